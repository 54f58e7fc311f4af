"""Running the plan-success protocol: sample and enumerate sets, plan with each model, verify, count.

Planning (torch) runs in this process; enumeration and verification (PyBullet only) run on
worker processes. Results: ``{model: {task: {size: {"success", "no_plan", "failure", "total",
"robust", "unproven", "meets_best_found", "seconds"}}}}`` with ``robust`` = plans that succeeded
under all five verification seeds (the first model), ``unproven`` = tasks whose simulator optimum
was not proven (never counted as successes), ``meets_best_found`` = plans at least as good as
the best the simulator found, proven or not; ``plans`` lists every task's outcome per model.
"""

from __future__ import annotations

import random
import time
from collections import defaultdict
from dataclasses import replace

from tqdm import tqdm

from mogan_sym.backends import executor
from mogan_sym.oracles.learned import LearnedOracle
from mogan_sym.oracles.observe import photograph
from mogan_sym.evaluation.plan_protocol import (ENUM_SEEDS, TASKS, VERIFY_SEEDS, ObjectSet, best_order, judged,
                                 random_plan, sample_sets, sim_optimum, task_specs, verify_many)
from mogan_sym.planning.spec import model_path, task_from_dict
from mogan_sym.closed_loop import SIM, run_closed_loop
from mogan_sym.solve import plan, sim_oracle
from mogan_sym.verify import execute

OPTIMUM = "optimum"  # not a planner: the enumeration's own best robust order, executed like every plan
FIXED_ORDERS = ("random", OPTIMUM)  # rows whose order is fixed before execution (never closed loop)


def _cell() -> dict:
    return {"success": 0, "no_plan": 0, "failure": 0, "total": 0, "robust": 0, "unproven": 0, "meets_best_found": 0,
            "goal_not_met": 0, "short_of_optimum": 0, "seconds": 0.0}


def _steps(state) -> list[tuple[str, str]]:
    return [(n, str(a)) for n, a in zip(state.names, state.actions)]


def learned_oracle(m: str, task, frame) -> LearnedOracle:
    """The learned oracle of model name ``m`` (under learned/<mode>/; ``NAME-single``: its first
    ensemble member alone)."""
    name = m.removesuffix("-single")
    return LearnedOracle(model_path(name, task.mode), task.inventory, task.objects, task.actions, frame,
                         ensemble=name == m)


_WORKER_ORACLES: dict[tuple, LearnedOracle] = {}


def _closed_loop_job(job: tuple[dict, str, tuple[int, ...], float]) -> list[tuple[bool, float | None, int, int]]:
    """(goal met, measured value, re-plans, plan changes) of a closed-loop run per seed, in a worker."""
    import torch

    torch.set_num_threads(1)
    spec, m, seeds, seconds = job
    task = task_from_dict(spec, f"eval:{spec.get('task', '')}")
    task = replace(task, budget=replace(task.budget, seconds=seconds))
    key = (m, task.objects, task.actions, task.seed)
    if key not in _WORKER_ORACLES and m != SIM:
        if len(_WORKER_ORACLES) >= 8:
            _WORKER_ORACLES.clear()
        _WORKER_ORACLES[key] = learned_oracle(m, task, photograph(task.inventory, task.objects, task.seed))
    out = []
    for sd in seeds:
        run = run_closed_loop(task, SIM if m == SIM else _WORKER_ORACLES[key], sd)
        out.append((run.verification.goal_met, run.verification.value, run.replans, run.plan_changes))
    return out


def execute_many(jobs: list, closed: list, workers: int, progress=None) -> tuple[list, dict]:
    """Open-loop verification of ``jobs`` (spec, steps, seeds); where ``closed[i]`` names a model,
    job i runs closed loop with it instead. Returns each job's (goal met, value) per seed, and the
    closed loop's re-plan counts."""
    open_idx = [i for i, c in enumerate(closed) if c is None]
    out: list = [None] * len(jobs)
    for i, r in zip(open_idx, verify_many([jobs[i] for i in open_idx], workers, progress)):
        out[i] = r
    loop_idx = [i for i, c in enumerate(closed) if c is not None]
    counts = {"runs": 0, "replans": 0, "plan_changes": 0}
    if loop_idx:
        with executor(workers) as ex:
            for i, r in zip(loop_idx, ex.map(_closed_loop_job, [(jobs[i][0], closed[i][0], jobs[i][2], closed[i][1])
                                                                for i in loop_idx], chunksize=2)):
                out[i] = [(met, value) for met, value, _, _ in r]
                counts["runs"] += len(r)
                counts["replans"] += sum(x[2] for x in r)
                counts["plan_changes"] += sum(x[3] for x in r)
                if progress is not None:
                    progress.update(1)
    return out, counts


def overridden(specs: dict[str, dict], max_plan_risk: float | None = None,
               confidence: float | None = None) -> dict[str, dict]:
    """The protocol's task specs with the planner settings an evaluation run sets for every task (None: the
    spec default): the plan-risk limit, and the objective's confidence (optimise that one-sided bound)."""
    out = {}
    for name, spec in specs.items():
        out[name] = spec = dict(spec)
        if max_plan_risk is not None:
            spec["max_plan_risk"] = max_plan_risk
        if confidence is not None:
            spec["objective"] = {**spec["objective"], "confidence": confidence}
    return out


def run_plans(models: list[str], sizes: list[int], configs: int, seed: int, workers: int = 2,
              exhaustive: bool = True, sim_seconds: float = 12.0, budget_seconds: float = 30.0,
              closed_loop: bool = False, max_plan_risk: float | None = None, planner: str = "search",
              confidence: float | None = None) -> dict:
    """The plan-success table for ``models`` (names under learned/linear/, plus ``random``, and
    ``sim``: the simulator oracle's own plans, searched with the protocol's seed, which the
    verification seeds are apart from; ``optimum``: the enumeration's best robust order itself,
    what the protocol lets an open-loop plan reach); with ``closed_loop`` every model's plan is
    executed closed loop (random and optimum orders stay open; ``sim`` re-plans over the executed
    scene); failures are split into ``goal_not_met`` (a collapse, a broken constraint or a missed
    target under the first verification seed) and ``short_of_optimum`` (the goal met, the value not as good as
    the optimum allows);
    ``max_plan_risk`` sets the planner's plan-risk limit in every task (default: the spec default),
    ``confidence`` every objective's confidence (the planner optimises that one-sided bound of the value);
    ``planner="bilevel"`` plans through the learned symbols (cells then count ``symbolic``: plans
    whose proposal held unchanged, and ``proposal_held``: tasks with a proposal that passed the check)."""
    if OPTIMUM in models and not exhaustive:
        raise ValueError(f"model {OPTIMUM!r} needs exhaustive enumeration (sizes that are enumerated)")
    t0 = time.perf_counter()
    bar = tqdm(total=len(sizes) * configs, desc="enumerate sets in simulation", unit="set")
    if exhaustive:
        sets = sample_sets(sizes, configs, seed, workers, bar)
    else:
        sets = _sets_without_enumeration(sizes, configs, seed)
        bar.update(len(sets))
    bar.close()
    t_enum = time.perf_counter() - t0
    jobs, meta, closed, no_plans = [], [], [], []
    results: dict = {m: {t: defaultdict(_cell) for t in TASKS} for m in models}
    optima: dict[tuple[int, int, str], tuple[float | None, bool]] = {}
    if not exhaustive:  # the simulator's budgeted branch-and-bound, on the worker processes
        keys = [(s.size, s.index, tn) for s in sets for tn in TASKS]
        specs_of = {(s.size, s.index): task_specs(s, seed) for s in sets}
        obar = tqdm(total=len(keys), desc="simulator optimum (budgeted)", unit="task")
        with executor(workers) as ex:
            for key, (val, status) in zip(keys, ex.map(_sim_optimum_job, [specs_of[k[:2]][k[2]] for k in keys],
                                                       [sim_seconds] * len(keys))):
                optima[key] = (val, status == "optimal")
                obar.update(1)
        obar.close()
    plan_bar = tqdm(total=len(sets) * len(TASKS) * len(models), desc="plan", unit="task")
    rng = random.Random(seed)
    for obj_set in sets:
        specs = task_specs(obj_set, seed)
        specs = overridden(specs, max_plan_risk, confidence)
        frame = None
        oracles = {}
        for tname, spec in specs.items():
            task = task_from_dict(spec, f"eval:{tname}")
            task = replace(task, budget=replace(task.budget, seconds=budget_seconds))
            best = best_order(task, obj_set.orders) if exhaustive else None
            if exhaustive:
                opt, proven = (None if best is None else best[1]), True
            else:
                opt, proven = optima[(obj_set.size, obj_set.index, tname)]
            for m in models:
                cell = results[m][tname][obj_set.size]
                cell["total"] += 1
                if not proven:
                    cell["unproven"] += 1
                if m == "random":
                    state, secs = random_plan(task, rng), 0.0
                elif m == OPTIMUM:
                    state, secs = (None if best is None else best[0][0]), 0.0
                elif m == SIM:
                    if m not in oracles:
                        oracles[m] = sim_oracle(task)  # one per set: its answers hold for every task of it
                    r = plan(task, oracles[m])
                    state, secs = r.state, r.stats.seconds
                    cell["within_budget"] = cell.get("within_budget", 0) + (r.status == "best-within-budget")
                else:
                    if m not in oracles:
                        frame = frame if frame is not None else photograph(task.inventory, task.objects, task.seed)
                        oracles[m] = learned_oracle(m, task, frame)
                    r = plan(task, oracles[m], planner)
                    state, secs = r.state, r.stats.seconds
                    if r.planner is not None:
                        cell["symbolic"] = cell.get("symbolic", 0) + (r.planner["level"] == "symbolic")
                        cell["proposal_held"] = cell.get("proposal_held", 0) + (r.planner["level"] != "search")
                cell["seconds"] += secs
                plan_bar.update(1)
                if state is None:
                    cell["no_plan"] += 1
                    no_plans.append({"model": m, "task": tname, "size": obj_set.size, "set": obj_set.index,
                                     "success": False, "goal_met": None, "value": None, "optimum": opt})
                    continue
                seeds = VERIFY_SEEDS if m == models[0] else VERIFY_SEEDS[:1]
                jobs.append((spec, _steps(state), seeds))
                closed.append((m, budget_seconds) if closed_loop and m not in FIXED_ORDERS else None)
                meta.append((m, tname, obj_set.size, opt, proven, task, obj_set.index))
        if SIM in oracles:
            oracles[SIM].close()
    plan_bar.close()
    t_plan = time.perf_counter() - t0 - t_enum
    vbar = tqdm(total=len(jobs), desc="execute in PyBullet" + (" (closed loop)" if closed_loop else ""), unit="plan")
    outcomes, loops = execute_many(jobs, closed, workers, vbar)
    vbar.close()
    plans = list(no_plans)
    for (m, tname, size, opt, proven, task, index), runs in zip(meta, outcomes):
        cell = results[m][tname][size]
        meets = [judged(task, value, success, opt) for success, value in runs]
        ok = [proven and m_ for m_ in meets]
        plans.append({"model": m, "task": tname, "size": size, "set": index, "success": ok[0],
                      "goal_met": runs[0][0], "value": runs[0][1], "optimum": opt})
        cell["meets_best_found"] += int(meets[0])
        if ok[0]:
            cell["success"] += 1
        else:
            cell["failure"] += 1
            if not runs[0][0]:
                cell["goal_not_met"] += 1
            elif proven:
                cell["short_of_optimum"] += 1
        if len(runs) > 1 and all(ok):
            cell["robust"] += 1
    out = {m: {t: {str(k): v for k, v in sorted(cells.items())} for t, cells in per.items()}
           for m, per in results.items()}
    return {"results": out, "sets": [{"size": s.size, "objects": list(s.objects), "orders": len(s.orders),
                                      "placements": s.placements} for s in sets],
            "plans": plans,
            "seconds": {"enumerate": round(t_enum, 1), "plan": round(t_plan, 1),
                        "verify": round(time.perf_counter() - t0 - t_enum - t_plan, 1)},
            "execution": {"closed_loop": closed_loop, **loops}}


def _sim_optimum_job(spec: dict, seconds: float) -> tuple[float | None, str]:
    return sim_optimum(task_from_dict(spec, f"eval:{spec.get('task', '')}"), seconds)


def _sets_without_enumeration(sizes: list[int], configs: int, seed: int, tries: int = 30) -> list[ObjectSet]:
    """Sets too large to enumerate: kept when a random order of them stands under every noise
    draw (that order's heights give the specific-height task its target)."""
    from mogan_sym.inventory import load_inventory

    inv = load_inventory()
    pool = [i.name for i in inv.instances(inv.mode("linear").set)]
    out = []
    for size in sizes:
        rng = random.Random(f"sets-{seed}-{size}")
        kept = 0
        for _ in range(configs * tries):
            if kept == configs:
                break
            objs = tuple(sorted(rng.sample(pool, size)))
            task = task_from_dict({"objects": list(objs), "objective": {"maximize": "height"}}, "probe")
            order = random_plan(task, rng)
            draws = [execute(task, order, 100 + seed + i).state for i in range(ENUM_SEEDS)]
            if all(d.size == size and not d.collapsed for d in draws):
                out.append(ObjectSet(size, kept, objs, [draws], False, size * ENUM_SEEDS))
                kept += 1
    return out


# A bridge search rarely proves its safest plan, so it goes on for a while after its first. Until 2026-12-15
# that was 10 s (as domains/bridge.yaml), which made the result depend on the machine's speed and load (and
# gave the ensemble half the expansions of a single model). Since then the protocol counts expanded states:
# 13,000 after the first plan (the median the three models reached in those 10 s on this machine) and at
# most 150,000 in all (every first plan of that run came within 85,000); the seconds are only a safety net.
BRIDGE_BUDGET = {"improve_expansions": 13_000, "expansions": 150_000, "seconds": 600.0}
SIM_BRIDGE_SECONDS = 300.0  # the simulator oracle's search (~30 states/s) would take hours to expand as many


def bridge_specs(n: int, seed: int, budget_seconds: float | None = None,
                 improve_expansions: int | None = None, constraint_doubt: bool = False) -> list[dict]:
    """The ablation's ``n`` bridge specs for ``seed`` with their search budget (see :func:`run_bridges`)."""
    from mogan_sym.inventory import load_inventory

    inv = load_inventory()
    pool = [i.name for i in inv.instances(inv.mode("nonlinear").set)]
    rng = random.Random(f"bridges-{seed}")
    budget = ({"improve_seconds": budget_seconds} if budget_seconds is not None
              else {**BRIDGE_BUDGET, **({} if improve_expansions is None else {"improve_expansions": improve_expansions})})
    return [{"task": f"bridge_{i}", "mode": "nonlinear", "objects": sorted(rng.sample(pool, 6)), "seed": seed,
             "constraints": [{"bridge": {"legs": ["left", "right"], "top": "center", "tolerance": 0.01}}],
             "budget": budget, **({"constraint_doubt": True} if constraint_doubt else {})} for i in range(n)]


def run_bridges(models: list[str], n: int = 10, seed: int = 0, workers: int = 2, closed_loop: bool = False,
                budget_seconds: float | None = None, improve_expansions: int | None = None,
                constraint_doubt: bool = False) -> dict:
    """The bridge ablation: ``n`` six-object tasks from the bridge set, 3 slots x 2 orientations
    (``closed_loop``: executed closed loop; model ``sim``: the simulator oracle's own plans, searched
    with the protocol's seed, apart from the verification seed, within ``SIM_BRIDGE_SECONDS``). Each search's budget is :data:`BRIDGE_BUDGET`, or
    ``improve_expansions`` more states after its first plan, or (``budget_seconds``, the protocol
    until 2026-12-15) that many seconds after it within the spec's default budget;
    ``constraint_doubt``: the specs' key of that name (count the legs' doubt in a plan's risk)."""
    specs = bridge_specs(n, seed, budget_seconds, improve_expansions, constraint_doubt)
    results = {m: {"success": 0, "no_plan": 0, "failure": 0, "total": 0, "seconds": 0.0} for m in models}
    jobs, meta, closed = [], [], []
    for spec in tqdm(specs, desc="plan bridges", unit="task"):
        task = task_from_dict(spec, spec["task"])
        frame = photograph(task.inventory, task.objects, task.seed)
        for m in models:
            if m == SIM:  # risks are 0 or 1 under it: its first plan is as safe as any, and it stops there
                oracle = sim_oracle(task)
                try:
                    r = plan(replace(task, budget=replace(task.budget, seconds=SIM_BRIDGE_SECONDS)), oracle)
                finally:
                    oracle.close()
            else:
                r = plan(task, learned_oracle(m, task, frame))
            results[m]["total"] += 1
            results[m]["seconds"] += r.stats.seconds
            if r.state is None:
                results[m]["no_plan"] += 1
                continue
            jobs.append((spec, _steps(r.state), VERIFY_SEEDS[:1]))
            closed.append((m, task.budget.seconds) if closed_loop else None)
            meta.append((m, spec["task"], _steps(r.state), r.stats))
    outcomes, loops = execute_many(jobs, closed, workers)
    plans = []
    for (m, name, steps, stats), runs in zip(meta, outcomes):
        ok = runs[0][0]
        results[m]["success" if ok else "failure"] += 1
        plans.append({"model": m, "task": name, "plan": steps, "success": ok, "expanded": stats.expanded,
                      "first_plan_expanded": stats.first_plan_expanded})
    return {"results": results, "tasks": specs, "plans": plans, "execution": {"closed_loop": closed_loop, **loops}}
