#!/usr/bin/env python
"""E1 by size on the fixed test set against the number of training points.

    python scripts/learning_curve.py --data data/linear50k --points 5000,10000,20000,50000 \\
        [--epochs 60] [--test data/test] [--out results/learning_curve]

Each size trains the shipped MOGAN configuration on the first N points (same epochs and schedule)
into <out>/mogan_<N>/model.pt (kept: a finished size is not retrained), then scores it; the size
the shipped MOGAN was trained on (that folder alone, all of it) is the shipped checkpoint itself.
Writes <out>.json and <out>.png and prints the table.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

from mogan_sym.cli import EXIT_CODES, run_main


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True, help='dataset folder')
    ap.add_argument("--points", default="5000,10000,20000,50000", help='comma-separated training sizes')
    ap.add_argument("--epochs", type=int, default=None, help="default: the shipped MOGAN's")
    ap.add_argument("--test", default="data/test", help='the fixed test sets (scripts/collect_testset.py)')
    ap.add_argument("--out", default="results/learning_curve", help='folder for the table, plot and models')
    a = ap.parse_args()
    from mogan_sym.evaluation.prediction import TestGraphs, score
    from mogan_sym.evaluation.prediction_report import plot_curve
    from mogan_sym.learning.fit import train_and_save
    from mogan_sym.learning.shipped import SHIPPED_LINEAR_MOGAN
    from mogan_sym.models.checkpoint import card_path
    from mogan_sym.models.paths import LEARNED

    base = Path(a.out)
    ship = SHIPPED_LINEAR_MOGAN
    cfg = ship.config if a.epochs is None else replace(ship.config, max_epochs=a.epochs)
    tg = TestGraphs("linear", a.test)
    rows: dict[str, dict] = {}
    shipped = LEARNED / "linear" / "mogan" / "model.pt"
    card = json.loads(card_path(shipped).read_text()) if card_path(shipped).exists() else {"data": {}}
    for n in [int(p) for p in a.points.split(",") if p]:
        path = base / f"mogan_{n}" / "model.pt"
        if (a.epochs is None and card["data"].get("points") == n and not card["data"].get("more")
                and Path(card["data"].get("folder", "")).resolve() == Path(a.data).resolve()):
            path = shipped
        elif not (path.exists() and path.with_name("card.json").exists()):
            train_and_save(a.data, "mogan", path, ship.edges, cfg=cfg, points=n, progress=False,
                           command=f"python scripts/learning_curve.py --data {a.data} --points {n}", **ship.options)
        rows[str(n)] = score(path, tg)["table"]
        print(f"{n:>6} points: " + " ".join(f"{k}:{v['e1_dm']:.3f}" for k, v in rows[str(n)].items()
                                           if v["e1_dm"] is not None), flush=True)
    base.parent.mkdir(parents=True, exist_ok=True)
    Path(f"{base}.json").write_text(json.dumps(rows, indent=1))
    plot_curve(f"{base}.png", rows)
    print(f"wrote {base}.json and {base}.png")
    return 0


if __name__ == "__main__":
    run_main(main)
