#!/usr/bin/env python
"""Planning speed: python scripts/bench_plan.py [--sizes 2-9] [--sets 3] [--json] [--restore]

Prints, per task and size: search seconds, expanded states/s, learned-oracle predictions/s
inside the search, and children evaluated as a share of exhaustive enumeration; then the
bridge, the raw oracle throughput and the whole solve.py command's wall time. ``--restore``
instead measures how a restored simulator state's outcome differs from a fresh replay.
"""

from __future__ import annotations

import argparse
import json

from mogan_sym.cli import EXIT_CODES, run_main, size_range


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="2-9", type=size_range, help='compound sizes, e.g. 2-9')
    ap.add_argument("--sets", type=int, default=3, help="object sets per size")
    ap.add_argument("--json", action="store_true", help='print one JSON object')
    ap.add_argument("--restore", action="store_true", help="also measure how far restoreState's warm start moves a replayed placement")
    a = ap.parse_args()
    from mogan_sym.evaluation.bench_plan import bench_plan, restore_agreement

    if a.restore:
        r = restore_agreement()
        print(json.dumps(r) if a.json else
              f"restored vs fresh ({r['samples']} placements): E3 agrees {r['e3_agreement']:.0%}, box differs by "
              f"median {r['box_diff_median_m'] * 1000:.2f} mm, max {r['box_diff_max_m'] * 1000:.2f} mm")
        return 0
    r = bench_plan(a.sizes, a.sets)
    if a.json:
        for rows in r["tasks"].values():
            for row in rows:
                row.pop("runs")
        print(json.dumps(r))
        return 0
    for task, rows in r["tasks"].items():
        print(f"{task}:  size  search s (mean/max)  expanded/s  predictions/s  children  exhaustive  share(max)")
        for row in rows:
            print(f"        {row['size']:>4}  {row['seconds_mean']:>8.3f} / {row['seconds_max']:<8.3f} "
                  f"{row['expanded_per_s']:>10.0f}  {row['predictions_per_s']:>13.0f}  {row['generated_mean']:>8.0f}  "
                  f"{row['exhaustive']:>10}  {row['share_max']:>9.2%}  {','.join(row['statuses'])}")
    b = r["bridge"]
    print(f"bridge: {b['status']} in {b['seconds']:.2f} s ({b['expanded']} expanded, {b['generated']} children)")
    o = r["oracle"]
    print(f"learned oracle alone: {o['batched_per_s']:.0f} predictions/s in batches of {o['batch']}, "
          f"{o['single_per_s']:.0f}/s one at a time")
    if "solve_command_seconds" in r:
        print(f"python scripts/solve.py domains/tallest.yaml: {r['solve_command_seconds']:.2f} s wall")
    return 0


if __name__ == "__main__":
    run_main(main)
