#!/usr/bin/env python
"""Evaluate shipped models: python scripts/evaluate.py prediction [--json] [--plot results/prediction.png]

``prediction`` prints the test error per tower size (the paper's Table IV layout) of the shipped
linear MOGAN and MDS side by side, and the nonlinear MOGAN / MOGAAN / MOFFAN table. The test
episodes are those of each model's own split of the dataset its card names; the dataset is
collected first (resumably) where it is not on disk yet.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from mogan_sym.cli import run_main
from mogan_sym.collect import collect
from mogan_sym.errors import MoganError
from mogan_sym.learn import LEARNED, prediction_table
from mogan_sym.models.checkpoint import card_path
from mogan_sym.report import plot_tables, table_text

PANELS = {"linear": ("mogan", "mds"), "bridge": ("mogan", "mogaan", "moffan")}
FOLDER = {"linear": "linear", "bridge": "nonlinear"}


def _ensure_data(card_path: Path) -> str:
    try:
        card = json.loads(card_path.read_text())
        d = card["data"]
    except (OSError, json.JSONDecodeError, KeyError) as e:
        raise MoganError(str(card_path), f"unreadable model card ({e})") from None
    collect(d["folder"], int(d["points"]), seed=int(d["seed"]), mode=d["mode"], progress=True,
            policy=d.get("policy", "random"))
    return d["folder"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["prediction"])
    ap.add_argument("--json", action="store_true", help="print one JSON object keyed by panel/model/size")
    ap.add_argument("--plot", default="results/prediction.png")
    ap.add_argument("--learned", default=str(LEARNED))
    a = ap.parse_args()
    learned = Path(a.learned)
    result: dict[str, dict] = {}
    for panel, models in PANELS.items():
        paths = [learned / FOLDER[panel] / m / "model.pt" for m in models]
        data = _ensure_data(card_path(paths[0]))
        result[panel] = prediction_table(data, paths)
    if a.json:
        out = {"linear": {}, "bridge": {}}
        for panel, tables in result.items():
            out[panel] = {m: {str(k): v for k, v in t.items()} for m, t in tables.items()}
        # keyed by model, then tower size; the linear models at the top level, as the table's layout
        print(json.dumps({**out["linear"], "bridge": out["bridge"]}))
    else:
        print(table_text("Linear towers: test error by tower size (E1, E2 in dm; E3 collapse probability)",
                         result["linear"], paper=True))
        print()
        print(table_text("Bridge set (3 slots x 2 orientations): test error by compound size", result["bridge"]))
    if a.plot:
        plot_tables(a.plot, result)
        if not a.json:
            print(f"plot -> {a.plot}")
    return 0


if __name__ == "__main__":
    run_main(main)
