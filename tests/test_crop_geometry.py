"""Sizes measured from depth crops (models/crop_geometry.py) and the autoencoder that adds them to the features."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from mogan_sym.models.autoencoder import AutoEncoder, state_sha256
from mogan_sym.models.checkpoint import load_autoencoder, save_autoencoder
from mogan_sym.models.crop_geometry import crop_geometry
from mogan_sym.models.features import encode_objects, feature_dim
from mogan_sym.perception import crop_objects, segment_by_mask
from mogan_sym.world import Scene

OBJECTS = ["ball_1", "ring_12", "ring_8", "cup_10_5", "cup_6_5", "cube"]


@pytest.fixture(scope="module")
def measured(inventory):
    """{seed: {name: (outer, hole, opening) in mm}} for three layouts of the same objects (other spots, yaws)."""
    w, s = inventory.camera.crop_window, inventory.camera.crop_size
    out = {}
    for seed in (3, 4, 5):
        with Scene(inventory, OBJECTS, seed=seed) as scene:
            frame = scene.render()
        crops = crop_objects(frame, segment_by_mask(frame), w, s)
        g = crop_geometry(np.stack([crops[n].image for n in OBJECTS]), w) * 100.0  # dm -> mm
        out[seed] = {n: g[i] for i, n in enumerate(OBJECTS)}
    return out


def test_a_balls_diameter_is_measured_to_two_millimetres_wherever_it_lies(inventory, measured):
    true = inventory.spec("ball").width * 1000
    for seed, m in measured.items():
        outer, hole, _ = m["ball_1"]
        assert outer == pytest.approx(true, abs=2.0), seed
        assert hole == 0.0


def test_sizes_differ_as_the_objects_do(inventory, measured):
    """Between two rings, the measured outer and hole diameters differ as their specs do (within 2 mm), and so do
    the openings of two cups (their rims: the widths less the walls); the cube has no hole and no opening."""
    big, small = inventory.spec("ring_12"), inventory.spec("ring_8")
    wide, narrow = inventory.spec("cup_10_5"), inventory.spec("cup_6_5")
    for seed, m in measured.items():
        assert m["ring_12"][0] - m["ring_8"][0] == pytest.approx((big.width - small.width) * 1000, abs=2.0), seed
        assert m["ring_12"][1] - m["ring_8"][1] == pytest.approx((big.hole_diameter - small.hole_diameter) * 1000,
                                                                 abs=2.0), seed
        assert m["ring_12"][2] == pytest.approx(m["ring_12"][1], abs=3.0)  # a ring's opening is its hole
        assert m["cup_10_5"][2] - m["cup_6_5"][2] == pytest.approx((wide.width - narrow.width) * 1000, abs=2.5), seed
        assert m["cube"][1] == 0.0 and m["cube"][2] == 0.0


def test_round_objects_measure_the_same_in_every_layout(measured):
    for name in ("ball_1", "ring_12", "ring_8", "cup_10_5", "cup_6_5"):
        outer = [m[name][0] for m in measured.values()]
        assert max(outer) - min(outer) < 2.5, (name, outer)


def test_the_sizes_are_features_only_of_an_autoencoder_that_measures_them(tmp_path, inventory):
    """The plain autoencoder gives the paper's 6 features; with the crop window it adds three, keeps the same
    latent, saves and loads the window with its weights, and hashes differently (a model trained on either
    refuses the other)."""
    torch.manual_seed(0)
    plain = AutoEncoder()
    sized = AutoEncoder(geometry_window=inventory.camera.crop_window)
    sized.load_state_dict(plain.state_dict(), strict=False)
    crops = np.zeros((2, 32, 32), dtype=np.float32)
    crops[:, 8:24, 8:24] = 1.0  # a 16-cell square: 90 mm a side on the shipped camera
    depth = np.array([[0.9, 0.9], [0.8, 0.9]], dtype=np.float32)
    a, b = encode_objects(plain, crops, depth), encode_objects(sized, crops, depth)
    assert a.shape == (2, 6) and b.shape == (2, 9) and np.array_equal(a, b[:, :6])
    assert b[0, 6] == pytest.approx(2 * np.sqrt(0.09 ** 2 / np.pi) * 10, rel=1e-5) and b[0, 7] == 0.0
    assert feature_dim([], sized.code_dim) == 9  # (an empty action list: no slot columns)
    assert state_sha256(sized) != state_sha256(plain)
    save_autoencoder(tmp_path / "ae.pt", sized, {})
    again = load_autoencoder(tmp_path / "ae.pt")
    assert again.geometry_window == inventory.camera.crop_window and state_sha256(again) == state_sha256(sized)
    assert np.array_equal(encode_objects(again, crops, depth), b)


def test_train_autoencoder_from_the_shipped_one_adds_the_sizes_and_keeps_its_latent(tmp_path, inventory):
    import json
    import subprocess
    import sys

    from mogan_sym.models.paths import AE_PATH

    out = tmp_path / "ae" / "model.pt"
    subprocess.run([sys.executable, "scripts/train_autoencoder.py", "--from", str(AE_PATH), "--geometry", "--out",
                    str(out)], check=True, capture_output=True)
    shipped, sized = load_autoencoder(AE_PATH), load_autoencoder(out)
    assert sized.geometry_window == inventory.camera.crop_window and shipped.geometry_window is None
    crops = np.random.default_rng(0).random((3, 32, 32)).astype(np.float32)
    depth = np.full((3, 2), 0.9, dtype=np.float32)
    assert np.array_equal(encode_objects(sized, crops, depth)[:, :6], encode_objects(shipped, crops, depth))
    card = json.loads((out.parent / "card.json").read_text())
    assert card["from"] == str(AE_PATH) and card["sha256"] == state_sha256(sized) != state_sha256(shipped)


def test_a_model_trained_on_the_sizes_plans_with_them_and_refuses_the_plain_autoencoder(tmp_path):
    """Trained (one epoch, the fixture shard) on the features of an autoencoder that measures the sizes, a model's
    oracle builds 9-wide object features from the camera and predicts; given the shipped autoencoder instead, it
    refuses to load."""
    from dataclasses import replace

    from mogan_sym.learning.fit import train_and_save
    from mogan_sym.models.checkpoint import ModelError
    from mogan_sym.models.config import TrainConfig
    from mogan_sym.models.paths import AE_PATH
    from mogan_sym.oracles.learned import LearnedOracle
    from mogan_sym.oracles.observe import photograph
    from mogan_sym.planning.oracle import Query
    from mogan_sym.planning.spec import task_from_dict

    shipped = load_autoencoder(AE_PATH)
    sized = AutoEncoder(shipped.size, shipped.latent, 0.18)
    sized.load_state_dict(shipped.state_dict(), strict=False)
    save_autoencoder(tmp_path / "ae" / "model.pt", sized.eval(), {})
    cfg = replace(TrainConfig(), max_epochs=1, patience=1, max_seconds=60)
    model = tmp_path / "m" / "model.pt"
    train_and_save("tests/fixtures/linear_shard", "mogan", model, ae_path=tmp_path / "ae" / "model.pt", cfg=cfg,
                   progress=False, e1="geo")
    task = task_from_dict({"objects": ["ring_12", "cup_6_5"], "objective": {"maximize": "height"}}, "case.yaml")
    frame = photograph(task.inventory, task.objects, seed=task.seed)
    oracle = LearnedOracle(model, task.inventory, task.objects, task.actions, frame,
                           ae_path=tmp_path / "ae" / "model.pt", ensemble=False)
    assert oracle.table.shape[-1] == 9
    s = task.root()
    p = oracle.predict([Query(s, "cup_6_5", task.actions[0])])[0]
    assert 0.0 <= p.p_collapse <= 1.0 and np.isfinite(p.box).all()
    with pytest.raises(ModelError, match="another autoencoder"):
        LearnedOracle(model, task.inventory, task.objects, task.actions, frame, ensemble=False)


def test_replacing_the_autoencoder_freezes_a_copy_for_the_steering_model_that_reads_it(tmp_path):
    """Before the shipped autoencoder is replaced, a copy goes beside each steering checkpoint trained on its
    features, and the steering model then reads that copy; a folder already frozen is left as it is, and once the
    autoencoder is replaced no steering model matches it."""
    import shutil

    from mogan_sym.collection.steering import freeze_autoencoder, steering_autoencoder
    from mogan_sym.models.paths import AE_PATH, LEARNED

    learned = tmp_path / "learned"
    for mode in ("linear", "other"):
        (learned / mode / "steer").mkdir(parents=True)
        shutil.copyfile(LEARNED / "linear" / "steer" / "model.pt", learned / mode / "steer" / "model.pt")
    ae = learned / "autoencoder" / "model.pt"
    ae.parent.mkdir()
    shutil.copyfile(AE_PATH, ae)
    shutil.copyfile(AE_PATH.parent / "card.json", ae.parent / "card.json")
    other = learned / "other" / "steer" / "autoencoder" / "model.pt"
    other.parent.mkdir()
    sized = AutoEncoder(geometry_window=0.18)
    save_autoencoder(other, sized, {"marker": 1})  # already frozen: left as it is
    frozen = learned / "linear" / "steer" / "autoencoder" / "model.pt"
    assert freeze_autoencoder(ae, learned) == [frozen]
    assert frozen.read_bytes() == AE_PATH.read_bytes() and (frozen.parent / "card.json").is_file()
    assert steering_autoencoder(learned / "linear" / "steer" / "model.pt") == frozen
    assert load_autoencoder(other).geometry_window == 0.18
    save_autoencoder(ae, sized, {})  # the shipped one replaced: its hash no longer matches any steering model
    frozen.unlink()
    assert freeze_autoencoder(ae, learned) == []
