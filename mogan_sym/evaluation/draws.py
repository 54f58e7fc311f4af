"""The robust protocol: plans judged on the same n fresh-scene noise draws as every order.

A placement's outcome depends on a millimetre of release noise (a ring rests on a ball or
slips past it), so one execution is one draw from a bimodal distribution. Here every order of
an object set is executed under the same ``n`` noise seeds (a fresh scene each, through the
verification's own execution path, :func:`mogan_sym.verify.placed`), and:

* an order's outcome under a task: in how many draws it meets the goal, and the median of its
  measured value over those draws;
* the task's reference: the best median among the orders that meet the goal in at least
  ``ceil(n/2)`` draws (none: the task has no robust reference and is reported apart);
* a plan succeeds when, on the same ``n`` draws, it meets the goal in at least ``ceil(n/2)`` of
  them and its median is within the protocol's tolerance of the reference (1 cm for lengths,
  exact for counts; a target or a constraint-only goal: meeting it in the majority is enough).

A plan that is an enumerated order reuses that order's draws. Identical objects swapped
(``ball_1`` for ``ball_2``) give the same measurements bit for bit (tested), so an order's draws
are looked up by its sequence of kinds and the measured states renamed to the plan's objects.
Where a set is too large to enumerate, the candidates are the plans of every method (and the
simulator oracle's), each executed under the draws, and the reference is the best of them: a
best-found reference, not a proven optimum.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from mogan_sym.actions import Action
from mogan_sym.evaluation.cache import cached
from mogan_sym.planning.spec import Task
from mogan_sym.planning.state import State
from mogan_sym.verify import measure

DRAWS = 8
SEED0 = 1000  # the draws' seeds are SEED0, SEED0 + 1, ...: the verification's seeds, never a search's


def draw_seeds(n: int = DRAWS) -> tuple[int, ...]:
    return tuple(range(SEED0, SEED0 + n))


def majority(n: int) -> int:
    """How many of ``n`` draws a plan must meet the goal in."""
    return math.ceil(n / 2)


Key = tuple[str, ...]  # an order as its sequence of "kind<TAB>action"


def order_key(names: Sequence[str], actions: Sequence[Action | str], kinds: Mapping[str, str]) -> Key:
    """The order as its kinds and actions (an action or its text, ``center/up``)."""
    return tuple(f"{kinds[n]}\t{a}" for n, a in zip(names, actions))


def rename(state: State, names: Sequence[str]) -> State:
    """``state`` (a measured execution) with its placed objects called ``names`` (same kinds)."""
    k = state.size
    if tuple(names[:k]) == state.names:
        return state
    left = tuple(sorted((set(state.names) | set(state.left)) - set(names[:k])))
    return replace(state, names=tuple(names[:k]), left=left)


@dataclass
class DrawTable:
    """Every enumerated order of one object set, measured under each draw seed."""

    seeds: tuple[int, ...]
    kinds: dict[str, str]  # object name -> kind (identical objects share one)
    runs: dict[Key, tuple[State, ...]]  # order -> its measured state under each seed (the representative's names)
    placements: int = 0  # placements simulated to fill the table

    def draws_of(self, names: Sequence[str], actions: Sequence[Action | str]) -> tuple[State, ...] | None:
        """The draws of the plan ``names``/``actions``, renamed to its objects (None: not enumerated)."""
        if len(names) != len(next(iter(self.runs), ())):
            return None
        runs = self.runs.get(order_key(names, actions, self.kinds))
        return None if runs is None else tuple(rename(s, names) for s in runs)


def orders(objects: Sequence[str], actions: Sequence[Action], kinds: Mapping[str, str]
           ) -> list[tuple[tuple[str, ...], tuple[Action, ...]]]:
    """Every distinct full order of ``objects`` (identical objects merged: the first unused name of
    a kind stands for it) with every action at every step, in lexicographic order."""
    out = []

    def grow(names: tuple[str, ...], acts: tuple[Action, ...], left: tuple[str, ...]) -> None:
        if not left:
            out.append((names, acts))
            return
        seen = set()
        for n in left:
            if kinds[n] in seen:
                continue
            seen.add(kinds[n])
            rest = tuple(m for m in left if m != n)
            for a in actions:
                grow(names + (n,), acts + (a,), rest)

    grow((), (), tuple(sorted(objects)))
    return out


def enumerate_draw(task: Task, seed: int) -> tuple[dict[Key, State], int]:
    """Every order of ``task``'s objects executed in a fresh scene seeded ``seed``; with the
    placements simulated. An order whose prefix collapsed in this draw is that collapse (a fresh
    scene replays the prefix bit for bit), so it is not executed again."""
    kinds = dict(task.info.kinds)
    collapsed: dict[Key, State] = {}
    out: dict[Key, State] = {}
    placements = 0
    for names, acts in orders(task.objects, task.actions, kinds):
        key = order_key(names, acts, kinds)
        hit = next((collapsed[key[:j]] for j in range(1, len(key)) if key[:j] in collapsed), None)
        if hit is not None:
            out[key] = hit
            continue
        m = measure(task, names, acts, seed)
        placements += m.size
        out[key] = m
        if m.collapsed:
            collapsed[key[:m.size]] = m
    return out, placements


def cached_enumeration(task: Task, seed: int, cache: Path | None) -> tuple[dict[Key, State], int]:
    """:func:`enumerate_draw`, kept in the ``cache`` folder (None: not kept), keyed by the objects,
    the actions, the seed and the inventory's digest (:func:`mogan_sym.evaluation.cache.cached`)."""
    ident = [list(task.objects), [str(a) for a in task.actions], seed, task.inventory.digest]
    return cached(cache, "draw", ident, lambda: enumerate_draw(task, seed))


def table(task: Task, per_seed: Mapping[int, tuple[dict[Key, State], int]]) -> DrawTable:
    """The draw table of ``task``'s object set from each seed's enumeration."""
    seeds = tuple(sorted(per_seed))
    keys = list(per_seed[seeds[0]][0])
    runs = {k: tuple(per_seed[s][0][k] for s in seeds) for k in keys}
    return DrawTable(seeds, dict(task.info.kinds), runs, sum(p for _, p in per_seed.values()))


@dataclass(frozen=True)
class Judged:
    """A plan's executions under the draws, judged for one task."""

    met: tuple[bool, ...]  # the goal met in each draw (no collapse, constraints, a target)
    values: tuple[float | None, ...]  # the objective's measured value in each complete draw

    @property
    def n(self) -> int:
        return len(self.met)

    @property
    def wins(self) -> int:
        return sum(self.met)

    @property
    def robust(self) -> bool:
        return self.wins >= majority(self.n)

    @property
    def median(self) -> float | None:
        """The median value over the draws that met the goal (None: none did, or no objective)."""
        vals = [v for m, v in zip(self.met, self.values) if m and v is not None]
        return float(np.median(vals)) if vals else None

    def to_dict(self) -> dict:
        return {"wins": self.wins, "draws": self.n, "median": None if self.median is None else round(self.median, 4)}


def judge(task: Task, runs: Iterable[State], size: int | None = None) -> Judged:
    """``runs`` (a plan's measured states, one per draw) judged for ``task``: a draw meets the goal
    when all ``size`` objects (default: the task's) were placed, nothing collapsed and the goal holds."""
    size = len(task.objects) if size is None else size
    met, values = [], []
    for s in runs:
        complete = s.size == size and not s.collapsed
        ok = complete and task.goal.accepts(s)
        met.append(ok)
        q = task.goal.objective.quantity
        values.append(task.goal.objective.measure(s) if complete and q is not None and q.defined(s) else None)
    return Judged(tuple(met), tuple(values))


def _sense(task: Task) -> str:
    return task.goal.objective.sense


def reference(task: Task, candidates: Iterable[Judged]) -> float | None:
    """The best median among the candidates that meet the goal in the majority of draws (None:
    none does, or the goal has no value to compare: a target or constraints only)."""
    sense = _sense(task)
    meds = [j.median for j in candidates if j.robust and j.median is not None]
    if not meds or sense not in ("maximize", "minimize", "closest"):
        return None
    if sense == "maximize":
        return max(meds)
    if sense == "minimize":
        return min(meds)
    value = task.goal.objective.aim
    return min(meds, key=lambda v: abs(v - value))


def needs_reference(task: Task) -> bool:
    return _sense(task) in ("maximize", "minimize", "closest")


def succeeds(task: Task, j: Judged, ref: float | None, tol: float) -> bool:
    """Whether a judged plan succeeds against the task's reference (see the module's rule)."""
    if not j.robust:
        return False
    if not needs_reference(task):
        return True
    med = j.median
    if ref is None or med is None:
        return False
    sense = _sense(task)
    if sense == "maximize":
        return med >= ref - tol - 1e-9
    if sense == "minimize":
        return med <= ref + tol + 1e-9
    value = task.goal.objective.aim
    return abs(med - value) <= abs(ref - value) + tol + 1e-9


def order_judgements(task: Task, tab: DrawTable) -> dict[Key, Judged]:
    """Every enumerated order of the table judged for ``task`` (the orders' names as enumerated)."""
    out = {}
    for key, runs in tab.runs.items():
        out[key] = judge(task, runs)
    return out


