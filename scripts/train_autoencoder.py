#!/usr/bin/env python
"""Train the single-object autoencoder: python scripts/train_autoencoder.py --crops data/crops.npz"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

import numpy as np

from mogan_sym.cli import EXIT_CODES, run_main
from mogan_sym.models.paths import AE_PATH


def _save(out: str, ae, card: dict) -> str:
    """Save the autoencoder; replacing the shipped one, first freeze a copy beside each steering model that reads it
    (its features must not change under it: mogan_sym/collection/steering.py)."""
    from mogan_sym.collection.steering import freeze_autoencoder
    from mogan_sym.models.checkpoint import save_autoencoder

    if Path(out).resolve() == AE_PATH.resolve():
        for frozen in freeze_autoencoder(AE_PATH):
            print(f"the steering model keeps the autoencoder it was trained with: {AE_PATH} copied to {frozen}")
    return save_autoencoder(out, ae, card)


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__)
    ap.add_argument("--crops", default="data/crops.npz", help='crops from scripts/collect_crops.py')
    ap.add_argument("--out", default=str(AE_PATH), help='checkpoint path')
    ap.add_argument("--epochs", type=int, default=150, help='training epochs')
    ap.add_argument("--seed", type=int, default=42, help='initialisation seed')
    ap.add_argument("--geometry", action="store_true",
                    help="the features also carry the sizes measured from the crop (models/crop_geometry.py)")
    ap.add_argument("--from", dest="start", default=None,
                    help="keep this autoencoder's weights instead of training (with --geometry: the same latent, "
                         "sizes added)")
    ap.add_argument("--inventory", default="domains/inventory.yaml", help="its camera's crop window (--geometry)")
    a = ap.parse_args()
    from mogan_sym.models.autoencoder import train_autoencoder
    from mogan_sym.models.checkpoint import load_autoencoder

    window = None
    if a.geometry:
        from mogan_sym.inventory import load_inventory

        window = float(load_inventory(a.inventory).camera.crop_window)
    if a.start is not None:
        import json

        from mogan_sym.models.autoencoder import AutoEncoder
        from mogan_sym.models.checkpoint import card_path

        base = load_autoencoder(a.start)
        ae = AutoEncoder(base.size, base.latent, window)
        ae.load_state_dict(base.state_dict(), strict=False)  # the window is the one buffer the base lacks
        ae.eval()
        card = {**json.loads(card_path(a.start).read_text()), "from": a.start, "geometry_window": window,
                "command": "python " + " ".join(shlex.quote(x) for x in sys.argv)}
        sha = _save(a.out, ae, card)
        print(f"autoencoder of {a.start}{' with the crop sizes' if window else ''} sha256 {sha[:12]} -> {a.out}")
        return 0

    with np.load(a.crops) as z:
        crops = z["crop"]
        seed = int(z["seed"]) if "seed" in z.files else None
        scenes = int(z["scenes"]) if "scenes" in z.files else None
        share = float(z["inventory_share"]) if "inventory_share" in z.files else 1.0
    ae, metrics = train_autoencoder(crops, seed=a.seed, epochs=a.epochs, geometry_window=window)
    drawn = f" --inventory-share {share:g}" if share < 1 else ""
    card = {"data": {"crops": a.crops, "n": int(len(crops)), "seed": seed, "scenes": scenes,
                     **({"inventory_share": share} if share < 1 else {}),
                     "made_by": f"python scripts/collect_crops.py --out {a.crops} --scenes {scenes} --seed {seed}{drawn}"},
            "metrics": metrics, "seed": a.seed, **({"geometry_window": window} if window else {}),
            "command": "python " + " ".join(shlex.quote(x) for x in sys.argv)}
    sha = _save(a.out, ae, card)
    print(f"autoencoder val mse {metrics['val_mse']:.5f} sha256 {sha[:12]} -> {a.out}")
    return 0


if __name__ == "__main__":
    run_main(main)
