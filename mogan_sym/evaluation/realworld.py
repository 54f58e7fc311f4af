"""The paper's real-world protocol in simulation: shortest and tallest, 5 object sets of each size
2, 3 and 4 (30 tasks), planned by the model from the depth image, executed by the arm.

The paper's UR10 succeeded on 28 of its 30 real tasks. Here each set comes from the linear set as
the plan protocol draws them (:func:`~mogan_sym.evaluation.plan_protocol.sample_sets`); the model
sees the waiting objects through the top camera's depth frame alone (the executor's depth groups
and assignment, :func:`mogan_sym.executor.depth_segments`: no mask) and plans; the arm executes
the plan, from the depth camera too. Judged by:

* ``robust`` (the default): the plan executed by arm under the same ``n`` fresh-scene draws as every
  order of its set was executed by drop (the references: the best majority median of those orders,
  :mod:`~mogan_sym.evaluation.draws`); beside it, the same plan dropped under the same draws (the
  order's own draws), and the one-draw figure: the first draw (seed 1000, the one-draw protocol's
  verification seed) against the best three-draw median of the one-draw enumeration;
* ``one-draw``: the first draw alone, by arm and by drop.

Rows: ``MODEL`` (by arm) and ``MODEL-drop`` (the same plans dropped), so that the exact McNemar
test says whether the arm changes outcomes.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

from tqdm import tqdm

from mogan_sym.evaluation import draws as dr
from mogan_sym.evaluation.executions import Job, Runs, arm_outcomes, run_jobs
from mogan_sym.evaluation.plan_protocol import VERIFY_SEEDS, sample_sets, task_specs
from mogan_sym.evaluation.plan_runs import (
    ONE_DRAW,
    PROTOCOLS,
    ROBUST,
    Planned,
    PlanRun,
    count_one_draw,
    count_robust,
    draw_tables,
    statistics,
)
from mogan_sym.executor import ARM, depth_segments
from mogan_sym.oracles.executable import executable_oracle
from mogan_sym.oracles.learned import LearnedOracle
from mogan_sym.oracles.observe import photograph
from mogan_sym.perception.camera import DepthFrame
from mogan_sym.planning.spec import model_path, task_from_dict
from mogan_sym.solve import plan

TASKS = ("tallest", "shortest")
PAPER_REAL_UR10 = (28, 30)  # the paper's real-world result (successes, tasks)


@dataclass(frozen=True)
class RealWorldRun:
    """One run of the real-world protocol: ``model`` plans ``configs`` sets of each of ``sizes``
    (seed ``seed``), executed by ``execution`` (the arm), judged by ``protocol``."""

    model: str = "mogan"
    sizes: tuple[int, ...] = (2, 3, 4)
    configs: int = 5
    seed: int = 0
    protocol: str = ROBUST
    draws: int = dr.DRAWS
    execution: str = ARM
    budget_seconds: float = 30.0
    workers: int = 2
    cache: Path | None = None

    def __post_init__(self) -> None:
        if self.protocol not in PROTOCOLS:
            raise ValueError(f"unknown protocol {self.protocol!r} (known: {', '.join(PROTOCOLS)})")

    @property
    def seeds(self) -> tuple[int, ...]:
        """The draws plans are executed under (one-draw: the first verification seed alone)."""
        return dr.draw_seeds(self.draws) if self.protocol == ROBUST else VERIFY_SEEDS[:1]

    @property
    def dropped(self) -> str:
        return f"{self.model}-drop"


def depth_oracle(m: str, task) -> LearnedOracle:
    """The learned oracle of model ``m`` fed by the depth frame alone: the waiting objects found and
    told apart by depth (no mask)."""
    shot = photograph(task.inventory, task.objects, task.seed)
    frame = DepthFrame(depth=shot.depth, camera=shot.camera)
    segments = depth_segments(task.inventory, task.objects, frame)
    return LearnedOracle(model_path(m, task.mode), task.inventory, task.objects, task.actions, frame, segments)


def _plan_all(sets, run: RealWorldRun) -> list[Planned]:
    """The model's plan of every task (by arm: without the steps the arm cannot execute)."""
    out = []
    bar = tqdm(total=len(sets) * len(TASKS), desc="plan from depth", unit="task")
    for obj_set in sets:
        specs = task_specs(obj_set, run.seed)
        oracle = None
        for tname in TASKS:
            spec = specs[tname]
            task = task_from_dict(spec, f"eval:{tname}")
            task = replace(task, budget=replace(task.budget, seconds=run.budget_seconds))
            if oracle is None:  # one per set: the same photograph for both tasks
                oracle = executable_oracle(depth_oracle(run.model, task), task.inventory, task.objects,
                                           task.actions, run.execution)
            r = plan(task, oracle)
            steps = None if r.state is None else tuple((n, str(a)) for n, a in zip(r.state.names, r.state.actions))
            out.append(Planned(run.model, obj_set, tname, spec, steps, r.stats.seconds, predicted=r.state))
            bar.update(1)
    bar.close()
    return out


def _execute(planned: list[Planned], run: RealWorldRun) -> dict[int, Runs]:
    """Every plan executed under the run's draws by its execution (the same plan of one set once)."""
    jobs: dict[tuple, Job] = {}
    key_of = {}
    for i, item in enumerate(planned):
        if item.steps is None:
            continue
        key = (item.obj_set.size, item.obj_set.index, item.steps)
        key_of[i] = key
        if key not in jobs:
            jobs[key] = Job(item.spec, item.steps, run.seeds, None, run.budget_seconds, run.execution, item.boxes)
    keys = list(jobs)
    bar = tqdm(total=len(keys), desc=f"execute by {run.execution}", unit="plan")
    results = run_jobs([jobs[k] for k in keys], run.workers, bar)
    bar.close()
    by_key = dict(zip(keys, results))
    return {i: by_key[k] for i, k in key_of.items()}


def run_realworld(run: RealWorldRun) -> dict:
    """The real-world table of ``run``: ``results`` per row (the model by arm, its plans dropped), task
    and size; every task's outcome; the statistics; the one-draw figure beside the robust one; every
    arm step's outcome; the seconds each stage took."""
    t0 = time.perf_counter()
    bar = tqdm(total=len(run.sizes) * run.configs, desc="enumerate sets in simulation", unit="set")
    sets = sample_sets(run.sizes, run.configs, run.seed, run.workers, bar, run.cache)
    bar.close()
    tables = draw_tables(sets, dr.draw_seeds(run.draws), run.workers, run.cache) if run.protocol == ROBUST else {}
    t_enum = time.perf_counter() - t0
    planned = _plan_all(sets, run)
    t_plan = time.perf_counter() - t0 - t_enum
    armed = _execute(planned, run)
    dropped_items = [replace(p, model=run.dropped) for p in planned]
    items = planned + dropped_items
    n = len(planned)
    by_arm = {i: r.states for i, r in armed.items()}
    by_drop = {n + i: states for i, states in _dropped(run, tables, planned).items()}
    rows = (run.model, run.dropped)
    judge_run = PlanRun(rows, run.sizes, run.configs, run.seed, protocol=run.protocol, draws=run.draws,
                        execution=run.execution)
    arm_of = dict(armed)
    out: dict = {"protocol": run.protocol, "draws": len(run.seeds), "seed": run.seed, "execution": run.execution}
    if run.protocol == ROBUST:
        results, plans = count_robust(items, {**by_arm, **by_drop}, judge_run, tables, arm_of)
        out.update(_table(results, plans, rows))
    first = {i: s[:1] for i, s in {**by_arm, **by_drop}.items()}  # seed 1000: the one-draw verification seed
    one_run = replace(judge_run, protocol=ONE_DRAW)
    results1, plans1 = count_one_draw(items, first, one_run, None, arm_of)
    one = _table(results1, plans1, rows)
    if run.protocol == ROBUST:
        out["one_draw"] = one
    else:
        out.update(one)
    out["arm"] = arm_outcomes(list({id(r): r for r in armed.values()}.values()))  # each executed plan once
    out["sets"] = [{"size": s.size, "objects": list(s.objects)} for s in sets]
    out["seconds"] = {"enumerate": round(t_enum, 1), "plan": round(t_plan, 1),
                      "execute": round(time.perf_counter() - t0 - t_enum - t_plan, 1)}
    return out


def _dropped(run: RealWorldRun, tables: dict, planned: list[Planned]) -> dict[int, tuple]:
    """Each plan's measured states dropped under the run's draws, by index into ``planned``: its own
    order's draws in the set's table (one-draw, or an order not enumerated: executed by drop)."""
    out: dict[int, tuple] = {}
    missing = []
    for i, item in enumerate(planned):
        if item.steps is None:
            continue
        if run.protocol == ROBUST:
            names, acts = zip(*item.steps)
            found = tables[(item.obj_set.size, item.obj_set.index)].draws_of(names, acts)
            if found is not None:
                out[i] = found
                continue
        missing.append(i)
    done = run_jobs([Job(planned[i].spec, planned[i].found_steps(), run.seeds) for i in missing], run.workers)
    out.update({i: r.states for i, r in zip(missing, done)})
    return out


def _table(results: dict, plans: list[dict], rows: tuple[str, ...]) -> dict:
    """``results`` (only the protocol's two tasks), every plan's outcome and the statistics."""
    kept = {m: {t: {str(k): v for k, v in sorted(per[t].items())} for t in TASKS} for m, per in results.items()}
    return {"results": kept, "plans": plans, "stats": statistics(plans, list(rows))}


def json_results(r: dict) -> dict:
    """The ``--json`` layout, keyed like ``plans``: {row: {task: {size: cell}}, ``wilson``, ``mcnemar``},
    with the one-draw figure under ``one_draw`` (robust protocol) and every arm step's outcome under ``arm``."""
    from mogan_sym.evaluation.plan_runs import json_results as plan_json

    out = plan_json(r)
    if "one_draw" in r:
        out["one_draw"] = plan_json(r["one_draw"])
    out["arm"] = r["arm"]
    return out


def realworld_text(r: dict) -> str:
    """The table: per row and size the tallest and shortest cells and the total with its Wilson
    interval, the one-draw figure beside, the paired test arm vs drop, and the arm's step outcomes."""
    from mogan_sym.evaluation.plan_report import paired_text
    from mogan_sym.evaluation.stats import wilson

    def block(res: dict, title: str) -> list[str]:
        lines = [title, "  row             size  tallest      shortest     all"]
        for m, per in res.items():
            sizes = sorted({int(k) for cells in per.values() for k in cells})
            for size in sizes + ["all"]:
                cells = {t: ([per[t][str(s)] for s in sizes] if size == "all" else [per[t][str(size)]])
                         for t in TASKS}
                text = [f"{sum(c['success'] for c in cs)}/{sum(c['total'] for c in cs)}" for cs in cells.values()]
                s = sum(c["success"] for cs in cells.values() for c in cs)
                n = sum(c["total"] for cs in cells.values() for c in cs)
                lines.append(f"  {m:<15} {size!s:<5} {text[0]:<12} {text[1]:<12} {wilson(s, n).text()}")
        return lines

    paper = f"the paper's real UR10: {PAPER_REAL_UR10[0]}/{PAPER_REAL_UR10[1]}"
    what = f"robust protocol, {r['draws']} draws" if r["protocol"] == ROBUST else "one-draw protocol"
    lines = block(r["results"], f"Real-world protocol in simulation ({what}, seed {r['seed']}; executed by "
                                f"{r['execution']}; {paper})")
    if "one_draw" in r:
        lines += block(r["one_draw"]["results"], "The same executions, one-draw protocol (the first draw, seed 1000, "
                                                 "against the best three-draw median)")
    lines.append(paired_text(r["stats"]))
    arm = r["arm"]
    total = sum(arm.values())
    lines.append(f"arm: {total} pick-and-places: " + ", ".join(f"{k} {v}" for k, v in arm.items()))
    return "\n".join(lines)
