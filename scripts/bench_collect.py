#!/usr/bin/env python
"""Collection speed: python scripts/bench_collect.py [--json] [--points 600] [--full 5000]"""

from __future__ import annotations

import argparse
import json

from mogan_sym.cli import EXIT_CODES, run_main
from mogan_sym.evaluation.bench_collect import bench_collect


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__)
    ap.add_argument("--points", type=int, default=1500, help="points for the 1- and 2-worker rates")
    ap.add_argument("--full", type=int, default=5000, help="points for the wall-time run (2 workers)")
    ap.add_argument("--json", action="store_true", help='print one JSON object')
    a = ap.parse_args()
    r = bench_collect(a.points, a.full)
    if a.json:
        print(json.dumps(r))
    else:
        print(f"placements/s: 1 worker {r['per_s_1_worker']:.1f}, 2 workers {r['per_s_2_workers']:.1f} "
              f"(x{r['speedup_2_workers']:.2f})")
        for k, v in r.items():
            if k.startswith("seconds_"):
                print(f"{k.split('_')[1]} points on 2 workers: {v:.0f} s")
    return 0


if __name__ == "__main__":
    run_main(main)
