#!/usr/bin/env python
"""Fit an ensemble's calibration on validation data and write it to <folder>/ensemble/card.json.

    python scripts/calibrate.py --model learned/linear/mogan/model.pt [--test-set data/test]

The ensemble is the checkpoint and the members in its ``ensemble/`` folder (trained with
``scripts/train.py --seed N --out <folder>/ensemble/sN/model.pt``: every seed shares the episode
split). On the validation split of the checkpoint's own dataset (never its test split, never the
fixed test set) it fits a Platt scaling of the mean collapse probability and the factor that makes
the members' E1 spread cover 90 % of the errors; the card records both, the members, and the
calibration before and after on validation and on the fixed test set (E3 ECE in 10 equal-width
bins with their counts, Brier, E1 interval coverage).
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

from mogan_sym.cli import EXIT_CODES, run_main


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 epilog=__doc__.split("\n\n", 1)[1] + "\n\n" + EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", required=True, help="the ensemble's first member (its ensemble/ folder holds the rest)")
    ap.add_argument("--data", default=None, nargs="+", help="dataset folder(s) (default: the ones in the model's card)")
    ap.add_argument("--test-set", default="data/test", help="fixed test set to report on (scripts/collect_testset.py; "
                    "'none': fit and report on validation only)")
    ap.add_argument("--level", type=float, default=0.9, help="E1 interval level the spread is widened to cover")
    a = ap.parse_args()

    from mogan_sym.evaluation.prediction import TestGraphs, calibration
    from mogan_sym.learning.fit import card_splits, fitting_ensemble
    from mogan_sym.models import calibration as cal
    from mogan_sym.models.checkpoint import read_card
    from mogan_sym.models.ensemble import ENSEMBLE_DIR, noise_path, noise_sha256
    from mogan_sym.models.metrics import node_errors

    model = Path(a.model)
    ens, meta, card, ae = fitting_ensemble(model)
    ens.platt, ens.e1_scale = (1.0, 0.0), 1.0  # fit on the raw ensemble
    split_seed = card["train"]["config"].get("split_seed", 42)
    (_, val, _), sets, data = card_splits(model, card, ae, meta["edges"], a.data)
    err = node_errors(ens, val)
    platt = cal.fit_platt(err.p3, err.e3)
    scale = cal.fit_e1_scale(err.e1_ratio[~err.collapsed], a.level)
    val_raw = calibration(err)
    report = a.test_set != "none"
    if report:
        graphs, _ = TestGraphs(card["data"]["mode"], a.test_set, ae).graphs(meta["edges"])
        test_raw = calibration(node_errors(ens, graphs))
    ens.platt, ens.e1_scale = platt, scale
    val_cal = calibration(node_errors(ens, val))
    test_cal = calibration(node_errors(ens, graphs)) if report else None
    members = []
    for p in meta["members"]:
        c = read_card(p)
        members.append({"path": str(Path(p).relative_to(model.parent)), "seed": c["train"]["config"]["seed"],
                        "val_loss": c["train"]["val_loss"]})
    out = {"members": members,
           "calibration": {"platt": list(platt), "e1_scale": scale, "e1_level": a.level,
                           "noise_sha256": noise_sha256(noise_path(model)),
                           "fitted_on": {"data": [str(f) for f in data], "sha256": [d.sha256() for d in sets],
                                         "split": "val", "split_seed": split_seed, "placements": len(val)}},
           "metrics": {"val": {"raw": val_raw, "calibrated": val_cal},
                       **({"testset": {"folder": str(a.test_set), "raw": test_raw, "calibrated": test_cal}}
                          if report else {})},
           "parameters": ens.parameter_count(),
           "command": "python " + " ".join(shlex.quote(x) for x in sys.argv)}
    path = model.parent / ENSEMBLE_DIR / "card.json"
    path.write_text(json.dumps(out, indent=1, sort_keys=True) + "\n")
    for name, before, after in (("validation", val_raw, val_cal),
                                *((("fixed test set", test_raw, test_cal),) if report else ())):
        cov = lambda c: " ".join(f"{k}:{v:.3f}" for k, v in c.get("e1_coverage", {}).items())  # noqa: E731
        print(f"{name}: E3 ECE {before['e3']['ece']:.4f} -> {after['e3']['ece']:.4f}, Brier "
              f"{before['e3']['brier']:.4f} -> {after['e3']['brier']:.4f}; E1 coverage {cov(before)} -> {cov(after)}")
    print(f"{len(members)} members; Platt a={platt[0]:.3f} b={platt[1]:.3f}, E1 spread x{scale:.3f} -> {path}")
    return 0


if __name__ == "__main__":
    run_main(main)
