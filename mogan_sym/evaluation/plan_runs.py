"""Running the plan-success protocols: sample and enumerate sets, plan with each model, execute, judge, count.

Two protocols judge the same tasks and the same plans:

* ``one-draw`` (the paper's table, :mod:`~mogan_sym.evaluation.plan_protocol`): each set enumerated
  by the simulator oracle under three noise draws; a plan is executed under one verification seed
  and judged against the best three-draw median;
* ``robust`` (:mod:`~mogan_sym.evaluation.draws`): every order executed under the same ``n`` fresh
  draws as the plans; a plan must meet the goal in the majority of them with its median within
  tolerance of the best majority median.

Planning (torch) runs in this process; enumeration and execution (PyBullet) on worker processes.
Results: ``{model: {task: {size: cell}}}``; ``plans`` lists every task's outcome per model (keyed by
seed, size, set and task, so that methods and seeds can be paired and pooled).
"""

from __future__ import annotations

import random
import time
from collections import defaultdict
from dataclasses import dataclass, field, replace
from pathlib import Path

from tqdm import tqdm

from mogan_sym.backends import executor
from mogan_sym.closed_loop import SIM
from mogan_sym.evaluation import draws as dr
from mogan_sym.evaluation.executions import Job, Runs, execution_counts, learned_oracle, merged_execution, run_jobs
from mogan_sym.evaluation.plan_protocol import (
    ENUM_SEEDS,
    TASKS,
    VERIFY_SEEDS,
    ObjectSet,
    best_order,
    judged,
    random_plan,
    sample_sets,
    sim_optimum,
    task_specs,
    tolerance,
)
from mogan_sym.evaluation.plan_report import by_drawn
from mogan_sym.evaluation.stats import all_pairs, wilson
from mogan_sym.executor import DROP, EXECUTIONS
from mogan_sym.oracles.executable import executable_oracle
from mogan_sym.oracles.observe import photograph
from mogan_sym.planning.spec import Task, task_from_dict
from mogan_sym.planning.state import State
from mogan_sym.solve import plan, sim_oracle
from mogan_sym.verify import execute

ONE_DRAW, ROBUST = "one-draw", "robust"
PROTOCOLS = (ROBUST, ONE_DRAW)
OPTIMUM = "optimum"  # not a planner: the one-draw enumeration's best robust order, executed like every plan
FIXED_ORDERS = ("random", OPTIMUM)  # rows whose order is fixed before execution (never closed loop)


@dataclass(frozen=True)
class PlanRun:
    """What one run of the plan-success protocol evaluates, and how.

    ``exhaustive``: the sets are enumerated (sizes 2-5); otherwise (sizes 6-8) the one-draw
    protocol takes the simulator oracle's budgeted optimum (``sim_seconds``; unproven ones are
    never successes) and the robust protocol the best-found reference among every method's plans
    and the simulator oracle's. ``closed_loop``: each planner's plan is executed closed loop;
    ``planner``: the search or ``bilevel``; ``max_plan_risk`` / ``confidence``: set in every task.
    ``execution``: the plans (not the enumeration, which stays the drop's) executed by ``drop`` or
    ``arm``; by arm the planners plan without the steps the arm cannot execute. ``novel_share``: each
    set mixes objects drawn from the families outside the inventory's sizes in (each object with this
    probability, at least one; 0: inventory objects only), defined in every task's spec (enumerated sets only).
    """

    models: tuple[str, ...]
    sizes: tuple[int, ...] = (2, 3, 4, 5)
    configs: int = 10
    seed: int = 0
    protocol: str = ONE_DRAW
    draws: int = dr.DRAWS
    exhaustive: bool = True
    closed_loop: bool = False
    planner: str = "search"
    max_plan_risk: float | None = None
    confidence: float | None = None
    sim_seconds: float = 12.0
    budget_seconds: float = 30.0
    workers: int = 2
    cache: Path | None = None  # a folder keeping the robust protocol's enumerations (model-independent)
    execution: str = DROP
    novel_share: float = 0.0

    def __post_init__(self) -> None:
        if self.protocol not in PROTOCOLS:
            raise ValueError(f"unknown protocol {self.protocol!r} (known: {', '.join(PROTOCOLS)})")
        if self.execution not in EXECUTIONS:
            raise ValueError(f"unknown execution {self.execution!r} (known: {', '.join(EXECUTIONS)})")
        if OPTIMUM in self.models and not self.exhaustive:
            raise ValueError(f"model {OPTIMUM!r} needs exhaustive enumeration (sizes that are enumerated)")
        if not 0.0 <= self.novel_share <= 1.0:
            raise ValueError(f"novel_share: {self.novel_share:g} is not in [0, 1]")
        if self.novel_share and not self.exhaustive:
            raise ValueError("novel objects need exhaustive enumeration (sizes that are enumerated)")

    @property
    def seeds(self) -> tuple[int, ...]:
        """The noise seeds plans are executed under (the robust protocol's draws)."""
        return dr.draw_seeds(self.draws) if self.protocol == ROBUST else VERIFY_SEEDS


@dataclass
class Planned:
    """One model's plan for one task (``steps`` None: no plan)."""

    model: str
    obj_set: ObjectSet
    task_name: str
    spec: dict
    steps: tuple[tuple[str, str], ...] | None
    seconds: float = 0.0
    extra: dict = field(default_factory=dict)  # planner counts: within_budget, symbolic, proposal_held
    reference_only: bool = False  # a candidate of the best-found reference, not a reported row
    predicted: State | None = field(default=None, repr=False)  # the planner's plan with its prediction

    def found_steps(self) -> tuple[tuple[str, str], ...]:
        """``steps`` of an item that has a plan (callers leave out those without)."""
        assert self.steps is not None, f"{self.model} found no plan for {self.key}"
        return self.steps

    @property
    def boxes(self) -> tuple[tuple[float, ...], ...] | None:
        """The plan's predicted boxes, which an arm releases over (None: a fixed order, no prediction)."""
        return None if self.predicted is None else tuple(tuple(float(v) for v in b) for b in self.predicted.boxes)

    @property
    def key(self) -> tuple[int, int, str]:
        return self.obj_set.size, self.obj_set.index, self.task_name


def _cell(protocol: str) -> dict:
    if protocol == ROBUST:
        return {"success": 0, "no_plan": 0, "failure": 0, "total": 0, "no_reference": 0, "goal_not_met": 0,
                "short_of_reference": 0, "wins": 0, "draws": 0, "seconds": 0.0}
    return {"success": 0, "no_plan": 0, "failure": 0, "total": 0, "robust": 0, "unproven": 0, "meets_best_found": 0,
            "goal_not_met": 0, "short_of_optimum": 0, "seconds": 0.0}


def _steps(state: State) -> tuple[tuple[str, str], ...]:
    return tuple((n, str(a)) for n, a in zip(state.names, state.actions))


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


# ---------------------------------------------------------------------------------------------- sets

def _sets(run: PlanRun) -> list[ObjectSet]:
    bar = tqdm(total=len(run.sizes) * run.configs, desc="enumerate sets in simulation", unit="set")
    try:
        if run.exhaustive:
            return sample_sets(run.sizes, run.configs, run.seed, run.workers, bar, run.cache, run.novel_share)
        sets = sets_without_enumeration(list(run.sizes), run.configs, run.seed)
        bar.update(len(sets))
        return sets
    finally:
        bar.close()


def sets_without_enumeration(sizes: list[int], configs: int, seed: int, tries: int = 30) -> list[ObjectSet]:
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
            drawn = [execute(task, order, 100 + seed + i).state for i in range(ENUM_SEEDS)]
            if all(d.size == size and not d.collapsed for d in drawn):
                out.append(ObjectSet(size, kept, objs, [drawn], False, size * ENUM_SEEDS))
                kept += 1
    return out


def _enumeration_task(obj_set: ObjectSet) -> Task:
    return task_from_dict(obj_set.spec(objective={"maximize": "height"}), "enumerate")


def _draw_job(obj_set: ObjectSet, seed: int, cache: Path | None) -> tuple[dict, int]:
    return dr.cached_enumeration(_enumeration_task(obj_set), seed, cache)


def draw_tables(sets: list[ObjectSet], seeds: tuple[int, ...], workers: int,
                cache: Path | None = None) -> dict[tuple[int, int], dr.DrawTable]:
    """Every set's orders executed under every draw seed (one job per set and seed; ``cache``: a
    folder that keeps each job's result, :func:`~mogan_sym.evaluation.draws.cached_enumeration`)."""
    jobs = [(s, sd) for s in sets for sd in seeds]
    per: dict[tuple[int, int], dict[int, tuple[dict, int]]] = defaultdict(dict)
    bar = tqdm(total=len(jobs), desc=f"execute every order under {len(seeds)} draws", unit="draw")
    with executor(workers) as ex:
        bare = [replace(s, orders=[]) for s, _ in jobs]  # a job needs the objects, not the one-draw orders
        for (s, sd), out in zip(jobs, ex.map(_draw_job, bare, [sd for _, sd in jobs], [cache] * len(jobs))):
            per[(s.size, s.index)][sd] = out
            bar.update(1)
    bar.close()
    return {k: dr.table(_enumeration_task(next(s for s in sets if (s.size, s.index) == k)), v)
            for k, v in per.items()}


def _sim_optimum_job(spec: dict, seconds: float) -> tuple[float | None, str]:
    return sim_optimum(task_from_dict(spec, f"eval:{spec.get('task', '')}"), seconds)


def _sim_optima(sets: list[ObjectSet], run: PlanRun) -> dict[tuple[int, int, str], tuple[float | None, bool]]:
    """The simulator's budgeted branch-and-bound optimum of every task (one-draw, sizes past enumeration)."""
    keys = [(s.size, s.index, tn) for s in sets for tn in TASKS]
    specs_of = {(s.size, s.index): task_specs(s, run.seed) for s in sets}
    out = {}
    bar = tqdm(total=len(keys), desc="simulator optimum (budgeted)", unit="task")
    with executor(run.workers) as ex:
        for key, (val, status) in zip(keys, ex.map(_sim_optimum_job, [specs_of[k[:2]][k[2]] for k in keys],
                                                   [run.sim_seconds] * len(keys))):
            out[key] = (val, status == "optimal")
            bar.update(1)
    bar.close()
    return out


# ---------------------------------------------------------------------------------------------- planning

def plan_all(sets: list[ObjectSet], run: PlanRun) -> list[Planned]:
    """Every model's plan for every task of every set (the planners run in this process)."""
    models = list(run.models)
    with_reference_sim = run.protocol == ROBUST and not run.exhaustive and SIM not in models
    rows = models + ([SIM] if with_reference_sim else [])
    bar = tqdm(total=len(sets) * len(TASKS) * len(rows), desc="plan", unit="task")
    rng = random.Random(run.seed)
    out: list[Planned] = []
    for obj_set in sets:
        specs = overridden(task_specs(obj_set, run.seed), run.max_plan_risk, run.confidence)
        frame, oracles = None, {}
        for tname, spec in specs.items():
            task = task_from_dict(spec, f"eval:{tname}")
            task = replace(task, budget=replace(task.budget, seconds=run.budget_seconds))
            best = best_order(task, obj_set.orders) if run.exhaustive else None
            for m in rows:
                item = Planned(m, obj_set, tname, spec, None, reference_only=m not in models)
                if m == "random":
                    item.steps = _steps(random_plan(task, rng))
                elif m == OPTIMUM:
                    item.steps = None if best is None else _steps(best[0][0])
                elif m == SIM:
                    if m not in oracles:
                        oracles[m] = executable_oracle(sim_oracle(task), task.inventory, task.objects, task.actions,
                                                       run.execution)  # one per set: for every task of it
                    sim_task = task if run.exhaustive else replace(task, budget=replace(task.budget,
                                                                                        seconds=run.sim_seconds))
                    r = plan(sim_task, oracles[m])
                    item.steps = None if r.state is None else _steps(r.state)
                    item.predicted = r.state
                    item.seconds = r.stats.seconds
                    item.extra["within_budget"] = int(r.status == "best-within-budget")
                else:
                    if m not in oracles:
                        frame = frame if frame is not None else photograph(task.inventory, task.objects, task.seed)
                        oracles[m] = executable_oracle(learned_oracle(m, task, frame), task.inventory, task.objects,
                                                       task.actions, run.execution)
                    r = plan(task, oracles[m], run.planner)
                    item.steps = None if r.state is None else _steps(r.state)
                    item.predicted = r.state
                    item.seconds = r.stats.seconds
                    if r.planner is not None:
                        item.extra["symbolic"] = int(r.planner["level"] == "symbolic")
                        item.extra["proposal_held"] = int(r.planner["level"] != "search")
                out.append(item)
                bar.update(1)
        if SIM in oracles:
            oracles[SIM].close()
    bar.close()
    return out


# ---------------------------------------------------------------------------------------------- execution

def _jobs(planned: list[Planned], run: PlanRun, tables: dict) -> tuple[list[int], list[Job]]:
    """The executions the judge needs: (index into ``planned``, job). A robust open-loop plan of an
    enumerated set reuses the table's draws and needs none."""
    idx, jobs = [], []
    first = run.models[0] if run.models else None
    for i, item in enumerate(planned):
        if item.steps is None:
            continue
        closed = run.closed_loop and item.model not in FIXED_ORDERS
        if run.protocol == ROBUST:
            if not closed and run.exhaustive and run.execution == DROP:
                continue  # every use_all plan is an enumerated order
            seeds = run.seeds
        else:
            seeds = VERIFY_SEEDS if item.model == first else VERIFY_SEEDS[:1]
        idx.append(i)
        jobs.append(Job(item.spec, item.steps, seeds, item.model if closed else None, run.budget_seconds,
                        run.execution, item.boxes))
    return idx, jobs


def _execute(planned: list[Planned], run: PlanRun, tables: dict
             ) -> tuple[dict[int, tuple[State, ...]], dict, dict[int, Runs]]:
    """Each executed plan's measured states (by index into ``planned``), the run's ``execution``
    entry, and each executed job's :class:`Runs` (with its arm records)."""
    idx, jobs = _jobs(planned, run, tables)
    loop = " (closed loop)" if run.closed_loop else ""
    bar = tqdm(total=len(jobs), desc=f"execute in PyBullet{loop}" + (" by arm" if run.execution != DROP else ""),
               unit="plan")
    results = run_jobs(jobs, run.workers, bar)
    bar.close()
    runs: dict[int, tuple[State, ...]] = {i: r.states for i, r in zip(idx, results)}
    counts = execution_counts(jobs, results, run.closed_loop, run.execution)
    if run.protocol == ROBUST and run.exhaustive:  # the rest from the tables
        for i, item in enumerate(planned):
            if item.steps is not None and i not in runs:
                tab = tables[(item.obj_set.size, item.obj_set.index)]
                names, acts = zip(*item.steps)
                found = tab.draws_of(names, acts)
                if found is None:  # not an enumerated order (a plan of fewer objects): execute it
                    r = run_jobs([Job(item.spec, item.steps, run.seeds)], 1)[0]
                    found = r.states
                runs[i] = found
    return runs, counts, dict(zip(idx, results))


# ---------------------------------------------------------------------------------------------- judging

def _plan_row(item: Planned, run: PlanRun, arm: Runs | None) -> dict:
    """What every protocol records of a planned task: who planned which task of which set, the plan, the
    set's objects drawn outside the inventory (name -> kind) and, by arm, its steps' records."""
    return {"model": item.model, "task": item.task_name, "size": item.obj_set.size, "set": item.obj_set.index,
            "seed": run.seed, "plan": item.steps, "drawn": {d["name"]: d["kind"] for d in item.obj_set.define},
            **_arm_row(arm)}


def _arm_row(r: Runs | None) -> dict:
    """A plan row's arm outcomes: per seed, each executed step's (nothing when dropped)."""
    if r is None or not r.arm:
        return {}
    return {"arm": [[None if rec is None else rec["outcome"] for rec in seed] for seed in r.arm]}


def count_one_draw(planned, runs, run: PlanRun, optima, arm_of: dict[int, Runs]) -> tuple[dict, list[dict]]:
    """The one-draw protocol's cells and plan rows: each plan's first execution against the set's
    best three-draw median (``optima``: the budgeted optimum where the sets are not enumerated)."""
    results: dict[str, dict[str, defaultdict[int, dict]]] = {
        m: {t: defaultdict(lambda: _cell(ONE_DRAW)) for t in TASKS} for m in run.models}
    plans = []
    tasks: dict[tuple, Task] = {}
    for i, item in enumerate(planned):
        if item.key not in tasks:
            tasks[item.key] = task_from_dict(item.spec, f"eval:{item.task_name}")
        task = tasks[item.key]
        if run.exhaustive:
            best = best_order(task, item.obj_set.orders)
            opt, proven = (None if best is None else best[1]), True
        else:
            opt, proven = optima[item.key]
        cell = results[item.model][item.task_name][item.obj_set.size]
        cell["total"] += 1
        cell["seconds"] += item.seconds
        for k, v in item.extra.items():
            cell[k] = cell.get(k, 0) + v
        if not proven:
            cell["unproven"] += 1
        row = {**_plan_row(item, run, arm_of.get(i)), "optimum": opt}
        if item.steps is None:
            cell["no_plan"] += 1
            plans.append({**row, "success": False, "goal_met": None, "value": None})
            continue
        j = dr.judge(task, runs[i], len(item.steps))
        meets = [judged(task, v, m, opt) for m, v in zip(j.met, j.values)]
        ok = [proven and m for m in meets]
        plans.append({**row, "success": ok[0], "goal_met": j.met[0], "value": j.values[0]})
        cell["meets_best_found"] += int(meets[0])
        if ok[0]:
            cell["success"] += 1
        else:
            cell["failure"] += 1
            if not j.met[0]:
                cell["goal_not_met"] += 1
            elif proven:
                cell["short_of_optimum"] += 1
        if len(ok) > 1 and all(ok):
            cell["robust"] += 1
    return results, plans


def count_robust(planned, runs, run: PlanRun, tables, arm_of: dict[int, Runs]) -> tuple[dict, list[dict]]:
    """The robust protocol's cells and plan rows: each plan's draws against the best majority median
    (the sets' enumerated orders under the same draws, ``tables``; else every plan's)."""
    results: dict[str, dict[str, defaultdict[int, dict]]] = {
        m: {t: defaultdict(lambda: _cell(ROBUST)) for t in TASKS} for m in run.models}
    judged_of: dict[int, dr.Judged] = {}
    tasks: dict[tuple, Task] = {}
    for i, item in enumerate(planned):
        if item.key not in tasks:
            tasks[item.key] = task_from_dict(item.spec, f"eval:{item.task_name}")
        if item.steps is not None:
            judged_of[i] = dr.judge(tasks[item.key], runs[i], len(item.steps))
    refs: dict[tuple, tuple[float | None, bool]] = {}  # task -> (reference, whether the task has one)
    for key, task in tasks.items():
        if run.exhaustive:
            cands = list(dr.order_judgements(task, tables[key[:2]]).values())
        else:
            cands = [judged_of[i] for i, it in enumerate(planned) if it.key == key and i in judged_of]
        ref = dr.reference(task, cands)
        has = ref is not None if dr.needs_reference(task) else any(c.robust for c in cands)
        refs[key] = (ref, has)
    plans = []
    for i, item in enumerate(planned):
        if item.reference_only:
            continue
        task = tasks[item.key]
        ref, has = refs[item.key]
        cell = results[item.model][item.task_name][item.obj_set.size]
        row = {**_plan_row(item, run, arm_of.get(i)), "reference": ref, "has_reference": has}
        cell["seconds"] += item.seconds
        for k, v in item.extra.items():
            cell[k] = cell.get(k, 0) + v
        if not has:
            cell["no_reference"] += 1
            plans.append({**row, "success": None, "wins": None, "median": None})
            continue
        cell["total"] += 1
        if item.steps is None:
            cell["no_plan"] += 1
            plans.append({**row, "success": False, "wins": None, "median": None})
            continue
        j = judged_of[i]
        ok = dr.succeeds(task, j, ref, tolerance(task))
        cell["wins"] += j.wins
        cell["draws"] += j.n
        cell["success" if ok else "failure"] += 1
        if not ok:
            cell["goal_not_met" if not j.robust else "short_of_reference"] += 1
        plans.append({**row, "success": ok, "wins": j.wins, "median": j.median})
    return results, plans


def task_outcomes(plans: list[dict]) -> dict[str, dict[tuple, bool]]:
    """{model: {(seed, size, set, task): success}} over the tasks that count (those with a reference)."""
    out: dict[str, dict[tuple, bool]] = defaultdict(dict)
    for p in plans:
        if p.get("success") is None:
            continue
        out[p["model"]][(p.get("seed", 0), p["size"], p["set"], p["task"])] = bool(p["success"])
    return dict(out)


def statistics(plans: list[dict], models: list[str]) -> dict:
    """Per model its Wilson interval on the total, and the exact McNemar test of every pair of models
    (each against ``optimum`` among them) over the tasks in ``plans`` (any number of seeds pooled)."""
    outcomes = task_outcomes(plans)
    order = [m for m in models if m in outcomes]
    intervals = {m: wilson(sum(outcomes[m].values()), len(outcomes[m])) for m in order}
    pairs = all_pairs({m: outcomes[m] for m in order})
    return {"wilson": {m: iv.to_dict() for m, iv in intervals.items()},
            "mcnemar": [p.to_dict() for p in pairs]}


def run_plans(run: PlanRun) -> dict:
    """The plan-success table of ``run`` (see :class:`PlanRun`): results per model, task and size,
    every task's outcome, the statistics, and the seconds each stage took."""
    t0 = time.perf_counter()
    sets = _sets(run)
    t_sets = time.perf_counter() - t0
    tables = draw_tables(sets, run.seeds, run.workers, run.cache) if run.protocol == ROBUST and run.exhaustive else {}
    optima = _sim_optima(sets, run) if run.protocol == ONE_DRAW and not run.exhaustive else {}
    t_enum = time.perf_counter() - t0
    planned = plan_all(sets, run)
    t_plan = time.perf_counter() - t0 - t_enum
    runs, execution, arm_of = _execute(planned, run, tables)
    count = count_robust if run.protocol == ROBUST else count_one_draw
    results, plans = count(planned, runs, run, tables if run.protocol == ROBUST else optima, arm_of)
    out = {m: {t: {str(k): v for k, v in sorted(cells.items())} for t, cells in per.items()}
           for m, per in results.items()}
    return {"protocol": run.protocol, "draws": len(run.seeds) if run.protocol == ROBUST else 1,
            "seed": run.seed, "results": out, "plans": plans, "stats": statistics(plans, list(run.models)),
            "sets": [{"size": s.size, "objects": list(s.objects), **({"define": list(s.define)} if s.define else {}),
                      "orders": len(s.orders),
                      "placements": s.placements + (tables[(s.size, s.index)].placements if tables else 0)}
                     for s in sets],
            "seconds": {"sets": round(t_sets, 1), "enumerate": round(t_enum, 1), "plan": round(t_plan, 1),
                        "verify": round(time.perf_counter() - t0 - t_enum - t_plan, 1)},
            "execution": execution}


def pooled(runs: list[dict]) -> dict:
    """Several seeds' runs of the same models as one: cells summed, plans joined, statistics anew."""
    first = runs[0]
    results: dict = {}
    for r in runs:
        for m, per in r["results"].items():
            for t, cells in per.items():
                for size, c in cells.items():
                    into = results.setdefault(m, {}).setdefault(t, {}).setdefault(size, {})
                    for k, v in c.items():
                        into[k] = into.get(k, 0) + v
    plans = [p for r in runs for p in r["plans"]]
    models = list(first["results"])
    return {"protocol": first["protocol"], "draws": first["draws"], "seed": [r["seed"] for r in runs],
            "results": results, "plans": plans, "stats": statistics(plans, models),
            "seconds": {k: round(sum(r["seconds"][k] for r in runs), 1) for k in first["seconds"]},
            "execution": merged_execution([r["execution"] for r in runs])}


def json_results(r: dict) -> dict:
    """The ``--json`` layout: {model: {task: {size: cell}}, plus per model ``wilson`` (its total's
    interval) and ``mcnemar`` (its paired tests against every other model); where the sets drew objects
    outside the inventory (the novel tier), ``by_drawn``: :func:`~mogan_sym.evaluation.plan_report.by_drawn`."""
    drawn = by_drawn(r["plans"])
    out = {}
    for m, per in r["results"].items():
        out[m] = dict(per)
        out[m]["wilson"] = r["stats"]["wilson"].get(m)
        out[m]["mcnemar"] = [p for p in r["stats"]["mcnemar"] if m in (p["a"], p["b"])]
        if m in drawn:
            out[m]["by_drawn"] = drawn[m]
    return out
