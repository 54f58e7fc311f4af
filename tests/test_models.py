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


@pytest.mark.parametrize("name,config", [("mds", {}), ("mds", {"split": True}), ("moffan", {})])
def test_padded_models_take_up_to_14_and_say_so_beyond(name, config):
    rng = np.random.default_rng(0)
    model = make_model(name, F, **config)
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
    # options this code does not build: at the value that builds nothing (every shipped card's) a checkpoint loads, else refused
    obj = torch.load(path, weights_only=True)
    obj["config"].update(position=False, readout="pool", stack_prior=None)
    torch.save(obj, tmp_path / "old.pt")
    with torch.no_grad():
        assert torch.equal(load_model(tmp_path / "old.pt", sha)[0](batch).e1, model(batch).e1)
    obj["config"]["readout"] = "gru"
    torch.save(obj, tmp_path / "gru.pt")
    with pytest.raises(ModelError, match="gru.pt: trained with the MOGAN option readout"):
        load_model(tmp_path / "gru.pt")
    (tmp_path / "text.pt").write_text("hello")
    with pytest.raises(ModelError, match="text.pt"):
        load_model(tmp_path / "text.pt")
    with pytest.raises(ModelError, match="no such checkpoint"):
        load_model(tmp_path / "missing.pt")


def test_prefixes_hold_each_graphs_first_nodes_and_their_edges():
    from mogan_sym.models.prefix import prefixes

    rng = np.random.default_rng(3)
    gs = [graph(k, rng, "chain:both") for k in (1, 3, 2, 4)]
    b = Batch.from_data_list(gs)
    pref, g_of, j_of = prefixes(b.x, b.edge_index, b.batch, b.num_graphs)
    assert list(zip(g_of.tolist(), j_of.tolist())) == [(1, 1), (1, 2), (2, 1), (3, 1), (3, 2), (3, 3)]
    for p, (g, j) in enumerate(zip(g_of.tolist(), j_of.tolist())):
        nodes = pref.x[pref.batch == p]
        assert torch.equal(nodes, gs[g].x[:j]) and torch.equal(pref.new[p], gs[g].x[j])
        first = int((pref.batch < p).sum())
        edges = {(int(s) - first, int(t) - first) for s, t in pref.edge_index.T if pref.batch[s] == p}
        assert edges == {(int(s), int(t)) for s, t in compound_edges(j, "chain:both").T}


def test_telescoped_e1_is_the_rise_plus_the_rises_above_each_node():
    from mogan_sym.models.prefix import telescope

    # one graph of 4 nodes: rises of prefixes j = 1, 2, 3 are 1, 2, 4; the new object's is 10
    e1 = telescope(torch.tensor([[10.0, -10.0]]), torch.tensor([[1.0, -1.0], [2.0, -2.0], [4.0, -4.0]]),
                   torch.tensor([0, 0, 0]), torch.tensor([1, 2, 3]), torch.zeros(4, dtype=torch.long), 1)
    assert e1[:, 0].tolist() == [17.0, 16.0, 14.0, 10.0] and e1[:, 1].tolist() == [-17.0, -16.0, -14.0, -10.0]


def test_a_rise_model_answers_deep_nodes_with_its_own_prefix_predictions():
    rng = np.random.default_rng(4)
    model = make_model("mogan", F, e1="rise").eval()
    g = graph(5, rng)
    with torch.no_grad():
        full = model(Batch.from_data_list([g])).e1
        rises = []
        for j in range(1, 6):  # prefix j: nodes 0..j-1 with node j (or the new object) placed
            new = g.x[j] if j < 5 else g.new[0]
            h = make_graph(g.x[:j].numpy(), new.numpy(), "chain:prev")
            model.train()  # in training a rise model answers for the last node only
            p = model(Batch.from_data_list([h]))
            model.eval()
            assert p.e1.shape == (1, 2) and p.e1_index.tolist() == [j - 1]
            rises.append(p.e1[0])
    for i in range(5):
        assert torch.allclose(full[i], sum(rises[i:]), atol=1e-5)


def _places(compounds: list[np.ndarray]) -> np.ndarray:
    """Each node's (T - top, bottom - T) dm, for compounds given as (bottom, top) dm rows."""
    from mogan_sym.models.features import compound_offsets_from_boxes

    z = [np.zeros((len(bx), 2)) for bx in compounds]
    return np.concatenate([compound_offsets_from_boxes(np.c_[o, bx[:, :1] / 10, o, bx[:, 1:] / 10])
                           for o, bx in zip(z, compounds)])


def test_the_geo_rollout_rebuilds_each_compound_from_its_own_placements():
    from mogan_sym.models.prefix import rollout

    rng = np.random.default_rng(5)
    sizes = (1, 4, 2, 5)
    gs, boxes = [], []
    for k in sizes:  # true boxes of a compound (dm): bottoms and tops that nest, slide and stack
        bottom = np.concatenate([[0.0], rng.uniform(0.0, 2.0, size=k - 1)])
        top = bottom + rng.uniform(0.2, 1.0, size=k)
        boxes.append(np.stack([bottom, top], 1))
        gs.append(graph(k, rng))
    b = Batch.from_data_list(gs)
    ids = torch.arange(b.num_nodes, dtype=torch.float32)
    x = torch.cat([ids[:, None], b.x[:, 1:]], 1)  # column 0 names the node
    flat = torch.tensor(np.concatenate(boxes), dtype=torch.float32)
    seen = []

    def step(prefix, off):  # the truth: where the new node j sits below its prefix's top T
        nodes, new = prefix.x[:, 0].long(), prefix.new[:, 0].long()
        t = torch.zeros(prefix.num_graphs).scatter_reduce(0, prefix.batch, flat[nodes, 1], "amax", include_self=False)
        want = torch.stack([t[prefix.batch] - flat[nodes, 1], flat[nodes, 0] - t[prefix.batch]], 1)
        seen.append(torch.allclose(off, want, atol=1e-5))  # it was fed the places it built itself
        return torch.stack([flat[new, 1] - t, t - flat[new, 0]], 1)

    _, first = torch.unique_consecutive(b.batch, return_counts=True)
    height0 = flat[torch.cumsum(first, 0) - first, 1]
    got = rollout(step, x, b.edge_index, b.batch, b.num_graphs, height0)
    want = _places(boxes)
    assert len(seen) == max(sizes) - 1 and all(seen)
    assert np.allclose(got.numpy(), want, atol=1e-5)


def test_the_geo_rollout_builds_on_what_was_observed_in_place_of_its_own_places():
    from mogan_sym.models.prefix import rollout

    rng = np.random.default_rng(7)
    b = Batch.from_data_list([graph(4, rng), graph(3, rng)])
    fed = []

    def step(prefix, off):  # the model's own belief: every object stacks on the top, 1 dm tall
        fed.append(off.clone())
        return torch.tensor([[1.0, 0.0]]).repeat(prefix.num_graphs, 1)

    known = torch.full((7, 2), float("nan"))
    known[1] = torch.tensor([5.0, 7.0])  # graph 0's second object was seen at 5-7 dm
    known[4] = torch.tensor([0.0, 3.0])  # graph 1's first one stands 3 dm tall, not 2
    got = rollout(step, b.x, b.edge_index, b.batch, b.num_graphs, torch.tensor([2.0, 2.0]), known)
    built = [np.array([[0, 2], [5, 7], [7, 8], [8, 9]]), np.array([[0, 3], [3, 4], [4, 5]])]  # (bottom, top) dm
    want = _places(built)
    assert np.allclose(got.numpy(), want, atol=1e-5)
    assert torch.allclose(fed[1][:2], torch.tensor([[5.0, -7.0], [0.0, -2.0]]))  # the next step read the seen place
    plain = rollout(step, b.x, b.edge_index, b.batch, b.num_graphs, torch.tensor([2.0, 2.0]))
    assert not np.allclose(plain.numpy(), want)  # without the observation the model's own stack


@pytest.mark.parametrize("members", [1, 2])
def test_a_geo_rollout_extended_by_the_predicted_place_is_the_longer_compounds_rollout(members):
    """What the learned oracle keeps for a child instead of rolling its compound out again."""
    from mogan_sym.models.ensemble import Ensemble
    from mogan_sym.models.prefix import extend

    rng = np.random.default_rng(8)
    torch.manual_seed(3)
    nets = [make_model("mogan", F, e1="geo").eval() for _ in range(members)]
    model = nets[0] if members == 1 else Ensemble(nets)
    for k in (1, 3, 6):
        g = graph(k, rng)
        longer = make_graph(np.vstack([g.x.numpy(), g.new.numpy()]), g.new[0].numpy(), "chain:prev")
        with torch.no_grad():
            off = model.compound_offsets(Batch.from_data_list([g]))
            p = model(Batch.from_data_list([g]), offsets=off)
            want = model.compound_offsets(Batch.from_data_list([longer]))
        assert p.place.shape == ((1, 2) if members == 1 else (1, members, 2))
        got = extend(off, p.place[0])
        assert got.shape == want.shape and torch.allclose(got, want, atol=1e-5)
        assert not torch.allclose(extend(off, p.place[0] + 0.1), want, atol=1e-3)  # the place matters


def test_extending_many_compounds_at_once_is_extending_each():
    """What the learned oracle does for all expanded children of a round (prefix.extend_many)."""
    from mogan_sym.models.prefix import extend, extend_many

    torch.manual_seed(9)
    offsets = [torch.randn(k, 5, 2) for k in (1, 4, 2, 7)]
    places = torch.randn(4, 5, 2)  # some below the top (negative rise), some above
    got = extend_many(offsets, places)
    assert all(torch.equal(g, extend(o, p)) for g, o, p in zip(got, offsets, places))


def test_a_geo_model_answers_every_node_from_one_place_below_the_top():
    rng = np.random.default_rng(6)
    model = make_model("mogan", F, e1="geo").eval()
    g = graph(4, rng)
    off = torch.tensor([[0.5, -1.5], [0.0, -1.0], [0.3, -0.6], [0.1, -0.3]])
    with torch.no_grad():
        p = model(Batch.from_data_list([g]), offsets=off)
        other = model(Batch.from_data_list([g]), offsets=off + torch.tensor([[0.2, 0.0]]))
    u = p.e1 - off  # the new object's place below the top, the same for every node
    assert torch.allclose(u, u[:1].expand_as(u), atol=1e-5)
    assert not torch.allclose(p.e1, other.e1)  # the places are read, not only added
    model.train()
    g.geo = off
    t = model(Batch.from_data_list([g]))
    assert t.e1.shape == (1, 2) and t.e1_index.tolist() == [3]  # trained on the last node, measured places


def test_training_on_two_folders_keeps_each_folders_own_split(tmp_path):
    """Several training folders are joined part by part: the first folder's validation split
    is the same with or without another beside it, and the card names every folder."""
    import shutil
    from dataclasses import replace
    from pathlib import Path

    from mogan_sym.learning.fit import card_folders, dataset_splits, train_and_save
    from mogan_sym.models.checkpoint import load_autoencoder
    from mogan_sym.models.paths import AE_PATH
    from mogan_sym.models.train import TrainConfig

    shard = Path(__file__).resolve().parent / "fixtures" / "linear_shard"
    other = tmp_path / "other"
    shutil.copytree(shard, other)
    ae = load_autoencoder(AE_PATH)
    (_, val1, _), sets1, _ = dataset_splits(shard, ae, "chain:prev")
    (train2, val2, _), sets2, _ = dataset_splits([shard, other], ae, "chain:prev", points=60)
    assert [len(d) for d in sets2] == [60, 100] and len(sets1) == 1
    (_, val60, _), _, _ = dataset_splits(shard, ae, "chain:prev", points=60)
    assert len(val2) == len(val60) + len(val1) > len(val60)
    for a, b in zip(val2, val60 + val1):
        assert torch.equal(a.e1, b.e1) and int(a.episode) == int(b.episode)
    cfg = replace(TrainConfig(), max_epochs=1, patience=1, max_seconds=60)
    card = train_and_save([shard, other], "mogan", tmp_path / "m" / "model.pt", cfg=cfg, progress=False, e1="rise")
    folders, hashes = card_folders(card)
    assert folders == [str(shard), str(other)] and hashes[0] == hashes[1] == sets1[0].sha256()
    assert card["data"]["points"] == 100 and card["data"]["split"]["val"] == 2 * len(val1)


def test_the_split_mds_is_three_networks_each_stopped_on_its_own_effect():
    """As MOGAN's: every weight belongs to one effect's group, so that each group keeps its own
    best epoch; the paper's single network has one group judged on the summed loss."""
    torch.manual_seed(0)
    split, single = make_model("mds", F, split=True), make_model("mds", F)
    assert 44_000 <= split.parameter_count() <= 52_000
    groups = split.stopping_groups()
    assert sorted(groups.values()) == [("e1",), ("e2", "hit"), ("e3",)]
    weights = [n for n, _ in split.named_parameters()]
    assert all(sum(n.startswith(g) for g in groups) == 1 for n in weights)
    assert single.stopping_groups() == {"": ("e1", "e2", "hit", "e3")}
    rng = np.random.default_rng(4)
    data = [graph(int(k), rng) for k in rng.integers(1, 8, size=16)]
    split.set_stats(torch.zeros(F), torch.ones(F))
    opt = torch.optim.Adam(split.parameters(), lr=3e-3)
    batch = Batch.from_data_list(data)
    for _ in range(300):  # only E1's network moves under an E1 loss: the three share nothing
        loss = (split(batch).e1 - batch.e1).abs().mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    torch.manual_seed(0)
    fresh = make_model("mds", F, split=True)
    moved = {g: any(not torch.equal(a, b) for (n, a), (_, b) in zip(split.named_parameters(), fresh.named_parameters())
                    if n.startswith(g)) for g in groups}
    assert moved == {"net_e1.": True, "net_e2.": False, "net_e3.": False}


@pytest.mark.parametrize("name,config", [("mogan", {}), ("mogan", {"e1": "geo"}), ("mogan", {"e1": "rise"}),
                                         ("mogaan", {}), ("moffan", {})])
def test_queries_sharing_a_compound_are_answered_as_if_each_had_its_own(name, config):
    """The learned oracle's batches: the children of one state share its compound (one encoder
    pass), and each child gets exactly what a graph of its own would give."""
    from mogan_sym.models.prefix import GraphBatch

    rng = np.random.default_rng(11)
    torch.manual_seed(5)
    model = make_model(name, F, **config).eval()
    assert model.shares_compounds and not make_model("mds", F).shares_compounds
    compounds = [graph(k, rng) for k in (3, 1, 5)]
    query_graph = [0, 2, 2, 0, 1, 2]  # not grouped by compound, one compound with one child
    news = rng.normal(size=(len(query_graph), F)).astype(np.float32)
    each = Batch.from_data_list([make_graph(compounds[c].x.numpy(), news[q], "chain:prev")
                                 for q, c in enumerate(query_graph)])
    shared = Batch.from_data_list(compounds)
    shared = GraphBatch(shared.x, torch.from_numpy(news), shared.edge_index, shared.batch, shared.num_graphs,
                        torch.tensor(query_graph))
    with torch.no_grad():
        kw = {}
        if config.get("e1") in ("rise", "geo"):  # offsets per compound node, as the oracle keeps them per state
            off = model.compound_offsets(shared)
            kw = {"offsets": off}
            first = np.cumsum([0] + [c.num_nodes for c in compounds])
            each_kw = {"offsets": torch.cat([off[first[c]:first[c + 1]] for c in query_graph])}
        else:
            each_kw = {}
        a, b = model(shared, **kw), model(each, **each_kw)
    assert a.e1.shape == b.e1.shape == (sum(compounds[c].num_nodes for c in query_graph), 2)
    for f in ("e1", "e2", "hit", "e3") + (("place",) if config.get("e1") == "geo" else ()):
        assert torch.allclose(getattr(a, f), getattr(b, f), atol=1e-5), f
    assert not torch.allclose(a.e2[0:3], a.e2[13:16], atol=1e-3)  # queries 0 and 3: one compound, two new objects


def test_gcn_layers_on_the_batchs_normalised_edges_are_pyg_gcnconv():
    """The GCN layers take the batch's normalised edges (``gcn_edges``, computed once per batch) instead of
    normalising in every layer: the shipped checkpoints were trained with GCNConv's own normalisation."""
    from torch_geometric.nn import GCNConv

    from mogan_sym.models.mogan import gcn_edges
    from mogan_sym.models.prefix import GraphBatch

    rng = np.random.default_rng(2)
    b = Batch.from_data_list([graph(k, rng) for k in (1, 4, 7)])
    shared = GraphBatch(b.x, b.new, b.edge_index, b.batch, b.num_graphs)
    net = make_model("mogan", F).net_e2
    assert net.gcn and not net.conv1.normalize
    plain = GCNConv(F, 32)  # normalises itself
    plain.load_state_dict(net.conv1.state_dict())
    with torch.no_grad():
        want = plain(b.x, b.edge_index)
        assert torch.allclose(net.conv1(b.x, *gcn_edges(b)), want, atol=1e-6)
        assert torch.allclose(net.conv1(b.x, *gcn_edges(shared)), want, atol=1e-6)
    assert shared.gcn_edges is not None and gcn_edges(shared) is shared.gcn_edges  # kept for the other networks
