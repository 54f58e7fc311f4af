"""Running the plan-success protocol: sample and enumerate sets, plan with each model, verify, count.

Planning (torch) runs in this process; enumeration and verification (PyBullet only) run on
worker processes. Results: ``{model: {task: {size: {"success", "no_plan", "failure", "total",
"robust", "unproven", "seconds"}}}}`` with ``robust`` = plans that succeeded under all five
verification seeds (MOGAN), ``unproven`` = cells where the simulator's optimum was not proven.
"""

from __future__ import annotations

import random
import time
from collections import defaultdict
from dataclasses import replace

from tqdm import tqdm

from mogan_sym.oracles.learned import LearnedOracle
from mogan_sym.oracles.observe import photograph
from mogan_sym.plan_eval import (TASKS, VERIFY_SEEDS, ObjectSet, judged, optimum, random_plan, sample_sets,
                                 sim_optimum, task_specs, verify_many)
from mogan_sym.planning.search import Budget, search
from mogan_sym.planning.spec import task_from_dict


def _cell() -> dict:
    return {"success": 0, "no_plan": 0, "failure": 0, "total": 0, "robust": 0, "unproven": 0, "seconds": 0.0}


def _steps(state) -> list[tuple[str, str]]:
    return [(n, str(a)) for n, a in zip(state.names, state.actions)]


def run_plans(models: list[str], sizes: list[int], configs: int, seed: int, workers: int = 2,
              exhaustive: bool = True, sim_seconds: float = 20.0, budget_seconds: float = 30.0) -> dict:
    """The plan-success table for ``models`` (names under learned/linear/, plus ``random``)."""
    t0 = time.perf_counter()
    bar = tqdm(total=len(sizes) * configs, desc="enumerate sets in simulation", unit="set")
    if exhaustive:
        sets = sample_sets(sizes, configs, seed, workers, bar)
    else:
        sets = _sets_without_enumeration(sizes, configs, seed)
        bar.update(len(sets))
    bar.close()
    t_enum = time.perf_counter() - t0
    jobs, meta = [], []
    results: dict = {m: {t: defaultdict(_cell) for t in TASKS} for m in models}
    plan_bar = tqdm(total=len(sets) * len(TASKS) * len(models), desc="plan", unit="task")
    rng = random.Random(seed)
    for obj_set in sets:
        specs = task_specs(obj_set, seed)
        frame = None
        oracles = {}
        for tname, spec in specs.items():
            task = task_from_dict(spec, f"eval:{tname}")
            task = replace(task, budget=Budget(task.budget.expansions, budget_seconds, task.budget.width))
            if exhaustive:
                opt, proven = optimum(task, obj_set.orders), True
            else:
                opt, status = sim_optimum(task, sim_seconds)
                proven = status == "optimal"
            for m in models:
                cell = results[m][tname][obj_set.size]
                cell["total"] += 1
                if not proven:
                    cell["unproven"] += 1
                if m == "random":
                    state, secs = random_plan(task, rng), 0.0
                else:
                    if m not in oracles:
                        frame = frame if frame is not None else photograph(task.inventory, task.objects, task.seed)
                        oracles[m] = LearnedOracle(task.model.parent.parent / m / "model.pt", task.inventory,
                                                   task.objects, task.actions, frame)
                    r = search(task.root(), task.goal, oracles[m], task.actions, task.info.kinds, task.budget)
                    state, secs = r.state, r.stats.seconds
                cell["seconds"] += secs
                plan_bar.update(1)
                if state is None:
                    cell["no_plan"] += 1
                    continue
                seeds = VERIFY_SEEDS if m == models[0] else VERIFY_SEEDS[:1]
                jobs.append((spec, _steps(state), seeds))
                meta.append((m, tname, obj_set.size, opt, proven, task))
    plan_bar.close()
    t_plan = time.perf_counter() - t0 - t_enum
    vbar = tqdm(total=len(jobs), desc="verify in PyBullet", unit="plan")
    outcomes = verify_many(jobs, workers, vbar)
    vbar.close()
    for (m, tname, size, opt, proven, task), runs in zip(meta, outcomes):
        cell = results[m][tname][size]
        ok = [proven and judged(task, value, success, opt) for success, value in runs]
        if ok[0]:
            cell["success"] += 1
        else:
            cell["failure"] += 1
        if len(runs) > 1 and all(ok):
            cell["robust"] += 1
    out = {m: {t: {str(k): v for k, v in sorted(cells.items())} for t, cells in per.items()}
           for m, per in results.items()}
    return {"results": out, "sets": [{"size": s.size, "objects": list(s.objects), "orders": len(s.orders),
                                      "placements": s.placements} for s in sets],
            "seconds": {"enumerate": round(t_enum, 1), "plan": round(t_plan, 1),
                        "verify": round(time.perf_counter() - t0 - t_enum - t_plan, 1)}}


def _sets_without_enumeration(sizes: list[int], configs: int, seed: int) -> list[ObjectSet]:
    from mogan_sym.inventory import load_inventory

    inv = load_inventory()
    pool = [i.name for i in inv.instances(inv.mode("linear").set)]
    out = []
    for size in sizes:
        rng = random.Random(f"sets-{seed}-{size}")
        for i in range(configs):
            objs = tuple(sorted(rng.sample(pool, size)))
            out.append(ObjectSet(size, i, objs, [], False, 0))
    return out


def run_bridges(models: list[str], n: int = 10, seed: int = 0, workers: int = 2) -> dict:
    """The bridge ablation: ``n`` six-object tasks from the bridge set, 3 slots x 2 orientations."""
    from mogan_sym.inventory import load_inventory

    inv = load_inventory()
    pool = [i.name for i in inv.instances(inv.mode("nonlinear").set)]
    rng = random.Random(f"bridges-{seed}")
    specs = [{"task": f"bridge_{i}", "mode": "nonlinear", "objects": sorted(rng.sample(pool, 6)), "seed": seed,
              "constraints": [{"bridge": {"legs": ["left", "right"], "top": "center", "tolerance": 0.01}}]}
             for i in range(n)]
    results = {m: {"success": 0, "no_plan": 0, "failure": 0, "total": 0, "seconds": 0.0} for m in models}
    jobs, meta = [], []
    for spec in tqdm(specs, desc="plan bridges", unit="task"):
        task = task_from_dict(spec, spec["task"])
        frame = photograph(task.inventory, task.objects, task.seed)
        for m in models:
            oracle = LearnedOracle(task.model.parent.parent / m / "model.pt", task.inventory, task.objects,
                                   task.actions, frame)
            r = search(task.root(), task.goal, oracle, task.actions, task.info.kinds, task.budget)
            results[m]["total"] += 1
            results[m]["seconds"] += r.stats.seconds
            if r.state is None:
                results[m]["no_plan"] += 1
                continue
            jobs.append((spec, _steps(r.state), VERIFY_SEEDS[:1]))
            meta.append((m, spec["task"], _steps(r.state)))
    outcomes = verify_many(jobs, workers)
    plans = []
    for (m, name, steps), runs in zip(meta, outcomes):
        ok = runs[0][0]
        results[m]["success" if ok else "failure"] += 1
        plans.append({"model": m, "task": name, "plan": steps, "success": ok})
    return {"results": results, "tasks": specs, "plans": plans}
