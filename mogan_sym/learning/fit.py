"""Training and evaluating effect models from a collected dataset (behind scripts/train.py and
scripts/evaluate.py): features from the shipped autoencoder, the shared loop, cards."""

from __future__ import annotations

import shlex
import sys
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from mogan_sym.data import load_dataset
from mogan_sym.data.format import Dataset, dataset_inventory
from mogan_sym.errors import DatasetError
from mogan_sym.learning.coverage import training_coverage
from mogan_sym.models.autoencoder import AutoEncoder, state_sha256
from mogan_sym.models.checkpoint import ModelError, card_path, load_autoencoder, load_model, read_card, save_model
from mogan_sym.models.ensemble import ENSEMBLE_DIR, Ensemble, load_effect_model
from mogan_sym.models.features import dataset_graphs, feature_dim
from mogan_sym.models.metrics import errors_by_size, overall
from mogan_sym.models.paths import AE_PATH
from mogan_sym.models.train import TrainConfig, batch1_seconds_per_epoch, split_by_episode, train_model

Folders = str | Path | Sequence[str | Path]


def _folders(data: Folders) -> list[str | Path]:
    return [data] if isinstance(data, (str, Path)) else list(data)


def dataset_splits(data: Folders, ae: AutoEncoder, edges: str, seed: int = 42, points: int | None = None):
    """(train, val, test) graphs of one dataset folder or several, the datasets, their actions.

    Each folder is split by its own episodes (so a folder's validation split is the same with
    or without others beside it) and the parts are joined; ``points`` takes the first folder's
    first points only (the others whole). Every folder must be of one mode and action list.
    """
    parts: tuple[list, list, list] = ([], [], [])
    sets: list[Dataset] = []
    actions = None
    for i, folder in enumerate(_folders(data)):
        ds = load_dataset(folder, points if i == 0 else None)
        acts = dataset_inventory(ds).actions(ds.mode)
        if actions is not None and [str(a) for a in acts] != [str(a) for a in actions]:
            raise DatasetError(str(folder), f"its actions are not those of {sets[0].folder} (mode {sets[0].mode})")
        actions = acts
        for whole, part in zip(parts, split_by_episode(dataset_graphs(ds, ae, acts, edges), seed)):
            whole.extend(part)
        sets.append(ds)
    return parts, sets, actions


def data_record(folder: str | Path, ds: Dataset) -> dict:
    """What a card says of one training folder (its policy, and the model that steered it)."""
    rec = {"folder": str(folder), "seed": ds.manifest["seed"], "mode": ds.mode, "points": len(ds),
           "policy": ds.manifest.get("policy", "random"), "sha256": ds.sha256()}
    if "steer_sha256" in ds.manifest:
        rec.update(steer_model=ds.manifest.get("steer_model"), steer_sha256=ds.manifest["steer_sha256"])
    return rec


def card_folders(card: dict) -> tuple[list[str], list[str]]:
    """The training folders a card names (the first, then ``data.more``) and their hashes."""
    recs = [card["data"]] + list(card["data"].get("more", []))
    return [r["folder"] for r in recs], [r["sha256"] for r in recs]


def fitting_ensemble(model: Path) -> tuple[Ensemble, dict, dict, AutoEncoder]:
    """(ensemble, its meta, the first member's card, the autoencoder) of the ensemble that ``model`` is
    the first member of, as scripts that fit something for it read it: with the heads and calibration
    it has, not checked against each other (:func:`load_effect_model`'s ``strict_calibration``)."""
    card = read_card(model)
    ae = load_autoencoder(AE_PATH)
    ens, meta = load_effect_model(model, state_sha256(ae), strict_calibration=False)
    if not isinstance(ens, Ensemble):
        raise ModelError(str(model), f"no ensemble members in {model.parent / ENSEMBLE_DIR}/*/model.pt")
    return ens, meta, card, ae


def card_splits(model: str | Path, card: dict, ae: AutoEncoder, edges: str, data: list[str] | None = None):
    """The (train, val, test) graphs of the datasets ``model``'s card names (or ``data`` in their
    place, which must hash the same), split as it was trained, and the folders read."""
    folders, hashes = card_folders(card)
    data = data or folders
    split_seed = card["train"]["config"].get("split_seed", 42)
    parts, sets, _ = dataset_splits(data, ae, edges, split_seed, card["data"]["points"])
    if len(sets) != len(hashes):
        raise DatasetError(str(model), f"trained on {len(hashes)} folders ({', '.join(folders)}), given {len(sets)}")
    for folder, ds, want in zip(data, sets, hashes):
        if ds.sha256() != want:
            raise DatasetError(str(folder), f"not the dataset {model} was trained on (hash {ds.sha256()[:12]}, "
                                            f"card {want[:12]})")
    return parts, sets, list(data)


def train_and_save(data: Folders, model: str, out: str | Path, edges: str = "chain:prev",
                   ae_path: str | Path = AE_PATH, cfg: TrainConfig = TrainConfig(), measure_batch1: bool = False,
                   progress: bool = True, command: str | None = None, points: int | None = None,
                   test_set: str | Path | None = None, **model_config) -> dict:
    """Train ``model`` (with ``model_config``) on ``data`` (one folder or several; of the first,
    its first ``points``), write ``out`` (.pt) and its card; returns the card. The card's ``data``
    describes the first folder, ``data.more`` the others. With ``test_set`` the card also holds
    the errors on the fixed test set (:mod:`mogan_sym.collection.testset`)."""
    ae = load_autoencoder(ae_path)
    (train, val, test), sets, actions = dataset_splits(data, ae, edges, cfg.split_seed, points)
    folders = _folders(data)
    if model_config.get("e1") == "geo":  # the first object's height from depth_min needs the camera's height
        model_config = {**model_config, "camera": float(dataset_inventory(sets[0]).camera.height)}
    cfg = replace(cfg, model=model, edges=edges)
    net, info = train_model(train, val, feature_dim(actions, ae.code_dim), cfg, progress=progress, **model_config)
    table = errors_by_size(net, test)
    if measure_batch1:
        b1 = batch1_seconds_per_epoch(net, train)
        info["batch1_seconds_per_epoch"] = b1
        info["speedup_per_epoch_vs_batch1"] = b1 / info["seconds_per_epoch"]
    card: dict[str, Any] = {
        "data": {**data_record(folders[0], sets[0]),
                 **({"more": [data_record(f, d) for f, d in zip(folders[1:], sets[1:])]} if len(sets) > 1 else {}),
                 "split": {"train": len(train), "val": len(val), "test": len(test)}},
        # the objects and family ranges it saw: solve.py warns about a spec's objects outside them
        "coverage": training_coverage(sets),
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
