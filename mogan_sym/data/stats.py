"""Dataset statistics: points per compound size, collapse rate, share of each object kind."""

from __future__ import annotations

from collections import Counter

from mogan_sym.data.format import Dataset
from mogan_sym.inventory import Inventory


def dataset_stats(ds: Dataset, inventory: Inventory) -> dict:
    """Counts of a dataset, as one JSON-able dict."""
    sizes: Counter[int] = Counter()
    kinds: Counter[str] = Counter()
    collapses = 0
    for p in ds:
        sizes[p.k] += 1
        kinds[inventory.instance(p.new).kind] += 1
        collapses += p.e3
    n = len(ds)
    return {
        "points": n,
        "mode": ds.mode,
        "points_per_size": {str(k): sizes[k] for k in sorted(sizes)},
        "largest_compound": max(sizes) if sizes else 0,
        "collapse_rate": collapses / n if n else 0.0,
        "placed_kind_share": {k: kinds[k] / n for k in sorted(kinds)},
    }
