"""The bridge ablation (paper Table V): six objects of the bridge set, 3 slots x 2 orientations, a
bridge constraint with 1 cm leg tolerance; success = all six placed, nothing collapsed, the bridge holds.

``one-draw``: each plan executed under the first verification seed. ``robust``: under the same ``n``
draws for every method, a success when the bridge holds in at least ``ceil(n/2)`` of them (a goal
with no value to compare needs no reference). Closed loop: ``n`` closed-loop runs.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, replace
from pathlib import Path

from tqdm import tqdm

from mogan_sym.closed_loop import SIM
from mogan_sym.evaluation import draws as dr
from mogan_sym.evaluation.executions import Job, execution_counts, learned_oracle, run_jobs
from mogan_sym.evaluation.plan_protocol import VERIFY_SEEDS, plan_state, random_plan
from mogan_sym.evaluation.plan_runs import ONE_DRAW, PROTOCOLS, ROBUST, statistics
from mogan_sym.executor import DROP, EXECUTIONS, inexecutable
from mogan_sym.oracles.executable import executable_oracle
from mogan_sym.oracles.observe import photograph
from mogan_sym.planning.spec import task_from_dict
from mogan_sym.solve import plan, sim_oracle

# A bridge search rarely proves its safest plan, so it goes on after its first: for a number of
# expanded states (machine-independent), at most BRIDGE_BUDGET["expansions"] in all.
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


@dataclass(frozen=True)
class BridgeRun:
    """One run of the bridge ablation: ``sets`` tasks of ``seed``, the ``models`` (learned names,
    ``random``: a random order with random actions, ``sim``: the simulator oracle's own plans within
    ``SIM_BRIDGE_SECONDS``), judged by ``protocol``. ``budget_seconds``: instead of the state budget,
    that many seconds of improvement after the first plan; ``improve_expansions``: that many states."""

    models: tuple[str, ...]
    sets: int = 10
    seed: int = 0
    protocol: str = ONE_DRAW
    draws: int = dr.DRAWS
    closed_loop: bool = False
    budget_seconds: float | None = None
    improve_expansions: int | None = None
    constraint_doubt: bool = False
    workers: int = 2
    cache: Path | None = None  # unused: bridges are not enumerated (the field keeps the runs alike)
    execution: str = DROP

    def __post_init__(self) -> None:
        if self.protocol not in PROTOCOLS:
            raise ValueError(f"unknown protocol {self.protocol!r} (known: {', '.join(PROTOCOLS)})")
        if self.execution not in EXECUTIONS:
            raise ValueError(f"unknown execution {self.execution!r} (known: {', '.join(EXECUTIONS)})")

    @property
    def seeds(self) -> tuple[int, ...]:
        return dr.draw_seeds(self.draws) if self.protocol == ROBUST else VERIFY_SEEDS[:1]


def _plan_one(m: str, task, frame, rng: random.Random, execution: str = DROP):
    def executable(oracle):
        return executable_oracle(oracle, task.inventory, task.objects, task.actions, execution)

    if m == "random":
        return (random_plan(task, rng) if execution == DROP else _random_executable(task, rng, execution)), None
    if m == SIM:  # risks are 0 or 1 under it: its first plan is as safe as any, and it stops there
        oracle = executable(sim_oracle(task))
        try:
            r = plan(replace(task, budget=replace(task.budget, seconds=SIM_BRIDGE_SECONDS)), oracle)
        finally:
            oracle.close()
    else:
        r = plan(task, executable(learned_oracle(m, task, frame)))
    return r.state, r


def _random_executable(task, rng: random.Random, execution: str):
    """A random order of the task's objects, each with a random action ``execution`` can execute."""
    banned = {(n, str(a)) for n, a in inexecutable(task.inventory, task.objects, task.actions, execution)}
    names = list(task.objects)
    rng.shuffle(names)
    return plan_state(task, [(n, str(rng.choice([a for a in task.actions if (n, str(a)) not in banned])))
                             for n in names])


def run_bridges(run: BridgeRun) -> dict:
    """The bridge table of ``run``: ``results`` per model (success, no plan, failure, total, search
    seconds), every plan's outcome, the statistics (Wilson intervals, paired tests)."""
    specs = bridge_specs(run.sets, run.seed, run.budget_seconds, run.improve_expansions, run.constraint_doubt)
    results = {m: {"success": 0, "no_plan": 0, "failure": 0, "total": 0, "seconds": 0.0} for m in run.models}
    jobs, meta, no_plans = [], [], []
    rng = random.Random(f"bridge-random-{run.seed}")
    for spec in tqdm(specs, desc="plan bridges", unit="task"):
        task = task_from_dict(spec, spec["task"])
        frame = photograph(task.inventory, task.objects, task.seed)
        for m in run.models:
            state, r = _plan_one(m, task, frame, rng, run.execution)
            results[m]["total"] += 1
            results[m]["seconds"] += 0.0 if r is None else r.stats.seconds
            if state is None:
                results[m]["no_plan"] += 1
                no_plans.append({"model": m, "task": spec["task"], "size": 6, "set": int(spec["task"].split("_")[1]),
                                 "seed": run.seed, "plan": None, "success": False, "wins": None})
                continue
            steps = tuple((n, str(a)) for n, a in zip(state.names, state.actions))
            closed = run.closed_loop and m != "random"
            boxes = None if r is None else tuple(tuple(float(v) for v in b) for b in state.boxes)
            jobs.append(Job(spec, steps, run.seeds, m if closed else None, task.budget.seconds, run.execution, boxes))
            meta.append((m, spec, steps, r))
    bar = tqdm(total=len(jobs), desc="execute bridges in PyBullet", unit="plan")
    outcomes = run_jobs(jobs, run.workers, bar)
    bar.close()
    plans = list(no_plans)
    for (m, spec, steps, r), runs in zip(meta, outcomes):
        task = task_from_dict(spec, spec["task"])
        j = dr.judge(task, runs.states)
        ok = j.robust if run.protocol == ROBUST else j.met[0]
        results[m]["success" if ok else "failure"] += 1
        arm = {"arm": [[None if a is None else a["outcome"] for a in seed] for seed in runs.arm]} if runs.arm else {}
        plans.append({"model": m, "task": spec["task"], "size": 6, "set": int(spec["task"].split("_")[1]),
                      "seed": run.seed, "plan": steps, "success": ok, "wins": j.wins, "draws": j.n,
                      "expanded": None if r is None else r.stats.expanded,
                      "first_plan_expanded": None if r is None else r.stats.first_plan_expanded, **arm})
    return {"protocol": run.protocol, "draws": len(run.seeds), "seed": run.seed, "results": results,
            "tasks": specs, "plans": plans, "stats": statistics(plans, list(run.models)),
            "execution": execution_counts(jobs, outcomes, run.closed_loop, run.execution)}
