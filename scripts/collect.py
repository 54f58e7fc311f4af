#!/usr/bin/env python
"""Collect exploration data: python scripts/collect.py --points 5000 --seed 0 --out data/linear

Re-running the same command after an interruption resumes; the run ends with
``dataset <N> points sha256 <hex>``.
"""

from __future__ import annotations

import argparse

from mogan_sym.cli import EXIT_CODES, RESUMES, add_backend_args, run_main, use_backend
from mogan_sym.collection.exploration import collect
from mogan_sym.collection.families import Draws
from mogan_sym.inventory import DEFAULT_INVENTORY


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=5000, help="data points to collect (default 5000)")
    ap.add_argument("--seed", type=int, default=0, help='the dataset seed (the same seed gives the same points)')
    ap.add_argument("--out", required=True, help="dataset folder (created; resumed if it exists)")
    ap.add_argument("--mode", default="linear", help="linear (one slot, upright) or nonlinear (3 slots x 2 "
                                                     "orientations, the bridge set)")
    ap.add_argument("--policy", default="random", help="random (the paper's); legs (nonlinear: every second "
                    "episode starts with two even legs at the outer slots); undo (a collapse is undone and another "
                    "object tried); steer (undo, with tries ordered by --steer-model's predicted collapse); deep (undo "
                    "that also undoes a placement that stood when nothing left stands on it: a depth-first search, "
                    "to size 13)")
    ap.add_argument("--steer-model", default=None, help="policy steer: the frozen checkpoint that orders the tries "
                                                        "(e.g. learned/linear/steer/model.pt; its hash goes in the manifest)")
    ap.add_argument("--inventory-share", type=float, default=1.0, metavar="S",
                    help="keep each object chosen from the inventory with probability S, else replace it by an object "
                         "drawn from its kind's family (the inventory's families:); default 1: inventory objects only")
    ap.add_argument("--novel", action="store_true", help="drawn objects have none of the inventory's sizes (a validation "
                                                         "folder of novel objects)")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    ap.add_argument("--inventory", default=str(DEFAULT_INVENTORY), help='object inventory YAML')
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    add_backend_args(ap)
    a = ap.parse_args()
    use_backend(a)
    if not 0 <= a.inventory_share <= 1:
        ap.error(f"--inventory-share: {a.inventory_share:g} is not in [0, 1]")
    if a.novel and a.inventory_share == 1:
        ap.error("--novel needs --inventory-share below 1 (objects drawn from the families)")
    r = collect(a.out, a.points, seed=a.seed, mode=a.mode, workers=a.workers, inventory_path=a.inventory,
                progress=not a.quiet, policy=a.policy, steer_model=a.steer_model, draws=Draws(a.inventory_share, a.novel))
    print(f"dataset {r.points} points sha256 {r.sha256}")
    return 0


if __name__ == "__main__":
    run_main(main, RESUMES)
