"""Local refinement of a finished plan under the oracle (a plan-space hill climb).

A plan's neighbours are the plans one change away: two objects of different kinds swapped, one
object moved to another position, one placement's action (slot, orientation) changed, and with
``use_all: false`` one object left out, one exchanged for one left out, or one more put in. All
neighbours of a round are replayed through the oracle together, one batch per depth, sharing the
prefixes they have in common (a neighbour that first differs at step i costs only its steps from
i on; one cut there -- a predicted collapse, a step or plan risk over the goal's limits -- costs
nothing more). The finished ones are offered to the search's own
:class:`~mogan_sym.planning.search.Choice` (the least likely to fail within the objective's slack
of the best score), and its choice is the next round's plan, until a
round changes nothing (a local optimum), ``rounds`` rounds have run, or the time is up.

Where the best-first search cannot improve a first plan in its time -- many objects, every one
placed: its frontier holds thousands of states whose bounds all beat the plan -- the changes that
matter are a few swaps deep in the order, which is where this looks.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

import networkx as nx

from mogan_sym.actions import Action
from mogan_sym.planning.goals import Goal
from mogan_sym.planning.oracle import Oracle, Query
from mogan_sym.planning.search import Choice
from mogan_sym.planning.state import State

Steps = tuple[tuple[str, Action], ...]


@dataclass
class ImproveStats:
    rounds: int = 0  # rounds that evaluated neighbours
    neighbours: int = 0  # plans replayed
    predictions: int = 0  # placements the oracle predicted
    improved: int = 0  # rounds whose choice changed the plan
    local_optimum: bool = False  # the last round changed nothing (else: out of time)
    seconds: float = 0.0


def neighbours(steps: Steps, left: Sequence[str], actions: Sequence[Action], identities: Mapping[str, str],
               use_all: bool, seen: set[tuple] | None = None) -> Iterator[Steps]:
    """The plans one change away from ``steps`` (see the module docstring); ``left``: the objects it leaves out.
    Plans equal up to identical objects in swapped order come once, and none whose key (identities and actions) is
    in ``seen``, which gets the keys of those yielded."""
    n = len(steps)
    seen = set() if seen is None else seen
    seen.add(_kind_key(steps, identities))

    def fresh(cand: Steps) -> bool:
        k = _kind_key(cand, identities)
        if k in seen:
            return False
        seen.add(k)
        return True

    for i in range(n):
        for j in range(i + 1, n):
            if identities[steps[i][0]] != identities[steps[j][0]]:
                cand = list(steps)
                cand[i], cand[j] = cand[j], cand[i]
                if fresh(c := tuple(cand)):
                    yield c
    for i in range(n):
        rest = steps[:i] + steps[i + 1:]
        for j in range(n):
            if j != i and fresh(c := rest[:j] + (steps[i],) + rest[j:]):
                yield c
    for i, (name, action) in enumerate(steps):
        for a in actions:
            if a != action and fresh(c := steps[:i] + ((name, a),) + steps[i + 1:]):
                yield c
    if use_all:
        return
    for i in range(n):
        if n > 1 and fresh(c := steps[:i] + steps[i + 1:]):
            yield c
    others = dict((identities[x], x) for x in sorted(left)).values()  # one object of each kind left out
    for i, (name, action) in enumerate(steps):  # one placed object exchanged for one left out
        for other in others:
            if identities[other] != identities[name] and fresh(c := steps[:i] + ((other, action),) + steps[i + 1:]):
                yield c
    for name in others:
        for i in range(n + 1):
            for a in actions:
                if fresh(c := steps[:i] + ((name, a),) + steps[i:]):
                    yield c


def _kind_key(steps: Steps, identities: Mapping[str, str]) -> tuple:
    return tuple((identities[n], a) for n, a in steps)


class Replayer:
    """Replays many plans from one root through an oracle, a batch per depth, each prefix predicted once; a
    prefix cut by the goal's risk limits (or a predicted collapse) is not continued."""

    def __init__(self, root: State, goal: Goal, oracle: Oracle, identities: Mapping[str, str]) -> None:
        self.goal, self.oracle, self.identities = goal, oracle, identities
        self.cache: dict[Steps, State | None] = {(): root}  # None: cut
        self.predictions = 0

    def run(self, plans: Sequence[Steps]) -> list[State | None]:
        """The final state of each plan (None: cut on the way)."""
        depth = 0
        alive = [p for p in plans if p]
        while alive:
            depth += 1
            need: dict[Steps, Query] = {}
            for p in alive:
                pre = p[:depth]
                if pre not in self.cache:
                    parent = self.cache[p[:depth - 1]]
                    assert parent is not None  # an alive plan's shorter prefixes were not cut
                    need.setdefault(pre, Query(parent, *p[depth - 1]))
            if need:
                outs = self.oracle.predict(list(need.values()))
                self.predictions += len(outs)
                for pre, q, o in zip(need, need.values(), outs):
                    child = q.state.then(q.name, q.action, o, self.identities)
                    self.cache[pre] = None if self.goal.cut(child) else child
            alive = [p for p in alive if len(p) > depth and self.cache[p[:depth]] is not None]
        return [self.cache.get(p) for p in plans]  # absent: a prefix of it was cut


def improve(plan: State, root: State, goal: Goal, oracle: Oracle, actions: Sequence[Action],
            identities: Mapping[str, str], seconds: float, rounds: int | None = None) -> tuple[State, ImproveStats]:
    """The plan the hill climb ends at from ``plan`` (a finished plan from ``root``) within ``seconds`` and at
    most ``rounds`` rounds (None: no limit), and what it did. The result is ``plan`` itself when no neighbour is
    preferred to it. Bounded by rounds alone, the climb is a pure function of its arguments: the same plan on
    every run and machine."""
    t0 = time.perf_counter()
    stats = ImproveStats()
    choice = Choice(goal.objective.slack)
    choice.offer(plan, goal.score(plan), goal.failure_risk(plan))
    replay = Replayer(root, goal, oracle, identities)
    tried: set[tuple] = {_kind_key(tuple(zip(plan.names, plan.actions)), identities)}
    current = plan
    while time.perf_counter() - t0 < seconds and (rounds is None or stats.rounds < rounds):
        steps = tuple(zip(current.names, current.actions))
        left = [n for n in root.left if n not in current.names]
        cands = list(neighbours(steps, left, actions, identities, goal.use_all, seen=tried))
        if not cands:
            stats.local_optimum = True
            break
        stats.rounds += 1
        stats.neighbours += len(cands)
        for s in replay.run(cands):
            if s is not None and goal.finished(s) and not goal.violated(s):
                choice.offer(s, goal.score(s), goal.failure_risk(s))
        if choice.chosen is current:
            stats.local_optimum = True
            break
        assert choice.chosen is not None  # ``plan`` was offered
        current = choice.chosen
        stats.improved += 1
    stats.predictions = replay.predictions
    stats.seconds = time.perf_counter() - t0
    return current, stats


def graft(graph: nx.DiGraph, plan: State, labels: Mapping[Action, str]) -> int:
    """Add the states along ``plan`` that ``graph`` (a search's) lacks, chained to the root (node 0) the
    way the search adds them, and return the plan's node (to mark it chosen)."""
    by_plan = {d.get("plan"): n for n, d in graph.nodes(data=True)}
    node, text = 0, ""
    for k, (name, action) in enumerate(zip(plan.names, plan.actions)):
        text = f"{text} {name}@{labels[action]}".lstrip()
        if text not in by_plan:
            nid = graph.number_of_nodes()
            while nid in graph:
                nid += 1
            risk = 1.0 - math.prod(1.0 - p for p in plan.p_steps[: k + 1])
            graph.add_node(nid, plan=text, size=k + 1, height=round(float(plan.boxes[: k + 1, 5].max()), 4),
                           collapsed=False, parent=node, risk=round(risk, 4))
            graph.add_edge(node, nid, object=name, action=labels[action], p_collapse=round(plan.p_steps[k], 4))
            by_plan[text] = nid
        node = by_plan[text]
    return node

