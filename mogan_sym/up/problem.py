"""A goal spec as a unified-planning ``Problem``.

Objects of type ``Obj`` (the spec's objects) and ``Slot``; one action per placement kind
(``place_up(o, s)``, and ``place_down(o, s)`` where the spec allows turning objects over).
Fluents: ``placed(o)``, ``order(o)`` (1 for the first object placed, 0 while waiting),
``at(o, s)``, ``down(o)``, ``n_placed``, and the predicted geometry ``top(o)``, ``bottom(o)``,
``height``, ``collapsed``, ``value`` (the objective's quantity) and ``ok`` (the constraints
hold). The geometry fluents are set by a ``SimulatedEffect`` that rebuilds the compound from
the state and asks the oracle, so UP's ``PlanValidator`` replays the oracle's (the model's)
predictions: it checks a plan's consistency with the model, not with reality -- PyBullet
verification stays the judge.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from fractions import Fraction

import unified_planning.model as upm
from unified_planning.shortcuts import (
    LT,
    BoolType,
    Equals,
    IntType,
    MaximizeExpressionOnFinalState,
    MinimizeExpressionOnFinalState,
    Not,
    Plus,
    RealType,
    UserType,
)

from mogan_sym.actions import Action, Orientation
from mogan_sym.planning.oracle import Oracle, Query
from mogan_sym.planning.spec import Task
from mogan_sym.planning.state import State

_NUMBER = itertools.count()
ATTACHED: dict[str, tuple[Task, Oracle]] = {}  # problem name -> what the mogan-bfs engine solves it with


def _real(x: float) -> Fraction:
    return Fraction(round(float(x) * 1_000_000), 1_000_000)


class _Replayer:
    """Rebuilds our State from a UP state's order/at/down fluents, asking the oracle once per new prefix."""

    def __init__(self, task: Task, oracle: Oracle) -> None:
        self.task, self.oracle = task, oracle
        self.cache: dict[tuple, State] = {(): task.root()}

    def state(self, steps: tuple[tuple[str, Action], ...]) -> State:
        s = self.cache.get(steps)
        if s is None:
            parent = self.state(steps[:-1])
            name, action = steps[-1]
            o = self.oracle.predict([Query(parent, name, action)])[0]
            s = parent.then(name, action, o, self.task.info.identity)
            self.cache[steps] = s
        return s


def build_problem(task: Task, oracle: Oracle) -> upm.Problem:
    """The UP problem of ``task`` whose geometry comes from ``oracle``; attached for ``mogan-bfs``."""
    obj_t, slot_t = UserType("Obj"), UserType("Slot")
    n = len(task.objects)
    problem = upm.Problem(f"mogan_{task.name}_{next(_NUMBER)}")
    objs = {name: upm.Object(name, obj_t) for name in task.objects}
    slot_list = list(dict.fromkeys(a.slot for a in task.actions))
    slots = {s.name: upm.Object(s.name, slot_t) for s in slot_list}
    problem.add_objects(list(objs.values()) + list(slots.values()))
    placed = upm.Fluent("placed", BoolType(), o=obj_t)
    order = upm.Fluent("order", IntType(0, n), o=obj_t)
    at = upm.Fluent("at", BoolType(), o=obj_t, s=slot_t)
    down = upm.Fluent("down", BoolType(), o=obj_t)
    n_placed = upm.Fluent("n_placed", IntType(0, n))
    top = upm.Fluent("top", RealType(), o=obj_t)
    bottom = upm.Fluent("bottom", RealType(), o=obj_t)
    height = upm.Fluent("height", RealType())
    collapsed = upm.Fluent("collapsed", BoolType())
    value = upm.Fluent("value", RealType())
    ok = upm.Fluent("ok", BoolType())
    for f, default in ((placed, False), (order, 0), (at, False), (down, False), (n_placed, 0), (top, 0),
                       (bottom, 0), (height, 0), (collapsed, False), (value, 0), (ok, False)):
        problem.add_fluent(f, default_initial_value=default)
    replay = _Replayer(task, oracle)
    goal, objective = task.goal, task.goal.objective
    by_slot = {s.name: s for s in slot_list}

    def steps_of(state, env_objs, extra: tuple[str, Action]) -> tuple[tuple[str, Action], ...]:
        rows = []
        for name, o in env_objs.items():
            k = state.get_value(order(o)).constant_value()
            if k > 0:
                slot = next(sn for sn, so in slots.items() if state.get_value(at(o, so)).bool_constant_value())
                flip = Orientation.DOWN if state.get_value(down(o)).bool_constant_value() else Orientation.UP
                rows.append((k, name, Action(by_slot[slot], flip)))
        rows.sort()
        return tuple((nm, a) for _, nm, a in rows) + (extra,)

    def effect_for(orientation: Orientation) -> Callable:
        def fun(_problem, state, params):
            o_exp, s_exp = params.values()
            name = o_exp.object().name
            act = Action(by_slot[s_exp.object().name], orientation)
            s = replay.state(steps_of(state, objs, (name, act)))
            box = s.boxes[-1]
            v = objective.measure(s)  # None on a partial state where it cannot be measured
            holds = not [w for w in goal.violated(s) if w != "collapse"]
            v = 0.0 if v is None else abs(v - objective.value) if objective.sense == "closest" else v
            env = _problem.environment.expression_manager
            return [env.Real(_real(box[5])), env.Real(_real(box[2])), env.Real(_real(s.height)),
                    env.Bool(s.collapsed), env.Real(_real(v)), env.Bool(holds)]
        return fun

    orientations = list(dict.fromkeys(a.orientation for a in task.actions))
    for flip in orientations:
        act = upm.InstantaneousAction(f"place_{flip.value}", o=obj_t, s=slot_t)
        o, s = act.parameter("o"), act.parameter("s")
        act.add_precondition(Not(placed(o)))
        act.add_precondition(Not(collapsed()))
        act.add_effect(placed(o), True)
        act.add_effect(order(o), Plus(n_placed(), 1))
        act.add_increase_effect(n_placed(), 1)
        act.add_effect(at(o, s), True)
        if flip is Orientation.DOWN:
            act.add_effect(down(o), True)
        act.set_simulated_effect(upm.SimulatedEffect(
            [top(o), bottom(o), height(), collapsed(), value(), ok()], effect_for(flip)))
        problem.add_action(act)
    problem.add_goal(Not(collapsed()))
    if goal.use_all:
        for o in objs.values():
            problem.add_goal(placed(o))
    else:
        problem.add_goal(Not(Equals(n_placed(), 0)))
    if goal.constraints or objective.sense == "target":
        problem.add_goal(ok())
    for c in goal.constraints:  # what a position constraint says is symbolic: PDDL planners see it too
        for g in _order_goals(c, {n: order(o) for n, o in objs.items()}, placed, objs, n if goal.use_all else n_placed()):
            problem.add_goal(g)
    if objective.sense == "maximize":
        problem.add_quality_metric(MaximizeExpressionOnFinalState(value()))
    elif objective.sense in ("minimize", "closest"):  # closest: value holds the miss |quantity - value|
        problem.add_quality_metric(MinimizeExpressionOnFinalState(value()))
    ATTACHED[problem.name] = (task, oracle)
    return problem


def _order_goals(c, order_of: dict, placed, objs: dict, last) -> list:
    """The goals of a first / last / order constraint over the ``order`` fluents (others: none; the
    ``ok`` fluent carries every constraint for the validator)."""
    name = type(c).name
    if name == "first":
        return [Equals(order_of[c.params.object], 1)]
    if name == "last":
        return [placed(objs[c.params.object]), Equals(order_of[c.params.object], last)]
    if name == "order":
        seq = c.params.objects
        return [placed(objs[a]) for a in seq] + [LT(order_of[a], order_of[b]) for a, b in zip(seq, seq[1:])]
    return []
