"""Plan success as the paper measures it (Table III), judged in simulation, and the bridge ablation.

For each compound size, object sets are drawn from the linear set; each set is enumerated in
simulation once (every collapse-free order, through the simulator oracle, which restores saved
states instead of replaying) and shared by its six tasks, written as goal specs:

tallest / shortest (max / min height), occluded / occluding (max count), height (a target: the
collapse-free heights grouped at 1 cm, one group's mean picked by seed, tolerance 1 cm), pair
(two objects drawn at random, their distance maximised or minimised).

A tier may mix objects the models never saw into the sets (``novel_share``,
:func:`mogan_sym.collection.families.novel_object_set`): they reach every task as the goal spec's
``define:``, so the enumeration, the planners, the simulator and the verification build the same objects.

Marginal compounds (a ball balanced on a ring's rim) stand or fall with a millimetre of
placement noise, so one noise draw is no ground truth: each set is enumerated under three noise
seeds, and an order counts only where it stands under all three; its value is the median of
the three, and the optimum is the best such value (``ENUM_SEEDS``; measured: with one draw, the
simulator oracle's own plans met the one-draw optimum in only 46 of 54 quick tasks).

A model's plan succeeds when its execution under verification noise seeds the search never
saw has no collapse and its measured value is at least as good as that optimum less 1 cm
(heights, distances; counts exactly), or a target is met within its tolerance. Where
exhaustive enumeration is out of reach (larger sizes) the optimum comes from the simulator
oracle's branch-and-bound with a budget, and a cell whose optimum was not proven is reported
as such, never as a success.
"""

from __future__ import annotations

import random
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from mogan_sym.backends import executor
from mogan_sym.collection.families import novel_object_set
from mogan_sym.evaluation.cache import cached
from mogan_sym.inventory import Inventory, extend_inventory, load_inventory
from mogan_sym.oracles.sim import SimOracle
from mogan_sym.planning.oracle import Query
from mogan_sym.planning.spec import Task, task_from_dict
from mogan_sym.planning.state import State
from mogan_sym.solve import plan

TASKS = ("tallest", "shortest", "occluded", "occluding", "height", "pair")
METRE_TOL = 0.01
VERIFY_SEEDS = (1000, 1001, 1002, 1003, 1004)
ENUM_SEEDS = 3  # noise draws an order must stand under to count (seeds 100 + seed + i)
# paper Table III: per cell, successes out of 10
PAPER = {"mogan": {2: (10, 10, 10, 10, 10, 10), 3: (10, 10, 10, 10, 9, 10), 4: (9, 9, 8, 9, 9, 9),
                   5: (8, 9, 9, 8, 8, 9)},
         "mds": {2: (8, 8, 8, 8, 9, 10), 3: (6, 8, 9, 7, 6, 6), 4: (5, 8, 8, 6, 6, 6), 5: (1, 6, 4, 6, 5, 6)}}
PAPER_BRIDGE = {"mogan": (10, 0, 0), "mogaan": (6, 4, 0), "moffan": (7, 0, 3)}


@dataclass
class ObjectSet:
    """One sampled configuration and what simulation says about it."""

    size: int
    index: int
    objects: tuple[str, ...]
    orders: list[list[State]] = field(default_factory=list)  # per robust order: its state under each draw
    exhaustive: bool = True
    placements: int = 0
    define: tuple[dict, ...] = ()  # objects drawn outside the inventory, as a goal spec's define: entries

    def spec(self, **more) -> dict:
        """A goal spec over the set's objects (with ``define:`` where it has drawn ones), and ``more``."""
        return set_spec(self.objects, self.define, **more)

    @property
    def finished(self) -> list[State]:
        """One state per robust order (its first draw)."""
        return [o[0] for o in self.orders]


def set_spec(objects: Iterable[str], define: Iterable[dict] = (), **more) -> dict:
    """A goal spec naming ``objects``, with ``define`` (drawn objects' specs) where there are any."""
    define = [dict(d) for d in define]
    return {"objects": list(objects), **({"define": define} if define else {}), **more}


def set_inventory(define: Iterable[dict] = ()) -> Inventory:
    """The shipped inventory with a set's drawn objects (itself when there are none)."""
    inv = load_inventory()
    define = [dict(d) for d in define]
    return extend_inventory(inv, define, "define") if define else inv


def enumerate_set(inv: Inventory, objects: tuple[str, ...], seed: int) -> tuple[list[State], int]:
    """Every collapse-free order of ``objects`` (instances of ``inv``) in simulation (identical objects merged)."""
    task = task_from_dict({"objects": list(objects), "objective": {"maximize": "height"}}, "enumerate",
                          inventory=inv)
    sim = SimOracle(inv, objects, seed=seed)
    kinds = task.info.identity
    frontier = [task.root()]
    finished: list[State] = []
    try:
        while frontier:
            queries = [Query(s, name, a) for s in frontier for name, a, _ in s.successors(task.actions, kinds)]
            seen = set()
            out = sim.predict(queries)
            frontier = []
            for q, o in zip(queries, out):
                c = q.state.then(q.name, q.action, o, kinds)
                if c.collapsed or c.key in seen:
                    continue
                seen.add(c.key)
                (frontier if c.left else finished).append(c)
        return finished, sim.placements
    finally:
        sim.close()


Candidate = tuple[tuple[str, ...], tuple[dict, ...]]  # a set's object names and its drawn objects' specs


def candidate_sets(size: int, seed: int, count: int, novel_share: float = 0.0, start: int = 0,
                   rng: random.Random | None = None) -> list[Candidate]:
    """``count`` candidate sets of ``size`` objects from the linear set (names sorted). With ``novel_share``,
    candidate ``start + j`` is novel-object set ``start + j`` of ``seed``
    (:func:`~mogan_sym.collection.families.novel_object_set`: each object replaced with that probability, at
    least one, by a family member outside the inventory's sizes); else drawn from ``rng``."""
    inv = load_inventory()
    if novel_share > 0.0:
        out = []
        for j in range(start, start + count):
            s = novel_object_set(inv, "linear", size, seed, j, novel_share)
            out.append((tuple(sorted(s["objects"])), tuple(s["define"])))
        return out
    pool = [i.name for i in inv.instances(inv.mode("linear").set)]
    rng = rng or random.Random(f"sets-{seed}-{size}")
    return [(tuple(sorted(rng.sample(pool, size))), ()) for _ in range(count)]


def sample_sets(sizes: Iterable[int], configs: int, seed: int, workers: int = 2,
                progress=None, cache: Path | None = None, novel_share: float = 0.0) -> list[ObjectSet]:
    """``configs`` object sets per size that have at least one collapse-free order, enumerated
    (``cache``: a folder keeping each set's enumeration, :func:`mogan_sym.evaluation.cache.cached`;
    ``novel_share``: sets mixing objects drawn outside the inventory's sizes in, :func:`candidate_sets`)."""
    out: list[ObjectSet] = []
    with executor(workers) as ex:
        for size in sizes:
            rng = random.Random(f"sets-{seed}-{size}")
            kept: list[ObjectSet] = []
            tried = 0
            while len(kept) < configs:
                cands = candidate_sets(size, seed, configs - len(kept), novel_share, tried, rng)
                tried += len(cands)
                jobs = ex.map(_enumerate_job, [c[0] for c in cands], [seed] * len(cands), [cache] * len(cands),
                              [c[1] for c in cands])
                for (objs, define), (fin, n) in zip(cands, jobs):
                    if fin and len(kept) < configs:
                        kept.append(ObjectSet(size, len(kept), objs, fin, True, n, define))
                        if progress is not None:
                            progress.update(1)
                if tried > 50 * configs:
                    raise RuntimeError(f"size {size}: fewer than {configs} sets with a collapse-free order")
            out += kept
    return out


def _enumerate_job(objects: tuple[str, ...], seed: int, cache: Path | None = None,
                   define: tuple[dict, ...] = ()) -> tuple[list[list[State]], int]:
    """The orders of ``objects`` (``define``: the drawn ones among them) that stand under every one of
    ``ENUM_SEEDS`` noise draws (kept under the inventory's digest, the drawn objects' specs included)."""
    inv = set_inventory(define)
    return cached(cache, "sets", [list(objects), seed, ENUM_SEEDS, inv.digest], lambda: _enumerated(inv, objects, seed))


def _enumerated(inv: Inventory, objects: tuple[str, ...], seed: int) -> tuple[list[list[State]], int]:
    draws, placements = [], 0
    for i in range(ENUM_SEEDS):
        fin, n = enumerate_set(inv, objects, 100 + seed + i)
        draws.append({s.key[0]: s for s in fin})
        placements += n
    common = [k for k in draws[0] if all(k in d for d in draws[1:])]
    return [[d[k] for d in draws] for k in common], placements


def task_specs(obj_set: ObjectSet, seed: int) -> dict[str, dict]:
    """The six goal specs of one object set (the height target and pair drawn by ``seed``)."""
    rng = random.Random(f"tasks-{seed}-{obj_set.size}-{obj_set.index}")
    objects = list(obj_set.objects)
    base = obj_set.spec(seed=seed)
    heights = sorted(float(np.median([s.height for s in o])) for o in obj_set.orders)
    groups = defaultdict(list)
    for h in heights:
        groups[int(h // METRE_TOL)].append(h)
    target = float(np.mean(groups[rng.choice(sorted(groups))])) if groups else 0.1
    a, b = rng.sample(objects, 2)
    return {
        "tallest": {**base, "task": "tallest", "objective": {"maximize": "height"}},
        "shortest": {**base, "task": "shortest", "objective": {"minimize": "height"}},
        "occluded": {**base, "task": "occluded", "objective": {"maximize": "occluded"}},
        "occluding": {**base, "task": "occluding", "objective": {"maximize": "occluding"}},
        "height": {**base, "task": "height", "objective": {"target": "height", "value": round(target, 4),
                                                           "tolerance": METRE_TOL}},
        "pair": {**base, "task": "pair", "objective": {rng.choice(["maximize", "minimize"]): "distance",
                                                       "between": [a, b]}},
    }


def tolerance(task: Task) -> float:
    q = task.goal.objective.quantity
    return METRE_TOL if q is not None and q.unit == "m" else 0.0


def best_order(task: Task, orders: list[list[State]]) -> tuple[list[State], float] | None:
    """The robust order (its state under each draw) with the best median score among those that
    meet the goal under every draw, and its median value (None: no order does)."""
    best = None
    for draws in orders:
        if all(task.goal.accepts(s) for s in draws):
            sc = float(np.median([task.goal.objective.score(s) for s in draws]))
            if best is None or sc > best[0]:
                best = (sc, draws)
    if best is None:
        return None
    return best[1], float(np.median([task.goal.objective.measure(s) for s in best[1]]))


def optimum(task: Task, orders: list[list[State]]) -> float | None:
    """The best median value over the robust orders that meet the goal under every draw
    (None: no order does)."""
    best = best_order(task, orders)
    return None if best is None else best[1]


def judged(task: Task, measured: float | None, ok: bool, opt: float | None) -> bool:
    """Whether a verified execution meets the goal as well as the simulator's optimum allows."""
    obj = task.goal.objective
    if not ok or measured is None:
        return False
    if obj.sense == "target" or obj.sense == "satisfy":
        return True  # verification already checked the tolerance / constraints
    if opt is None:
        return False
    tol = tolerance(task)
    return measured >= opt - tol - 1e-9 if obj.sense == "maximize" else measured <= opt + tol + 1e-9


def random_plan(task: Task, rng: random.Random) -> State:
    """A random order of the task's objects with random actions (its 'predicted' geometry is unused)."""
    names = list(task.objects)
    rng.shuffle(names)
    return plan_state(task, [(n, str(rng.choice(task.actions))) for n in names])


def sim_optimum(task: Task, seconds: float) -> tuple[float | None, str]:
    """The simulator oracle's branch-and-bound optimum within ``seconds`` (for sizes past enumeration)."""
    sim = SimOracle(task.inventory, task.objects, seed=task.seed)
    try:
        r = plan(replace(task, budget=replace(task.budget, seconds=seconds)), sim)
    finally:
        sim.close()
    val = None if r.state is None else task.goal.objective.measure(r.state)
    return val, r.status


def plan_state(task: Task, steps: list[tuple[str, str]]) -> State:
    """A state that only carries a plan's order and actions (what verification executes)."""
    acts = {str(a): a for a in task.actions}
    s = task.root()
    for name, a in steps:
        s = s.child(name, acts[a], np.zeros(6), np.zeros((s.size, 2)), np.zeros((s.size, 4)),
                    np.zeros((s.size, 4), bool), False, 0.0, task.info.identity)
    return s
