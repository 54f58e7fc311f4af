#!/usr/bin/env python
"""Fit a noise head per member of a geo ensemble and write <folder>/ensemble/noise.pt and noise.json.

    python scripts/fit_noise.py --model learned/linear/mogan/model.pt
    python scripts/calibrate.py --model learned/linear/mogan/model.pt    # then: the widening is refitted

Each head predicts the Laplace scale of the error of the place its member predicts for a new
object (``mogan_sym/models/noise.py``): fitted on the training split of the checkpoint's own
datasets, on the measured geometry before each placement, with the member frozen; the best epoch by
the validation split's negative log likelihood. The card records, per member, the NLL of the head
and of one constant scale on validation, and the datasets' hashes. The ensemble's calibration
(``ensemble/card.json``) must be fitted again afterwards: the ensemble refuses a calibration
fitted without the heads it now has.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from pathlib import Path

from mogan_sym.cli import EXIT_CODES, run_main


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 epilog=__doc__.split("\n\n", 1)[1] + "\n\n" + EXIT_CODES,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", required=True, help="the ensemble's first member (its ensemble/ folder holds the rest)")
    ap.add_argument("--data", default=None, nargs="+", help="dataset folder(s) (default: the ones in the model's card)")
    ap.add_argument("--epochs", type=int, default=40, help="passes over the training rows (the best by validation kept)")
    ap.add_argument("--hidden", type=int, default=64, help="the head's hidden width")
    ap.add_argument("--seed", type=int, default=0, help="the heads' initialisation and row order")
    a = ap.parse_args()

    import torch

    from mogan_sym.learning.fit import card_splits, fitting_ensemble
    from mogan_sym.models.checkpoint import ModelError
    from mogan_sym.models.ensemble import noise_path, noise_sha256
    from mogan_sym.models.noise import fit_noise, place_residuals, save_heads

    model = Path(a.model)
    ens, meta, card, ae = fitting_ensemble(model)
    if ens.e1_mode != "geo":
        raise ModelError(str(model), f"a noise head needs a geo model (this one's E1 is {ens.e1_mode!r})")
    (train, val, _), sets, data = card_splits(model, card, ae, meta["edges"], a.data)
    torch.set_num_threads(1)
    heads, rows = [], []
    names = [str(Path(p).relative_to(model.parent)) for p in meta["members"]]
    for name, member in zip(names, ens.members):
        t0 = time.perf_counter()
        head, info = fit_noise(*place_residuals(member, train), val=place_residuals(member, val),
                               epochs=a.epochs, hidden=a.hidden, seed=a.seed)
        heads.append(head)
        rows.append({"member": name, **{k: round(v, 5) if isinstance(v, float) else v for k, v in info.items()},
                     "seconds": round(time.perf_counter() - t0, 1)})
        print(f"{name}: validation NLL {info['val_nll']:.4f} (one constant scale: {info['constant_nll']:.4f}), "
              f"best epoch {info['best_epoch']}, {rows[-1]['seconds']} s", flush=True)
    path = noise_path(model)
    save_heads(path, heads, names)
    out = {"members": rows, "epochs": a.epochs, "hidden": a.hidden, "seed": a.seed,
           "parameters": sum(p.numel() for h in heads for p in h.parameters()),
           "data": {"folders": [str(f) for f in data], "sha256": [d.sha256() for d in sets],
                    "train_placements": len(train), "val_placements": len(val)},
           "sha256": noise_sha256(path),
           "command": "python " + " ".join(shlex.quote(x) for x in sys.argv)}
    path.with_suffix(".json").write_text(json.dumps(out, indent=1, sort_keys=True) + "\n")
    print(f"{len(heads)} heads -> {path}; now refit the calibration: python scripts/calibrate.py --model {model}")
    return 0


if __name__ == "__main__":
    run_main(main)
