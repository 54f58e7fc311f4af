#!/usr/bin/env python
"""Single-object crops for the autoencoder: python scripts/collect_crops.py --out data/crops.npz"""

from __future__ import annotations

import argparse

import numpy as np

from mogan_sym.cli import EXIT_CODES, run_main
from mogan_sym.collection.families import Draws
from mogan_sym.collection.single_crops import collect_single_crops, save_single_crops
from mogan_sym.inventory import DEFAULT_INVENTORY, load_inventory


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__)
    ap.add_argument("--out", default="data/crops.npz", help='where the crops go (.npz)')
    ap.add_argument("--scenes", type=int, default=150, help="scenes of 12 objects each (default 150)")
    ap.add_argument("--seed", type=int, default=0, help='scene seed')
    ap.add_argument("--inventory", default=str(DEFAULT_INVENTORY), help='object inventory YAML')
    ap.add_argument("--inventory-share", type=float, default=1.0, metavar="S",
                    help="keep each object with probability S, else draw one of its kind's family instead (default 1)")
    ap.add_argument("--novel", action="store_true", help="drawn objects have none of the inventory's sizes")
    ap.add_argument("--upside-down", type=float, default=1 / 3, metavar="P",
                    help="the share of objects spawned upside-down (default 1/3)")
    a = ap.parse_args()
    if not 0 <= a.inventory_share <= 1:
        ap.error(f"--inventory-share: {a.inventory_share:g} is not in [0, 1]")
    draws = Draws(a.inventory_share, a.novel)
    arrays = collect_single_crops(load_inventory(a.inventory), a.scenes, a.seed, draws=draws,
                                  upside_down=a.upside_down)
    arrays["seed"] = np.array(a.seed)
    arrays["scenes"] = np.array(a.scenes)
    arrays["inventory_share"] = np.array(a.inventory_share)
    arrays["novel"] = np.array(a.novel)
    save_single_crops(a.out, arrays)
    print(f"crops {len(arrays['crop'])} ({int(arrays['upside_down'].sum())} upside-down) -> {a.out}")
    return 0


if __name__ == "__main__":
    run_main(main)
