#!/usr/bin/env python
"""Train every shipped model into learned/ and record its errors on the fixed test set and on
the test fixtures; plot each one's train/validation E1 per size against epochs into results/.

python scripts/ship_models.py [--only NAME] [--mode linear|nonlinear] [--test data/test] [--member SEED] [--families]
(needs the data folders of mogan_sym/learning/shipped.py; docs/method.md, "The shipped datasets", has the commands)

``--member SEED`` trains an ensemble member instead: the same data, split and configuration with
initialisation seed SEED, into learned/<mode>/<model>/ensemble/sSEED/ (then scripts/calibrate.py).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from mogan_sym.cli import EXIT_CODES, run_main

FIXTURES = {"linear": "tests/fixtures/linear_shard", "nonlinear": "tests/fixtures/bridge_shard"}


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", help="train only this model name")
    ap.add_argument("--mode", help="train only this mode's models")
    ap.add_argument("--test", default="data/test", help="the fixed test sets (scripts/collect_testset.py)")
    ap.add_argument("--results", default="results", help="where the training-curve plots go")
    ap.add_argument("--score-only", action="store_true",
                    help="train nothing: record the test-set and fixture errors of the checkpoints in their cards")
    ap.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's own)")
    ap.add_argument("--families", action="store_true",
                    help="train on each mode's family folder too (mogan_sym/learning/shipped.py FAMILY_DATA)")
    ap.add_argument("--member", type=int, default=None, metavar="SEED",
                    help="train an ensemble member with this seed (into <model>/ensemble/sSEED/)")
    a = ap.parse_args()
    if a.threads:
        import torch

        torch.set_num_threads(a.threads)
    from mogan_sym.evaluation.prediction_report import plot_training
    from mogan_sym.learning.fit import record_fixture, record_testset, train_and_save
    from mogan_sym.learning.shipped import SHIPPED, with_families
    from mogan_sym.models.paths import LEARNED

    for s in SHIPPED:
        if (a.only and a.only != s.model) or (a.mode and a.mode != s.mode):
            continue
        if a.families:
            s = with_families(s)
        if a.member is not None:
            s = s.member(a.member)
        out = LEARNED / s.out
        test = a.test if Path(a.test, s.mode).is_dir() else None
        if a.score_only:
            fx = record_fixture(out, FIXTURES[s.mode])
            if test:
                record_testset(out, test)
            print(f"{s.mode}/{s.model}: fixture E1 {fx['e1_dm']:.3f}" + (" (+ test set)" if test else ""))
            continue
        card = train_and_save(s.folders, s.model, out, s.edges, cfg=s.config, command=s.command(), **s.options)
        fx = record_fixture(out, FIXTURES[s.mode])
        if a.member is None:
            plot_training(Path(a.results) / f"training_{s.mode}_{s.model}.png", card["train"]["curve"])
        if test:  # last: an unfinished test set is one line, and the checkpoint is already saved
            record_testset(out, test)
        m = card["metrics"]["test"]
        print(f"{s.mode}/{s.model}: {card['parameters']} parameters, {card['train']['seconds']:.0f} s, test E1 "
              f"{m['e1_dm']:.3f} dm, E2 {m['e2_dm']:.3f} dm, E3 {m['e3']:.3f}; fixture E1 {fx['e1_dm']:.3f}", flush=True)
    return 0


if __name__ == "__main__":
    run_main(main)
