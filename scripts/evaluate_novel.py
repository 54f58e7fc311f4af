#!/usr/bin/env python
"""Objects no model was trained on: python scripts/evaluate_novel.py [--test data/test] [--json]
(or one checkpoint of your own: --model PATH [--mode linear|nonlinear] [--ae ITS_AUTOENCODER])

Every shipped model on the fixed test set's novel part (objects drawn from the inventory's families, none of
the inventory's sizes) beside the inventory's random part, by size: E1 and the ratio against the target
(novel E1 <= 1.25 x the inventory's at every size 1-8), E3; and, for each ensemble, how well its E1 spread
separates novel from inventory predictions (AUROC per size and pooled over the sizes where the novel E1 is the
larger; target >= 0.8); and E1 apart for the placements that sank into or around the compound and those that
stacked on its top (mogan_sym/learning/novel.py, sank). Collect the parts with
python scripts/collect_testset.py --parts novel.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from mogan_sym.cli import EXIT_CODES, run_main


def _f(v, digits: int = 3) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def _report(path: Path, label: str, test: str, folder: str, ae, lines: list[str]) -> dict:
    """Score one checkpoint (its ensemble, where it has one) and append its lines; returns its record."""
    from mogan_sym.learning.novel import TARGET_AUROC, TARGET_RATIO, compare_split, spread_separation
    from mogan_sym.models.ensemble import ENSEMBLE_DIR

    ens = (path.parent / ENSEMBLE_DIR).is_dir()
    split = compare_split(path, test, folder, ae=ae)
    rows = split["all"]
    rec: dict = {"by_size": {str(k): v for k, v in rows.items()},
                 **{how: {str(k): v for k, v in split[how].items()} for how in ("sank", "stacked")}}
    lines.append(f"{label}{' (ensemble)' if ens else ''}: size, E1 novel / inventory (dm), ratio [its 95 % "
                 f"interval] (target <= {TARGET_RATIO}), E3 novel / inventory, placements novel / inventory")
    for k, r in rows.items():
        ok = "" if r["ratio"] is None or k > 8 else ("  ok" if r["ratio"] <= TARGET_RATIO else "  MISSED")
        ci = r.get("ratio_ci")
        if ci and k <= 8 and ci[0] > TARGET_RATIO:
            ok += ", the target below the interval"
        elif ci and k <= 8 and ci[1] < TARGET_RATIO:
            ok += ", the whole interval under the target"
        ci_text = f" [{ci[0]:.2f}-{ci[1]:.2f}]" if ci else ""
        lines.append(f"  {k:>2}  {_f(r['e1_novel_dm'])} / {_f(r['e1_inventory_dm'])}  x{_f(r['ratio'], 2)}"
                     f"{ci_text}{ok}  "
                     f"{_f(r['e3_novel'])} / {_f(r['e3_inventory'])}  {r['n_novel']} / {r['n_inventory']}")
    for how in ("sank", "stacked"):
        lines.append(f"  E1 novel / inventory (dm) of the placements that {how}: " + "; ".join(
            f"{k}: {_f(r['e1_novel_dm'])} / {_f(r['e1_inventory_dm'])} ({r['n_novel']} / {r['n_inventory']})"
            for k, r in split[how].items() if k <= 8))
    if ens:
        sep = spread_separation(path, test, folder, ae=ae)
        rec["spread"] = {**sep, "by_size": {str(k): v for k, v in sep["by_size"].items()}}
        w = sep["where_worse"]
        lines.append("  E1 spread (dm) novel / inventory and its AUROC per placement / node: " + "; ".join(
            f"{k}: {_f(r['spread_novel_dm'])} / {_f(r['spread_inventory_dm'])} {_f(r['auroc_placement'], 2)} / "
            f"{_f(r['auroc_node'], 2)}" for k, r in sep["by_size"].items()))
        lines.append(f"  pooled over the sizes where novel E1 is larger ({', '.join(map(str, w['sizes'])) or 'none'}): "
                     f"AUROC {_f(w['auroc_placement'], 3)} per placement, {_f(w['auroc_node'], 3)} per node "
                     f"(target >= {TARGET_AUROC}); spread-error Spearman {_f(sep['spread_error_spearman'], 3)}")
    return rec


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--test", default="data/test", help="the fixed test sets (scripts/collect_testset.py)")
    ap.add_argument("--model", default=None, help="score this checkpoint instead of the shipped models")
    ap.add_argument("--mode", choices=("linear", "nonlinear"), default="linear", help="--model's mode")
    ap.add_argument("--ae", default=None, help="the autoencoder --model was trained on (default: the shipped one)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args()
    from mogan_sym.errors import DatasetError
    from mogan_sym.learning.novel import PANELS, has_part
    from mogan_sym.models.checkpoint import load_autoencoder
    from mogan_sym.models.paths import AE_PATH, LEARNED

    ae = load_autoencoder(a.ae or AE_PATH)
    out: dict = {}
    lines: list[str] = []
    if a.model is not None:
        if not has_part(a.test, a.mode):
            raise DatasetError(f"{a.test}/{a.mode}", "no novel part (python scripts/collect_testset.py --parts novel)")
        out[a.mode] = {a.model: _report(Path(a.model), f"{a.mode} {a.model}", a.test, a.mode, ae, lines)}
    else:
        for panel, (folder, models) in PANELS.items():
            if not has_part(a.test, folder):
                lines.append(f"{panel}: no novel part in {a.test}/{folder} (python scripts/collect_testset.py --parts novel)")
                continue
            for m in models:
                out.setdefault(panel, {})[m] = _report(LEARNED / folder / m / "model.pt", f"{panel} {m}", a.test, folder,
                                                       ae, lines)
    print(json.dumps(out) if a.json else "\n".join(lines))
    return 0


if __name__ == "__main__":
    run_main(main)
