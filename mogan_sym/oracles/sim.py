"""The simulator oracle: ground truth. Each query is placed for real in one PyBullet scene that
jumps between search states with saveState / restoreState (about 1 ms), so a child costs one
placement, not a replay of its whole compound. Each query's placement noise is seeded by the
oracle's seed and the query's own path. PyBullet's restoreState does not restore the contact
solver's warm start, so a restored state differs from a freshly replayed one by a fraction of
a millimetre (``scripts/bench_plan.py --restore`` measures it); an oracle answers a path it
was asked before from memory, so one oracle is self-consistent."""

from __future__ import annotations

import zlib
from collections.abc import Sequence

import numpy as np

from mogan_sym.actions import Action
from mogan_sym.inventory import Inventory
from mogan_sym.planning.oracle import Oracle, Outcome, Query, answered
from mogan_sym.world.scene import SavedScene, Scene


def _path(names: tuple[str, ...], actions: tuple[Action, ...]) -> str:
    return " ".join(f"{n}@{a}" for n, a in zip(names, actions))


def noise_rng(seed: int, path: str) -> np.random.Generator:
    """The placement-noise generator of the placement that ends ``path``."""
    return np.random.default_rng([seed, zlib.crc32(path.encode())])


class SimOracle(Oracle):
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
        return [self.answer(q.state.names, q.state.actions, q.name, q.action, len(q.state.left) > 1) for q in queries]

    def answer(self, names: tuple[str, ...], actions: tuple[Action, ...], name: str, action: Action,
               keep: bool = True) -> Outcome:
        """The outcome of placing ``name`` with ``action`` on the compound ``names``/``actions``
        (``keep``: save the result for its children). A compound never reached here is reached
        by replaying its path from the nearest saved one, each placement with its own path's noise;
        if the replay collapses, so does the answer."""
        child = _path(names + (name,), actions + (action,))
        if child in self._known:
            return self._known[child]
        here = _path(names, actions)
        if here not in self._saved:
            parent = self.answer(names[:-1], actions[:-1], names[-1], actions[-1], True)
            if parent.collapsed or here not in self._saved:
                # another process reached this state standing; replayed here it falls (restoreState's warm
                # start differs): under this scene's physics the placement collapses
                k = len(names)
                self._known[child] = Outcome(np.zeros((k, 2)), np.zeros((k, 4)), np.zeros((k, 4), dtype=bool), 1.0,
                                             np.zeros(6))
                return self._known[child]
        self.scene.restore(self._saved[here])
        pl = self.scene.place(name, action, rng=noise_rng(self.seed, child))
        self.placements += 1
        if not pl.e3 and keep:
            self._saved[child] = self.scene.save()
        self._known[child] = Outcome(pl.e1, pl.e2, pl.e2_hit, float(pl.e3), pl.after.states[-1].aabb.copy())
        return self._known[child]

    def close(self) -> None:
        self.scene.close()


class SceneSimOracle(SimOracle):
    """The simulator oracle over the scene being acted on: the closed loop's ceiling. Rooted with
    :meth:`rebase` at what the scene holds now (the real compound after the placements executed so
    far, not a replay of them), it answers queries there as :class:`SimOracle` does (each query's
    noise from this oracle's seed and its path, never the scene's own generator, so the execution's
    noise stays its own); :meth:`resume` puts the scene back where the execution stands. The scene
    needs ``park=False`` and is not closed with the oracle."""

    def __init__(self, scene: Scene, seed: int = 0) -> None:
        self.seed = seed
        self.scene = scene
        self._saved = {}
        self._known = {}
        self.placements = 0
        self._root: SavedScene | None = None

    def rebase(self, names: tuple[str, ...], actions: tuple[Action, ...]) -> None:
        """Search from the scene's present state, which holds ``names`` placed with ``actions``."""
        self.close()
        self._root = self.scene.save()
        self._saved = {_path(names, actions): self._root}
        self._known = {}

    def resume(self) -> None:
        """Put the scene back at the state of the last :meth:`rebase` (the execution goes on from it)."""
        if self._root is not None:
            self.scene.restore(self._root)

    def close(self) -> None:
        for saved in self._saved.values():
            self.scene.forget(saved)
        self._saved = {}
        self._root = None


_WORKER: SimOracle | None = None


def _start(inventory: Inventory, objects: list[str], seed: int) -> None:
    global _WORKER
    _WORKER = SimOracle(inventory, objects, seed)


def _answer_all(jobs: list[tuple]) -> list[Outcome]:
    worker = _WORKER
    assert worker is not None  # the pool's initializer (_start) made it
    return [worker.answer(*job) for job in jobs]


class ParallelSimOracle(Oracle):
    """The simulator oracle on several processes, each with its own scene. A state's children are
    placed by the process that placed the state (it holds the state saved; the root's children are
    spread over all), so each process answers a fixed sequence of queries: the same search gives
    the same answers whatever the timing (restoreState's warm start depends on what the process
    did before). The same seeds and paths as :class:`SimOracle`; its answers can differ from a
    single process's by that warm start (``scripts/bench_plan.py --restore``)."""

    name = "sim"
    width = 4  # states per round: two per process
    chunk = 16  # queries per call, so that the budget holds within a round

    def __init__(self, inventory: Inventory, objects: Sequence[str], seed: int = 0, workers: int = 2) -> None:
        import multiprocessing

        ctx = multiprocessing.get_context("fork")
        self.workers = workers
        self.pools = [ctx.Pool(1, _start, (inventory, list(objects), seed)) for _ in range(workers)]
        self._known: dict[str, Outcome] = {}
        self._owner: dict[str, int] = {}  # path -> the process that placed it (and holds it saved)

    def predict(self, queries: Sequence[Query]) -> list[Outcome]:
        groups: dict[str, list[int]] = {}
        for i, q in enumerate(queries):
            groups.setdefault(_path(q.state.names, q.state.actions), []).append(i)
        bins: list[list[int]] = [[] for _ in range(self.workers)]
        free: list[int] = []
        for parent, idx in groups.items():
            if parent in self._owner:
                bins[self._owner[parent]].extend(idx)
            else:  # the root, or a state this oracle never placed: any process (it replays)
                free.extend(idx)
        for i in free:
            min(bins, key=len).append(i)
        pending = [(w, b, self.pools[w].apply_async(_answer_all, ([(queries[i].state.names, queries[i].state.actions,
                                                                     queries[i].name, queries[i].action,
                                                                     len(queries[i].state.left) > 1) for i in b],)))
                   for w, b in enumerate(bins) if b]
        out: list[Outcome | None] = [None] * len(queries)
        for w, b, job in pending:
            for i, o in zip(b, job.get()):
                q = queries[i]
                child = _path(q.state.names + (q.name,), q.state.actions + (q.action,))
                self._owner.setdefault(child, w)
                out[i] = self._known.setdefault(child, o)  # a path answered twice keeps its first answer
        return answered(out)

    def close(self) -> None:
        for pool in self.pools:
            pool.terminate()

    def __del__(self) -> None:
        for pool in getattr(self, "pools", ()):
            pool.terminate()
