"""Models on synthetic graphs: they learn, take any compound size, respect placement order only."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch_geometric.data import Batch

from mogan_sym.models.autoencoder import AutoEncoder, state_sha256
from mogan_sym.models.checkpoint import ModelError, load_model, save_model
from mogan_sym.models.features import make_graph
from mogan_sym.models.graph import compound_edges
from mogan_sym.models.losses import effect_loss
from mogan_sym.models.registry import MODELS, make_model

F = 6


def graph(k: int, rng: np.random.Generator, rule: str = "chain:prev"):
    return make_graph(rng.normal(size=(k, F)).astype(np.float32), rng.normal(size=F).astype(np.float32), rule,
                      e1=rng.normal(size=(k, 2)).astype(np.float32), e2=rng.normal(size=(k, 4)).astype(np.float32),
                      hit=(rng.random((k, 4)) > 0.5).astype(np.float32),
                      e3=np.array([float(rng.random() > 0.5)], dtype=np.float32), tower=torch.tensor([k]),
                      episode=torch.tensor([0]))


def test_parameter_counts_near_the_paper():
    counts = {n: make_model(n, F).parameter_count() for n in MODELS}
    assert 44_000 <= counts["mogan"] <= 50_000  # the paper's 46,786
    assert counts["mds"] >= counts["mogan"]  # the paper's baseline: no fewer parameters
    assert 44_000 <= counts["mogaan"] <= 52_000 and 44_000 <= counts["moffan"] <= 52_000


@pytest.mark.parametrize("name", ["mogan", "mogaan"])
def test_graph_models_take_any_size_from_1_to_20(name):
    rng = np.random.default_rng(0)
    model = make_model(name, F)
    batch = Batch.from_data_list([graph(k, rng) for k in range(1, 21)])
    with torch.no_grad():
        p = model(batch)
    assert p.e1.shape == (210, 2) and p.e2.shape == (210, 4) and p.hit.shape == (210, 4) and p.e3.shape == (20,)
    assert torch.isfinite(p.e1).all() and torch.isfinite(p.e3).all()


@pytest.mark.parametrize("name", ["mds", "moffan"])
def test_padded_models_take_up_to_14_and_say_so_beyond(name):
    rng = np.random.default_rng(0)
    model = make_model(name, F)
    with torch.no_grad():
        p = model(Batch.from_data_list([graph(k, rng) for k in range(1, 15)]))
        assert p.e1.shape == (105, 2)
        with pytest.raises(ValueError, match="at most 14"):
            model(Batch.from_data_list([graph(15, rng)]))


@pytest.mark.parametrize("name", sorted(MODELS))
def test_every_model_overfits_a_small_batch(name):
    rng = np.random.default_rng(1)
    data = [graph(int(k), rng) for k in rng.integers(1, 8, size=16)]
    torch.manual_seed(0)
    model = make_model(name, F)
    model.set_stats(torch.zeros(F), torch.ones(F))
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    batch = Batch.from_data_list(data)
    first = None
    for _ in range(400):
        loss, _ = effect_loss(model(batch), batch)
        first = float(loss.detach()) if first is None else first
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert float(loss.detach()) < first / 10, (first, float(loss.detach()))


@pytest.mark.parametrize("name", ["mogan", "mogaan"])
def test_predictions_do_not_depend_on_node_storage_order(name):
    rng = np.random.default_rng(2)
    g = graph(7, rng)
    perm = torch.from_numpy(rng.permutation(7))
    inv = torch.argsort(perm)
    shuffled = g.clone()
    shuffled.x = g.x[perm]
    shuffled.edge_index = inv[g.edge_index]  # node perm[j] is stored at j
    model = make_model(name, F)
    with torch.no_grad():
        a, b = model(Batch.from_data_list([g])), model(Batch.from_data_list([shuffled]))
    assert torch.allclose(a.e1[perm], b.e1, atol=1e-5) and torch.allclose(a.e3, b.e3, atol=1e-5)
    # ...but the placement order the edges encode does matter
    reversed_edges = g.clone()
    reversed_edges.edge_index = torch.as_tensor(compound_edges(7, "chain:next"))
    with torch.no_grad():
        c = model(Batch.from_data_list([reversed_edges]))
    assert not torch.allclose(a.e1, c.e1, atol=1e-4)


def test_edge_rules():
    assert compound_edges(1).tolist() == [[0], [0]]
    e = compound_edges(3, "chain:prev")
    assert {(int(s), int(t)) for s, t in e.T} == {(1, 0), (2, 1), (0, 0), (1, 1), (2, 2)}
    assert compound_edges(3, "chain:both").shape[1] == 7
    # a bridge: left leg, right leg, top across both
    boxes = np.array([[-0.09, -0.03, 0, -0.03, 0.03, 0.06], [0.03, -0.03, 0, 0.09, 0.03, 0.06],
                      [-0.05, -0.05, 0.06, 0.05, 0.05, 0.16]])
    alg1 = {(int(s), int(t)) for s, t in compound_edges(3, "alg1:prev", boxes).T if s != t}
    assert alg1 == {(2, 1)}  # Algorithm 1 never links the top to the first leg
    allp = {(int(s), int(t)) for s, t in compound_edges(3, "alg1_all:prev", boxes).T if s != t}
    assert allp == {(2, 1), (2, 0)}
    with pytest.raises(ValueError, match="edge rule"):
        compound_edges(2, "ring:prev")


def test_checkpoint_roundtrip_and_clear_errors(tmp_path):
    rng = np.random.default_rng(3)
    model = make_model("mogan", F)
    ae = AutoEncoder()
    sha = state_sha256(ae)
    path = tmp_path / "m.pt"
    save_model(path, model, edges="chain:prev", actions=["center/up"], ae_sha256=sha, card={"note": "test"})
    loaded, meta = load_model(path, sha)
    batch = Batch.from_data_list([graph(4, rng)])
    with torch.no_grad():
        assert torch.equal(model(batch).e1, loaded(batch).e1)
    assert meta["edges"] == "chain:prev" and (tmp_path / "card.json").exists()
    with pytest.raises(ModelError, match="m.pt: trained on features of another autoencoder"):
        load_model(path, "0" * 64)
    truncated = tmp_path / "t.pt"
    truncated.write_bytes(path.read_bytes()[:500])
    with pytest.raises(ModelError, match="t.pt: corrupt or truncated"):
        load_model(truncated)
    obj = torch.load(path, weights_only=True)
    obj["config"]["feat_dim"] = 10
    torch.save(obj, tmp_path / "other.pt")
    with pytest.raises(ModelError, match="other.pt: weights do not fit a mogan"):
        load_model(tmp_path / "other.pt")
    (tmp_path / "text.pt").write_text("hello")
    with pytest.raises(ModelError, match="text.pt"):
        load_model(tmp_path / "text.pt")
    with pytest.raises(ModelError, match="no such checkpoint"):
        load_model(tmp_path / "missing.pt")
