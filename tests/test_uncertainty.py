"""Uncertainty: an ensemble is its members' mean with their spread, loads from a checkpoint's
``ensemble/`` folder with its calibration, and the calibration measures and maps behave on
hand-made numbers."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from torch_geometric.data import Batch

from mogan_sym.models import calibration as cal
from mogan_sym.models.checkpoint import ModelError, save_model
from mogan_sym.models.ensemble import Ensemble, load_effect_model
from mogan_sym.models.registry import make_model
from tests.test_models import F, graph


def members(n: int, **config):
    out = []
    for seed in range(n):
        torch.manual_seed(seed)
        out.append(make_model("mogan", F, **config).eval())
    return out


@pytest.mark.parametrize("e1", ["node", "rise", "geo"])
def test_an_ensemble_is_the_mean_of_its_members_with_their_spread(e1):
    rng = np.random.default_rng(0)
    batch = Batch.from_data_list([graph(k, rng) for k in (1, 3, 5)])
    ms = members(3, e1=e1)
    ens = Ensemble(ms, e1_scale=2.0).eval()
    with torch.no_grad():
        got = ens(batch)
        one = [m(batch) for m in ms]
        if e1 == "rise":  # the oracle's path: prefix offsets once per compound, for every member
            cached = ens(batch, offsets=ens.compound_offsets(batch))
            assert torch.allclose(cached.e1, got.e1, atol=1e-5)
        if e1 == "geo":  # the oracle's path: each member's own rollout once per compound
            cached = ens(batch, offsets=ens.compound_offsets(batch))
            assert torch.allclose(cached.e1, got.e1, atol=1e-5)
            # every member can also read one compound given to all
            held = torch.rand(batch.num_nodes, 2) * torch.tensor([1.0, -1.0])
            read = ens(batch, offsets=held)
            assert torch.allclose(read.e1, torch.stack([m(batch, offsets=held).e1 for m in ms]).mean(0), atol=1e-6)
            assert not torch.allclose(read.e1, got.e1)  # not the members' own rollouts
    e1s = torch.stack([p.e1 for p in one])
    assert torch.allclose(got.e1, e1s.mean(0), atol=1e-6)
    assert torch.allclose(got.e1_std, 2.0 * e1s.std(0, unbiased=False), atol=1e-6)
    p3 = torch.stack([torch.sigmoid(p.e3) for p in one]).mean(0)
    assert torch.allclose(torch.sigmoid(got.e3), p3, atol=1e-5)  # the identity calibration
    assert (got.e1_std > 0).all()


def test_members_and_calibration_load_from_the_ensemble_folder(tmp_path):
    meta = {"edges": "chain:prev", "actions": ["center/up"], "ae_sha256": "x", "card": {}}
    ms = members(3)
    save_model(tmp_path / "model.pt", ms[0], **meta)
    for i, m in enumerate(ms[1:]):
        save_model(tmp_path / "ensemble" / f"s{i}" / "model.pt", m, **meta)
    (tmp_path / "ensemble" / "card.json").write_text(json.dumps({"calibration": {"platt": [0.5, -1.0], "e1_scale": 1.5}}))
    ens, info = load_effect_model(tmp_path / "model.pt")
    assert isinstance(ens, Ensemble) and len(ens.members) == 3 and len(info["members"]) == 3
    assert ens.platt == (0.5, -1.0) and ens.e1_scale == 1.5
    single, _ = load_effect_model(tmp_path / "model.pt", ensemble=False)
    assert not isinstance(single, Ensemble)
    save_model(tmp_path / "ensemble" / "s9" / "model.pt", make_model("mds", F), **meta)
    with pytest.raises(ModelError, match="ensemble member must be a mogan"):
        load_effect_model(tmp_path / "model.pt")


def test_reliability_bins_and_expected_calibration_error():
    p = np.array([0.05, 0.05, 0.95, 0.95, 0.55, 0.55])
    y = np.array([0, 0, 1, 1, 1, 0])
    r = cal.reliability(p, y)
    assert [b["n"] for b in r["bins"]] == [2, 0, 0, 0, 0, 2, 0, 0, 0, 2]
    assert r["ece"] == pytest.approx((2 * 0.05 + 2 * 0.05 + 2 * 0.05) / 6)
    assert r["brier"] == pytest.approx(np.mean((p - y) ** 2))


def test_platt_scaling_repairs_an_overconfident_model_and_the_spread_factor_covers():
    rng = np.random.default_rng(1)
    z = rng.normal(0, 2, 20000)
    y = (rng.random(z.size) < 1 / (1 + np.exp(-z))).astype(float)
    overconfident = 1 / (1 + np.exp(-3 * z))
    a, b = cal.fit_platt(overconfident, y)
    assert a == pytest.approx(1 / 3, abs=0.03) and abs(b) < 0.05
    before, after = cal.reliability(overconfident, y)["ece"], cal.reliability(cal.apply_platt(overconfident, (a, b)), y)["ece"]
    assert after < 0.02 < before
    ratio = np.abs(rng.normal(0, 2.0, 50000))  # errors twice the spread
    s = cal.fit_e1_scale(ratio, 0.9)
    assert s == pytest.approx(2.0, rel=0.03)
    assert cal.coverage(ratio / s)["0.9"] == pytest.approx(0.9, abs=0.01)
