"""Executing many plans on worker processes: open loop (measured states per noise seed) or closed
loop (re-planning with a model, or with the simulator over the executed scene, after every placement),
by drop or by arm (:mod:`mogan_sym.executor`).

Every job returns the measured :class:`~mogan_sym.planning.state.State` of each run, so one judge
(:func:`mogan_sym.evaluation.draws.judge`) reads every protocol's executions; by arm, each executed
step's arm record beside it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from mogan_sym.backends import executor
from mogan_sym.closed_loop import SIM, run_closed_loop
from mogan_sym.evaluation.plan_protocol import plan_state
from mogan_sym.executor import DROP
from mogan_sym.oracles.learned import LearnedOracle
from mogan_sym.oracles.observe import photograph
from mogan_sym.planning.spec import model_path, task_from_dict
from mogan_sym.planning.state import State
from mogan_sym.verify import executed, measure


def learned_oracle(m: str, task, frame) -> LearnedOracle:
    """The learned oracle of model name ``m`` (under learned/<mode>/; ``NAME-single``: its first
    ensemble member alone)."""
    name = m.removesuffix("-single")
    return LearnedOracle(model_path(name, task.mode), task.inventory, task.objects, task.actions, frame,
                         ensemble=name == m)


@dataclass(frozen=True)
class Job:
    """One plan to execute: the task's spec, the plan's steps, the noise seeds, and the model that
    re-plans it closed loop (None: open loop) with that search's seconds; ``execution``: ``drop``
    or ``arm``, which releases over ``boxes``, the plan's predicted boxes (None: over what it sees)."""

    spec: dict
    steps: tuple[tuple[str, str], ...]
    seeds: tuple[int, ...]
    closed_loop: str | None = None
    seconds: float = 30.0
    execution: str = DROP
    boxes: tuple[tuple[float, ...], ...] | None = None


@dataclass(frozen=True)
class Runs:
    """A job's measured states (one per seed), closed loop its re-plan counts, and by arm each
    seed's arm records (one per executed step)."""

    states: tuple[State, ...]
    replans: int = 0
    plan_changes: int = 0
    arm: tuple[tuple[dict | None, ...], ...] = ()


_WORKER_ORACLES: dict[tuple, LearnedOracle] = {}


def _task(job: Job):
    task = task_from_dict(job.spec, f"eval:{job.spec.get('task', '')}")
    return replace(task, budget=replace(task.budget, seconds=job.seconds)) if job.closed_loop else task


def run_job(job: Job) -> Runs:
    """Execute one job in this process (a worker's unit of work)."""
    task = _task(job)
    plan = plan_state(task, list(job.steps))
    if job.closed_loop is None and job.execution == DROP:
        return Runs(tuple(measure(task, plan.names, plan.actions, sd) for sd in job.seeds))
    import torch

    torch.set_num_threads(1)  # a worker forked from a process that ran torch's thread pool hangs in it
    if job.closed_loop is None:
        boxes = None if job.boxes is None else np.array(job.boxes, dtype=float)
        runs = [executed(task, plan.names, plan.actions, sd, job.execution, boxes) for sd in job.seeds]
        return Runs(tuple(r.state for r in runs), arm=tuple(r.arm for r in runs))
    m = job.closed_loop
    key = (m, task.objects, task.actions, task.seed, task.inventory.digest)  # two novel sets share names
    if key not in _WORKER_ORACLES and m != SIM:
        if len(_WORKER_ORACLES) >= 8:
            _WORKER_ORACLES.clear()
        _WORKER_ORACLES[key] = learned_oracle(m, task, photograph(task.inventory, task.objects, task.seed))
    states, replans, changes, records = [], 0, 0, []
    for sd in job.seeds:
        run = run_closed_loop(task, SIM if m == SIM else _WORKER_ORACLES[key], sd, execution=job.execution)
        states.append(run.verification.state)
        records.append(tuple(s.arm for s in run.verification.steps))
        replans += run.replans
        changes += run.plan_changes
    return Runs(tuple(states), replans, changes, tuple(records) if job.execution != DROP else ())


def run_jobs(jobs: list[Job], workers: int, progress=None) -> list[Runs]:
    """Every job's runs, in order, on ``workers`` processes (closed-loop jobs in chunks of two)."""
    if not jobs:
        return []
    out = []
    with executor(workers) as ex:
        # closed-loop and arm jobs are long: small chunks keep both workers busy to the end
        chunk = 1 if any(j.execution != DROP for j in jobs) else 2 if any(j.closed_loop for j in jobs) else 4
        for r in ex.map(run_job, jobs, chunksize=chunk):
            out.append(r)
            if progress is not None:
                progress.update(1)
    return out


def arm_outcomes(runs: list[Runs]) -> dict[str, int]:
    """How often each arm outcome (``placed``, or the failure class) came up over every step of
    every seed of ``runs`` (empty where nothing was executed by arm)."""
    out: dict[str, int] = {}
    for r in runs:
        for seed in r.arm:
            for rec in seed:
                if rec is not None:
                    out[rec["outcome"]] = out.get(rec["outcome"], 0) + 1
    return dict(sorted(out.items(), key=lambda kv: (kv[0] != "placed", kv[0])))


def execution_counts(jobs: list[Job], results: list[Runs], closed_loop: bool, by: str) -> dict:
    """A run's ``execution`` entry: closed loop or not, by drop or arm, the closed-loop runs and
    re-plans, and by arm every step's outcome (:func:`arm_outcomes`)."""
    closed = [r for r, j in zip(results, jobs) if j.closed_loop]
    out = {"closed_loop": closed_loop, "by": by, "runs": sum(len(r.states) for r in closed),
           "replans": sum(r.replans for r in closed), "plan_changes": sum(r.plan_changes for r in closed)}
    if by != DROP:
        out["arm"] = arm_outcomes(results)
    return out


def merged_execution(entries: list[dict]) -> dict:
    """Several runs' ``execution`` entries as one (counts summed)."""
    out = dict(entries[0])
    out["closed_loop"] = all(e["closed_loop"] for e in entries)
    for k in ("runs", "replans", "plan_changes"):
        out[k] = sum(e.get(k, 0) for e in entries)
    if "arm" in out:
        arm: dict[str, int] = {}
        for e in entries:
            for o, n in e.get("arm", {}).items():
                arm[o] = arm.get(o, 0) + n
        out["arm"] = arm
    return out
