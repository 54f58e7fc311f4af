"""The oracles by name (``solve.py --oracle NAME``): each makes the oracle of a task. Importing
this module loads neither torch nor pybullet; a name's oracle loads what it needs when made."""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import TYPE_CHECKING

from mogan_sym.planning.oracle import Oracle

if TYPE_CHECKING:
    from mogan_sym.planning.spec import Task

MakeOracle = Callable[["Task"], Oracle]
ORACLES: dict[str, MakeOracle] = {}


def register_oracle(name: str) -> Callable[[MakeOracle], MakeOracle]:
    """Register a maker of oracles under ``name`` (``solve.py --oracle name``)."""
    def add(make: MakeOracle) -> MakeOracle:
        ORACLES[name] = make
        return make
    return add


def make_oracle(task: Task, name: str = "learned") -> Oracle:
    """The oracle registered as ``name``, for ``task``."""
    if name not in ORACLES:
        raise ValueError(f"unknown oracle {name!r} (known: {', '.join(ORACLES)})")
    return ORACLES[name](task)


@register_oracle("learned")
def learned_oracle(task: Task) -> Oracle:
    """The spec's learned model, fed by a photograph of the table."""
    from mogan_sym.oracles.learned import LearnedOracle
    from mogan_sym.oracles.observe import photograph

    frame = photograph(task.inventory, task.objects, seed=task.seed)
    return LearnedOracle(task.model, task.inventory, task.objects, task.actions, frame)


@register_oracle("sim")
def sim_oracle(task: Task) -> Oracle:
    """The simulator (ground truth, slow), on both cores where there are two."""
    from mogan_sym.oracles.sim import ParallelSimOracle, SimOracle

    if (os.cpu_count() or 1) > 1:
        return ParallelSimOracle(task.inventory, task.objects, seed=task.seed, workers=2)
    return SimOracle(task.inventory, task.objects, seed=task.seed)
