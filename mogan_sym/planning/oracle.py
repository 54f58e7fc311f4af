"""The oracle protocol: the only thing the planner knows about a model or the simulator.

Given many (state, object, action) queries, an oracle returns one :class:`Outcome` each: the
new object's effects against every compound object (E1, E2 with ray hits), the collapse
probability (0/1 from the simulator), and the new object's box. ``predict`` is batched: the
search asks once per round for all the children it generates.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass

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


def answered(out: Sequence[Outcome | None]) -> list[Outcome]:
    """``out``, an oracle's answers filled in out of order, once every query has one."""
    missing = [i for i, o in enumerate(out) if o is None]
    if missing:
        raise RuntimeError(f"queries {missing[:5]} got no answer")
    return [o for o in out if o is not None]


class Oracle(ABC):
    """Anything with a batched ``predict``; ``name`` says which model or simulator it is.

    An oracle declares what it can do on these attributes and methods; the defaults are those of
    an oracle that promises nothing beyond ``predict``, so a new model needs ``name`` and
    ``predict`` only.
    """

    name: str
    # Each predicted box keeps its object's height and rests at most on the compound's top, so a
    # goal may bound what a state can still reach by exact heights (Goal.reach).
    boxes_keep_height: bool = False
    # States per search round at most (None: the search's own width): an oracle whose queries
    # cost the same one by one (the simulator) gains nothing from wide rounds.
    width: int | None = None
    # Queries per predict call at most (None: a whole round at once), so that a time budget is
    # checked within a round of slow queries.
    chunk: int | None = None

    @abstractmethod
    def predict(self, queries: Sequence[Query]) -> list[Outcome]:
        """One outcome per query, in order."""

    def forget(self) -> None:
        """Drop what is cached per search state: after an observation moved boxes, a state's key
        no longer names the same geometry."""

    def close(self) -> None:
        """Release what the oracle holds (processes, scenes); it is not asked again."""
