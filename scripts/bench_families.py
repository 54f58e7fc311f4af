#!/usr/bin/env python
"""What objects drawn from the families cost a collection: python scripts/bench_families.py [--episodes 60] [--json]

CPU seconds per point of the same episodes (seed 5) with inventory objects only and with --shares of them kept
(the rest drawn), interleaved in one process. Multiply the inventory's collection time (scripts/bench_collect.py)
by cpu_vs_inventory for a collection drawn from the families.
"""

from __future__ import annotations

import argparse
import json

from mogan_sym.cli import EXIT_CODES, run_main


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episodes", type=int, default=60, help="episodes per share (default 60)")
    ap.add_argument("--mode", default="linear", help="linear or nonlinear")
    ap.add_argument("--policy", default="random", help="exploration policy (default random)")
    ap.add_argument("--shares", default="1,0.5,0", help="inventory shares, comma-separated (1: inventory only)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args()
    from mogan_sym.collection.bench_families import draw_cost
    from mogan_sym.inventory import load_inventory

    shares = tuple(float(x) for x in a.shares.split(",") if x)
    r = draw_cost(load_inventory(), a.mode, a.episodes, shares=shares, policy=a.policy)
    if a.json:
        print(json.dumps(r))
        return 0
    for s, v in r.items():
        rel = "" if v["cpu_vs_inventory"] is None else f", x{v['cpu_vs_inventory']:.2f} the inventory's CPU per point"
        print(f"inventory share {s}: {v['points']} points, {v['cpu_s']:.1f} CPU s ({v['points_per_cpu_s']:.2f} points "
              f"per CPU s){rel}")
    return 0


if __name__ == "__main__":
    run_main(main)
