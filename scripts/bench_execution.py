#!/usr/bin/env python
"""The same plans executed by drop and by the arm: the share of the drop's successes the arm keeps
under the same noise draw (every arm failure classified), the model's E1 drift on the arm's
placements against the drop's own noise, and what a pick-and-place costs.

    python scripts/bench_execution.py [--sizes 2-5] [--configs 10] [--seed 0] [--models mogan]
        [--cache data/cache/draws] [--json] [--out results/arm_vs_drop.json]

The paper protocol's 240 tasks (sizes 2-5, 10 sets, six tasks) planned once; each distinct plan
dropped under noise seeds 1000 and 1001 and executed by arm under 1000 (the same release noise as
the drop's), judged by the one-draw protocol. Writes the whole result (every task's row included)
to --out.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from mogan_sym.cli import EXIT_CODES, run_main, size_range


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], epilog=EXIT_CODES,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=size_range, default=(2, 3, 4, 5), help="compound sizes (default 2-5)")
    ap.add_argument("--configs", type=int, default=10, help="object sets per size (default 10)")
    ap.add_argument("--seed", type=int, default=0, help="the protocol's seed (sets, tasks, search noise)")
    ap.add_argument("--models", default="mogan", help="comma-separated models that plan (default mogan)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--cache", default="data/cache/draws", help="a folder keeping the sets' enumerations; 'none'")
    ap.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    ap.add_argument("--out", default="results/arm_vs_drop.json", help="where to write the whole result (JSON)")
    a = ap.parse_args()
    if a.configs < 1:
        ap.error(f"--configs: {a.configs} must be at least 1")
    from mogan_sym.evaluation.by_arm import ArmVsDrop, run_arm_vs_drop, text

    r = run_arm_vs_drop(ArmVsDrop(tuple(m for m in a.models.split(",") if m), tuple(a.sizes), a.configs, a.seed,
                                  workers=a.workers, cache=None if a.cache == "none" else Path(a.cache)))
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(r, default=str))
    if a.json:
        print(json.dumps({k: v for k, v in r.items() if k != "plans"}, default=str))
    else:
        print(text(r))
    return 0


if __name__ == "__main__":
    run_main(main)
