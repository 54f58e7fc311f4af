"""The fixed held-out test sets: every model, data size and exploration policy is scored on them.

``python scripts/collect_testset.py`` collects, per mode, with seeds no training set uses:

* linear ``random`` -- random exploration, the paper's distribution (sizes 1-8 are scored here);
* linear ``tall`` -- policy ``undo`` (compounds that keep standing) and ``deep`` -- policy ``deep``
  (undo that also backs up over placements that stood: it reaches 13); sizes 9-14 are scored
  on both together;
* nonlinear ``random`` and ``legs`` -- random and bridge-curious exploration (both scored);
* linear and nonlinear ``novel`` -- random exploration whose every object is drawn from the inventory's
  families (:mod:`mogan_sym.collection.families`), none of the inventory's sizes: objects no model was
  trained on, scored beside the others by :mod:`mogan_sym.learning.novel`;
* ``repeat1``, ``repeat2`` (and ``tall_repeat1``) -- the first episodes of ``random`` (``tall``)
  replayed with the same objects, spawn places, order and actions under placement noise of
  their own. They give the data's **floor**: for every node of a placement that stood in every
  repeat, the mean pairwise |E1_a - E1_b| / sqrt(2) (for Gaussian noise that is the expected
  |E1 - its mean|, the least error any predictor of these features can have on average).

Every part is an ordinary resumable dataset folder (``<out>/<mode>/<part>``), so an interrupted
collection resumes and a finished one is checked by its manifest.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mogan_sym.collection.exploration import CHUNK_EPISODES, collect
from mogan_sym.collection.families import Draws
from mogan_sym.data import load_dataset
from mogan_sym.data.format import DataPoint, Dataset
from mogan_sym.errors import DatasetError

DEFAULT_TEST = Path("data/test")
TALL = 9  # sizes from here on are scored on the tall parts
TALL_PARTS = ("tall", "deep")  # the linear parts of compounds that keep standing


@dataclass(frozen=True)
class Part:
    name: str
    seed: int
    points: int
    policy: str = "random"
    repeat: int = 0
    # deep episodes give ~95 points each: small chunks, so that little is simulated past the points asked
    chunk_episodes: int = CHUNK_EPISODES
    draws: Draws = Draws()


NOVEL = Draws(inventory_share=0.0, novel=True)  # every object drawn, none of the inventory's sizes
NOVEL_PART = "novel"
PARTS: dict[str, tuple[Part, ...]] = {
    "linear": (Part("random", 900001, 3000), Part("tall", 900002, 2000, "undo"),
               Part("deep", 900003, 1500, "deep", chunk_episodes=2),
               Part("repeat1", 900001, 1000, repeat=1), Part("repeat2", 900001, 1000, repeat=2),
               Part("tall_repeat1", 900002, 1000, "undo", repeat=1), Part(NOVEL_PART, 900021, 3000, draws=NOVEL)),
    "nonlinear": (Part("random", 900011, 1500), Part("legs", 900012, 1000, "legs"),
                  Part("repeat1", 900011, 500, repeat=1), Part("repeat2", 900011, 500, repeat=2),
                  Part(NOVEL_PART, 900022, 1500, draws=NOVEL)),
}
SCORED = {"linear": ("random", "tall", "deep"), "nonlinear": ("random", "legs")}
FLOORS = {"linear": (("random", "repeat1", "repeat2"), ("tall", "tall_repeat1")),
          "nonlinear": (("random", "repeat1", "repeat2"),)}


def collect_testset(out: str | Path = DEFAULT_TEST, workers: int | None = None, progress: bool = True,
                    only: tuple[str, ...] | None = None) -> dict:
    """Collect (or finish) every part (or the parts named in ``only``); returns {mode: {part: (points, sha256)}}."""
    result: dict = {}
    for mode, parts in PARTS.items():
        for p in parts:
            if only is not None and p.name not in only:
                continue
            r = collect(Path(out) / mode / p.name, p.points, seed=p.seed, mode=mode, workers=workers,
                        progress=progress, policy=p.policy, repeat=p.repeat, chunk_episodes=p.chunk_episodes,
                        draws=p.draws)
            result.setdefault(mode, {})[p.name] = (r.points, r.sha256)
    return result


def load_part(folder: str | Path, mode: str, part: str) -> Dataset:
    path = Path(folder) / mode / part
    if not (path / "manifest.json").exists():
        raise DatasetError(str(path), "no test set here: run python scripts/collect_testset.py "
                                      f"--out {folder}")
    return load_dataset(path)


def scored_parts(folder: str | Path, mode: str) -> dict[str, Dataset]:
    return {p: load_part(folder, mode, p) for p in SCORED[mode]}


def size_rule(mode: str, part: str, k: int) -> bool:
    """Which part a size is scored on: linear sizes 1-8 on ``random``, 9-14 on ``tall`` and
    ``deep``; every size of both nonlinear parts."""
    if mode != "linear":
        return True
    return k >= TALL if part in TALL_PARTS else k < TALL


def placement_keys(ds: Dataset) -> Iterator[tuple[tuple[int, int], DataPoint]]:
    """(key, point) for every point in order; key = (episode, index of the point in its episode): the same
    placement in a repeat of the episode has the same key."""
    count: dict[int, int] = defaultdict(int)
    for p in ds:
        yield (p.episode, count[p.episode]), p
        count[p.episode] += 1


def _points_by_key(ds: Dataset) -> dict[tuple[int, int], DataPoint]:
    return dict(placement_keys(ds))


def _repeated(datasets: list[Dataset]):
    """(key, points) for every placement of the first dataset that every repeat placed alike
    (the same objects, new object and action) and that stood in all of them."""
    maps = [_points_by_key(d) for d in datasets]
    for key, p0 in maps[0].items():
        same = [m.get(key) for m in maps]
        if not any(q is None or q.names != p0.names or q.new != p0.new or q.action != p0.action
                   or q.e3 for q in same):
            yield key, same


def floor_by_size(datasets: list[Dataset]) -> dict[int, dict[str, float]]:
    """{size: {floor_dm, pairs}}: the E1 spread between repeats of the same ordered objects."""
    acc: dict[int, list[float]] = defaultdict(list)
    for _, same in _repeated(datasets):
        e1 = np.stack([q.e1 for q in same]) * 10.0  # (repeats, k, 2) in dm
        spread = [np.abs(e1[a] - e1[b]).mean(1) / np.sqrt(2) for a in range(len(same)) for b in range(a)]
        acc[same[0].k].extend(np.mean(spread, axis=0).tolist())
    return {k: {"floor_dm": float(np.mean(v)), "nodes": len(v)} for k, v in sorted(acc.items())}


def floor_keys(folder: str | Path, mode: str) -> dict[str, set[tuple[int, int]]]:
    """{scored part: its placements ((episode, index in the episode)) that the floor is measured on}: those
    that stood in every repeat -- the placements whose outcome other noise leaves less in doubt, so a
    model's error on them is what compares like for like with the floor."""
    out: dict[str, set[tuple[int, int]]] = {}
    for group in FLOORS[mode]:
        datasets = [load_part(folder, mode, p) for p in group]
        out[group[0]] = {key for key, same in _repeated(datasets) if size_rule(mode, group[0], same[0].k)}
    return out


def floors(folder: str | Path, mode: str) -> dict[int, dict[str, float]]:
    """The floor per size, each size from the repeats of the part it is scored on."""
    out: dict[int, dict[str, float]] = {}
    for group in FLOORS[mode]:
        for k, v in floor_by_size([load_part(folder, mode, p) for p in group]).items():
            if size_rule(mode, group[0], k):
                out[k] = v
    return out
