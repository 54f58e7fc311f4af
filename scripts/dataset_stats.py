#!/usr/bin/env python
"""Print a dataset's statistics: python scripts/dataset_stats.py data/linear [--json]"""

from __future__ import annotations

import argparse
import json

from mogan_sym.cli import EXIT_CODES, run_main
from mogan_sym.data import load_dataset
from mogan_sym.data.format import dataset_inventory
from mogan_sym.data.stats import dataset_stats


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__)
    ap.add_argument("folder", help='dataset folder')
    ap.add_argument("--json", action="store_true", help='print one JSON object')
    a = ap.parse_args()
    ds = load_dataset(a.folder)
    s = dataset_stats(ds, dataset_inventory(ds))
    if a.json:
        print(json.dumps(s))
        return 0
    steer = f", steered by {s['steer_sha256'][:12]}" if "steer_sha256" in s else ""
    print(f"{s['points']} points ({s['mode']}, policy {s['policy']}{steer}), largest compound "
          f"{s['largest_compound']}, collapse rate {s['collapse_rate']:.3f}")
    print("points per compound size: " + ", ".join(f"{k}: {v}" for k, v in s["points_per_size"].items()))
    print("standing points per size: " + ", ".join(f"{k}: {v}" for k, v in s["standing_per_size"].items()))
    print("placed object kinds: " + ", ".join(f"{k} {v:.1%}" for k, v in s["placed_kind_share"].items()))
    print("below|placed pairs (points/standing): " + ", ".join(f"{k} {v['points']}/{v['standing']}"
                                                             for k, v in s["pairs"].items()))
    return 0


if __name__ == "__main__":
    run_main(main)
