"""Effect and object categories discovered from an oracle's predictions, with no human naming.

What the top of one column can be, symbolically, is a *context*: nothing (the table), one object
(its *surface*), or a surface with one object sunk into it (an *inner* object: a ball in a cup,
a ring around a pole). For every context, every object and every action at the context's slot,
the oracle (the learned model) predicts the short compound, and the prediction is reduced to an
**effect code** of three bits, as DeepSym forms binary codes from learned effects:

* ``r`` -- the new object's top rises above the context's top by more than ``EPS``,
* ``e`` -- its bottom enters the context (lies below the context's top by more than ``EPS``),
* ``c`` -- the placement collapses (p(collapse) reaches the goal's ``max_risk``).

``r1e0c0`` stacks on top, ``r0e1c0`` sinks into or around what is below (the column's top stays),
``r1e1c0`` sinks in part and sticks out, ``c1`` falls. With the code each *record* keeps how far
the column's top rises (in ``GRID`` steps), how much each counted quantity of the goal changes
(``deltas``), the objective's change and which context objects the new one rests on.
In the nonlinear mode a *span* context is the surfaces of a bridge constraint's two legs, and a
record says whether the new object at the top slot rests across both.

**Object categories** are the coarsest partition of the task's objects under which objects of one
category behave alike: every record with members of the same categories in the same roles has the
same summary. They are found by colour refinement (start with one category, plus one per object
the goal names; split by the multiset of (record with partners replaced by their category,
summary) until stable; where records of one category tuple still disagree, split by kind).
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field

from mogan_sym.actions import Action
from mogan_sym.planning import predicates as pr
from mogan_sym.planning.goals import Bridge, QuantityRange
from mogan_sym.planning.oracle import Oracle, Query
from mogan_sym.planning.quantities import Quantity
from mogan_sym.planning.spec import Task
from mogan_sym.planning.state import State

EPS = 0.01  # m: a top that moves less than this has not risen; a bottom this far under the top has entered
GRID = 0.005  # m: one level of a length counter (and one unit of a length cost)

Step = tuple[str, Action]


@dataclass(frozen=True)
class Summary:
    """What a placement does, symbolically (identical within a category tuple)."""

    code: str  # e.g. "r1e0c0"
    rise: int  # GRID steps the column's top rises (a span: over the legs' level)
    deltas: tuple[int, ...]  # per counter: the change of its quantity (GRID steps for lengths, counts)
    gain: int  # the objective's change, in its unit steps (0 without an additive objective)
    rests: tuple[int, ...]  # positions in the context the new object rests directly on
    risk: int  # -100 ln(1 - p(collapse)): summed along a plan, 100 x -ln(1 - the plan's risk)
    inside: tuple[int, ...] = ()  # positions in the context the new object is inserted inside (an in constraint's)

    @property
    def rises(self) -> bool:
        return self.code[1] == "1"

    @property
    def collapses(self) -> bool:
        return self.code.endswith("c1")


@dataclass(frozen=True)
class Record:
    kind: str  # "table", "bare", "sink", "span" or "over" (onto a span, its legs in the context)
    context: tuple[Step, ...]  # the short compound before the placement
    name: str
    action: Action
    summary: Summary


@dataclass(frozen=True)
class Counter:
    """A quantity the PDDL goal bounds, tracked as a level: ``lo..hi`` levels (inclusive) are goals."""

    quantity: Quantity
    unit: float  # m per level (lengths) or 1 (counts)
    lo: int | None
    hi: int | None
    what: str  # the constraint or target it encodes


@dataclass
class Abstraction:
    """Records, categories and what the PDDL goal can and cannot encode, for one task."""

    task: Task
    records: list[Record]
    category: dict[str, str]  # object -> "k0", "k1", ...
    counters: list[Counter]
    objective_unit: float | None  # the unit of the objective's gain (None: no additive objective)
    bridge: Bridge | None
    left_to_refinement: list[str] = field(default_factory=list)  # constraints the PDDL does not encode

    def members(self) -> dict[str, list[str]]:
        out: dict[str, list[str]] = defaultdict(list)
        for n in self.task.objects:
            out[self.category[n]].append(n)
        return dict(sorted(out.items(), key=lambda kv: int(kv[0][1:])))

    def codes(self) -> list[str]:
        return sorted({r.summary.code for r in self.records})

    def table(self) -> str:
        """Categories with their members and, per category placed on another (upright, first slot),
        the effect code and the rise: what each object does under the discovered symbols."""
        cats = self.members()
        first = self.task.actions[0]
        cell: dict[tuple[str, str], str] = {}
        for r in self.records:
            if r.kind == "bare" and r.action == first and r.context[0][1] == first:
                below, new = self.category[r.context[0][0]], self.category[r.name]
                s = r.summary
                cell.setdefault((below, new), s.code if s.collapses else f"{s.code}+{s.rise * GRID * 100:.1f}cm")
        lines = [f"{k}: {', '.join(v)}" for k, v in cats.items()]
        lines.append("placed (columns) on (rows), upright at " + first.slot.name + ":")
        head = "      " + "".join(f"{k:>16}" for k in cats)
        lines.append(head)
        for below in cats:
            lines.append(f"{below:>6}" + "".join(f"{cell.get((below, new), '-'):>16}" for new in cats))
        return "\n".join(lines)


def _unit(q: Quantity) -> float:
    return GRID if q.unit == "m" else 1.0


def _value(q: Quantity, s: State) -> float:
    if s.size == 0 or not q.defined(s):
        return 0.0
    return float(q.value(s))


def _additive(q: Quantity) -> bool:
    """Quantities whose change over a short compound says how they grow in a tall one (not a
    distance between two objects, which only a finished plan defines)."""
    return q.name != "distance"


def goal_counters(task: Task) -> tuple[list[Counter], Bridge | None, list[str]]:
    """The counters the PDDL goal bounds, the bridge constraint (if any), and what it leaves out."""
    goal = task.goal
    counters, left, bridge = [], [], None
    for c in goal.constraints:
        if isinstance(c, Bridge):
            bridge = c
        elif isinstance(c, QuantityRange):
            q, u = c.quantity, _unit(c.quantity)
            if not _additive(q) or task.mode != "linear":
                left.append(c.describe())
                continue
            lo = None if c.params.min is None else int(-(-round(c.params.min / u, 6) // 1))
            hi = None if c.params.max is None else int(round(c.params.max / u, 6) // 1)
            counters.append(Counter(q, u, lo, hi, c.describe()))
        elif type(c).name not in ("first", "last", "order", "on", "in"):
            left.append(c.describe())
    obj = goal.objective
    if obj.sense == "target":
        target = obj.quantity
        assert target is not None, "a target objective without a quantity"
        if _additive(target) and task.mode == "linear":
            u = _unit(target)
            counters.append(Counter(target, u, int(-(-round((obj.aim - obj.tolerance) / u, 6) // 1)),
                                    int(round((obj.aim + obj.tolerance) / u, 6) // 1), obj.describe()))
        else:
            left.append(obj.describe())
    return counters, bridge, left


def discover(task: Task, oracle: Oracle) -> Abstraction:
    """Ask ``oracle`` about every context of ``task`` and reduce its predictions to symbols."""
    counters, bridge, left = goal_counters(task)
    asker = _Asker(task, oracle, counters, bridge)
    by_slot: dict[str, list[Action]] = defaultdict(list)
    for a in task.actions:
        by_slot[a.slot.name].append(a)
    records = _column_records(asker, by_slot, bridge.params.top if bridge is not None else None)
    if bridge is not None:
        records += _span_records(asker, by_slot, bridge, records)
    return Abstraction(task, records, categories(task, records), counters, asker.ounit, bridge, left)


def _column_records(asker: _Asker, by_slot: dict[str, list[Action]], top_slot: str | None) -> list[Record]:
    """Per slot: an object on the table, one on another (``bare``), and one on a surface with an
    object sunk into it (``sink``)."""
    objects = asker.task.objects
    records: list[Record] = []
    for slot in by_slot:
        at_slot = _at(by_slot[slot])
        table = asker.ask("table", [()], at_slot)
        if slot == top_slot:  # an object on the table under the span: never a bridge
            table = []
        records += table
        ok = [(r.name, r.action) for r in table if not r.summary.collapses]
        if slot == top_slot:
            ok = [(n, a) for n in objects for a in by_slot[slot]]  # the span's top stands on the legs
        bare = asker.ask("bare", [(step,) for step in ok], at_slot)
        records += bare
        sunk = [r.context + ((r.name, r.action),) for r in bare if not r.summary.rises and not r.summary.collapses]
        records += asker.ask("sink", sunk, at_slot)
    return records


def _span_records(asker: _Asker, by_slot: dict[str, list[Action]], bridge: Bridge,
                  records: list[Record]) -> list[Record]:
    """An object across a bridge's two legs (``span``: legs that stand on the table in ``records``),
    and the first object on a span that holds (``over``)."""
    objects = asker.task.objects
    top = bridge.params.top
    l0, l1 = bridge.params.legs
    legs = [((u, a), (w, b)) for u in objects for a in by_slot[l0] for w in objects for b in by_slot[l1] if u != w]
    legs = [lg for lg in legs if any(r.kind == "table" and (r.name, r.action) == lg[0] for r in records)]
    spans = asker.ask("span", legs, _at(by_slot[top]))
    tops = [r.context + ((r.name, r.action),) for r in spans if not r.summary.collapses]
    return spans + asker.ask("over", tops, _at(by_slot[top]))


def _at(actions: list[Action]):
    """The places of a context: these actions, whatever the context."""
    return lambda steps: actions


class _Asker:
    """The oracle's answers about short compounds of one task, each reduced to a :class:`Summary`
    once per key (the identities and actions of the compound and the placement)."""

    def __init__(self, task: Task, oracle: Oracle, counters: list[Counter], bridge: Bridge | None) -> None:
        self.task, self.oracle, self.counters, self.bridge = task, oracle, counters, bridge
        self.goal = task.goal
        self.identity = task.info.identity
        obj = self.goal.objective
        q = obj.quantity
        # the objective's quantity where each placement's gain in it is a symbol (an additive maximum or minimum)
        self.gained = q if q is not None and obj.sense in ("maximize", "minimize") and _additive(q) else None
        self.ounit = _unit(self.gained) if self.gained is not None else None
        self.root = task.root()
        self.wants_in = any(type(c).name == "in" for c in self.goal.constraints)  # else summaries as without it
        self.cache: dict[tuple, Summary] = {}
        self.prefixes: dict[tuple[Step, ...], State] = {(): self.root}

    def key(self, steps: Sequence[Step], name: str, action: Action) -> tuple:
        return tuple((self.identity[n], a) for n, a in steps) + ((self.identity[name], action),)

    def ask(self, kind: str, contexts: Sequence[tuple[Step, ...]], places) -> list[Record]:
        """Summaries of every (context, object, action) asked, one oracle query per new key."""
        asks, new = [], []
        for steps in contexts:
            used = {n for n, _ in steps}
            for a in places(steps):
                for name in self.task.objects:
                    if name not in used:
                        asks.append((steps, name, a))
        pending: set[tuple] = set()
        for steps, name, a in asks:
            k = self.key(steps, name, a)
            if k not in self.cache and k not in pending:
                pending.add(k)
                new.append((steps, name, a))
        states = _contexts(self.root, [st for st, _, _ in new], self.oracle, self.identity, self.prefixes)
        outcomes = self.oracle.predict([Query(states[st], n, a) for st, n, a in new]) if new else []
        for (steps, name, a), o in zip(new, outcomes):
            before = states[steps]
            self.cache[self.key(steps, name, a)] = self.summarise(kind, before, before.then(name, a, o, self.identity),
                                                                  a.slot.name)
        return [Record(kind, steps, name, a, self.cache[self.key(steps, name, a)]) for steps, name, a in asks]

    def summarise(self, kind: str, before: State, after: State, slot: str) -> Summary:
        """The placement ``before`` -> ``after`` as a symbol: its effect code, rise, counter deltas,
        objective gain, what it rests on and its risk."""
        box, p = after.boxes[-1], after.p_steps[-1]
        if kind == "span":
            code, rise, rests = self._across(before, after, box, p)
        else:  # table, bare, sink, over (on the span: the context's top is the span's)
            top = before.slot_top(slot) if before.size else 0.0
            rises = box[5] > top + EPS
            enters = before.size > 0 and box[2] < top - EPS
            collapsed = after.collapsed or p >= self.goal.max_risk
            code = f"r{int(rises)}e{int(enters)}c{int(collapsed)}"
            rise = max(0, round((box[5] - top) / GRID)) if rises else 0
            rests = tuple(j for j in range(before.size) if pr.directly_on(after, after.size - 1, j))
        inside = (tuple(j for j in range(before.size) if pr.inserted(after, after.size - 1, j))
                  if self.wants_in else ())
        deltas = tuple(round((_value(c.quantity, after) - _value(c.quantity, before)) / c.unit) for c in self.counters)
        g, unit = self.gained, self.ounit
        gain = round((_value(g, after) - _value(g, before)) / unit) if g is not None and unit is not None else 0
        return Summary(code, int(rise), deltas, int(gain), rests, round(-100 * math.log(max(1e-6, 1.0 - p))), inside)

    def _across(self, before: State, after: State, box, p: float) -> tuple[str, int, tuple[int, ...]]:
        """A span's code, rise over the legs' level, and rests: it holds only resting across both legs."""
        bridge = self.bridge
        assert bridge is not None  # spans are asked only of a task with a bridge
        legs = [before.slot_top(s) for s in bridge.params.legs]
        level = sum(legs) / 2
        tol = bridge.params.tolerance  # the bridge predicate's own test of resting across
        across = all(pr.resting_on(after, after.size - 1, j, tol) for j in range(before.size))
        collapsed = after.collapsed or p >= self.goal.max_risk or not across
        rise = max(0, round((box[5] - level) / GRID))
        return f"r1e0c{int(collapsed)}", rise, tuple(range(before.size)) if across else ()


def _contexts(root: State, wanted: list[tuple[Step, ...]], oracle: Oracle, identity,
              known: dict[tuple[Step, ...], State]) -> dict[tuple[Step, ...], State]:
    """The predicted states of the ``wanted`` step sequences, one batched query per depth."""
    for depth in range(1, max((len(w) for w in wanted), default=0) + 1):
        todo = list(dict.fromkeys(w[:depth] for w in wanted if len(w) >= depth and w[:depth] not in known))
        outs = oracle.predict([Query(known[w[:-1]], *w[-1]) for w in todo]) if todo else []
        for w, o in zip(todo, outs):
            known[w] = known[w[:-1]].then(w[-1][0], w[-1][1], o, identity)
    return known


def categories(task: Task, records: list[Record]) -> dict[str, str]:
    """The coarsest partition of the task's objects under which records agree (module docstring)."""
    named = task.info.named
    cls = {n: (f"named:{n}" if n in named else "all") for n in task.objects}
    while True:
        sig: dict[str, list] = defaultdict(list)
        for r in records:
            members = [n for n, _ in r.context] + [r.name]
            acts = tuple(a for _, a in r.context) + (r.action,)
            for i, x in enumerate(members):
                partners = tuple("SELF" if j == i else cls[m] for j, m in enumerate(members))
                sig[x].append((r.kind, partners, acts, r.summary))
        new = {n: (cls[n], tuple(sorted(map(repr, sig[n])))) for n in task.objects}
        labels = {v: i for i, v in enumerate(dict.fromkeys(new[n] for n in task.objects))}
        refined = {n: str(labels[new[n]]) for n in task.objects}
        if len(set(refined.values())) == len(set(cls.values())):
            break
        cls = refined
    # one summary per category tuple, or split the disagreeing categories by kind
    while True:
        seen: dict[tuple, Summary] = {}
        split: set[str] = set()
        for r in records:
            members = [n for n, _ in r.context] + [r.name]
            k = (r.kind, tuple(cls[m] for m in members), tuple(a for _, a in r.context) + (r.action,))
            if seen.setdefault(k, r.summary) != r.summary:
                split.update(cls[m] for m in members)
        if not split:
            break
        identity = task.info.identity
        cls = {n: (f"{c}/{identity[n]}" if c in split else c) for n, c in cls.items()}
    order = list(dict.fromkeys(cls[n] for n in task.objects))
    return {n: f"k{order.index(cls[n])}" for n in task.objects}

