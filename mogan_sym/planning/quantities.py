"""Quantities a goal can maximise, minimise, aim at or bound, registered by name.

A quantity is one small class: ``value(state)`` on a (predicted or measured) state, and
``bounds(state, reach)``, an optimistic interval of the value any completion of the state can
reach (the branch-and-bound prunes with it; :class:`Reach` says how far the oracle's placements
can move the compound's top). Register a new one with :func:`register_quantity`::

    @register_quantity
    class TopKind(Quantity):
        name = "top_is_ball"
        def value(self, s): return float(bool(s.names) and self.task.kinds[s.names[-1]] == "ball")
        def bounds(self, s, reach): return (0.0, 1.0)
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import ClassVar, Protocol, TypeVar

import numpy as np
from pydantic import BaseModel, ConfigDict, field_validator

from mogan_sym.planning import predicates as pr
from mogan_sym.planning.state import State

SETTLE = 0.002  # m: a compound may settle this much under a new object
MAX_TILT = math.radians(60)  # a steeper tilt is a collapse, which the search cuts


@dataclass(frozen=True)
class Size:
    height: float
    width: float
    depth: float
    opening: float = 0.0  # m: the widest object that can pass into or over it (a ring's hole, a cup's rim); 0: solid
    core: float | None = None  # m: its narrowest horizontal section (a pole's rod); None: min(width, depth)

    @property
    def narrowest(self) -> float:
        return min(self.width, self.depth) if self.core is None else self.core


@dataclass(frozen=True)
class TaskInfo:
    """What a quantity may know about the task besides the state: object sizes and kinds."""

    sizes: Mapping[str, Size]
    kinds: Mapping[str, str]
    use_all: bool
    slot_span: float  # m between the outermost slots
    named: frozenset[str] = frozenset()  # objects the goal names (kept apart from identical ones)
    shapes: Mapping[str, str] = field(default_factory=dict)  # name -> pole / ring / cup / ball / cube

    @property
    def identity(self) -> dict[str, str]:
        """What makes two objects interchangeable in a search state: their kind, except for the
        objects the goal names (``ball_1`` on top is not ``ball_2`` on top)."""
        return {n: (f"{k}#{n}" if n in self.named else k) for n, k in self.kinds.items()}

    def reach(self, exact: bool) -> Reach:
        return Reach.exact(self.sizes) if exact else Reach.tilted(self.sizes)


@dataclass(frozen=True)
class Reach:
    """Per object: the most one placement of it can raise the compound's top (``rise``), and
    the least height its top can end at (``stand``), for a given kind of oracle."""

    rise: Mapping[str, float]
    stand: Mapping[str, float]
    most: int | None = None  # the most objects a plan may place (a ``placed`` range's max; None: all)

    @staticmethod
    def exact(sizes: Mapping[str, Size]) -> Reach:
        """Oracles whose boxes keep each object's height and rest at most on the compound's top
        (the learned oracle's geometry): an object raises the top by at most its height."""
        return Reach({n: s.height + SETTLE for n, s in sizes.items()}, {n: s.height - SETTLE for n, s in sizes.items()})

    @staticmethod
    def tilted(sizes: Mapping[str, Size]) -> Reach:
        """Any physical outcome without collapse: a box tilted up to 60 degrees stands at most
        h cos t + w sin t tall (balls: their diameter) -- what the simulator oracle can measure."""
        rise, stand = {}, {}
        for n, s in sizes.items():
            w = max(s.width, s.depth)
            best = math.atan2(w, s.height)
            t = min(best, MAX_TILT)
            rise[n] = s.height * math.cos(t) + w * math.sin(t) + SETTLE
            stand[n] = min(s.height, s.height * math.cos(MAX_TILT) + w * math.sin(MAX_TILT)) - SETTLE
        return Reach(rise, stand)


class NoParams(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Quantity:
    name: ClassVar[str] = ""
    unit: ClassVar[str] = "m"
    Params: ClassVar[type[BaseModel]] = NoParams

    @property
    def default_tolerance(self) -> float:
        """How far a measured value may differ from a promised one by default: 1 cm for
        lengths, exact for counts."""
        return 0.01 if self.unit == "m" else 0.0

    def __init__(self, params: BaseModel, task: TaskInfo) -> None:
        self.params = params
        self.task = task

    def check(self) -> list[tuple[str, str]]:
        """(key, problem) pairs for parameters that do not fit the task (unknown objects...)."""
        return []

    def names(self) -> tuple[str, ...]:
        """The objects the quantity is about by name (none: it is about the compound)."""
        return ()

    def limits(self) -> tuple[float, float]:
        """Simple bounds of any value (used to refuse impossible targets before searching)."""
        return self.bounds(State.empty(tuple(self.task.kinds), self.task.kinds), self.task.reach(False))

    def defined(self, s: State) -> bool:
        """Whether ``value`` can be measured on ``s`` (e.g. a distance needs both objects placed)."""
        return True

    def spread(self, s: State) -> float:
        """The standard deviation of ``value`` on a predicted ``s`` (from the boxes' ``sigma``;
        0 for counts and for oracles that are certain)."""
        return 0.0

    def value(self, s: State) -> float:  # pragma: no cover - every quantity defines it
        raise NotImplementedError

    def bounds(self, s: State, reach: Reach) -> tuple[float, float]:  # pragma: no cover
        raise NotImplementedError

    def label(self) -> str:
        return self.name


QUANTITIES: dict[str, type[Quantity]] = {}


class _Named(Protocol):
    name: ClassVar[str]


_N = TypeVar("_N", bound=_Named)


def register_class(registry: dict[str, type[_N]], cls: type[_N], what: str) -> None:
    """Register ``cls`` under its name; the same class again (a plugin loaded twice) is a no-op."""
    if not cls.name:
        raise ValueError(f"a {what} class needs a name (class attribute `name`)")
    old = registry.get(cls.name)
    if old is not None and (old.__module__, old.__qualname__) != (cls.__module__, cls.__qualname__):
        raise ValueError(f"{what} {cls.name!r} is already registered by {old.__module__}.{old.__qualname__}")
    registry[cls.name] = cls


def register_quantity(cls: type[Quantity]) -> type[Quantity]:
    """Make ``cls`` known to specs by its ``name`` (a name another class holds is refused)."""
    register_class(QUANTITIES, cls, "quantity")
    return cls


def _rise(reach: Reach, s: State) -> float:
    """The most the objects left can raise ``s``'s top: each one's rise, or, when a plan may place
    only ``reach.most`` objects, the largest rises of as many as may still come."""
    rises = [reach.rise[n] for n in s.left]
    more = len(rises) if reach.most is None else max(0, reach.most - s.size)
    if more < len(rises):
        rises = sorted(rises, reverse=True)[:more]
    return sum(rises)


class OneParams(BaseModel):
    """``of``: one object (default: the whole compound)."""

    model_config = ConfigDict(extra="forbid")
    of: str | None = None


@register_quantity
class Height(Quantity):
    """The compound's height over the table (m), or with ``of`` the top of that object."""

    name = "height"
    Params = OneParams
    params: OneParams

    def check(self) -> list[tuple[str, str]]:
        return unknown_names((self.params.of,), self.task, "of") if self.params.of else []

    def names(self) -> tuple[str, ...]:
        return (self.params.of,) if self.params.of else ()

    def defined(self, s: State) -> bool:
        return self.params.of is None or self.params.of in s.names

    def value(self, s: State) -> float:
        if self.params.of is not None:
            return float(s.boxes[s.index(self.params.of), 5])
        return pr.height(s)

    def spread(self, s: State) -> float:
        if not s.sigma:
            return 0.0
        j = s.index(self.params.of) if self.params.of is not None else int(np.argmax(s.boxes[:, 5]))
        return s.sigma[j]

    def bounds(self, s: State, reach: Reach) -> tuple[float, float]:
        of = self.params.of
        if of is not None:
            if of in s.names:
                v = self.value(s)
                return v, v  # a placed object's predicted box does not move
            return reach.stand[of], s.height + _rise(reach, s)
        lo = s.height - SETTLE * len(s.left)
        if self.task.use_all and s.left:
            # every object ends somewhere in the compound, its top at least this high
            lo = max(lo, max(reach.stand[n] for n in s.left))
        return lo, s.height + _rise(reach, s)

    def label(self) -> str:
        return f"height({self.params.of})" if self.params.of else "height"


def _could_fit_inside(task: TaskInfo, name: str) -> bool:
    """Whether some other object's opening (a cup's rim, a ring's hole) is wider than this one's
    narrowest section: else it can never be inside another."""
    me = task.sizes[name].narrowest
    return any(o.opening > me for n, o in task.sizes.items() if n != name)


def _could_enclose(task: TaskInfo, name: str) -> bool:
    """Whether this object's opening is wider than some other object's narrowest section (a ring
    over a pole's rod, a cup turned over a ball): solid objects enclose nothing."""
    me = task.sizes[name].opening
    return any(o.narrowest < me for n, o in task.sizes.items() if n != name)


@register_quantity
class Occluded(Quantity):
    """How many objects are inserted inside another (count)."""

    name = "occluded"
    unit = "objects"

    def value(self, s: State) -> float:
        return float(sum(pr.occluded(s, j) for j in range(1, s.size)))

    def bounds(self, s: State, reach: Reach) -> tuple[float, float]:
        v = self.value(s)
        # only an object narrower than some other can end up inside it
        return v, v + sum(_could_fit_inside(self.task, n) for n in s.left)


@register_quantity
class Occluding(Quantity):
    """How many objects enclose the top part of the compound (count)."""

    name = "occluding"
    unit = "objects"

    def value(self, s: State) -> float:
        return float(sum(pr.occluding(s, j) for j in range(1, s.size)))

    def bounds(self, s: State, reach: Reach) -> tuple[float, float]:
        v = self.value(s)
        return v, v + sum(_could_enclose(self.task, n) for n in s.left)


def unknown_names(names, task: TaskInfo, key: str) -> list[tuple[str, str]]:
    """(key, problem) for every name that is not one of the spec's objects."""
    return [(f"{key}[{i}]" if len(names) > 1 else key, f"{n!r} is not one of the spec's objects")
            for i, n in enumerate(names) if n not in task.kinds]


class OfParams(BaseModel):
    """``of``: one object or a list (default: every object)."""

    model_config = ConfigDict(extra="forbid")
    of: tuple[str, ...] | None = None

    @field_validator("of", mode="before")
    @classmethod
    def _one(cls, v):
        return (v,) if isinstance(v, str) else v


def _opaque(task: TaskInfo, names) -> list[bool]:
    """Which objects hide what is below them from the top camera (rings do not: it sees through the hole)."""
    return [task.shapes.get(n) != "ring" for n in names]


class _OfObjects(Quantity):
    unit = "objects"
    Params = OfParams
    params: OfParams

    def check(self) -> list[tuple[str, str]]:
        return unknown_names(self.params.of or (), self.task, "of")

    def names(self) -> tuple[str, ...]:
        return tuple(self.params.of or ())

    def _of(self) -> set[str]:
        return set(self.params.of or self.task.kinds)

    def _covered(self, s: State) -> list[bool]:
        opaque = _opaque(self.task, s.names)
        return [pr.covered(s, i, opaque) for i in range(s.size)]

    def _can_cover(self, s: State) -> bool:
        return any(_opaque(self.task, s.left))

    def label(self) -> str:
        return f"{self.name}({', '.join(self.params.of)})" if self.params.of else self.name


@register_quantity
class Hidden(_OfObjects):
    """How many objects (``of``: these, default all) a later object hides from the top camera
    (count; rings hide nothing; the verification also counts the camera's pixels, ``visible``)."""

    name = "hidden"

    def value(self, s: State) -> float:
        of = self._of()
        return float(sum(c for n, c in zip(s.names, self._covered(s)) if n in of))

    def bounds(self, s: State, reach: Reach) -> tuple[float, float]:
        of, covered = self._of(), self._covered(s)  # once: the search asks for every child
        v = float(sum(c for n, c in zip(s.names, covered) if n in of))
        if not self._can_cover(s):
            return v, v  # a hidden object stays hidden; nothing left can hide another
        open_placed = sum(n in of and not c for n, c in zip(s.names, covered))
        of_left = sum(n in of for n in s.left)
        if of_left == len(s.left):  # the last of them to be placed has nothing above it
            of_left -= 1
        return v, v + open_placed + max(of_left, 0)


@register_quantity
class Visible(_OfObjects):
    """How many placed objects (``of``: these, default all) the top camera sees (count; the
    complement of ``hidden`` among the placed ones)."""

    name = "visible"

    def value(self, s: State) -> float:
        of = self._of()
        return float(sum(not c for n, c in zip(s.names, self._covered(s)) if n in of))

    def bounds(self, s: State, reach: Reach) -> tuple[float, float]:
        v = self.value(s)
        of = self._of()
        of_left = sum(n in of for n in s.left)
        lo = 0.0 if self._can_cover(s) else v + (of_left if self.task.use_all else 0)
        return lo, v + of_left


@register_quantity
class Placed(Quantity):
    """How many objects the plan places (count; with ``use_all: false`` a plan may leave some)."""

    name = "placed"
    unit = "objects"

    def value(self, s: State) -> float:
        return float(s.size)

    def bounds(self, s: State, reach: Reach) -> tuple[float, float]:
        full = float(s.size + len(s.left))
        return (full if self.task.use_all else float(s.size)), full


class PairParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    between: tuple[str, str]


@register_quantity
class Distance(Quantity):
    """Distance (m) between the centres of two named objects."""

    name = "distance"
    Params = PairParams
    params: PairParams

    def check(self) -> list[tuple[str, str]]:
        a, b = self.params.between
        out = unknown_names((a, b), self.task, "between")
        if a == b:
            out.append(("between", "the two objects must differ"))
        return out

    def names(self) -> tuple[str, ...]:
        return tuple(self.params.between)

    def defined(self, s: State) -> bool:
        return all(n in s.names for n in self.params.between)

    def value(self, s: State) -> float:
        a, b = self.params.between
        return pr.distance(s, a, b)

    def spread(self, s: State) -> float:
        if not s.sigma:
            return 0.0
        a, b = self.params.between
        return float(np.hypot(s.sigma[s.index(a)], s.sigma[s.index(b)]))  # heights only: x-y come from the slots

    def bounds(self, s: State, reach: Reach) -> tuple[float, float]:
        a, b = self.params.between
        if a in s.names and b in s.names:
            v = self.value(s)
            return v, v
        top = s.height + _rise(reach, s)
        wide = self.task.slot_span + 2 * max(max(z.width, z.depth) for z in self.task.sizes.values())
        return 0.0, math.hypot(top, wide)

    def label(self) -> str:
        return f"distance({self.params.between[0]}, {self.params.between[1]})"
