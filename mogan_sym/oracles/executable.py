"""An oracle restricted to the steps an executor can execute: every other step fails.

The arm cannot place a cup or a pole upside-down (it does not regrasp). The judge counts a step
the executor cannot carry out as failed (E3 = 1), so the oracle a planner uses for such an
execution says so too: those children are cut as collapses by every planner (the search, its
improvement, the bilevel planner's checks, the closed loop's re-plans) without any of them
knowing about the arm.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from mogan_sym.actions import Action
from mogan_sym.executor import inexecutable
from mogan_sym.inventory import Inventory
from mogan_sym.planning.oracle import Oracle, Outcome, Query


class Restricted(Oracle):
    """``inner`` with the (object name, action text) pairs in ``banned`` predicted to fail."""

    def __init__(self, inner: Oracle, banned: frozenset[tuple[str, str]]) -> None:
        self.inner, self.banned = inner, banned
        self.name = inner.name
        self.boxes_keep_height = inner.boxes_keep_height
        self.width, self.chunk = inner.width, inner.chunk

    def predict(self, queries: Sequence[Query]) -> list[Outcome]:
        ok = [(q.name, str(q.action)) not in self.banned for q in queries]
        asked = self.inner.predict([q for q, k in zip(queries, ok) if k]) if any(ok) else []
        answers = iter(asked)
        return [next(answers) if k else _failed(q) for q, k in zip(queries, ok)]

    def forget(self) -> None:
        self.inner.forget()

    def close(self) -> None:
        self.inner.close()


def _failed(q: Query) -> Outcome:
    k = q.state.size
    top = q.state.top if k else 0.0
    box = np.array([q.action.slot.x, 0.0, top, q.action.slot.x, 0.0, top])
    return Outcome(np.zeros((k, 2)), np.zeros((k, 4)), np.zeros((k, 4), dtype=bool), 1.0, box)


def executable_oracle(oracle, inventory: Inventory, objects: Sequence[str], actions: Sequence[Action],
                      execution: str):
    """``oracle`` as a planner executing by ``execution`` sees it: a step it cannot execute fails
    (predicted to collapse, as the judge counts a failed step), so every planner plans without it."""
    banned = inexecutable(inventory, objects, actions, execution)
    return Restricted(oracle, frozenset((n, str(a)) for n, a in banned)) if banned else oracle
