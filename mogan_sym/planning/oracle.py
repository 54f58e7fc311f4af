"""The oracle protocol: the only thing the planner knows about a model or the simulator.

Given many (state, object, action) queries, an oracle returns one :class:`Outcome` each: the
new object's effects against every compound object (E1, E2 with ray hits), the collapse
probability (0/1 from the simulator), and the new object's box. ``predict`` is batched: the
search asks once per round for all the children it generates.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, Sequence

import numpy as np

from mogan_sym.actions import Action
from mogan_sym.planning.state import State


@dataclass(frozen=True)
class Query:
    state: State
    name: str
    action: Action


@dataclass(frozen=True)
class Outcome:
    e1: np.ndarray  # (k, 2) metres
    e2: np.ndarray  # (k, 4) metres
    hit: np.ndarray  # (k, 4) bool
    p_collapse: float
    box: np.ndarray  # (6,) the new object's box
    spread: float = 0.0  # m: standard deviation of the new object's height given the compound (0: certain)

    @property
    def collapsed(self) -> bool:
        return self.p_collapse >= 0.5


class Oracle(Protocol):
    """Anything with a batched ``predict``; ``name`` says which model or simulator it is."""

    name: str

    def predict(self, queries: Sequence[Query]) -> list[Outcome]:
        ...
