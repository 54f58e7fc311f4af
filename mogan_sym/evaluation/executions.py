"""Executing many plans on worker processes: open loop (measured states per noise seed) or closed
loop (re-planning with a model, or with the simulator over the executed scene, after every placement).

Every job returns the measured :class:`~mogan_sym.planning.state.State` of each run, so one judge
(:func:`mogan_sym.evaluation.draws.judge`) reads every protocol's executions.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from mogan_sym.backends import executor
from mogan_sym.closed_loop import SIM, run_closed_loop
from mogan_sym.evaluation.plan_protocol import plan_state
from mogan_sym.oracles.learned import LearnedOracle
from mogan_sym.oracles.observe import photograph
from mogan_sym.planning.spec import model_path, task_from_dict
from mogan_sym.planning.state import State
from mogan_sym.verify import measure


def learned_oracle(m: str, task, frame) -> LearnedOracle:
    """The learned oracle of model name ``m`` (under learned/<mode>/; ``NAME-single``: its first
    ensemble member alone)."""
    name = m.removesuffix("-single")
    return LearnedOracle(model_path(name, task.mode), task.inventory, task.objects, task.actions, frame,
                         ensemble=name == m)


@dataclass(frozen=True)
class Job:
    """One plan to execute: the task's spec, the plan's steps, the noise seeds, and the model that
    re-plans it closed loop (None: open loop) with that search's seconds."""

    spec: dict
    steps: tuple[tuple[str, str], ...]
    seeds: tuple[int, ...]
    closed_loop: str | None = None
    seconds: float = 30.0


@dataclass(frozen=True)
class Runs:
    """A job's measured states (one per seed) and, closed loop, its re-plan counts."""

    states: tuple[State, ...]
    replans: int = 0
    plan_changes: int = 0


_WORKER_ORACLES: dict[tuple, LearnedOracle] = {}


def _task(job: Job):
    task = task_from_dict(job.spec, f"eval:{job.spec.get('task', '')}")
    return replace(task, budget=replace(task.budget, seconds=job.seconds)) if job.closed_loop else task


def run_job(job: Job) -> Runs:
    """Execute one job in this process (a worker's unit of work)."""
    task = _task(job)
    plan = plan_state(task, list(job.steps))
    if job.closed_loop is None:
        return Runs(tuple(measure(task, plan.names, plan.actions, sd) for sd in job.seeds))
    import torch

    torch.set_num_threads(1)
    m = job.closed_loop
    key = (m, task.objects, task.actions, task.seed)
    if key not in _WORKER_ORACLES and m != SIM:
        if len(_WORKER_ORACLES) >= 8:
            _WORKER_ORACLES.clear()
        _WORKER_ORACLES[key] = learned_oracle(m, task, photograph(task.inventory, task.objects, task.seed))
    states, replans, changes = [], 0, 0
    for sd in job.seeds:
        run = run_closed_loop(task, SIM if m == SIM else _WORKER_ORACLES[key], sd)
        states.append(run.verification.state)
        replans += run.replans
        changes += run.plan_changes
    return Runs(tuple(states), replans, changes)


def run_jobs(jobs: list[Job], workers: int, progress=None) -> list[Runs]:
    """Every job's runs, in order, on ``workers`` processes (closed-loop jobs in chunks of two)."""
    if not jobs:
        return []
    out = []
    with executor(workers) as ex:
        chunk = 2 if any(j.closed_loop for j in jobs) else 4
        for r in ex.map(run_job, jobs, chunksize=chunk):
            out.append(r)
            if progress is not None:
                progress.update(1)
    return out
