#!/usr/bin/env python
"""Train every shipped model into learned/ and record its errors on the test fixtures.

python scripts/ship_models.py [--only NAME] [--mode linear|nonlinear]
(needs data/linear and data/bridge_legs from scripts/collect.py; README "Learning" has the commands)
"""

from __future__ import annotations

import argparse

from mogan_sym.cli import run_main
from mogan_sym.learn import LEARNED, record_fixture, train_and_save
from mogan_sym.models.train import TrainConfig

SHIPPED = [  # (data folder, mode folder, model, edges)
    ("data/linear", "linear", "mogan", "chain:prev"),
    ("data/linear", "linear", "mds", "chain:prev"),
    ("data/bridge_legs", "nonlinear", "mogan", "alg1_all:prev"),
    ("data/bridge_legs", "nonlinear", "mogaan", "alg1_all:prev"),
    ("data/bridge_legs", "nonlinear", "moffan", "alg1_all:prev"),
]
FIXTURES = {"linear": "tests/fixtures/linear_shard", "nonlinear": "tests/fixtures/bridge_shard"}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--only", help="train only this model name")
    ap.add_argument("--mode", help="train only this mode's models")
    a = ap.parse_args()
    for data, mode, model, edges in SHIPPED:
        if (a.only and a.only != model) or (a.mode and a.mode != mode):
            continue
        out = LEARNED / mode / model / "model.pt"
        cmd = f"python scripts/train.py --model {model} --data {data} --edges {edges} --out learned/{mode}/{model}/model.pt"
        card = train_and_save(data, model, out, edges, cfg=TrainConfig(), measure_batch1=(model == "mogan"),
                              command=cmd)
        fx = record_fixture(out, FIXTURES[mode])
        m = card["metrics"]["test"]
        print(f"{mode}/{model}: {card['parameters']} parameters, test E1 {m['e1_dm']:.3f} dm, E2 {m['e2_dm']:.3f} dm, "
              f"E3 {m['e3']:.3f}; fixture E1 {fx['e1_dm']:.3f}", flush=True)
    return 0


if __name__ == "__main__":
    run_main(main)
