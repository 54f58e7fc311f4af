"""What drawing objects from the families costs a collection: CPU seconds per point of the same episodes with
inventory objects only and with a share of them drawn (one process, episodes interleaved, so that a machine
shared with other jobs slows every share alike)."""

from __future__ import annotations

import time
from collections.abc import Sequence

from mogan_sym.collection.exploration import run_episode
from mogan_sym.collection.families import Draws
from mogan_sym.inventory import Inventory


def draw_cost(inventory: Inventory, mode: str = "linear", episodes: int = 60, seed: int = 5,
              shares: Sequence[float] = (1.0, 0.5, 0.0), policy: str = "random") -> dict[str, dict[str, float | None]]:
    """{share: {points, cpu_s, points_per_cpu_s, cpu_vs_inventory}} over episodes 1..``episodes`` of ``seed``."""
    run_episode(inventory, mode, seed, 0, policy)  # imports and first-use costs out of the figures
    acc = {s: [0, 0.0] for s in shares}
    for e in range(1, episodes + 1):
        for s in shares:
            t = time.process_time()
            acc[s][0] += len(run_episode(inventory, mode, seed, e, policy, draws=Draws(s)).points["pt_k"])
            acc[s][1] += time.process_time() - t
    base = acc[1.0][1] / acc[1.0][0] if 1.0 in acc and acc[1.0][0] else None
    return {f"{s:g}": {"points": n, "cpu_s": round(c, 2), "points_per_cpu_s": round(n / c, 3),
                       "cpu_vs_inventory": None if base is None else round(c / n / base, 3)} for s, (n, c) in acc.items()}
