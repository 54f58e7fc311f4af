#!/usr/bin/env python
"""Train named model variants on the same data, split, epochs and schedule; compare them.

    python scripts/compare_models.py --data data/linear50k --points 10000 --epochs 60 \\
        [--variants paper,mogan-v1,rise,geo] [--out results/compare.json]

Prints validation and test-split E1 (dm) by size for each (choose on validation).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

from mogan_sym.cli import EXIT_CODES, run_main


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True, nargs="+", help='dataset folder(s) (scripts/collect.py --out; several '
                    'are joined, each split by its own episodes)')
    ap.add_argument("--points", type=int, default=None, help='use the first N points only')
    ap.add_argument("--epochs", type=int, default=60, help='epochs per variant (the same for all)')
    ap.add_argument("--schedule", choices=["step", "cosine"], default="cosine", help='learning-rate schedule')
    ap.add_argument("--lr", type=float, default=3e-3, help='learning rate')
    ap.add_argument("--batch-size", type=int, default=32, help='graphs per batch (a training regime: compare at equal wall time)')
    ap.add_argument("--variants", default="paper,mogan-v1,rise,geo", help='comma-separated names from mogan_sym/learning/variants.py')
    ap.add_argument("--threads", type=int, default=1, help='torch threads per training')
    ap.add_argument("--out", default="results/compare.json", help="JSON with every variant's figures")
    a = ap.parse_args()
    import torch

    from mogan_sym.learning.fit import dataset_splits
    from mogan_sym.learning.variants import VARIANTS
    from mogan_sym.models.checkpoint import load_autoencoder
    from mogan_sym.models.features import feature_dim
    from mogan_sym.models.metrics import errors_by_size
    from mogan_sym.models.paths import AE_PATH
    from mogan_sym.models.train import TrainConfig, train_model

    torch.set_num_threads(a.threads)
    ae = load_autoencoder(AE_PATH)
    names = [v for v in a.variants.split(",") if v]
    unknown = [v for v in names if v not in VARIANTS]
    if unknown:
        from mogan_sym.errors import MoganError

        raise MoganError("--variants", f"unknown {', '.join(unknown)} (known: {', '.join(VARIANTS)})")
    from mogan_sym.data import load_dataset

    edges = "chain:prev" if load_dataset(a.data[0], a.points).mode == "linear" else "alg1_all:prev"
    (train, val, test), sets, actions = dataset_splits(a.data, ae, edges, points=a.points)
    points = sum(len(d) for d in sets)
    out_path = Path(a.out)
    results = json.loads(out_path.read_text()) if out_path.exists() else {}
    for name in names:
        v = VARIANTS[name]
        cfg = replace(TrainConfig(), model=v.model, regression=v.regression, schedule=a.schedule, lr=a.lr,
                      batch_size=a.batch_size, max_epochs=a.epochs, patience=a.epochs, max_seconds=1e9)
        net, info = train_model(train, val, feature_dim(actions, ae.code_dim), cfg, progress=False, **v.options)
        regime = f"batch {a.batch_size}, lr {a.lr:g}, {a.epochs} epochs {a.schedule}"
        row = {"variant": name, "note": v.note, "regime": regime, "parameters": net.parameter_count(), "points": points,
               "epochs": info["epochs"], "seconds": round(info["seconds"], 1), "best_epoch": info["best_epoch"],
               "val": {str(k): r for k, r in errors_by_size(net, val).items()},
               "test": {str(k): r for k, r in errors_by_size(net, test).items()},
               "train": {str(k): r for k, r in errors_by_size(net, train[:: max(1, len(train) // len(val))]).items()}}
        results[f"{name}@{points}" + (f"/b{a.batch_size}e{a.epochs}" if a.batch_size != 32 else "")] = row
        out_path.parent.mkdir(parents=True, exist_ok=True)
        out_path.write_text(json.dumps(results, indent=1))
        fmt = lambda t: " ".join(f"{k}:{r['e1_dm']:.3f}" for k, r in t.items() if r["e1_dm"] is not None and int(k) <= 8)
        print(f"{name} [{regime}] ({row['parameters']} params, {row['epochs']} epochs, {row['seconds']} s)\n"
              f"  val   {fmt(row['val'])}\n  test  {fmt(row['test'])}\n  train {fmt(row['train'])}", flush=True)
    return 0


if __name__ == "__main__":
    run_main(main)
