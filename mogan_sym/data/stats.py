"""Dataset statistics: points (and standing points) per compound size, collapse rate, share of each object kind, and
coverage: points per (object below, object placed) kind pair and per size."""

from __future__ import annotations

from collections import Counter

from mogan_sym.data.format import Dataset
from mogan_sym.inventory import Inventory


def dataset_stats(ds: Dataset, inventory: Inventory) -> dict:
    """Counts of a dataset, as one JSON-able dict."""
    sizes: Counter[int] = Counter()
    stood: Counter[int] = Counter()
    kinds: Counter[str] = Counter()
    pairs: Counter[str] = Counter()
    standing: Counter[str] = Counter()
    collapses = 0
    for p in ds:
        sizes[p.k] += 1
        stood[p.k] += not p.e3
        # a folder drawn from the families records kinds (its drawn objects are not the inventory's)
        kind = p.new_kind or inventory.instance(p.new).kind
        kinds[kind] += 1
        pair = f"{p.kinds[-1] if p.kinds else inventory.instance(p.names[-1]).kind}|{kind}"
        pairs[pair] += 1
        standing[pair] += not p.e3
        collapses += p.e3
    n = len(ds)
    return {
        "points": n,
        "mode": ds.mode,
        "policy": ds.manifest.get("policy", "random"),
        **({"steer_sha256": ds.manifest["steer_sha256"]} if "steer_sha256" in ds.manifest else {}),
        "points_per_size": {str(k): sizes[k] for k in sorted(sizes)},
        # E1 and E2 are learned from the placements that stood
        "standing_per_size": {str(k): stood[k] for k in sorted(sizes)},
        "largest_compound": max(sizes) if sizes else 0,
        "collapse_rate": collapses / n if n else 0.0,
        "placed_kind_share": {k: kinds[k] / n for k in sorted(kinds)},
        # (kind of the object placed on, kind placed): points, and how many of them stood
        "pairs": {k: {"points": pairs[k], "standing": standing[k]} for k in sorted(pairs)},
    }
