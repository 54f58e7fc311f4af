"""A hand-made oracle for planner tests: exact, cheap, and with known physics rules.

Objects stack on the highest object under their slot; a ``ball`` on anything but a ``cup`` collapses; a
``ball`` or a smaller ``cup`` placed right on a ``cup`` goes inside it (rays inside the walls,
top below the cup's top); a ``ring`` placed while a ``pole`` is in the compound slides down
around the rod (encloses it). Heights come from the objects' sizes.
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np

from mogan_sym.planning.oracle import Oracle, Outcome, Query
from mogan_sym.planning.state import State


class RuleOracle(Oracle):
    name = "rules"
    boxes_keep_height = True  # every box is its object's height, resting at most on the top

    def __init__(self, sizes: dict[str, tuple[float, float]], kinds: dict[str, str]) -> None:
        self.sizes = sizes  # name -> (height, width)
        self.kinds = kinds  # name -> "cup" / "ball" / "pole" / "ring" / "cube"
        self.calls = 0

    def predict(self, queries):
        self.calls += 1
        return [self._one(q) for q in queries]

    def _one(self, q: Query) -> Outcome:
        s, name = q.state, q.name
        h, w = self.sizes[name]
        k = s.size
        kind = self.kinds[name]
        e2 = np.zeros((k, 4))
        hit = np.zeros((k, 4), dtype=bool)
        x = q.action.slot.x
        collapse = 0.0
        under = [j for j in range(k) if s.boxes[j, 0] < x + w / 2 and x - w / 2 < s.boxes[j, 3]]
        if not under:
            bottom = 0.0
        else:
            top_j = max(under, key=lambda j: s.boxes[j, 5])
            below = s.names[top_j]
            bk = self.kinds[below]
            bottom = float(s.boxes[top_j, 5])
            if kind == "ball" and bk != "cup":
                collapse = 1.0
            if kind in ("ball", "cup") and bk == "cup" and w < self.sizes[below][1]:
                bottom = s.boxes[top_j, 2] + 0.01  # on the cup's base
                e2[top_j], hit[top_j] = -(self.sizes[below][1] - w) / 2, True
            if kind == "ring" and any(self.kinds[n] == "pole" for n in s.names):
                p = next(j for j, n in enumerate(s.names) if self.kinds[n] == "pole")
                bottom = max(s.boxes[p, 2] + 0.02, max((s.boxes[j, 5] for j in range(p + 1, k)), default=0.0))
                e2[p], hit[p] = (w - 0.025) / 2, True
        box = np.array([x - w / 2, -w / 2, bottom, x + w / 2, w / 2, bottom + h])
        e1 = np.stack([box[5] - s.boxes[:, 5], s.boxes[:, 2] - box[2]], axis=1) if k else np.zeros((0, 2))
        return Outcome(e1, e2, hit, collapse, box)


class RiskyRuleOracle(RuleOracle):
    """The rules with graded collapse probabilities and height spreads: placing a ``kind`` on a
    ``below`` kind risks ``risk[(below, kind)]`` (else 0), and each kind's box has ``spread[kind]`` (m)."""

    def __init__(self, sizes, kinds, risk: dict[tuple[str, str], float], spread: dict[str, float]) -> None:
        super().__init__(sizes, kinds)
        self.risk, self.spread = risk, spread

    def _one(self, q: Query) -> Outcome:
        o = super()._one(q)
        if o.p_collapse >= 0.5 or not q.state.size:
            return o
        below = self.kinds[q.state.names[-1]]
        p = self.risk.get((below, self.kinds[q.name]), 0.0)
        return Outcome(o.e1, o.e2, o.hit, p, o.box, self.spread.get(self.kinds[q.name], 0.0))


def brute_force(task, oracle) -> tuple[float | None, list[State]]:
    """The best score over every order and action sequence (exhaustive, for small tasks), with
    the goal's per-step and plan risk limits."""
    best, best_states = None, []
    for s, sc in every_plan(task, oracle):
        if best is None or sc > best + 1e-9:
            best, best_states = sc, [s]
        elif abs(sc - best) <= 1e-9:
            best_states.append(s)
    return best, best_states


def every_plan(task, oracle) -> list[tuple[State, float]]:
    """Every finished plan that meets the goal within its risk limits, with its score (exhaustive)."""
    goal = task.goal
    out = []
    kinds = task.info.identity
    n = len(task.objects)
    lengths = [n] if goal.use_all else range(1, n + 1)
    for m in lengths:
        for order in itertools.permutations(task.objects, m):
            for acts in itertools.product(task.actions, repeat=m):
                s = task.root()
                for name, a in zip(order, acts):
                    o = oracle.predict([Query(s, name, a)])[0]
                    s = s.then(name, a, o, kinds)
                    if s.collapsed or o.p_collapse >= goal.max_risk or s.risk > goal.max_plan_risk + 1e-9:
                        break
                if s.collapsed or s.size != m or goal.violated(s) or s.risk > goal.max_plan_risk + 1e-9:
                    continue
                out.append((s, goal.objective.score(s)))
    return out


def without_wall_clock(task, **budget):
    """``task`` with its wall-clock ``improve_seconds`` replaced by a count of states (``budget``), so that
    a loaded machine finds the same plan as an idle one; unchanged where the spec has no such budget."""
    if task.budget.improve_seconds is None:
        return task
    return replace(task, budget=replace(task.budget, improve_seconds=None, seconds=600.0, **budget))
