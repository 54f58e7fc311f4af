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
from dataclasses import dataclass
from typing import ClassVar, Mapping

import numpy as np
from pydantic import BaseModel, ConfigDict

from mogan_sym.planning import predicates as pr
from mogan_sym.planning.state import State

SETTLE = 0.002  # m: a compound may settle this much under a new object
MAX_TILT = math.radians(60)  # a steeper tilt is a collapse, which the search cuts


@dataclass(frozen=True)
class Size:
    height: float
    width: float
    depth: float


@dataclass(frozen=True)
class TaskInfo:
    """What a quantity may know about the task besides the state: object sizes and kinds."""

    sizes: Mapping[str, Size]
    kinds: Mapping[str, str]
    use_all: bool
    slot_span: float  # m between the outermost slots

    def reach(self, exact: bool) -> Reach:
        return Reach.exact(self.sizes) if exact else Reach.tilted(self.sizes)


@dataclass(frozen=True)
class Reach:
    """Per object: the most one placement of it can raise the compound's top (``rise``), and
    the least height its top can end at (``stand``), for a given kind of oracle."""

    rise: Mapping[str, float]
    stand: Mapping[str, float]

    @staticmethod
    def exact(sizes: Mapping[str, Size]) -> "Reach":
        """Oracles whose boxes keep each object's height and rest at most on the compound's top
        (the learned oracle's geometry): an object raises the top by at most its height."""
        return Reach({n: s.height + SETTLE for n, s in sizes.items()}, {n: s.height - SETTLE for n, s in sizes.items()})

    @staticmethod
    def tilted(sizes: Mapping[str, Size]) -> "Reach":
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


def register_quantity(cls: type[Quantity]) -> type[Quantity]:
    QUANTITIES[cls.name] = cls
    return cls


def _rise(reach: Reach, names: tuple[str, ...]) -> float:
    return sum(reach.rise[n] for n in names)


@register_quantity
class Height(Quantity):
    """The compound's height over the table (m)."""

    name = "height"

    def value(self, s: State) -> float:
        return pr.height(s)

    def spread(self, s: State) -> float:
        return s.sigma[int(np.argmax(s.boxes[:, 5]))] if s.sigma else 0.0

    def bounds(self, s: State, reach: Reach) -> tuple[float, float]:
        lo = s.height - SETTLE * len(s.left)
        if self.task.use_all and s.left:
            # every object ends somewhere in the compound, its top at least this high
            lo = max(lo, max(reach.stand[n] for n in s.left))
        return lo, s.height + _rise(reach, s.left)


def _could_fit_inside(task: TaskInfo, name: str) -> bool:
    me = task.sizes[name]
    return any(o.width > me.width and o.depth > me.depth for n, o in task.sizes.items() if n != name)


def _could_enclose(task: TaskInfo, name: str) -> bool:
    me = task.sizes[name]
    return any(o.width < me.width or o.depth < me.depth for n, o in task.sizes.items() if n != name)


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


@register_quantity
class Hidden(Quantity):
    """How many objects a later object hides from the top camera (count; the verification
    also measures the camera's view, see ``visible`` in its report)."""

    name = "hidden"
    unit = "objects"

    def value(self, s: State) -> float:
        return float(sum(pr.covered(s, i) for i in range(s.size)))

    def bounds(self, s: State, reach: Reach) -> tuple[float, float]:
        return 0.0, float(s.size + len(s.left))


class PairParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    between: tuple[str, str]


@register_quantity
class Distance(Quantity):
    """Distance (m) between the centres of two named objects."""

    name = "distance"
    Params = PairParams

    def check(self) -> list[tuple[str, str]]:
        a, b = self.params.between
        out = [(f"between[{i}]", f"{n!r} is not one of the spec's objects")
               for i, n in enumerate((a, b)) if n not in self.task.kinds]
        if a == b:
            out.append(("between", "the two objects must differ"))
        return out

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
        top = s.height + _rise(reach, s.left)
        wide = self.task.slot_span + 2 * max(max(z.width, z.depth) for z in self.task.sizes.values())
        return 0.0, math.hypot(top, wide)

    def label(self) -> str:
        return f"distance({self.params.between[0]}, {self.params.between[1]})"
