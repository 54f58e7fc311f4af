"""Training and evaluating effect models from a collected dataset (behind scripts/train.py and
scripts/evaluate.py): features from the shipped autoencoder, the shared loop, cards."""

from __future__ import annotations

import shlex
import sys
from dataclasses import replace
from pathlib import Path

from mogan_sym.data import load_dataset
from mogan_sym.data.format import dataset_inventory
from mogan_sym.models.autoencoder import AutoEncoder, state_sha256
from mogan_sym.models.checkpoint import card_path, load_autoencoder, load_model, save_model
from mogan_sym.models.features import dataset_graphs, feature_dim
from mogan_sym.models.metrics import errors_by_size, overall
from mogan_sym.learning.paths import AE_PATH, LEARNED  # noqa: F401 (re-exported)
from mogan_sym.models.train import TrainConfig, batch1_seconds_per_epoch, split_by_episode, train_model



def dataset_splits(data: str | Path, ae: AutoEncoder, edges: str, seed: int = 42, points: int | None = None):
    """(train, val, test) graphs of a dataset folder (its first ``points``), the dataset, its actions."""
    ds = load_dataset(data, points)
    inv = dataset_inventory(ds)
    actions = inv.actions(ds.mode)
    graphs = dataset_graphs(ds, ae, actions, edges)
    return split_by_episode(graphs, seed), ds, actions


def train_and_save(data: str | Path, model: str, out: str | Path, edges: str = "chain:prev",
                   ae_path: str | Path = AE_PATH, cfg: TrainConfig = TrainConfig(), measure_batch1: bool = False,
                   progress: bool = True, command: str | None = None, points: int | None = None,
                   test_set: str | Path | None = None, **model_config) -> dict:
    """Train ``model`` (with ``model_config``) on ``data`` (its first ``points``), write ``out``
    (.pt) and its card; returns the card. With ``test_set`` the card also holds the errors on
    the fixed test set (:mod:`mogan_sym.collection.testset`)."""
    ae = load_autoencoder(ae_path)
    (train, val, test), ds, actions = dataset_splits(data, ae, edges, cfg.split_seed, points)
    if model_config.get("stack_prior") is True:  # heights from depth_min need the camera's height
        model_config = {**model_config, "stack_prior": float(dataset_inventory(ds).camera.height)}
    cfg = replace(cfg, model=model, edges=edges)
    net, info = train_model(train, val, feature_dim(actions), cfg, progress=progress, **model_config)
    table = errors_by_size(net, test)
    if measure_batch1:
        b1 = batch1_seconds_per_epoch(net, train)
        info["batch1_seconds_per_epoch"] = b1
        info["speedup_per_epoch_vs_batch1"] = b1 / info["seconds_per_epoch"]
    card = {
        "data": {"folder": str(data), "seed": ds.manifest["seed"], "mode": ds.mode, "points": len(ds),
                 "policy": ds.manifest.get("policy", "random"),
                 "sha256": ds.sha256(), "split": {"train": len(train), "val": len(val), "test": len(test)}},
        "architecture": {k: v for k, v in net.config.items() if k != "feat_dim"},
        "train": info,
        "metrics": {"test": overall(table), "test_by_size": {str(k): v for k, v in table.items()}},
        "command": command or "python " + " ".join(shlex.quote(a) for a in sys.argv),
    }
    save_model(out, net, edges=edges, actions=[str(a) for a in actions], ae_sha256=state_sha256(ae), card=card)
    if test_set is not None:
        card["metrics"]["testset"] = record_testset(out, test_set, ae_path)
    return {**card, "parameters": net.parameter_count()}


def _card_metrics(model_path: str | Path, key: str, record: dict) -> None:
    """Put ``record`` under ``metrics.<key>`` of the checkpoint's card."""
    import json

    path = card_path(model_path)
    card = json.loads(path.read_text())
    card["metrics"][key] = record
    path.write_text(json.dumps(card, indent=1, sort_keys=True) + "\n")


def record_testset(model_path: str | Path, test_set: str | Path, ae_path: str | Path = AE_PATH) -> dict:
    """Write the checkpoint's errors on the fixed test set (by size, by depth) into its card: of
    the checkpoint alone, even where an ensemble folder sits beside it (the ensemble's figures are
    ``evaluate.py prediction``'s)."""
    import json

    from mogan_sym.evaluation.prediction import TestGraphs, score

    mode = json.loads(card_path(model_path).read_text())["data"]["mode"]
    s = score(model_path, TestGraphs(mode, test_set, load_autoencoder(ae_path)), ensemble=False)
    rec = {"folder": str(test_set), "by_size": {str(k): v for k, v in s["table"].items()},
           "depth": {str(k): v for k, v in s["depth"].items()}}
    _card_metrics(model_path, "testset", rec)
    return rec


def fixture_metrics(model_path: str | Path, fixture: str | Path, ae_path: str | Path = AE_PATH) -> dict[str, float]:
    """Overall errors of a checkpoint on a small dataset folder (all of it, no split)."""
    ae = load_autoencoder(ae_path)
    net, meta = load_model(model_path, state_sha256(ae))
    ds = load_dataset(fixture)
    inv = dataset_inventory(ds)
    graphs = dataset_graphs(ds, ae, inv.actions(ds.mode), meta["edges"])
    return overall(errors_by_size(net, graphs))


def record_fixture(model_path: str | Path, fixture: str | Path, ae_path: str | Path = AE_PATH) -> dict[str, float]:
    """Write the checkpoint's errors on ``fixture`` into its card (tests check them)."""
    m = fixture_metrics(model_path, fixture, ae_path)
    _card_metrics(model_path, "fixture", {"folder": str(fixture), **m})
    return m
