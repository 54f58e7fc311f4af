"""The discovered symbols as a real, deterministic PDDL domain (a unified-planning ``Problem``).

Types: ``obj`` with one subtype per discovered object category (``k0``, ``k1``, ...), ``slot``
and ``level``. Boolean fluents only: ``waiting``, ``placed``, ``down`` (turned over), per slot
``empty``, ``surface``, ``inner``, ``hollow`` (nothing sunk into the surface), and where the goal
needs them ``on`` (rests directly on), ``inside`` (is inserted inside), ``closed`` (the last object is placed), ``rk`` (with an additive
objective: the plan's risk so far, in steps of 1/20 of ``max_plan_risk``'s -ln(1 - r), so a plan
cannot pass the limit; without one the costs are the risks and the cheapest plan the safest), ``bridged``/``capped`` (a span over two legs), and *counters*:
``cnt_i(level)`` for each bounded quantity and ``lvl(slot, level)`` for a bridge's legs, moved by
static ``add_d`` relations (level + d). One operator per category tuple and action with a
non-collapsing effect code; its effects are the code's: a rising placement makes the new object
the surface, a sinking one makes it the inner object, a span bridges. Action costs (constants)
carry the objective's loss against the best single placement (x10) plus the predicted risk
(``-10 ln(1 - p)``), or without an additive objective ``1 - 100 ln(1 - p)``: the plan's risk.
With ``use_all: false`` a ``skip`` action leaves an object out at the cost of a placement that
gains nothing, so every plan decides every object and costs compare plans of any length.
The goal encodes every constraint it can: all placed (or the placed range), first and order
(an object's operators need what it waits for placed: the goal's objects have categories of
their own, so these are preconditions on constants), last, on, bridge, and quantity ranges and targets over counters; what it cannot (a distance) is named
in ``Abstraction.left_to_refinement`` and in the file's header.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import unified_planning.model as upm
from unified_planning.shortcuts import And, BoolType, Int, MinimizeActionCosts, Not, Or, UserType

from mogan_sym.actions import Action, Orientation
from mogan_sym.planning.goals import First, In, Last, On, Order
from mogan_sym.symbols.effects import GRID, Abstraction, Summary


class BuiltProblem(upm.Problem):
    """A UP problem that is not changed once :func:`build` has made it (:meth:`seal`), so that what UP
    derives from the whole problem is derived once: UP computes ``kind`` and the static fluents afresh
    on every access -- five times per Fast Downward call through ``OneshotPlanner`` and the PDDL writer,
    ~0.2 s each at 255 operators, more than the planner's own run."""

    _static: frozenset | None = None
    _unused: frozenset | None = None
    _kind: upm.ProblemKind | None = None

    def seal(self) -> BuiltProblem:
        self._static = frozenset(super().get_static_fluents())
        self._unused = frozenset(super().get_unused_fluents())
        self._kind = super().kind  # from the sets above
        return self

    @property
    def kind(self) -> upm.ProblemKind:
        return super().kind if self._kind is None else self._kind

    def get_static_fluents(self) -> set:
        return super().get_static_fluents() if self._static is None else set(self._static)

    def get_unused_fluents(self) -> set:
        return super().get_unused_fluents() if self._unused is None else set(self._unused)


@dataclass(frozen=True)
class Operator:
    name: str
    kind: str
    cats: tuple[str, ...]
    actions: tuple[Action, ...]  # the context's actions, then the placement's
    summary: Summary
    cost: int

    @property
    def action(self) -> Action:
        return self.actions[-1]


RISK_LEVELS = 20  # the plan-risk budget in this many steps
SKIP = "skip"  # with use_all: false, leaving an object out is an action too (every plan decides every object)


@dataclass
class SymbolicProblem:
    problem: upm.Problem
    operators: dict[str, Operator]
    abstraction: Abstraction
    skip_cost: int | None = None  # the skip action's cost (None: use_all, no skip action)
    removed: tuple[str, ...] = ()  # discovered operators left out (the learned model refuted them on this task)

    def placements(self, plan) -> list[str]:
        """The names of the plan's placing actions (skips left out), in order."""
        return [ai.action.name for ai in plan.actions if ai.action.name != SKIP]

    def steps(self, plan) -> list[tuple[str, Action]]:
        """(object, action) per placement of a plan of this problem (or of its PDDL read back)."""
        out = []
        for ai in plan.actions:
            if ai.action.name == SKIP:
                continue
            op = self.operators[ai.action.name]  # parameters: the context's objects, then the placed one
            out.append((ai.actual_parameters[len(op.cats) - 1].object().name, op.action))
        return out


def _ident(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]", "_", text)


def _gain_range(ab: Abstraction) -> tuple[int, int]:
    """The best and worst single placement's objective gain, each counted against leaving it out (0)."""
    gains = [r.summary.gain for r in ab.records if not r.summary.collapses]
    return max(gains + [0]), min(gains + [0])


def operators(ab: Abstraction) -> list[Operator]:
    """One operator per (record kind, category tuple, actions) whose effect does not collapse."""
    groups: dict[tuple, Summary] = {}
    for r in ab.records:
        if r.summary.collapses:
            continue
        cats = tuple(ab.category[n] for n, _ in r.context) + (ab.category[r.name],)
        groups.setdefault((r.kind, cats, tuple(a for _, a in r.context) + (r.action,)), r.summary)
    obj = ab.task.goal.objective
    best, worst = _gain_range(ab)
    out = []
    for i, ((kind, cats, acts), s) in enumerate(sorted(groups.items(), key=lambda kv: repr(kv[0]))):
        if ab.objective_unit is not None:  # the objective first; risk (in tenths of its unit) breaks ties
            cost = 10 * (best - s.gain if obj.sense == "maximize" else s.gain - worst) + s.risk // 10
        else:  # no additive objective: the plan's risk (costs add up to -100 ln(1 - risk)), then length
            cost = 1 + s.risk
        a = acts[-1]
        name = _ident(f"{kind}_{'_'.join(cats)}_{i}__{a.slot.name}__{a.orientation.value}")
        out.append(Operator(name, kind, cats, acts, s, int(cost)))
    return out


def build(ab: Abstraction, banned: set[str] | frozenset = frozenset(), exact: bool = True) -> SymbolicProblem:
    """The UP problem of the abstraction (see the module docstring), without the ``banned`` operators.
    ``exact=False`` leaves out the plan-risk counter and the skip action: a smaller problem for a
    satisficing planner that does not weigh costs anyway (LAMA's first plan)."""
    ops = [op for op in operators(ab) if op.name not in banned]
    d = _Domain(ab, exact)
    costs = {d.operator(op): Int(op.cost) for op in ops}
    d.initial_state()
    d.goals()
    skip_cost = d.skip(costs) if not ab.task.goal.use_all and exact else None
    d.problem.add_quality_metric(MinimizeActionCosts(costs, default=Int(1)))
    return SymbolicProblem(d.problem.seal(), {op.name: op for op in ops}, ab, skip_cost, tuple(sorted(banned)))


class _Domain:
    """The UP problem :func:`build` makes: its types, objects and fluents, declared in the order
    the PDDL lists them, then one action per operator, the initial state and the goal."""

    def __init__(self, ab: Abstraction, exact: bool) -> None:
        self.ab, self.task, self.goal = ab, ab.task, ab.task.goal
        self.bridge = ab.bridge
        self.members = ab.members()
        self.obj_t = UserType("obj")
        self.cat_t = {k: UserType(k, self.obj_t) for k in self.members}
        self.slot_t, self.level_t, self.risk_t = UserType("slot"), UserType("level"), UserType("risk")
        self.problem = BuiltProblem(_ident(f"mogan_sym_{self.task.name}"))
        self.objs = {n: upm.Object(n, self.cat_t[ab.category[n]]) for n in self.task.objects}
        slot_names = list(dict.fromkeys(a.slot.name for a in self.task.actions))
        self.slots = {s: upm.Object(f"slot_{s}", self.slot_t) for s in slot_names}
        self.problem.add_objects(list(self.objs.values()) + list(self.slots.values()))
        self._columns()
        self._levels()
        self._risk(exact)
        self.lvl = self.fluent("lvl", s=self.slot_t, l=self.level_t) if self.bridge else None
        self.add = _Shifts("add", self.level_t, self.levels, self.fluent)

    def _columns(self) -> None:
        """The fluents of objects and columns, and those only the goal's constraints need."""
        fluent, obj_t, slot_t, task, goal, bridge = (self.fluent, self.obj_t, self.slot_t, self.task, self.goal,
                                                     self.bridge)
        self.waiting, self.placed = fluent("waiting", o=obj_t), fluent("placed", o=obj_t)
        turned = any(a.orientation is Orientation.DOWN for a in task.actions)
        self.down = fluent("down", o=obj_t) if turned else None
        self.empty, self.hollow = fluent("empty", True, s=slot_t), fluent("hollow", True, s=slot_t)
        self.surface, self.inner = fluent("surface", s=slot_t, o=obj_t), fluent("inner", s=slot_t, o=obj_t)
        self.started = fluent("started")
        self.needs_pairs: list[tuple[str, str]] = []
        for c in goal.constraints:
            if isinstance(c, First):
                self.needs_pairs += [(n, c.params.object) for n in task.objects if n != c.params.object]
            elif isinstance(c, Order):
                self.needs_pairs += list(zip(c.params.objects[1:], c.params.objects))
        self.closing = [c.params.object for c in goal.constraints if isinstance(c, Last)]
        self.closed = fluent("closed") if self.closing else None
        self.on = fluent("on", o=obj_t, u=obj_t) if any(isinstance(c, On) for c in goal.constraints) else None
        self.inside = (fluent("inside", o=obj_t, u=obj_t) if any(isinstance(c, In) for c in goal.constraints)
                       else None)
        self.bridged = fluent("bridged") if bridge else None
        self.spanning = fluent("spanning", o=obj_t) if bridge else None
        self.capped = fluent("capped", s=slot_t) if bridge else None

    def _levels(self) -> None:
        """Level objects, enough for every counter and leg, and the counters over them."""
        task, bridge, ab = self.task, self.bridge, self.ab
        tallest = sum(task.info.sizes[n].height for n in task.objects)
        self.leg_unit = max(GRID, bridge.params.tolerance) if bridge else GRID  # a leg's level: steps of the tolerance
        self.n_levels = 1 + max([int(tallest / self.leg_unit) + 2 if bridge else 0]
                                + [int(tallest / c.unit) + 2 if c.unit == GRID else len(task.objects) + 1
                                   for c in ab.counters])
        self.levels = ([upm.Object(f"h{i}", self.level_t) for i in range(self.n_levels)]
                       if (ab.counters or bridge) else [])
        self.problem.add_objects(self.levels)
        self.cnt = [self.fluent(f"cnt_{i}", l=self.level_t) for i in range(len(ab.counters))]

    def _risk(self, exact: bool) -> None:
        """The plan-risk counter: the risks -100 ln(1 - p) add up to at most -100 ln(1 - max_plan_risk).
        Without an additive objective the costs are those risks, so the cheapest plan is the safest
        and needs no counter."""
        goal = self.goal
        cap = (-100 * math.log(1 - goal.max_plan_risk) if goal.max_plan_risk < 1 and exact
               and self.ab.objective_unit is not None else None)
        self.risk_unit = max(1.0, cap / RISK_LEVELS) if cap is not None else 1.0
        self.risk_levels = ([upm.Object(f"r{i}", self.risk_t) for i in range(int(cap / self.risk_unit) + 1)]
                            if cap is not None else [])
        self.problem.add_objects(self.risk_levels)
        self.rk = self.fluent("rk", r=self.risk_t) if cap is not None else None
        self.radd = _Shifts("risk_add", self.risk_t, self.risk_levels, self.fluent)

    def fluent(self, name: str, default: bool = False, **params) -> upm.Fluent:
        f = upm.Fluent(name, BoolType(), **params)
        self.problem.add_fluent(f, default_initial_value=default)
        return f

    def leg_steps(self, rise: int) -> int:
        return round(rise * GRID / self.leg_unit)

    def operator(self, op: Operator) -> upm.InstantaneousAction:
        """The operator's action, added to the problem."""
        s, slot, bridge = op.summary, op.action.slot.name, self.bridge
        params = {f"c{i}": self.cat_t[k] for i, k in enumerate(op.cats[:-1])}
        params["o"] = self.cat_t[op.cats[-1]]
        moves = [(i, d) for i, d in enumerate(s.deltas) if d]
        for i, _ in moves:
            params[f"a{i}"], params[f"b{i}"] = self.level_t, self.level_t
        # only the legs keep levels (the span compares them); the top slot's height is the objective's business
        leveled = (bridge is not None and op.kind in ("bare", "sink") and self.leg_steps(s.rise) > 0
                   and slot in bridge.params.legs)
        risk_steps = round(s.risk / self.risk_unit) if self.rk is not None else 0
        if risk_steps:
            params["ra"], params["rb"] = self.risk_t, self.risk_t
        if leveled:
            params["la"], params["lb"] = self.level_t, self.level_t
        elif op.kind == "span":
            params["la"] = self.level_t
        act = upm.InstantaneousAction(op.name, **params)
        o = act.parameter("o")
        ctx = [act.parameter(f"c{i}") for i in range(len(op.cats) - 1)]
        pre, eff = self._waits(op, o, ctx)
        self._place(op, act, o, ctx, pre, eff)
        here = self.slots[slot]
        if leveled:
            assert self.lvl is not None  # a leveled placement is a leg's: the task has a bridge
            la, lb = act.parameter("la"), act.parameter("lb")
            pre += [self.add(self.leg_steps(s.rise))(la, lb), self.lvl(here, la)]
            eff += [(self.lvl(here, la), False), (self.lvl(here, lb), True)]
        if risk_steps:
            assert self.rk is not None  # risk steps are counted only with the risk counter
            ra, rb = act.parameter("ra"), act.parameter("rb")
            pre += [self.rk(ra), self.radd(risk_steps)(ra, rb)]
            eff += [(self.rk(ra), False), (self.rk(rb), True)]
        for i, d in moves:
            a_, b_ = act.parameter(f"a{i}"), act.parameter(f"b{i}")
            pre += [self.cnt[i](a_), self.add(d)(a_, b_)]
            eff += [(self.cnt[i](a_), False), (self.cnt[i](b_), True)]
        if self.on is not None:
            eff += [(self.on(o, ctx[j]), True) for j in s.rests]
        if self.inside is not None:
            eff += [(self.inside(o, ctx[j]), True) for j in s.inside]
        for p_ in pre:
            act.add_precondition(p_)
        for f, v in eff:
            act.add_effect(f, v)
        if self.closed is not None and set(self.members[op.cats[-1]]) & set(self.closing):
            act.add_effect(self.closed(), True)
        self.problem.add_action(act)
        return act

    def _waits(self, op: Operator, o, ctx: list) -> tuple[list, list[tuple]]:
        """The preconditions and effects every placement has: the object waits and is then placed,
        after what it waits for (first / order; the goal's objects have categories of their own, so
        these are preconditions on constants, plain STRIPS), in the context's orientations."""
        pre = [self.waiting(o)]
        if self.closed is not None:
            pre.append(Not(self.closed()))
        who = self.members[op.cats[-1]]
        pre += [self.placed(self.objs[b]) for b in sorted({b for a, b in self.needs_pairs if a in who})]
        if self.down is not None:
            for c, a in zip(ctx, op.actions[:-1]):
                pre.append(self.down(c) if a.orientation is Orientation.DOWN else Not(self.down(c)))
        if self.capped is not None and op.kind != "span":
            pre.append(Not(self.capped(self.slots[op.action.slot.name])))
        eff: list[tuple] = [(self.waiting(o), False), (self.placed(o), True), (self.started(), True)]
        if self.down is not None and op.action.orientation is Orientation.DOWN:
            eff.append((self.down(o), True))
        return pre, eff

    def _place(self, op: Operator, act, o, ctx: list, pre: list, eff: list[tuple]) -> None:
        """What the placement does to the column at its slot, by the record's kind."""
        s, slot, bridge = op.summary, op.action.slot.name, self.bridge
        here = self.slots[slot]
        empty, hollow, surface, inner = self.empty, self.hollow, self.surface, self.inner
        if op.kind == "table":
            pre.append(empty(here))
            eff += [(empty(here), False), (surface(here, o), True)]
            if bridge is not None and self.leg_steps(s.rise) and slot in bridge.params.legs:
                assert self.lvl is not None  # a bridge has the lvl fluent
                eff += [(self.lvl(here, self.levels[0]), False),
                        (self.lvl(here, self.levels[min(self.leg_steps(s.rise), self.n_levels - 1)]), True)]
        elif op.kind == "bare":
            pre += [surface(here, ctx[0]), hollow(here)]
            if bridge is not None and slot == bridge.params.top:
                assert self.spanning is not None  # a bridge has the spanning fluent
                pre.append(Not(self.spanning(ctx[0])))
            eff += ([(surface(here, ctx[0]), False), (surface(here, o), True)] if s.rises
                    else [(hollow(here), False), (inner(here, o), True)])
        elif op.kind == "over":  # onto the span: its legs' surfaces and the span in the context
            assert bridge is not None and self.bridged is not None  # spans are discovered only for a bridge
            leg0, leg1 = (self.slots[x] for x in bridge.params.legs)
            pre += [surface(leg0, ctx[0]), surface(leg1, ctx[1]), surface(here, ctx[2]), hollow(here), self.bridged()]
            eff += ([(surface(here, ctx[2]), False), (surface(here, o), True)] if s.rises
                    else [(hollow(here), False), (inner(here, o), True)])
        elif op.kind == "sink":
            pre += [surface(here, ctx[0]), inner(here, ctx[1])]
            eff += ([(surface(here, ctx[0]), False), (surface(here, o), True), (inner(here, ctx[1]), False),
                     (hollow(here), True)] if s.rises else [(inner(here, ctx[1]), False), (inner(here, o), True)])
        else:  # span
            assert bridge is not None  # spans are discovered only for a bridge, which has these fluents:
            assert self.lvl is not None and self.capped is not None
            assert self.bridged is not None and self.spanning is not None
            leg0, leg1 = (self.slots[x] for x in bridge.params.legs)
            la = act.parameter("la")
            capped = self.capped
            pre += [empty(here), surface(leg0, ctx[0]), surface(leg1, ctx[1]), self.lvl(leg0, la), self.lvl(leg1, la),
                    Not(capped(leg0)), Not(capped(leg1))]
            eff += [(empty(here), False), (surface(here, o), True), (capped(leg0), True), (capped(leg1), True),
                    (self.bridged(), True), (self.spanning(o), True)]

    def initial_state(self) -> None:
        p = self.problem
        for n in self.task.objects:
            p.set_initial_value(self.waiting(self.objs[n]), True)
        for c in self.cnt:
            p.set_initial_value(c(self.levels[0]), True)
        if self.lvl is not None and self.bridge is not None:  # the lvl fluent exists exactly with a bridge
            for leg in self.bridge.params.legs:
                p.set_initial_value(self.lvl(self.slots[leg], self.levels[0]), True)
        if self.rk is not None:
            p.set_initial_value(self.rk(self.risk_levels[0]), True)
        for fact in (*self.radd.facts(), *self.add.facts()):
            p.set_initial_value(fact, True)

    def goals(self) -> None:
        """The goal: every constraint the symbols can say (module docstring)."""
        p, objs, placed = self.problem, self.objs, self.placed
        if self.goal.use_all:
            for o_ in objs.values():
                p.add_goal(placed(o_))
        p.add_goal(self.started())
        for c in self.goal.constraints:
            if isinstance(c, First | Last):
                p.add_goal(placed(objs[c.params.object]))
            elif isinstance(c, Order):
                p.add_goal(And(*(placed(objs[x]) for x in c.params.objects)))
            elif isinstance(c, On):
                assert self.on is not None  # made for every task with an on constraint
                p.add_goal(self.on(objs[c.params.object], objs[c.params.support]))
            elif isinstance(c, In):
                assert self.inside is not None  # made for every task with an in constraint
                p.add_goal(self.inside(objs[c.params.object], objs[c.params.container]))
        if self.bridged is not None:
            p.add_goal(self.bridged())
        for f, counter in zip(self.cnt, self.ab.counters):
            lo = 0 if counter.lo is None else max(0, counter.lo)
            hi = self.n_levels - 1 if counter.hi is None else min(self.n_levels - 1, counter.hi)
            if hi < lo:  # no level meets the range: the problem is unsolvable, as it is
                p.add_goal(Not(self.started()))
            else:
                p.add_goal(Or(*(f(self.levels[i]) for i in range(lo, hi + 1))))

    def skip(self, costs: dict) -> int:
        """With ``use_all: false``: the skip action and a goal that every object is placed or
        skipped, so that plans compare at equal length; the skip's cost."""
        p = self.problem
        decided = self.fluent("decided", o=self.obj_t)
        for act in p.actions:
            act.add_effect(decided(act.parameter("o")), True)
        skip = upm.InstantaneousAction(SKIP, o=self.obj_t)
        skip.add_precondition(self.waiting(skip.parameter("o")))
        skip.add_effect(self.waiting(skip.parameter("o")), False)
        skip.add_effect(decided(skip.parameter("o")), True)
        p.add_action(skip)
        best, worst = _gain_range(self.ab)
        if self.ab.objective_unit is None:
            skip_cost = 1
        else:
            skip_cost = 10 * (best if self.goal.objective.sense == "maximize" else -worst)
        costs[skip] = Int(skip_cost)
        for o_ in self.objs.values():
            p.add_goal(decided(o_))
        return skip_cost


class _Shifts:
    """The static relations ``a + d = b`` over ordered level objects, one fluent per step ``d``
    (``add_3``, ``add_m2`` for -2), made as the operators ask for them."""

    def __init__(self, prefix: str, kind, objects: list, fluent) -> None:
        self.prefix, self.kind, self.objects, self.fluent = prefix, kind, objects, fluent
        self.made: dict[int, upm.Fluent] = {}

    def __call__(self, d: int) -> upm.Fluent:
        if d not in self.made:
            self.made[d] = self.fluent(f"{self.prefix}_{'m' if d < 0 else ''}{abs(d)}", a=self.kind, b=self.kind)
        return self.made[d]

    def facts(self) -> list:
        n = len(self.objects)
        return [f(self.objects[i], self.objects[i + d]) for d, f in self.made.items() for i in range(n)
                if 0 <= i + d < n]


def header(sp: SymbolicProblem) -> str:
    """PDDL comments: where the domain comes from, the categories, the operators the learned model
    refuted, what the goal leaves out."""
    ab = sp.abstraction
    lines = [f"mogan_sym: symbols discovered from the predictions of {ab.task.model} (no human naming).",
             "effect codes: r = the top rises, e = the new object enters what is below, c = collapse; "
             "collapsing effects have no operator.",
             "object categories:"]
    lines += [f"  {k}: {', '.join(v)}" for k, v in ab.members().items()]
    if sp.removed:
        lines.append("left out: operators whose use in a proposal for this task the full learned model predicted "
                     "to collapse or to miss the goal: " + ", ".join(sp.removed))
    if ab.left_to_refinement:
        lines.append("not in the goal (checked by the learned model's refinement): " + "; ".join(ab.left_to_refinement))
    return "".join(f";; {x}\n" for x in lines)


def write_pddl(sp: SymbolicProblem, folder: str | Path) -> list[Path]:
    """Write exactly ``domain.pddl`` and ``problem.pddl`` into ``folder``."""
    from unified_planning.io import PDDLWriter

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    w = PDDLWriter(sp.problem)
    out = []
    for name, body in (("domain.pddl", w.get_domain()), ("problem.pddl", w.get_problem())):
        p = folder / name
        p.write_text(header(sp) + body)
        out.append(p)
    return out

