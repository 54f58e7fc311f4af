"""Best-first branch-and-bound over a ``networkx.DiGraph`` of predicted states.

Each round pops the ``width`` most promising states (highest optimistic bound, deeper first,
lower predicted collapse risk first; with no objective, whose score is the plan's safety: deeper
first, safer first, then nearer to meeting the constraints, e.g. a bridge's legs more even) and asks the oracle once for all their children, so the oracle sees wide
batches (a slow oracle asks for fewer, in chunks). A child predicted to collapse (or whose
collapse probability reaches the goal's ``max_risk``, or whose plan risk 1 - prod(1 - p_i)
passes ``max_plan_risk``) is cut; a child whose bound cannot reach within the objective's
``slack`` of the best plan found so far, or that a found plan dominates (scoring at least the
child's bound at no more risk), or whose constraints can no longer hold, is not expanded;
identical objects in swapped order give one merged state. The plan returned is the least likely
to fail (a collapse, or, with the goal's ``constraint_doubt``, a constraint that the prediction's
spread may undo: ``Goal.failure_risk``) of those predicted within ``slack`` of the best score (slack 0:
the best, the safer of equal ones). The result says honestly what it is: ``optimal`` (under the
oracle and the goal's bound), ``best-within-budget``, or ``no-plan`` with the reason.
"""

from __future__ import annotations

import bisect
import heapq
import itertools
import time
from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any, Literal, Protocol

import networkx as nx

from mogan_sym.actions import Action
from mogan_sym.planning.goals import Goal
from mogan_sym.planning.oracle import Oracle, Outcome, Query
from mogan_sym.planning.quantities import TaskInfo
from mogan_sym.planning.state import State
from mogan_sym.settings import settings

EPS = 1e-9
# risks closer than this are ties: a learned model's float32 collapse probability for the same compound differs by
# ~1e-8 between batch compositions, and a plan found again must not displace the same plan found before
RISK_EPS = 1e-6
SCORE_EPS = 1e-6  # ... and the same plan's score (a height in m) by ~1e-8: closer scores are ties too
Status = Literal["optimal", "best-within-budget", "no-plan"]


@dataclass(frozen=True)
class Budget:
    expansions: int = field(default_factory=lambda: settings().expansions)
    seconds: float = field(default_factory=lambda: settings().seconds)
    width: int = field(default_factory=lambda: settings().width)  # states expanded per oracle call
    improve_seconds: float | None = None  # once a plan is found, search this long for a better one (None: to the end)
    improve_expansions: int | None = None  # ... or expand this many more states (a budget that does not depend
                                          # on the machine's speed or load: the evaluation's)
    dive: bool = False  # with an objective: deepest (then the hardest objects) first until the first plan, then best bound first


class Plannable(Protocol):
    """What a search reads of a task (:class:`mogan_sym.planning.spec.Task` is one)."""

    @property
    def goal(self) -> Goal: ...
    @property
    def actions(self) -> tuple[Action, ...]: ...
    @property
    def info(self) -> TaskInfo: ...
    @property
    def budget(self) -> Budget: ...
    def root(self) -> State: ...


@dataclass(frozen=True, eq=False)
class SearchProblem:
    """One search's question: the best plan from ``root`` towards ``goal`` under ``oracle``,
    placing with ``actions``, within ``budget``. ``identities`` maps each object to what makes it
    interchangeable (its kind, or its own name where the goal names it): objects of one identity
    in swapped order are one state."""

    root: State
    goal: Goal
    oracle: Oracle
    actions: tuple[Action, ...]
    identities: Mapping[str, str]
    budget: Budget = field(default_factory=Budget)

    @classmethod
    def of(cls, task: Plannable, oracle: Oracle, budget: Budget | None = None,
           root: State | None = None) -> SearchProblem:
        """The search of ``task`` under ``oracle`` (from its empty table and with its budget
        unless ``root`` or ``budget`` is given)."""
        return cls(task.root() if root is None else root, task.goal, oracle, tuple(task.actions),
                   task.info.identity, task.budget if budget is None else budget)


@dataclass
class SearchStats:
    expanded: int = 0
    generated: int = 0  # children evaluated by the oracle
    oracle_calls: int = 0
    merged: int = 0  # children that were an already-known state
    cut_collapse: int = 0
    cut_risk: int = 0  # children whose plan risk passed the goal's max_plan_risk
    pruned_bound: int = 0
    pruned_constraint: int = 0
    finished_rejected: int = 0
    first_plan_expanded: int | None = None  # states expanded when the first plan was found
    seconds: float = 0.0
    oracle_seconds: float = 0.0

    def to_dict(self) -> dict:
        return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in asdict(self).items()}


@dataclass
class SearchResult:
    status: Status
    state: State | None
    score: float | None
    reason: str
    stats: SearchStats
    graph: nx.DiGraph = field(repr=False)
    up_valid: bool | None = None  # set when the plan went through unified-planning's PlanValidator
    planner: dict | None = None  # how a bilevel planner got the plan (proposals, symbolic or refined)

    @property
    def plan(self) -> list[dict[str, str]]:
        return self.state.plan() if self.state is not None else []


Progress = Callable[[SearchStats, "float | None"], None]


@dataclass
class Choice:
    """The plan a search returns: of the finished plans scored within ``slack`` of the best score
    found, the least likely to fail (``Goal.failure_risk``: a collapse, or a constraint undone by
    the prediction's spread), then the higher score. A branch's collapse risk only grows
    and bounds its plans' failure risk from below, so a branch can be dropped when its bound cannot
    reach the window, or when a plan already found scores at least its bound at no more risk than
    the branch has already: whatever the window becomes, that plan is in it whenever one of the
    branch's is, and is as safe."""

    slack: float = 0.0
    best_score: float = -float("inf")
    chosen: State | None = None
    score: float | None = None  # the chosen plan's
    risk: float | None = None  # the chosen plan's failure risk
    pool: list[tuple[float, float, State]] = field(default_factory=list, repr=False)  # (score, risk, plan) in the window, best first
    # _safest[i]: the least risk among pool[:i + 1] (None: to recompute)
    _safest: list[float] | None = field(default=None, init=False, repr=False)

    def offer(self, s: State, score: float, risk: float) -> None:
        if score > self.best_score:
            self.best_score = score
            self.pool = [p for p in self.pool if p[0] >= score - self.slack - EPS]
            if self.score is not None and self.score < score - self.slack - EPS:  # out of the window now
                self.score, self.risk, self.chosen = min(self.pool, key=lambda p: (p[1], -p[0]),
                                                         default=(None, None, None))
        if score >= self.best_score - self.slack - EPS:
            bisect.insort(self.pool, (score, risk, s), key=lambda p: -p[0])
            self._safest = None
            # (score and risk are None exactly when nothing is chosen)
            if (self.score is None or self.risk is None or risk < self.risk - RISK_EPS
                    or (risk <= self.risk + RISK_EPS and score > self.score + SCORE_EPS)):
                self.score, self.risk, self.chosen = score, risk, s

    def out_of_reach(self, bound: float) -> bool:
        """Whether no plan under this bound can enter the window (nor can any later in a heap ordered by bound)."""
        return self.chosen is not None and bound < self.best_score - self.slack - EPS

    def useless(self, bound: float, risk: float) -> bool:
        """Whether a branch with this bound and (collapse) risk can change the choice."""
        if self.chosen is None:
            return False
        if self.out_of_reach(bound):
            return True
        if self._safest is None:
            self._safest = list(itertools.accumulate((p[1] for p in self.pool), min))
        n = bisect.bisect_right(self.pool, -(bound - EPS), key=lambda p: -p[0])  # the plans scoring >= bound
        return n > 0 and self._safest[n - 1] <= risk + RISK_EPS


def search(problem: SearchProblem, progress: Progress | None = None,
           incumbent: State | None = None) -> SearchResult:
    """The best plan of ``problem`` (see the module docstring); ``progress(stats, best score or
    None)`` is called after every round. ``incumbent``: a plan found elsewhere (a symbolic
    planner's, replayed through the oracle) that the search starts from as its best so far; it
    prunes with it and returns it when nothing beats it."""
    run = _Search(problem, incumbent)
    while run.heap and not run.budget_spent():
        batch = run.frontier()
        if not batch:
            break
        queries = run.expand(batch)
        if not queries:
            continue
        for q, o in zip(queries, run.ask(queries)):
            run.admit(q, o)
        if progress is not None:
            run.stats.seconds = time.perf_counter() - run.t0
            progress(run.stats, run.choice.score)
    return run.result()


class _Search:
    """One search's state between rounds: the frontier heap, the graph of what was generated, the
    plans found and the counts behind a no-plan reason."""

    def __init__(self, problem: SearchProblem, incumbent: State | None) -> None:
        self.t0 = time.perf_counter()
        self.problem = p = problem
        self.goal, self.oracle, self.budget = p.goal, p.oracle, p.budget
        self.actions, self.identities = p.actions, p.identities
        # how far a placement can move the compound's top: exact for oracles whose boxes keep each
        # object's height (the learned one says so), else what any non-collapsing tilt allows
        self.reach = p.goal.reach(p.oracle.boxes_keep_height)
        self.stats = SearchStats()
        # a slow oracle (the simulator) says how many states it wants per round: a wide round of it
        # would spend the budget on one level of the tree
        self.width = p.budget.width if p.oracle.width is None else min(p.budget.width, p.oracle.width)
        self.chunk = p.oracle.chunk  # ... and in how many queries at a time
        self.graph: nx.DiGraph[int] = nx.DiGraph()
        self.ids: dict[tuple, int] = {p.root.key: 0}
        self.labels = {a: str(a) for a in p.actions}
        self.plans = {0: ""}
        self.graph.add_node(0, plan="", size=0, height=0.0, collapsed=False)
        self.tie = itertools.count()
        # an objective orders the frontier by its bound (highest first: the first bound that cannot
        # beat the best plan ends the search); without one, deeper and safer first -- a plan is found
        # at once, then branches at least as risky as the safest plan so far are pruned one by one
        self.by_bound = p.goal.objective.quantity is not None
        # budget.dive: depth first until the first plan (an incumbent to prune with and to return when the budget
        # ends early), then best bound first; the proof of optimality is the same search either way
        self.diving = p.budget.dive and self.by_bound and incumbent is None
        # ... and, at equal depth, the hardest objects placed first ("fail first"): a kind's hardness is the share
        # of its evaluated placements that were cut (collapse, risk limit), learnt as the search goes (with a prior
        # of one cut in two tries), so that a dive does not spend a pole or the rings a ball needs over it and then
        # try every order of the rest (counted only while diving: nothing else reads it)
        self.tries: Counter[str] = Counter()
        self.passed: Counter[str] = Counter()
        self.heap: list[tuple[Any, ...]] = [(*self.priority(p.root, p.goal.objective.bound(p.root, self.reach)),
                                              next(self.tie), p.root)]
        self.choice = Choice(p.goal.objective.slack)
        if incumbent is not None and p.goal.finished(incumbent) and not p.goal.violated(incumbent):
            self.choice.offer(incumbent, p.goal.score(incumbent), p.goal.failure_risk(incumbent))
        self.rejected: Counter[str] = Counter()
        self.blocked: Counter[str] = Counter()
        self.out_of_budget = False
        self.found_at: float | None = self.t0 if self.choice.chosen is not None else None  # the first plan's time
        self.stats.first_plan_expanded = 0 if self.found_at is not None else None

    def priority(self, s: State, b: float) -> tuple:
        """A state's place in the frontier heap (lowest first)."""
        if self.diving:  # no plan yet: deeper first, then the hardest placed, then the higher bound
            return (-s.size, sum((self.tries[k] - self.passed[k] + 1) / (self.tries[k] + 2) for k in s.key[1]),
                    -b, s.risk)
        # equally safe branches (every risk 0 under the simulator): nearer to the constraints first
        return (-b, -s.size, s.risk) if self.by_bound else (-s.size, s.risk, self.goal.distance(s), -b)

    def budget_spent(self) -> bool:
        """Whether the budget is spent (expansions, seconds, or the improvement after the first plan)."""
        b, stats, now = self.budget, self.stats, time.perf_counter()
        spent = stats.expanded >= b.expansions or now - self.t0 > b.seconds or (self.found_at is not None and (
            (b.improve_seconds is not None and now - self.found_at > b.improve_seconds)
            or (b.improve_expansions is not None and stats.first_plan_expanded is not None
                and stats.expanded - stats.first_plan_expanded >= b.improve_expansions)))
        self.out_of_budget = self.out_of_budget or spent
        return spent

    def frontier(self) -> list[State]:
        """The next round's states: up to ``width`` popped from the heap that can still change the choice."""
        batch: list[State] = []
        while self.heap and len(batch) < self.width:
            s = heapq.heappop(self.heap)[-1]
            b = self.goal.objective.bound(s, self.reach)
            if self.by_bound and self.choice.out_of_reach(b):
                self.stats.pruned_bound += 1 + len(self.heap)  # the heap is ordered: nothing left can do better
                self.heap.clear()
                break
            if self.choice.useless(b, s.risk):
                self.stats.pruned_bound += 1
                continue
            batch.append(s)
        return batch

    def expand(self, batch: list[State]) -> list[Query]:
        """The queries of the batch's children that are new states (a known one only gains an edge)."""
        queries: list[Query] = []
        pending: set[tuple] = set()
        for s in batch:
            self.stats.expanded += 1
            for name, a, key in s.successors(self.actions, self.identities):
                if key in self.ids:
                    self.stats.merged += 1
                    self.graph.add_edge(self.ids[s.key], self.ids[key], object=name, action=self.labels[a])
                    continue
                if key in pending:
                    self.stats.merged += 1
                    continue
                pending.add(key)
                queries.append(Query(s, name, a))
        return queries

    def ask(self, queries: list[Query]) -> list[Outcome]:
        """The oracle's outcomes for the queries, in the oracle's chunks; the time budget holds inside a
        round too (the outcomes may then be fewer than the queries)."""
        t1 = time.perf_counter()
        outcomes: list[Outcome] = []
        step = self.chunk or len(queries)
        for start in range(0, len(queries), step):
            if outcomes and time.perf_counter() - self.t0 > self.budget.seconds:
                self.out_of_budget = True
                break
            outcomes += self.oracle.predict(queries[start:start + step])
            self.stats.oracle_calls += 1
        self.stats.oracle_seconds += time.perf_counter() - t1
        self.stats.generated += len(outcomes)
        return outcomes

    def admit(self, q: Query, o: Outcome) -> None:
        """Add the child of ``q`` to the graph; cut it, offer it as a plan, or push it on the frontier."""
        goal, stats = self.goal, self.stats
        child = q.state.then(q.name, q.action, o, self.identities)
        cid, pid = len(self.ids), self.ids[q.state.key]
        self.ids[child.key] = cid
        self.plans[cid] = f"{self.plans[pid]} {q.name}@{self.labels[q.action]}".lstrip()
        self.graph.add_node(cid, plan=self.plans[cid], size=child.size, height=round(child.height, 4),
                            collapsed=child.collapsed, parent=pid, risk=round(child.risk, 4))
        self.graph.add_edge(pid, cid, object=q.name, action=self.labels[q.action], p_collapse=round(o.p_collapse, 4))
        identity = self.identities[q.name]
        if self.diving:
            self.tries[identity] += 1
        if child.collapsed or o.p_collapse >= goal.max_risk:
            stats.cut_collapse += 1
            return
        if child.risk > goal.max_plan_risk + EPS:  # risk only grows along a branch: an exact cut
            stats.cut_risk += 1
            return
        if self.diving:
            self.passed[identity] += 1
        if goal.finished(child):
            self.offer(child, cid)
        if not child.left:
            return
        if not goal.possible(child, self.reach):
            stats.pruned_constraint += 1
            self.blocked.update(c.describe() for c in goal.constraints if not c.possible(child, self.reach))
            return
        b = goal.objective.bound(child, self.reach)
        if self.choice.useless(b, child.risk):
            stats.pruned_bound += 1
            return
        heapq.heappush(self.heap, (*self.priority(child, b), next(self.tie), child))

    def offer(self, child: State, cid: int) -> None:
        """A finished child: rejected with the constraints it breaks, or offered to the choice."""
        why = self.goal.violated(child)
        if why:
            self.stats.finished_rejected += 1
            self.rejected.update(why)
            return
        sc = self.goal.score(child)
        self.graph.nodes[cid]["score"] = round(sc, 6)  # a plan: the drawing ranks branches by it
        if self.found_at is None:
            self.found_at, self.stats.first_plan_expanded = time.perf_counter(), self.stats.expanded
        if self.diving:  # the dive's plan is the incumbent: from here on, best bound first
            self.diving = False
            self.heap = [(*self.priority(h[-1], self.goal.objective.bound(h[-1], self.reach)), h[-2], h[-1])
                         for h in self.heap]
            heapq.heapify(self.heap)
        self.choice.offer(child, sc, self.goal.failure_risk(child))

    def result(self) -> SearchResult:
        """What the search found, its status and (without a plan) the reason."""
        self.stats.seconds = time.perf_counter() - self.t0
        best = self.choice.chosen
        mark_chosen(self.graph, self.ids.get(best.key) if best is not None else None)
        if best is not None:
            status: Status = "best-within-budget" if self.out_of_budget else "optimal"
            reason = "budget reached before the search could prove optimality" if self.out_of_budget else ""
            return SearchResult(status, best, self.choice.score, reason, self.stats, self.graph)
        return SearchResult("no-plan", None, None, _no_plan_reason(self.stats, self.rejected, self.blocked,
                                                                    self.out_of_budget, self.budget),
                            self.stats, self.graph)


def mark_chosen(graph: nx.DiGraph, node: int | None) -> None:
    """Mark (``chosen`` = True/False on every node and edge) the branch from the root to ``node``."""
    nx.set_node_attributes(graph, False, "chosen")
    nx.set_edge_attributes(graph, False, "chosen")
    while node is not None:
        graph.nodes[node]["chosen"] = True
        parent = graph.nodes[node].get("parent")
        if parent is not None:
            graph.edges[parent, node]["chosen"] = True
        node = parent


def _no_plan_reason(stats: SearchStats, rejected: Counter, blocked: Counter, out_of_budget: bool,
                    budget: Budget) -> str:
    if out_of_budget:
        return (f"no plan found within the budget ({budget.expansions} expansions, {budget.seconds:g} s; "
                f"{stats.expanded} expanded)")
    if rejected:
        top = ", ".join(f"{what} ({n})" for what, n in rejected.most_common(3))
        n = stats.finished_rejected
        return f"no finished order meets the goal; {n} order{'' if n == 1 else 's'} checked, failing: {top}"
    if blocked:
        top = ", ".join(f"{what} ({n})" for what, n in blocked.most_common(2))
        return f"no order can meet the constraints ({top} branches given up)"
    if stats.cut_risk:
        return (f"every order is predicted to collapse, or to risk more than max_plan_risk, before all objects "
                f"are placed ({stats.cut_collapse} branches cut at a step, {stats.cut_risk} for the plan's risk)")
    return (f"every order is predicted to collapse before all objects are placed "
            f"({stats.cut_collapse} branches cut)")
