"""Goals: one objective (maximise / minimise / target a quantity, or none) and hard constraints.

The search asks a goal four things: ``score`` of a finished state (higher is better),
``bound`` (an optimistic score of any completion, given the oracle's :class:`Reach`),
``possible`` (can the constraints still hold), and ``accepts`` (a finished state that meets every constraint and the target). A new
kind of constraint is one class registered with :func:`register_constraint`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from statistics import NormalDist
from typing import ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, model_validator

from mogan_sym.planning import predicates as pr
from mogan_sym.planning.quantities import Placed, Quantity, Reach, TaskInfo, register_class, unknown_names
from mogan_sym.planning.state import State

Sense = Literal["maximize", "minimize", "target", "closest", "satisfy"]
_NORMAL = NormalDist()


def within(mean: float, sd: float, tol: float) -> float:
    """P(|x| <= tol) for x ~ N(mean, sd^2) (sd 0: whether |mean| <= tol)."""
    if sd <= 1e-12:
        return float(abs(mean) <= tol + 1e-9)
    return _NORMAL.cdf((tol - mean) / sd) - _NORMAL.cdf((-tol - mean) / sd)


@dataclass
class Objective:
    sense: Sense
    quantity: Quantity | None = None
    value: float | None = None  # target
    tolerance: float = 0.0  # how far a target may be missed, and a measured value may differ from a promised one
    confidence: float | None = None  # optimise the one-sided bound of the value at this level, not its mean
    slack: float = 0.0  # plans scored within this of the best count as equally good: the least risky is chosen

    @property
    def z(self) -> float:
        """Standard deviations between the mean and the optimised bound (0: the mean)."""
        return NormalDist().inv_cdf(self.confidence) if self.confidence else 0.0

    @property
    def aim(self) -> float:
        """The value a target or closest objective aims at (``parse_objective`` gives each one)."""
        assert self.value is not None, f"a {self.sense} objective without a value"
        return self.value

    def measure(self, s: State) -> float | None:
        """The quantity's value on ``s`` (None: no objective, or not measurable on ``s``)."""
        if self.quantity is None or not self.quantity.defined(s):
            return None
        return self.quantity.value(s)

    def score(self, s: State) -> float:
        """Higher is better. No objective: the plan least likely to collapse. With ``confidence``
        the value's pessimistic bound (mean -/+ z spread) counts, never more than the mean, so
        :meth:`bound` stays optimistic."""
        if self.quantity is None:
            return -s.risk
        v = self.quantity.value(s)
        doubt = self.z * self.quantity.spread(s) if self.confidence else 0.0
        if self.sense == "maximize":
            return v - doubt
        if self.sense == "minimize":
            return -(v + doubt)
        if self.sense == "closest":  # the nearer the better, however near
            return -(abs(v - self.aim) + doubt)
        # every plan within the tolerance is as good; outside, the miss is what counts
        return -max(0.0, abs(v - self.aim) + doubt - self.tolerance)

    def bound(self, s: State, reach: Reach) -> float:
        if self.quantity is None:
            return -s.risk  # risk never falls as objects are added
        lo, hi = self.quantity.bounds(s, reach)
        if self.sense == "maximize":
            return hi
        if self.sense == "minimize":
            return -lo
        miss = max(0.0, lo - self.aim, self.aim - hi)
        return -miss if self.sense == "closest" else -max(0.0, miss - self.tolerance)

    def met(self, s: State) -> bool:
        if self.sense != "target":
            return True
        assert self.quantity is not None, "a target objective without a quantity"
        return abs(self.quantity.value(s) - self.aim) <= self.tolerance + 1e-9

    def promise_kept(self, predicted: float | None, measured: float | None) -> bool | None:
        """Whether a measured value is the one the plan promised, within the tolerance (None:
        nothing was promised, as with no objective)."""
        if self.quantity is None or predicted is None:
            return None
        return measured is not None and abs(measured - predicted) <= self.tolerance + 1e-9

    def optimal(self, measured: float | None, optimum: float | None) -> bool | None:
        """Whether a measured value is within the tolerance of ``optimum`` (a target: misses it by
        at most the tolerance more than the optimum does); None when either is unknown."""
        if self.quantity is None or measured is None or optimum is None:
            return None
        tol = self.tolerance + 1e-9
        if self.sense == "maximize":
            return measured >= optimum - tol
        if self.sense == "minimize":
            return measured <= optimum + tol
        if self.sense == "closest":
            return abs(measured - self.aim) <= abs(optimum - self.aim) + tol
        return abs(measured - self.aim) <= max(abs(optimum - self.aim), self.tolerance) + tol

    def describe(self) -> str:
        if self.quantity is None:
            return "any plan that meets the constraints"
        at = f" (its {self.confidence:g} confidence bound)" if self.confidence else ""
        if self.slack > 0:
            at += f", the least risky plan within {self.slack:g} {self.quantity.unit} of the best"
        if self.sense == "target":
            return f"{self.quantity.label()} = {self.value:g} +- {self.tolerance:g} {self.quantity.unit}{at}"
        if self.sense == "closest":
            return f"{self.quantity.label()} as close to {self.value:g} {self.quantity.unit} as possible{at}"
        return f"{self.sense} {self.quantity.label()}{at}"


class Constraint:
    name: ClassVar[str] = ""
    Params: ClassVar[type[BaseModel]]
    shorthand: ClassVar[str | None] = None  # ``{first: cube}`` means ``{first: {object: cube}}`` when "object"

    def __init__(self, params: BaseModel, task: TaskInfo, slots: tuple[str, ...]) -> None:
        self.params = params
        self.task = task
        self.slots = slots

    def check(self) -> list[tuple[str, str]]:
        return []

    def names(self) -> tuple[str, ...]:
        """The objects the constraint names (kept apart from identical ones in the search)."""
        return ()

    def holds(self, s: State) -> bool:  # pragma: no cover
        raise NotImplementedError

    def possible(self, s: State, reach: Reach) -> bool:
        """False when no completion of ``s`` can satisfy the constraint (optimistic)."""
        return True

    def measure(self, s: State) -> float | None:
        """The value the constraint bounds, where it bounds one (a quantity range), on ``s``."""
        return None

    def distance(self, s: State) -> float:
        """How far ``s`` is from holding the constraint, >= 0 (0: no idea, or it could hold now): a
        heuristic that orders equally safe branches of a search without objective, never a bound."""
        return 0.0

    def doubt(self, s: State) -> float:
        """The chance that the constraint, holding on the predicted ``s``, fails under the
        prediction's spread (``State.sigma``); 0: no doubt (the default, and certain oracles)."""
        return 0.0

    def describe(self) -> str:
        return self.name


CONSTRAINTS: dict[str, type[Constraint]] = {}


def register_constraint(cls: type[Constraint]) -> type[Constraint]:
    """Make ``cls`` known to specs by its ``name`` (a name another class holds is refused)."""
    register_class(CONSTRAINTS, cls, "constraint")
    return cls


class RangeParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    min: float | None = None
    max: float | None = None


class QuantityRange(Constraint):
    """``{quantity: NAME, min: A, max: B}``: the quantity's value within [A, B]."""

    name = "range"
    params: RangeParams

    def __init__(self, params: RangeParams, quantity: Quantity) -> None:
        self.params = params
        self.quantity = quantity

    def names(self) -> tuple[str, ...]:
        return self.quantity.names()

    def measure(self, s: State) -> float | None:
        return self.quantity.value(s) if self.quantity.defined(s) else None

    def holds(self, s: State) -> bool:
        if not self.quantity.defined(s):
            return False
        v = self.quantity.value(s)
        return ((self.params.min is None or v >= self.params.min - 1e-9)
                and (self.params.max is None or v <= self.params.max + 1e-9))

    def possible(self, s: State, reach: Reach) -> bool:
        lo, hi = self.quantity.bounds(s, reach)
        return ((self.params.min is None or hi >= self.params.min - 1e-9)
                and (self.params.max is None or lo <= self.params.max + 1e-9))

    def describe(self) -> str:
        parts = [f"{self.params.min:g} <=" if self.params.min is not None else "",
                 self.quantity.label(), f"<= {self.params.max:g}" if self.params.max is not None else ""]
        return " ".join(p for p in parts if p)


class BridgeParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    legs: tuple[str, str] = ("left", "right")
    top: str = "center"
    tolerance: float = 0.01


@register_constraint
class Bridge(Constraint):
    """Legs at two slots of similar height (within ``tolerance``) and an object at the top slot
    resting across both (not on the table); with no collapse, as every plan."""

    name = "bridge"
    Params = BridgeParams
    params: BridgeParams

    def check(self) -> list[tuple[str, str]]:
        p = self.params
        out = [(f"legs[{i}]", f"unknown slot {s!r} (the spec's slots: {', '.join(self.slots)})")
               for i, s in enumerate(p.legs) if s not in self.slots]
        if p.top not in self.slots:
            out.append(("top", f"unknown slot {p.top!r} (the spec's slots: {', '.join(self.slots)})"))
        if len({*p.legs, p.top}) != 3:
            out.append(("legs", "the two legs and the top need three different slots"))
        return out

    def holds(self, s: State) -> bool:
        return bool(pr.bridge_tops(s, self.params.legs, self.params.top, self.params.tolerance))

    def possible(self, s: State, reach: Reach) -> bool:
        p = self.params
        # an object at the top slot standing on the table sits under the span: never a bridge
        for j in pr.leg(s, p.top):
            if s.boxes[j, 2] < p.tolerance:
                return False
        if not s.left and self.task.use_all:
            return self.holds(s)
        return True

    def doubt(self, s: State) -> float:
        """1 - P(the legs within the tolerance) for the likeliest top, with each leg's height a
        normal of its spread (the two legs' errors taken as independent)."""
        if not s.sigma:
            return 0.0
        p = self.params
        best = 0.0
        for _, jl, jr in pr.bridge_spans(s, p.legs, p.top, p.tolerance):
            d = s.boxes[jl, 5] - s.boxes[jr, 5]
            best = max(best, within(d, float(np.hypot(s.sigma[jl], s.sigma[jr])), p.tolerance))
        return 1.0 - best

    def distance(self, s: State) -> float:
        """The legs' height difference (m) while no top rests across them: even legs first."""
        p = self.params
        if self.holds(s):
            return 0.0
        return abs(s.slot_top(p.legs[0]) - s.slot_top(p.legs[1]))

    def describe(self) -> str:
        p = self.params
        return f"bridge (legs at {p.legs[0]} and {p.legs[1]} within {p.tolerance:g} m, top at {p.top})"


class ObjectParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    object: str


class _OneObject(Constraint):
    Params = ObjectParams
    params: ObjectParams
    shorthand = "object"

    def check(self) -> list[tuple[str, str]]:
        return unknown_names((self.params.object,), self.task, "object")

    def names(self) -> tuple[str, ...]:
        return (self.params.object,)


@register_constraint
class First(_OneObject):
    """``{first: NAME}``: the object is placed first, at the bottom of the compound."""

    name = "first"

    def holds(self, s: State) -> bool:
        return s.size > 0 and s.names[0] == self.params.object

    def possible(self, s: State, reach: Reach) -> bool:
        return s.size == 0 or self.holds(s)

    def describe(self) -> str:
        return f"{self.params.object} placed first"


@register_constraint
class Last(_OneObject):
    """``{last: NAME}``: the object is placed last (the plan's final placement)."""

    name = "last"

    def holds(self, s: State) -> bool:
        return s.size > 0 and s.names[-1] == self.params.object

    def possible(self, s: State, reach: Reach) -> bool:
        if self.params.object in s.left:
            return True
        return self.holds(s) and not (s.left and self.task.use_all)

    def describe(self) -> str:
        return f"{self.params.object} placed last"


class OnParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    object: str
    support: str

    @model_validator(mode="before")
    @classmethod
    def _pair(cls, v):
        if isinstance(v, (list, tuple)) and len(v) == 2:
            return {"object": v[0], "support": v[1]}
        return v


@register_constraint
class On(Constraint):
    """``{on: [A, B]}`` (or ``{on: {object: A, support: B}}``): A is placed after B and rests
    directly on B's top (within 1 cm, footprints overlapping, nothing between: a ball in a cup that
    stands on B is in the cup, not on B)."""

    name = "on"
    Params = OnParams
    params: OnParams

    def check(self) -> list[tuple[str, str]]:
        p = self.params
        out = unknown_names((p.object,), self.task, "object") + unknown_names((p.support,), self.task, "support")
        if p.object == p.support:
            out.append(("support", "an object cannot rest on itself"))
        return out

    def names(self) -> tuple[str, ...]:
        return self.params.object, self.params.support

    def holds(self, s: State) -> bool:
        return pr.rests_on(s, self.params.object, self.params.support)

    def possible(self, s: State, reach: Reach) -> bool:
        return self.params.object not in s.names or self.holds(s)

    def describe(self) -> str:
        return f"{self.params.object} directly on {self.params.support}"


class InParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    object: str
    container: str

    @model_validator(mode="before")
    @classmethod
    def _pair(cls, v):
        if isinstance(v, (list, tuple)) and len(v) == 2:
            return {"object": v[0], "container": v[1]}
        return v


@register_constraint
class In(Constraint):
    """``{in: [A, B]}`` (or ``{in: {object: A, container: B}}``): A is placed after B and is inserted
    inside it (its sides within B's, its top below B's top: a ball in a cup, a cup in a larger cup,
    a thin ring in a ring's hole; inside a cup nested in B counts)."""

    name = "in"
    Params = InParams
    params: InParams

    def check(self) -> list[tuple[str, str]]:
        p = self.params
        out = unknown_names((p.object,), self.task, "object") + unknown_names((p.container,), self.task, "container")
        if out:
            return out
        if p.object == p.container:
            return [("container", "an object cannot be inside itself")]
        a, b = self.task.sizes[p.object], self.task.sizes[p.container]
        if b.opening <= a.narrowest:
            what = (f"its opening is {b.opening:g} m" if b.opening else
                    "it is solid (only cups and rings hold objects)")
            return [("container", f"{p.object} ({a.narrowest:g} m across) cannot go inside {p.container}: {what}")]
        return []

    def names(self) -> tuple[str, ...]:
        return self.params.object, self.params.container

    def holds(self, s: State) -> bool:
        return pr.inside(s, self.params.object, self.params.container)

    def possible(self, s: State, reach: Reach) -> bool:
        return self.params.object not in s.names or self.holds(s)  # a placed object's effects do not change

    def describe(self) -> str:
        return f"{self.params.object} in {self.params.container}"


class OrderParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    objects: tuple[str, ...]

    @model_validator(mode="before")
    @classmethod
    def _list(cls, v):
        return {"objects": v} if isinstance(v, (list, tuple)) else v


@register_constraint
class Order(Constraint):
    """``{order: [A, B, C]}``: these objects are placed in this order (others may come between)."""

    name = "order"
    Params = OrderParams
    params: OrderParams

    def check(self) -> list[tuple[str, str]]:
        o = self.params.objects
        out = unknown_names(o, self.task, "objects")
        if len(o) < 2:
            out.append(("objects", "an order needs at least two objects"))
        if len(set(o)) != len(o):
            out.append(("objects", "an object is listed twice"))
        return out

    def names(self) -> tuple[str, ...]:
        return tuple(self.params.objects)

    def holds(self, s: State) -> bool:
        return pr.in_order(s, self.params.objects)

    def possible(self, s: State, reach: Reach) -> bool:
        placed = [n in s.names for n in self.params.objects]
        k = sum(placed)  # the placed ones must be the list's first k, in order
        return all(placed[:k]) and (k < 2 or pr.in_order(s, self.params.objects[:k]))

    def describe(self) -> str:
        return "order " + " < ".join(self.params.objects)


@dataclass
class Goal:
    objective: Objective
    constraints: list[Constraint]
    use_all: bool
    info: TaskInfo
    max_risk: float = 0.5  # a placement predicted to collapse with this probability is cut
    max_plan_risk: float = 1.0  # ... and a plan whose risk (1 - prod(1 - p_i)) would exceed this
    constraint_doubt: bool = False  # a plan's failure risk counts its constraints' doubt under the spread

    def reach(self, exact: bool) -> Reach:
        """The task's reach for an oracle kind (``TaskInfo.reach``), with ``most``: the fewest objects a
        ``placed`` range allows at most, so that the bounds add only that many more objects' rises."""
        caps = [int(math.floor(c.params.max + 1e-9)) for c in self.constraints
                if isinstance(c, QuantityRange) and isinstance(c.quantity, Placed) and c.params.max is not None]
        r = self.info.reach(exact)
        return replace(r, most=min(caps)) if caps else r

    def cut(self, s: State) -> bool:
        """Whether the search cuts ``s`` at its last placement: a predicted collapse, that placement's risk at
        ``max_risk`` or the plan's over ``max_plan_risk`` (a replayed plan is judged as the search judges it)."""
        return s.collapsed or s.p_steps[-1] >= self.max_risk or s.risk > self.max_plan_risk + 1e-9

    def finished(self, s: State) -> bool:
        """Whether ``s`` may end a plan (everything placed, or anything when not ``use_all``)."""
        return s.size > 0 and (not self.use_all or not s.left)

    def violated(self, s: State) -> list[str]:
        """What a finished state fails: collapse, constraints, the target."""
        out = ["collapse"] if s.collapsed else []
        out += [c.describe() for c in self.constraints if not c.holds(s)]
        q = self.objective.quantity
        if q is not None and not q.defined(s):
            out.append(f"{q.label()} cannot be measured (not every object it names is placed)")
        elif not self.objective.met(s):
            out.append(self.objective.describe())
        return out

    def accepts(self, s: State) -> bool:
        return not self.violated(s)

    def failure_risk(self, s: State) -> float:
        """The chance that a finished plan fails: some placement collapses (``State.risk``), and,
        with ``constraint_doubt``, that a constraint does not hold after all under the
        prediction's spread. Never below ``s.risk``, so the collapse risk of a branch bounds it
        from below."""
        holds = 1.0
        if self.constraint_doubt:
            for c in self.constraints:
                holds *= 1.0 - c.doubt(s)
        return s.risk if holds == 1.0 else 1.0 - (1.0 - s.risk) * holds

    def score(self, s: State) -> float:
        """The objective's score of a finished plan; with no objective, its safety (-failure risk)."""
        return -self.failure_risk(s) if self.objective.quantity is None else self.objective.score(s)

    def distance(self, s: State) -> float:
        """The constraints' :meth:`Constraint.distance`, summed (a search heuristic)."""
        return sum(c.distance(s) for c in self.constraints)

    def possible(self, s: State, reach: Reach) -> bool:
        return all(c.possible(s, reach) for c in self.constraints)
