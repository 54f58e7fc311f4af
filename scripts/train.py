#!/usr/bin/env python
"""Train an effect model: python scripts/train.py --model mogan|mds|mogaan|moffan --data data/linear

MOGAN's architecture options (docs/learning.md, "The models", has what each measured): ``--e1 rise`` (the
telescoped rise), ``--e1 geo`` (each node's place below the top), ``--layers N``, ``--no-embed``;
``--paper`` is the paper's configuration (2 GCN layers, no residual embedding, MSE, step decay).
"""

from __future__ import annotations

import argparse
from dataclasses import replace

from mogan_sym.cli import EXIT_CODES, run_main
from mogan_sym.models.config import MODEL_NAMES, TrainConfig
from mogan_sym.models.paths import AE_PATH


def _widths(text: str) -> tuple[int, int]:
    """``--decoder``: two positive layer widths, e.g. 192,96."""
    try:
        widths = tuple(int(w) for w in text.split(","))
    except ValueError:
        widths = ()
    if len(widths) != 2 or min(widths) < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: two positive widths, e.g. 192,96")
    return widths  # type: ignore[return-value]


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", choices=sorted(MODEL_NAMES), default="mogan", help='model kind')
    ap.add_argument("--data", required=True, nargs="+", help="dataset folder(s) (scripts/collect.py --out); "
                    "several are joined, each split by its own episodes")
    ap.add_argument("--points", type=int, default=None, help="train on the first folder's first N points only "
                                                             "(default all)")
    ap.add_argument("--out", help="checkpoint path (default learned/<mode>/<model>/model.pt)")
    ap.add_argument("--edges", default=None, help="edge rule <chain|alg1|alg1_all>:<prev|next|both> "
                                                   "(default chain:prev linear, alg1_all:prev nonlinear)")
    ap.add_argument("--test-set", default=None, help="also score on this fixed test set (scripts/collect_testset.py)")
    ap.add_argument("--ae", default=str(AE_PATH), help='the autoencoder that makes node features')
    ap.add_argument("--batch-size", type=int, default=TrainConfig.batch_size, help='graphs per batch')
    ap.add_argument("--lr", type=float, default=TrainConfig.lr, help='learning rate')
    ap.add_argument("--schedule", choices=["step", "cosine"], default=TrainConfig.schedule,
                    help="learning rate: step (x0.95 every 2 epochs) or cosine (to 0 over --max-epochs)")
    ap.add_argument("--max-epochs", type=int, default=TrainConfig.max_epochs, help='at most this many epochs')
    ap.add_argument("--patience", type=int, default=TrainConfig.patience, help="epochs without improvement")
    ap.add_argument("--max-seconds", type=float, default=TrainConfig.max_seconds, help="wall-clock cap")
    ap.add_argument("--seed", type=int, default=TrainConfig.seed, help="initialisation and batch order (the episode "
                    "split stays the same for every seed: ensemble members share validation and test data)")
    ap.add_argument("--regression", choices=["l1", "mse"], default=TrainConfig.regression,
                    help="E1/E2 loss beside the sign loss (default l1; the paper used mse)")
    ap.add_argument("--curve-every", type=int, default=0, help="record train/val E1 by size every N epochs")
    ap.add_argument("--e1", choices=["node", "rise", "geo"], default=None,
                    help="MOGAN: E1 per node, telescoped rises, or geo (each node's place below the top as input)")
    ap.add_argument("--layers", type=int, default=None, help="MOGAN: graph layers (default 2)")
    ap.add_argument("--hidden", type=int, default=None, help="graph layer width (MOGAN default 32)")
    ap.add_argument("--decoder", type=_widths, default=None, help="MOGAN: decoder widths, e.g. 192,96 (default 96,48)")
    ap.add_argument("--no-embed", action="store_true", help="MOGAN: no residual per-node layer")
    ap.add_argument("--paper", action="store_true", help="the paper's MOGAN: --no-embed --regression mse, step decay")
    ap.add_argument("--split", action="store_true", help="MDS: three networks, one per effect, each early-stopped "
                                                        "on its own effect (as MOGAN's); default: the paper's one")
    ap.add_argument("--measure-batch1", action="store_true", help="also time an epoch at batch size 1")
    a = ap.parse_args()
    from mogan_sym.data import load_dataset
    from mogan_sym.learning.fit import train_and_save

    mode = load_dataset(a.data[0], a.points).mode
    edges = a.edges or ("chain:prev" if mode == "linear" else "alg1_all:prev")
    out = a.out or f"learned/{mode}/{a.model}/model.pt"
    cfg = replace(TrainConfig(), batch_size=a.batch_size, lr=a.lr, max_epochs=a.max_epochs, patience=a.patience,
                  max_seconds=a.max_seconds, seed=a.seed, regression="mse" if a.paper else a.regression,
                  schedule="step" if a.paper else a.schedule, curve_every=a.curve_every)
    options = {"e1": a.e1, "layers": a.layers, "hidden": a.hidden}
    model_config = {k: v for k, v in options.items() if v is not None}
    if a.decoder:
        model_config["decoder"] = a.decoder
    if a.split:
        model_config["split"] = True
    if a.no_embed or a.paper:
        model_config["embed"] = False
    card = train_and_save(a.data, a.model, out, edges, a.ae, cfg, measure_batch1=a.measure_batch1, points=a.points,
                          test_set=a.test_set, **model_config)
    t, m = card["train"], card["metrics"]["test"]
    print(f"{a.model} ({card['parameters']} parameters, edges {edges}): {t['epochs']} epochs in {t['seconds']:.0f} s, "
          f"test E1 {m['e1_dm']:.4f} dm, E2 {m['e2_dm']:.4f} dm, E3 {m['e3']:.4f} -> {out}")
    if "testset" in card["metrics"]:
        rows = card["metrics"]["testset"]["by_size"]
        print("fixed test set E1 (dm) by size: " + " ".join(f"{k}:{v['e1_dm']:.3f}" for k, v in rows.items()
                                                           if v["e1_dm"] is not None))
    if "speedup_per_epoch_vs_batch1" in t:
        print(f"epoch: {t['seconds_per_epoch']:.2f} s at batch {a.batch_size}, {t['batch1_seconds_per_epoch']:.1f} s "
              f"at batch 1 (x{t['speedup_per_epoch_vs_batch1']:.1f})")
    return 0


if __name__ == "__main__":
    run_main(main)
