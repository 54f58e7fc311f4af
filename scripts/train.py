#!/usr/bin/env python
"""Train an effect model: python scripts/train.py --model mogan|mds|mogaan|moffan --data data/linear"""

from __future__ import annotations

import argparse
from dataclasses import replace

from mogan_sym.cli import run_main
from mogan_sym.learn import AE_PATH, train_and_save
from mogan_sym.models.registry import MODELS
from mogan_sym.models.train import TrainConfig


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--model", choices=sorted(MODELS), default="mogan")
    ap.add_argument("--data", required=True, help="dataset folder (scripts/collect.py --out)")
    ap.add_argument("--out", help="checkpoint path (default learned/<mode>/<model>/model.pt)")
    ap.add_argument("--edges", default=None, help="edge rule <chain|alg1|alg1_all>:<prev|next|both> "
                                                   "(default chain:prev linear, alg1_all:prev nonlinear)")
    ap.add_argument("--ae", default=str(AE_PATH))
    ap.add_argument("--batch-size", type=int, default=TrainConfig.batch_size)
    ap.add_argument("--lr", type=float, default=TrainConfig.lr)
    ap.add_argument("--max-epochs", type=int, default=TrainConfig.max_epochs)
    ap.add_argument("--max-seconds", type=float, default=TrainConfig.max_seconds)
    ap.add_argument("--seed", type=int, default=TrainConfig.seed)
    ap.add_argument("--regression", choices=["l1", "mse"], default=TrainConfig.regression,
                    help="E1/E2 loss beside the sign loss (default l1; the paper used mse)")
    ap.add_argument("--measure-batch1", action="store_true", help="also time an epoch at batch size 1")
    a = ap.parse_args()
    from mogan_sym.data import load_dataset

    mode = load_dataset(a.data).mode
    edges = a.edges or ("chain:prev" if mode == "linear" else "alg1_all:prev")
    out = a.out or f"learned/{mode}/{a.model}/model.pt"
    cfg = replace(TrainConfig(), batch_size=a.batch_size, lr=a.lr, max_epochs=a.max_epochs,
                  max_seconds=a.max_seconds, seed=a.seed, regression=a.regression)
    card = train_and_save(a.data, a.model, out, edges, a.ae, cfg, measure_batch1=a.measure_batch1)
    t, m = card["train"], card["metrics"]["test"]
    print(f"{a.model} ({card['parameters']} parameters, edges {edges}): {t['epochs']} epochs in {t['seconds']:.0f} s, "
          f"test E1 {m['e1_dm']:.4f} dm, E2 {m['e2_dm']:.4f} dm, E3 {m['e3']:.4f} -> {out}")
    if "speedup_per_epoch_vs_batch1" in t:
        print(f"epoch: {t['seconds_per_epoch']:.2f} s at batch {a.batch_size}, {t['batch1_seconds_per_epoch']:.1f} s "
              f"at batch 1 (x{t['speedup_per_epoch_vs_batch1']:.1f})")
    return 0


if __name__ == "__main__":
    run_main(main)
