"""Collection speed: placements per second on 1 and 2 workers, and the wall time for 5000 points."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from mogan_sym.collection.exploration import collect
from mogan_sym.data import load_dataset


def _placements(folder: Path) -> int:
    """Placements simulated for a dataset folder, k = 0 placements included (one per episode)."""
    ds = load_dataset(folder)
    episodes = {p.episode for p in ds}
    return len(ds) + len(episodes)


def bench_collect(points: int = 1500, full: int = 5000, seed: int = 0) -> dict[str, float]:
    """Time ``points`` points on 1 and on 2 workers and ``full`` points on 2 workers."""
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for workers, key in ((1, "per_s_1_worker"), (2, "per_s_2_workers")):
            folder = Path(tmp) / f"w{workers}"
            t = time.perf_counter()
            collect(folder, points, seed=seed, workers=workers, progress=False)
            out[key] = _placements(folder) / (time.perf_counter() - t)
        t = time.perf_counter()
        collect(Path(tmp) / "full", full, seed=seed, workers=2, progress=False)
        out["seconds_5000" if full == 5000 else f"seconds_{full}"] = time.perf_counter() - t
    out["speedup_2_workers"] = out["per_s_2_workers"] / out["per_s_1_worker"]
    return out
