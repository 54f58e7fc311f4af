"""Bilevel planning over many objects, judged against the simulator's own search
(``scripts/bench_bilevel.py``): the tasks, one bilevel run each, and the yardstick job that a
backend (local pool or Ray) runs per task with a generous budget."""

from __future__ import annotations

import random
from collections.abc import Iterator
from dataclasses import replace

TASKS = {"tallest": {"maximize": "height"}, "shortest": {"minimize": "height"}, "occluded": {"maximize": "occluded"}}


def linear_objects() -> list[str]:
    """The 15 object names of the inventory's linear set, in file order."""
    from mogan_sym.inventory import load_inventory

    return [i.name for i in load_inventory("domains/inventory.yaml").instances("linear")]


def object_sets(sizes: list[int], sets: int, seed: int) -> Iterator[tuple[int, int, list[str]]]:
    """(size, set index, object names) drawn from the linear set, the same for a seed."""
    pool = linear_objects()
    rng = random.Random(seed)
    for size in sizes:
        for k in range(sets):
            yield size, k, sorted(rng.sample(pool, size))


def spec(name: str, objects: list[str], use_all: bool, seconds: float) -> dict:
    return {"task": name, "objects": objects, "objective": TASKS[name], "use_all": use_all,
            "budget": {"seconds": seconds}}


def bilevel_row(raw: dict, where: str) -> dict | None:
    """Plan ``raw`` bilevel with the shipped model and verify it in PyBullet (None: no plan)."""
    from mogan_sym.planning.spec import task_from_dict
    from mogan_sym.solve import make_oracle
    from mogan_sym.symbols.bilevel import plan_bilevel
    from mogan_sym.verify import execute

    task = task_from_dict(raw, where)
    r = plan_bilevel(task, make_oracle(task))
    if r.state is None:
        return None
    v = execute(task, r.state, seed=task.verify_seeds[0])
    predicted = task.goal.objective.measure(r.state)
    return {"seconds": round(r.stats.seconds, 3),
            "status": r.status, "level": (r.planner or {}).get("level"),
            "proposals": (r.planner or {}).get("proposals"), "placed": r.state.size,
            "predicted": None if predicted is None else round(predicted, 4), "measured": None if v.value is None else round(v.value, 4),
            "verified": bool(v.success), "goal_met": bool(v.goal_met), "promise_kept": bool(v.promise_kept)}


def simulator_best(raw: dict, where: str, seconds: float) -> dict:
    """The simulator oracle's own search on ``raw`` with ``seconds`` of budget
    (:func:`mogan_sym.solve.simulator_search`): its best plan's value measured under the first
    verification seed (the draw our plan is measured under), and whether it holds under all of them."""
    from mogan_sym.planning.spec import task_from_dict
    from mogan_sym.solve import simulator_search

    task = task_from_dict(raw, where)
    r, runs = simulator_search(replace(task, budget=replace(task.budget, seconds=seconds)))
    if r.state is None:
        return {"status": r.status, "seconds": round(r.stats.seconds, 1), "value": None, "holds": None, "placed": 0}
    value = runs[0].value
    return {"status": r.status, "seconds": round(r.stats.seconds, 1), "placed": r.state.size,
            "value": None if value is None else round(value, 4), "holds": all(v.goal_met for v in runs),
            "expanded": r.stats.expanded}


def judged(row: dict, best: dict, task) -> dict:
    """``row`` with the yardstick and its verdict: ``meets_best`` when the plan verified and its
    measured value is within the objective's tolerance of the simulator's best found (the
    objective's own ``optimal``, as ``solve.py --against-sim`` judges). None: no yardstick (that
    best does not hold under the verification seeds, or neither found a plan); where the simulator
    found none, a verified plan of ours meets it; no plan of ours never does."""
    from mogan_sym.solve import gap

    out = {**row, "sim": best}
    if "measured" not in row:
        out["meets_best"] = False if best.get("value") is not None else None
        return out
    m, b = row["measured"], best.get("value")
    if b is None or best.get("holds") is False:  # no yardstick: a verified plan is as good as any found
        out["meets_best"] = None if best.get("holds") is False else bool(row["verified"])
        return out
    if m is None:  # nothing measurable: it collapsed
        out["meets_best"] = False
        return out
    g = gap(task, m, b)
    out["gap"] = None if g is None else round(g, 4)
    out["meets_best"] = bool(row["verified"]) and bool(task.goal.objective.optimal(m, b))
    return out
