#!/usr/bin/env python
"""Choose the share of inventory objects family episodes keep, on validation data:

    python scripts/choose_share.py --inventory data/linear50k --families data/fam_s0 data/fam_s0.5 ...
        --novel-val data/novel_val [--points N] [--family-points M [M ...]] [--epochs E] [--test data/test]
        [--autoencoder PATH] [--seed S] [--json]

One geo MOGAN per family folder (each collected with its --inventory-share), trained on the inventory folder and
that folder with the same budget, plus one on the inventory folder alone; each scored on the inventory folder's
validation split, the family folder's, and --novel-val (novel objects with a seed of their own, never the test
set's: python scripts/collect.py --inventory-share 0 --novel --seed S ...). Picks, by the rule in
mogan_sym/learning/share.py, the lowest novel-validation E1 among the candidates within 5 % of the best
inventory-validation E1. Several --family-points make one candidate per folder and budget (how E1 on novel
objects falls as family points are added). --test also scores every candidate on the fixed test set's novel part
and the inventory's random part, with their ratio per size (the issue's target: novel <= 1.25 x inventory); the
choice never reads them. --autoencoder gives every object feature from another autoencoder (one that measures
the crop's sizes: python scripts/train_autoencoder.py --from learned/autoencoder/model.pt --geometry --out ...).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace

from mogan_sym.cli import EXIT_CODES, run_main


def _sizes(by_size: dict) -> str:
    """E1 (dm) per scene size up to 8 objects, as ``size:E1`` pairs."""
    return " ".join(f"{k}:{v['e1_dm']:.3f}" for k, v in by_size.items() if v["e1_dm"] is not None and int(k) <= 8)


def _ratios(compare: dict) -> str:
    """novel / inventory E1 per size up to 8, where both have one."""
    return " ".join(f"{k}:{v['ratio']:.2f}" for k, v in compare.items() if int(k) <= 8 and v["ratio"] is not None)


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--inventory", required=True, help="a folder of inventory objects (its validation split is scored)")
    ap.add_argument("--families", required=True, nargs="+", help="family folders, one per share")
    ap.add_argument("--novel-val", required=True, help="novel objects for validation (never the test set)")
    ap.add_argument("--points", type=int, default=None, help="the inventory folder's first N points (default all)")
    ap.add_argument("--family-points", type=int, nargs="+", default=[None],
                    help="each family folder's first M points (default all); several: one candidate per budget")
    ap.add_argument("--epochs", type=int, default=60, help="epochs per candidate (cosine, batch 256, lr 8e-3)")
    ap.add_argument("--no-inventory-only", action="store_true", help="do not train the inventory-only reference")
    ap.add_argument("--threads", type=int, default=1, help="torch threads")
    ap.add_argument("--seed", type=int, default=42, help="every candidate's initialisation seed")
    ap.add_argument("--test", default=None, help="also score on this fixed test set (reported, never chosen on)")
    ap.add_argument("--autoencoder", default=None,
                    help="the object features' autoencoder (default the shipped one; see train_autoencoder.py --geometry)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args()
    import torch

    from mogan_sym.learning.share import candidate, choose
    from mogan_sym.models.config import TrainConfig
    from mogan_sym.models.paths import AE_PATH

    torch.set_num_threads(a.threads)
    ae = a.autoencoder or AE_PATH
    cfg = replace(TrainConfig(), batch_size=256, lr=8e-3, schedule="cosine", max_epochs=a.epochs, patience=a.epochs,
                  max_seconds=1e9, seed=a.seed)
    rows = [] if a.no_inventory_only else [candidate(a.inventory, None, a.novel_val, cfg, a.points, test=a.test,
                                                       autoencoder=ae, e1="geo")]
    rows += [candidate(a.inventory, f, a.novel_val, cfg, a.points, m, test=a.test, autoencoder=ae, e1="geo")
             for f in a.families for m in a.family_points]
    pick = choose(rows)
    if a.json:
        print(json.dumps({"candidates": rows, "chosen": pick["family"], "family_points": pick["family_points"],
                          "inventory_share": pick["inventory_share"]}))
        return 0
    for r in rows:
        print(f"{r['family'] or '(inventory only)'} share {r['inventory_share']:g}"
              + (f" (its first {r['family_points']} points)" if r["family_points"] else "")
              + f", {r['train_points']} training points, "
              f"{r['seconds']} s: point-weighted E1 inventory val {r['inventory_val_e1']:.4f}, novel val "
              f"{r['novel_val_e1']:.4f}" + (f", family val {r['family_val_e1']:.4f}" if "family_val_e1" in r else ""))
        print(f"  inventory val {_sizes(r['inventory_val'])}\n  novel val     {_sizes(r['novel_val'])}")
        if "test_novel" in r:
            print(f"  test novel    {_sizes(r['test_novel'])}\n  test inventory {_sizes(r['test_inventory'])}\n"
                  f"  ratio         {_ratios(r['test_compare'])}")
            for how in ("sank", "stacked"):  # placements that came to rest inside or around the compound, or on it
                print(f"  {how:7s} novel {_sizes(r['test_sank']['test_novel'][how])}\n"
                      f"  {how:7s} inv.  {_sizes(r['test_sank']['test_inventory'][how])}")
    print(f"chosen: {pick['family'] or '(inventory only)'} (inventory share {pick['inventory_share']:g})")
    return 0


if __name__ == "__main__":
    run_main(main)
