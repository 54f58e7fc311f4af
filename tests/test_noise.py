"""Noise heads: a head learns where outcomes scatter, the ensemble's spread becomes that of the
members' mixture, the residuals are the place's own on the measured geometry, and an ensemble
refuses a calibration fitted with other heads."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from torch_geometric.data import Batch

from mogan_sym.models.checkpoint import ModelError, save_model
from mogan_sym.models.ensemble import Ensemble, load_effect_model, noise_sha256
from mogan_sym.models.noise import NOISE_FILE, PlaceNoise, fit_noise, laplace_nll, place_residuals, save_heads
from tests.test_models import graph
from tests.test_uncertainty import members


def test_a_head_learns_which_placements_scatter():
    # rows whose first input is positive scatter 10x more than the others
    g = torch.Generator().manual_seed(0)
    x = torch.randn(4000, 5, generator=g)
    scale = torch.where(x[:, :1] > 0, 1.0, 0.1).expand(-1, 2)
    r = torch.distributions.Laplace(torch.zeros_like(scale), scale).sample()
    head, info = fit_noise(x[:3000], r[:3000], val=(x[3000:], r[3000:]), epochs=30, hidden=16, batch_size=128)
    with torch.no_grad():
        b = head(x[3000:])
    noisy = x[3000:, 0] > 0
    assert b[noisy].median() / b[~noisy].median() > 5  # the true ratio is 10
    assert 0.6 < float(b[noisy].median()) < 1.6 and 0.06 < float(b[~noisy].median()) < 0.16
    assert info["val_nll"] < info["constant_nll"] - 0.3  # better than one scale for all
    assert torch.allclose(head.std(x[:3]), np.sqrt(2) * head(x[:3]))
    assert float(laplace_nll(torch.ones(2), torch.zeros(2))) == 0.0


def _geo_graph(k: int, rng: np.random.Generator):
    d = graph(k, rng)
    d.geo = torch.as_tensor(rng.normal(size=(k, 2)).astype(np.float32))
    return d


def test_residuals_are_the_place_error_on_the_measured_geometry():
    rng = np.random.default_rng(1)
    gs = [_geo_graph(k, rng) for k in (1, 2, 4, 3)]
    m = members(1, e1="geo")[0]
    inp, res = place_residuals(m, gs)
    stood = [d for d in gs if float(d.e3) < 0.5]
    assert inp.shape[0] == res.shape[0] == len(stood) > 0
    with torch.no_grad():
        for i, d in enumerate(stood):  # the member's place on its measured geometry, against the target's
            b = Batch.from_data_list([d])
            p = m(b, offsets=b.geo)
            want = d.e1[-1] - d.geo[-1] - p.place[0]
            assert torch.allclose(res[i], want, atol=1e-5)


def test_the_ensemble_spread_is_that_of_the_members_mixture():
    rng = np.random.default_rng(0)
    batch = Batch.from_data_list([graph(k, rng) for k in (1, 3, 5)])
    ms = members(3, e1="geo")
    plain = Ensemble(ms).eval()
    with torch.no_grad():
        before = plain(batch)
        for i, m in enumerate(ms):
            torch.manual_seed(10 + i)
            m.noise = PlaceNoise(m.net_e1.decoder[0].in_features, 8).eval()
        after = plain(batch)
        one = [m(batch) for m in ms]
    # the means do not move (to float rounding: without heads the members run stacked, models/fused.py)
    assert torch.allclose(before.e1, after.e1, atol=1e-6) and torch.allclose(before.e3, after.e3, atol=1e-6)
    e1s = torch.stack([p.e1 for p in one])
    noise = torch.stack([p.e1_noise for p in one])
    assert noise.shape == e1s.shape and (noise > 0).all()
    # each query's noise is the same for every node of its compound (it is the new object's place's)
    assert torch.allclose(noise[0, 1:4], noise[0, 1:2].expand(3, 2))
    want = (e1s.var(0, unbiased=False) + noise.pow(2).mean(0)).sqrt()
    assert torch.allclose(after.e1_std, want, atol=1e-6)
    assert (after.e1_std > before.e1_std).all()


def test_an_ensemble_refuses_a_calibration_fitted_with_other_heads(tmp_path):
    meta = {"edges": "chain:prev", "actions": ["center/up"], "ae_sha256": "x", "card": {}}
    ms = members(2, e1="geo")
    save_model(tmp_path / "model.pt", ms[0], **meta)
    save_model(tmp_path / "ensemble" / "s1" / "model.pt", ms[1], **meta)
    card = tmp_path / "ensemble" / "card.json"
    card.write_text(json.dumps({"calibration": {"platt": [1.0, 0.0], "e1_scale": 1.0}}))
    ens, _ = load_effect_model(tmp_path / "model.pt")
    assert not ens.has_noise
    heads = [PlaceNoise(m.net_e1.decoder[0].in_features, 8) for m in ms]
    noise = tmp_path / "ensemble" / NOISE_FILE
    save_heads(noise, heads, ["model.pt", "ensemble/s1/model.pt"])
    with pytest.raises(ModelError, match="calibration was fitted with other noise heads"):
        load_effect_model(tmp_path / "model.pt")
    ens, _ = load_effect_model(tmp_path / "model.pt", strict_calibration=False)  # what calibrate.py reads
    assert ens.has_noise
    card.write_text(json.dumps({"calibration": {"platt": [1.0, 0.0], "e1_scale": 1.0,
                                                "noise_sha256": noise_sha256(noise)}}))
    ens, _ = load_effect_model(tmp_path / "model.pt")
    assert ens.has_noise and all(m.noise is not None for m in ens.members)
    save_heads(noise, heads, ["model.pt", "ensemble/s9/model.pt"])  # fitted for other members
    with pytest.raises(ModelError, match="fitted for members"):
        load_effect_model(tmp_path / "model.pt", strict_calibration=False)
