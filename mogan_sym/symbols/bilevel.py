"""Bilevel planning: a classical planner proposes over the discovered symbols, the learned model
checks and refines, the best-first search is the fallback.

1. :func:`~mogan_sym.symbols.effects.discover` asks the oracle about every short context and
   :func:`~mogan_sym.symbols.domain.build` turns the answers into a deterministic PDDL problem.
2. Fast Downward (through unified-planning's ``OneshotPlanner``: A* with LM-cut, the cheapest
   plan under the symbolic costs, or LAMA's first plan when A* takes too long) proposes a
   symbolic plan; it names objects, slots and orientations, so it is replayed as it is.
3. The replay is checked with the goal's own predicates (no predicted collapse, the step and
   plan risk limits, every constraint and target). A proposal that fails loses the operator
   of its failing step (a collapse or a risk limit), or where only the goal fails, of its first
   step whose full-model outcome contradicts the symbol (else its last), and the planner
   proposes again, up to ``Settings.proposals`` times (by default none beyond ``Settings.small`` objects,
   and then nothing is discovered either).
4. A checked proposal is the incumbent of the best-first branch-and-bound, which refines it --
   a better order, slots, orientations under the objective -- for ``refine_seconds`` (it
   proves optimality at once when the incumbent is as good as the bound allows). Without a
   checked proposal the search runs alone with what is left of the budget (proposals take at
   most ``Settings.symbolic_share`` of it), diving for a first plan (``Budget.dive``) and
   refining that one: up to ``Settings.small`` objects by the search for ``refine_seconds``,
   beyond by ``Settings.climb_rounds`` rounds of the plan-space hill climb of
   :mod:`~mogan_sym.planning.improve` (a budget in rounds: the same plan on every run). There the
   search's frontier is thousands of states whose bounds all beat the plan, so a second of it
   rarely changes a plan of all objects, while a round of the climb takes a tenth of a second;
   where refinement time is asked for (``refine_seconds``, the spec's ``improve_seconds``) the
   climb goes on to its local optimum within it and the search from the climbed plan for what is
   left. These are the large tasks, where a proof of the optimum rarely fits the budget: the
   direct search (``--planner search``) is the one that proves optima.

``result.planner`` says which level solved it: ``symbolic`` (the proposal is the plan),
``refined`` (the search improved on it) or ``search`` (no proposal held; ``local``: what the
climb did, where it ran); ``stats.seconds`` covers discovery, symbolic planning, checking and
refinement together.
"""

from __future__ import annotations

import contextlib
import tempfile
import time
from dataclasses import asdict, dataclass, replace
from typing import Any

from unified_planning.exceptions import UPException
from unified_planning.shortcuts import OneshotPlanner, get_environment

from mogan_sym.planning.improve import graft, improve
from mogan_sym.planning.oracle import Oracle, Query
from mogan_sym.planning.search import Budget, SearchProblem, SearchResult, mark_chosen, search
from mogan_sym.planning.spec import Task
from mogan_sym.planning.state import State
from mogan_sym.settings import settings
from mogan_sym.symbols.domain import SymbolicProblem, build
from mogan_sym.symbols.effects import EPS, Abstraction, discover

ENGINES = ("fast-downward-opt", "fast-downward")  # A* with LM-cut (optimal under the costs), then LAMA's first plan


def replay(task: Task, oracle: Oracle, steps) -> list[State]:
    """The states after each step of ``steps``, as ``oracle`` predicts them."""
    s, out = task.root(), []
    for name, action in steps:
        s = s.then(name, action, oracle.predict([Query(s, name, action)])[0], task.info.identity)
        out.append(s)
    return out


def check(task: Task, states: list[State]) -> tuple[bool, int | None]:
    """Whether the replayed plan is one the search would accept, and the first failing step."""
    goal = task.goal
    for j, s in enumerate(states):
        if goal.cut(s):
            return False, j
    final = states[-1] if states else None
    if final is None or not goal.finished(final) or goal.violated(final):
        return False, None
    return True, None


def _disagrees(sp: SymbolicProblem, step: int, states: list[State], op_name: str) -> bool:
    """Whether the full model's outcome of ``step`` contradicts its operator's effect code."""
    s = sp.operators[op_name].summary
    after = states[step]
    before_top = states[step - 1].slot_top(after.actions[-1].slot.name) if step else 0.0
    rises = after.boxes[-1, 5] > before_top + EPS
    return rises != s.rises


def propose(ab: Abstraction, banned: set[str], seconds: float):
    """Fast Downward's plan of the symbolic problem, the problem and the engine that found it:
    the cheapest plan of the exact problem (the plan-risk counter, skips; the lowest symbolic
    risk, the best symbolic objective) when A* proves it within ``Settings.optimal_seconds`` (and half of
    ``seconds``), else LAMA's first plan of the smaller problem; (None, None, None) when neither
    finds one in ``seconds``."""
    get_environment().credits_stream = None
    t0 = time.perf_counter()
    cfg = settings()
    cap = cfg.optimal_seconds[0] if len(ab.task.objects) <= cfg.small else cfg.optimal_seconds[1]
    for engine in ENGINES:
        left = seconds - (time.perf_counter() - t0)
        if left <= 0:
            break
        optimal = engine == ENGINES[0]
        if optimal and cap <= 0:
            continue
        sp = build(ab, banned, exact=optimal)
        # Fast Downward's driver writes its translated task (output.sas) into the working directory:
        # two planners in one folder read each other's task (seen: a plan naming another problem's
        # operators, UPException). Each call gets a folder of its own.
        try:
            with tempfile.TemporaryDirectory(prefix="mogan-fd-") as scratch, contextlib.chdir(scratch):
                with OneshotPlanner(name=engine) as planner:
                    res = planner.solve(sp.problem, timeout=max(1.0, min(left / 2, cap) if optimal else left))
        except UPException:
            continue
        if res.plan is not None and all(n in sp.operators for n in sp.placements(res.plan)):
            return res.plan, engine, sp
    return None, None, None


@dataclass
class Proposals:
    """What :func:`checked_proposal` found: the replayed states of the proposal that held (None: none held), the
    operators the model's check removed, and the counts ``result.planner`` reports."""

    states: list[State] | None
    banned: set[str]
    info: dict
    seconds: float  # spent in the symbolic planner


def _no_proposal() -> dict[str, Any]:
    """The planner info of no proposal yet (``SearchResult.planner``'s symbolic keys)."""
    return {"engines": [], "proposals": 0, "operators": 0, "banned": []}


def checked_proposal(task: Task, oracle: Oracle, ab: Abstraction, proposals: int, seconds: float) -> Proposals:
    """Steps 2-3 of the module docstring: propose, replay and check, ban the failing step's operator, propose
    again (at most ``proposals`` times, within ``seconds``)."""
    t0 = time.perf_counter()
    banned: set[str] = set()
    info = _no_proposal()
    t_sym = 0.0
    for _ in range(proposals):
        left = seconds - (time.perf_counter() - t0)
        if left <= 0:
            break
        t1 = time.perf_counter()
        plan, engine, sp = propose(ab, banned, left)
        t_sym += time.perf_counter() - t1
        if plan is None:
            break
        info["operators"] = len(sp.operators)
        info["proposals"] += 1
        info["engines"].append(engine)
        steps = sp.steps(plan)
        states = replay(task, oracle, steps)
        ok, bad = check(task, states)
        if ok:
            return Proposals(states, banned, info, t_sym)
        names = sp.placements(plan)
        if bad is None:  # only the goal fails: the first step where the model contradicts the symbol
            wrong = [j for j in range(len(names)) if _disagrees(sp, j, states, names[j])]
            j = wrong[0] if wrong else len(names) - 1
        else:  # a step collapses or passes a risk limit: that step
            j = bad
        banned.add(names[j])
        info["banned"].append(names[j])
    return Proposals(None, banned, info, t_sym)


def default_proposals(task: Task) -> int:
    """How many proposals ``task`` gets by default (``Settings.proposals``)."""
    cfg = settings()
    if len(task.objects) <= cfg.small:
        return cfg.proposals[0]
    return cfg.proposals[2] if task.goal.use_all else cfg.proposals[1]


def plan_bilevel(task: Task, oracle: Oracle, budget: Budget | None = None, proposals: int | None = None,
                 refine_seconds: float | None = None) -> SearchResult:
    """The bilevel plan of ``task`` (module docstring); ``budget`` defaults to the task's, ``proposals`` to
    :func:`default_proposals`."""
    t0 = time.perf_counter()
    budget = budget or task.budget
    if proposals is None:
        proposals = default_proposals(task)
    refine = refine_seconds if refine_seconds is not None else (
        task.budget.improve_seconds if task.budget.improve_seconds is not None else settings().refine_seconds)
    asked = refine_seconds is not None or task.budget.improve_seconds is not None  # (not the default)
    if proposals > 0:
        ab = discover(task, oracle)
        found = checked_proposal(task, oracle, ab, proposals,
                                 settings().symbolic_share * budget.seconds - (time.perf_counter() - t0))
        categories: int | None = len(ab.members())
    else:  # no proposal asked for: the symbols are not discovered at all
        found, categories = Proposals(None, set(), _no_proposal(), 0.0), None
    info = {**found.info, "level": "search", "categories": categories, "symbolic_seconds": round(found.seconds, 4)}
    incumbent = found.states[-1] if found.states else None
    left = max(0.0, budget.seconds - (time.perf_counter() - t0))
    large = len(task.objects) > settings().small
    if incumbent is not None:  # (beyond Settings.small too: there the climb from a held proposal lost to the search on 49
        # of 63 development tasks, e.g. an occluded count 2 against 4, in half the time)
        b = replace(budget, seconds=min(left, refine), improve_seconds=None)
    else:
        # a plan early (the dive), then refined: up to Settings.small objects by the search, as a held proposal is;
        # beyond, by the local hill climb (the search's frontier there is too wide to improve a plan in time)
        b = replace(budget, seconds=left, dive=True, improve_seconds=0.0 if large else refine)
    result = search(SearchProblem.of(task, oracle, b), incumbent=incumbent)
    if large and result.state is not None and incumbent is None:
        left = max(0.0, budget.seconds - (time.perf_counter() - t0))
        result = _climb(task, oracle, budget, result, info, min(left, refine) if asked else left, asked)
    if incumbent is not None:
        info["level"] = "symbolic" if result.state is incumbent else "refined"
    result.planner = info
    result.stats.seconds = time.perf_counter() - t0
    return result


def _climb(task: Task, oracle: Oracle, budget: Budget, dive: SearchResult, info: dict, seconds: float,
           asked: bool) -> SearchResult:
    """The dive's plan refined within ``seconds``. By default by ``Settings.climb_rounds`` rounds of the hill climb
    (fewer at its local optimum): a budget in rounds, so the same task gives the same plan on every run and machine,
    ``seconds`` (what is left of the task's budget) only a cap. Where the refinement time was asked for
    (``refine_seconds``, the spec's ``improve_seconds``): the climb to its local optimum within that time and, with
    some left, the search from the climbed plan (which may prove it optimal)."""
    assert dive.state is not None  # climbed only from a dive that found a plan
    better, how = improve(dive.state, task.root(), task.goal, oracle, task.actions, task.info.identity, seconds,
                          rounds=None if asked else settings().climb_rounds)
    info["local"] = asdict(how)
    result = dive
    if better is not dive.state:
        dive.state, dive.score = better, task.goal.score(better)
        leaf = graft(dive.graph, better, {a: str(a) for a in task.actions})
        dive.graph.nodes[leaf]["score"] = round(dive.score, 6)  # a plan: the drawing ranks branches by it
        mark_chosen(dive.graph, leaf)
    rest = seconds - how.seconds
    if asked and rest > 0:
        result = search(SearchProblem.of(task, oracle, replace(budget, seconds=rest, improve_seconds=None)),
                        incumbent=better)
        result.stats.first_plan_expanded = dive.stats.first_plan_expanded
        for f in ("expanded", "generated", "oracle_calls", "merged", "cut_collapse", "cut_risk", "pruned_bound",
                  "pruned_constraint", "finished_rejected", "oracle_seconds"):
            setattr(result.stats, f, getattr(result.stats, f) + getattr(dive.stats, f))
        assert result.state is not None  # the climbed plan was the search's incumbent
        mark_chosen(result.graph, graft(result.graph, result.state, {a: str(a) for a in task.actions}))
    return result


def checked_domain(task: Task, oracle: Oracle, proposals: int = 4, seconds: float = 30.0,
                   banned: set[str] | None = None) -> SymbolicProblem:
    """The discovered symbols' problem without the operators the learned model refuted on this task's own
    proposals (:func:`checked_proposal`; ``banned``: those a bilevel plan's check already refuted, its
    ``planner["banned"]``): what ``solve.py --pddl`` writes. Where a proposal held, that
    proposal is a plan of the file (and with A*, up to ``Settings.small`` objects, the cheapest plan of it costs the
    same); where none did in ``proposals`` tries, the file may have no plan left -- the symbols and the
    model agree on none."""
    ab = discover(task, oracle)
    if banned is None:
        banned = checked_proposal(task, oracle, ab, proposals, seconds).banned
    return build(ab, banned)
