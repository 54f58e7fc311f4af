"""Choosing the share of inventory objects that family episodes keep, on validation data: one model per
candidate, each trained on the same inventory folder and one family folder (collected with that share), and
scored on the inventory folder's validation split, the family folder's, and a novel validation folder (family
objects of none of the inventory's sizes, a seed of its own -- never the test set's).

The rule (``choose``): the lowest point-weighted novel-validation E1 at sizes 1-8 among the candidates whose
inventory-validation E1 is within ``tolerance`` of the best inventory-validation E1 of them all (the
inventory-only model among them, when it is trained).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from functools import lru_cache
from pathlib import Path

import numpy as np

from mogan_sym.collection.testset import NOVEL_PART
from mogan_sym.data import load_dataset
from mogan_sym.data.format import dataset_inventory
from mogan_sym.learning.fit import dataset_splits
from mogan_sym.learning.novel import INVENTORY_PART, part_graphs_sank, sank, sank_split, side_by_side
from mogan_sym.models.checkpoint import load_autoencoder
from mogan_sym.models.config import TrainConfig
from mogan_sym.models.features import dataset_graphs, feature_dim
from mogan_sym.models.metrics import errors_by_size, node_errors, overall, table_from
from mogan_sym.models.paths import AE_PATH
from mogan_sym.models.train import train_model

TOLERANCE = 0.05  # inventory-validation E1 may be this much (relative) above the best candidate's
SIZES = range(1, 9)


def _weighted(table: dict) -> float:
    return overall({k: v for k, v in table.items() if k in SIZES})["e1_dm"]


@lru_cache(maxsize=8)
def _graphs(folder: str, mode: str | None, part: str, edges: str, ae_path: str) -> tuple[list, np.ndarray]:
    """The graphs of a whole folder (``mode`` None) or of one part of the fixed test sets' folder, and which of
    their placements sank (:func:`~mogan_sym.learning.novel.sank`), built once for every candidate scored on them
    (the models only read them)."""
    ae = load_autoencoder(ae_path)
    if mode is not None:
        return part_graphs_sank(folder, mode, part, ae, edges)
    ds = load_dataset(folder)
    return dataset_graphs(ds, ae, dataset_inventory(ds).actions(ds.mode), edges), sank(ds)


def candidate(inventory: str | Path, family: str | Path | None, novel: str | Path, cfg: TrainConfig,
              points: int | None = None, family_points: int | None = None, edges: str = "chain:prev",
              test: str | Path | None = None, autoencoder: str | Path = AE_PATH, **options) -> dict:
    """One candidate: trained on the inventory folder (its first ``points``) and ``family`` (its first
    ``family_points``; None: the inventory alone); E1 by size on each validation set, and with ``test`` (the
    fixed test sets' folder) on the novel part of the folder's mode and the inventory's random part too --
    reported beside the choice, never read by :func:`choose`. Every object feature is the ``autoencoder``'s."""
    ae = load_autoencoder(autoencoder)
    (tr_i, va_i, _), sets, actions = dataset_splits(inventory, ae, edges, cfg.split_seed, points)
    train, val = list(tr_i), list(va_i)
    va_f: list = []
    share = 1.0
    if family is not None:
        (tr_f, va_f, _), fsets, _ = dataset_splits(family, ae, edges, cfg.split_seed, family_points)
        train += tr_f
        val += va_f
        share = float(fsets[0].manifest["families"]["inventory_share"])
    if options.get("e1") == "geo":
        options = {**options, "camera": float(dataset_inventory(sets[0]).camera.height)}
    net, info = train_model(train, val, feature_dim(actions, ae.code_dim), replace(cfg, edges=edges), progress=False,
                            **options)
    tables = {"inventory_val": errors_by_size(net, va_i),
              "novel_val": errors_by_size(net, _graphs(str(novel), None, "", edges, str(autoencoder))[0])}
    if va_f:
        tables["family_val"] = errors_by_size(net, va_f)
    split = {}
    if test is not None:
        for key, part in (("test_novel", NOVEL_PART), ("test_inventory", INVENTORY_PART)):
            graphs, sunk = _graphs(str(test), sets[0].mode, part, edges, str(autoencoder))
            err = node_errors(net, graphs)
            tables[key] = table_from(err)
            split[key] = {how: {str(k): r for k, r in t.items()} for how, t in sank_split(err, sunk).items()}
    out = {"family": None if family is None else str(family), "inventory_share": share,
           "autoencoder": str(autoencoder), "sizes_measured": ae.geometry_window is not None,
           "family_points": None if family is None else family_points, "train_points": len(train),
           "seconds": round(info["seconds"], 1),
           **{k: {str(s): r for s, r in t.items()} for k, t in tables.items()},
           **{f"{k}_e1": _weighted(t) for k, t in tables.items()}}
    if test is not None:
        out["test_compare"] = {str(k): r for k, r in side_by_side(tables["test_novel"], tables["test_inventory"]).items()}
        out["test_sank"] = split
    return out


def choose(rows: Sequence[dict], tolerance: float = TOLERANCE) -> dict:
    """The candidate the rule picks (see the module's docstring)."""
    best_inventory = min(r["inventory_val_e1"] for r in rows)
    ok = [r for r in rows if r["inventory_val_e1"] <= best_inventory * (1 + tolerance)]
    return min(ok, key=lambda r: r["novel_val_e1"])
