"""The shipped models: cards complete, checkpoints reproduce their card's errors on the fixtures,
and a model paired with another autoencoder is refused."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mogan_sym.learning.fit import fixture_metrics
from mogan_sym.models.autoencoder import AutoEncoder, state_sha256
from mogan_sym.models.checkpoint import ModelError, card_path, load_autoencoder, load_model
from mogan_sym.models.paths import AE_PATH, LEARNED

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = [("linear", "mogan"), ("linear", "mds"), ("nonlinear", "mogan"), ("nonlinear", "mogaan"),
           ("nonlinear", "moffan")]


def test_learned_stays_small():
    size = sum(p.stat().st_size for p in LEARNED.rglob("*") if p.is_file())
    assert size < 8 * 2**20


@pytest.mark.parametrize("mode,name", SHIPPED)
def test_card_is_complete(mode, name):
    card = json.loads((LEARNED / mode / name / "card.json").read_text())
    assert card["model"] == name and card["parameters"] > 40_000
    assert {"seed", "points", "sha256", "mode"} <= set(card["data"])
    assert card["command"].startswith("python scripts/")
    assert {"e1_dm", "e2_dm", "e3", "n"} <= set(card["metrics"]["test"])
    assert card["ae_sha256"] == json.loads(card_path(AE_PATH).read_text())["sha256"]


@pytest.mark.parametrize("mode,name", SHIPPED)
def test_checkpoint_reproduces_its_card_on_the_fixture(mode, name):
    path = LEARNED / mode / name / "model.pt"
    card = json.loads(card_path(path).read_text())
    want = card["metrics"]["fixture"]
    got = fixture_metrics(path, ROOT / want["folder"])
    for key in ("e1_dm", "e2_dm", "e3"):
        assert got[key] == pytest.approx(want[key], abs=1e-5), key
    assert got["n"] == want["n"]


def test_a_model_paired_with_another_encoder_is_refused():
    other = state_sha256(AutoEncoder())
    with pytest.raises(ModelError, match="mogan/model.pt: trained on features of another autoencoder"):
        load_model(LEARNED / "linear" / "mogan" / "model.pt", other)
    ae = load_autoencoder(AE_PATH)
    load_model(LEARNED / "linear" / "mogan" / "model.pt", state_sha256(ae))  # the shipped pair loads


def test_the_steering_checkpoint_is_frozen():
    """Datasets collected with policy steer name this checkpoint by hash: it must never be retrained."""
    from mogan_sym.collection.steering import steering_sha256

    path = LEARNED / "linear" / "steer" / "model.pt"
    card = json.loads(card_path(path).read_text())
    assert steering_sha256(path) == card["steer_sha256"]
    assert "frozen" in card["role"]


def test_the_family_training_keeps_the_step_budget():
    """--families trains on more points at (about) the same number of optimiser steps; every folder's size is
    the one its collect command asks for."""
    import re

    from mogan_sym.learning.shipped import FOLDER_POINTS, with_families
    from mogan_sym.learning.shipped import SHIPPED as RECIPES

    for s in RECIPES:
        w = with_families(s)
        asked = {f: int(n) for n, f in re.findall(r"--points (\d+) --seed \d+ --out (\S+)", w.collect)}
        assert asked == {f: FOLDER_POINTS[f] for f in w.folders}
        steps = s.config.max_epochs * sum(FOLDER_POINTS[f] for f in s.folders)
        more = w.config.max_epochs * sum(FOLDER_POINTS[f] for f in w.folders)
        assert abs(more - steps) <= sum(FOLDER_POINTS[f] for f in w.folders) / 2
        assert w.config.patience == w.config.max_epochs < s.config.max_epochs
        assert f"--max-epochs {w.config.max_epochs} " in w.command()
