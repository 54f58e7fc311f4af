"""The simulator oracle: ground truth. Each query is placed for real in one PyBullet scene that
jumps between search states with saveState / restoreState (about 1 ms), so a child costs one
placement, not a replay of its whole compound. Each query's placement noise is seeded by the
oracle's seed and the query's own path. PyBullet's restoreState does not restore the contact
solver's warm start, so a restored state differs from a freshly replayed one by a fraction of
a millimetre (``scripts/bench_plan.py --restore`` measures it); an oracle answers a path it
was asked before from memory, so one oracle is self-consistent."""

from __future__ import annotations

import zlib
from typing import Sequence

import numpy as np

from mogan_sym.actions import Action
from mogan_sym.inventory import Inventory
from mogan_sym.planning.oracle import Outcome, Query
from mogan_sym.world.scene import SavedScene, Scene


def _path(names: tuple[str, ...], actions: tuple[Action, ...]) -> str:
    return " ".join(f"{n}@{a}" for n, a in zip(names, actions))


def noise_rng(seed: int, path: str) -> np.random.Generator:
    """The placement-noise generator of the placement that ends ``path``."""
    return np.random.default_rng([seed, zlib.crc32(path.encode())])


class SimOracle:
    name = "sim"
    width = 2  # states per search round: placements cost ~70 ms each, batching gains nothing
    chunk = 8  # queries per call, so that the search's time budget is checked within a round

    def __init__(self, inventory: Inventory, objects: Sequence[str], seed: int = 0) -> None:
        self.seed = seed
        self.scene = Scene(inventory, list(objects), seed=seed, park=False)
        self._saved: dict[str, SavedScene] = {"": self.scene.save()}
        self._known: dict[str, Outcome] = {}  # a path asked again gets the same answer
        self.placements = 0

    def predict(self, queries: Sequence[Query]) -> list[Outcome]:
        out = []
        for q in queries:
            child = _path(q.state.names + (q.name,), q.state.actions + (q.action,))
            if child in self._known:
                out.append(self._known[child])
                continue
            here = _path(q.state.names, q.state.actions)
            if here not in self._saved:
                raise KeyError(f"the simulator oracle never reached state {here!r}")
            self.scene.restore(self._saved[here])
            pl = self.scene.place(q.name, q.action, rng=noise_rng(self.seed, child))
            self.placements += 1
            if not pl.e3 and len(q.state.left) > 1:
                self._saved[child] = self.scene.save()
            self._known[child] = Outcome(pl.e1, pl.e2, pl.e2_hit, float(pl.e3), pl.after.states[-1].aabb.copy())
            out.append(self._known[child])
        return out

    def close(self) -> None:
        self.scene.close()
