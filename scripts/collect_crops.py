#!/usr/bin/env python
"""Single-object crops for the autoencoder: python scripts/collect_crops.py --out data/crops.npz"""

from __future__ import annotations

import argparse

import numpy as np

from mogan_sym.cli import EXIT_CODES, run_main
from mogan_sym.collection.single_crops import collect_single_crops, save_single_crops
from mogan_sym.inventory import DEFAULT_INVENTORY, load_inventory


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__)
    ap.add_argument("--out", default="data/crops.npz", help='where the crops go (.npz)')
    ap.add_argument("--scenes", type=int, default=150, help="scenes of 12 objects each (default 150)")
    ap.add_argument("--seed", type=int, default=0, help='scene seed')
    ap.add_argument("--inventory", default=str(DEFAULT_INVENTORY), help='object inventory YAML')
    a = ap.parse_args()
    arrays = collect_single_crops(load_inventory(a.inventory), a.scenes, a.seed)
    arrays["seed"] = np.array(a.seed)
    arrays["scenes"] = np.array(a.scenes)
    save_single_crops(a.out, arrays)
    print(f"crops {len(arrays['crop'])} ({int(arrays['upside_down'].sum())} upside-down) -> {a.out}")
    return 0


if __name__ == "__main__":
    run_main(main)
