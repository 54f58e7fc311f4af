#!/usr/bin/env python
"""Objects no model was trained on: python scripts/evaluate_novel.py [--test data/test] [--json]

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

from mogan_sym.cli import EXIT_CODES, run_main


def _f(v, digits: int = 3) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--test", default="data/test", help="the fixed test sets (scripts/collect_testset.py)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args()
    from mogan_sym.learning.novel import PANELS, TARGET_AUROC, TARGET_RATIO, compare_split, has_part, spread_separation
    from mogan_sym.models.ensemble import ENSEMBLE_DIR
    from mogan_sym.models.paths import LEARNED

    out: dict = {}
    lines = []
    for panel, (folder, models) in PANELS.items():
        if not has_part(a.test, folder):
            lines.append(f"{panel}: no novel part in {a.test}/{folder} (python scripts/collect_testset.py --parts novel)")
            continue
        for m in models:
            path = LEARNED / folder / m / "model.pt"
            ens = (path.parent / ENSEMBLE_DIR).is_dir()
            split = compare_split(path, a.test, folder)
            rows = split["all"]
            rec: dict = {"by_size": {str(k): v for k, v in rows.items()},
                         **{how: {str(k): v for k, v in split[how].items()} for how in ("sank", "stacked")}}
            lines.append(f"{panel} {m}{' (ensemble)' if ens else ''}: size, E1 novel / inventory (dm), ratio "
                         f"(target <= {TARGET_RATIO}), E3 novel / inventory, placements novel / inventory")
            for k, r in rows.items():
                ok = "" if r["ratio"] is None or k > 8 else ("  ok" if r["ratio"] <= TARGET_RATIO else "  MISSED")
                lines.append(f"  {k:>2}  {_f(r['e1_novel_dm'])} / {_f(r['e1_inventory_dm'])}  x{_f(r['ratio'], 2)}{ok}  "
                             f"{_f(r['e3_novel'])} / {_f(r['e3_inventory'])}  {r['n_novel']} / {r['n_inventory']}")
            for how in ("sank", "stacked"):
                lines.append(f"  E1 novel / inventory (dm) of the placements that {how}: " + "; ".join(
                    f"{k}: {_f(r['e1_novel_dm'])} / {_f(r['e1_inventory_dm'])} ({r['n_novel']} / {r['n_inventory']})"
                    for k, r in split[how].items() if k <= 8))
            if ens:
                sep = spread_separation(path, a.test, folder)
                rec["spread"] = {**sep, "by_size": {str(k): v for k, v in sep["by_size"].items()}}
                w = sep["where_worse"]
                lines.append("  E1 spread (dm) novel / inventory and its AUROC per placement / node: " + "; ".join(
                    f"{k}: {_f(r['spread_novel_dm'])} / {_f(r['spread_inventory_dm'])} {_f(r['auroc_placement'], 2)} / "
                    f"{_f(r['auroc_node'], 2)}" for k, r in sep["by_size"].items()))
                lines.append(f"  pooled over the sizes where novel E1 is larger ({', '.join(map(str, w['sizes'])) or 'none'}): "
                             f"AUROC {_f(w['auroc_placement'], 3)} per placement, {_f(w['auroc_node'], 3)} per node "
                             f"(target >= {TARGET_AUROC}); spread-error Spearman {_f(sep['spread_error_spearman'], 3)}")
            out.setdefault(panel, {})[m] = rec
    print(json.dumps(out) if a.json else "\n".join(lines))
    return 0


if __name__ == "__main__":
    run_main(main)
