"""An ensemble's members stacked into one network (models/fused.py) predict what the members do."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch_geometric.data import Batch

from mogan_sym.models.ensemble import Ensemble
from mogan_sym.models.features import make_graph
from mogan_sym.models.fused import fusable
from mogan_sym.models.prefix import GraphBatch
from mogan_sym.models.registry import make_model

F = 6


def _shared_batch(rng: np.random.Generator, sizes=(3, 1, 5, 7), query_graph=(0, 2, 2, 0, 1, 3, 3, 2)) -> GraphBatch:
    """Compounds with several children each, as a planner's round asks them."""
    compounds = [make_graph(rng.normal(size=(k, F)).astype(np.float32), rng.normal(size=F).astype(np.float32),
                            "chain:prev") for k in sizes]
    b = Batch.from_data_list(compounds)
    news = torch.from_numpy(rng.normal(size=(len(query_graph), F)).astype(np.float32))
    return GraphBatch(b.x, news, b.edge_index, b.batch, b.num_graphs, torch.tensor(query_graph))


def _ensemble(members: int = 3, seed: int = 0, **config) -> Ensemble:
    torch.manual_seed(seed)
    nets = [make_model("mogan", F, **config) for _ in range(members)]
    for m in nets:  # members normalise with their own statistics, as trained ones do
        m.set_stats(torch.randn(F) * 0.3, torch.rand(F) + 0.5)
    return Ensemble(nets, platt=(1.3, -0.2), e1_scale=1.7).eval()


def _both(ens: Ensemble, batch, **kw):
    with torch.inference_mode():
        fused = ens(batch, **kw)
        ens._fusable = False  # the members one by one
        plain = ens(batch, **kw)
        ens._fusable = True
    return fused, plain


@pytest.mark.parametrize("config", [{"e1": "geo"}, {"e1": "rise"}, {"e1": "geo", "layers": 3},
                                    {"e1": "rise", "embed": False}])
def test_the_stacked_members_predict_what_the_members_do(config):
    ens = _ensemble(**config)
    assert fusable(list(ens.members))
    batch = _shared_batch(np.random.default_rng(3))
    with torch.inference_mode():
        off_fused = ens.compound_offsets(batch)
        ens._fusable = False
        off_plain = ens.compound_offsets(batch)
        ens._fusable = True
    assert off_fused.shape == (16, 3, 2) and torch.allclose(off_fused, off_plain, atol=1e-5)
    for kw in ({}, {"offsets": off_plain}):
        fused, plain = _both(ens, batch, **kw)
        for f in ("e1", "e2", "hit", "e3", "e1_std") + (("place",) if config["e1"] == "geo" else ()):
            a, b = getattr(fused, f), getattr(plain, f)
            assert a.shape == b.shape and torch.allclose(a, b, atol=1e-5), f
        assert fused.e1_std.abs().max() > 1e-3  # the members disagree: the spread is compared, not zeros


def test_the_stacked_geo_rollout_builds_on_what_was_observed():
    ens = _ensemble(e1="geo", seed=4)
    batch = _shared_batch(np.random.default_rng(5))
    known = torch.full((16, 2), float("nan"))
    known[1] = torch.tensor([0.9, 2.4])  # compound 0's second object was seen there
    known[9] = torch.tensor([1.0, 1.6])
    with torch.inference_mode():
        fused = ens.compound_offsets(batch, known)
        ens._fusable = False
        plain = ens.compound_offsets(batch, known)
        unseen = ens.compound_offsets(batch)
    assert torch.allclose(fused, plain, atol=1e-5)
    assert not torch.allclose(fused, unseen, atol=1e-3)


def test_the_stack_is_used_at_inference_only_and_follows_the_weights():
    ens = _ensemble(e1="geo", seed=6)
    batch = _shared_batch(np.random.default_rng(7))
    with torch.no_grad():
        assert ens.fused() is not None
        before = ens(batch).e1.clone()
    assert ens.fused() is None  # gradients on: the members, so that training and fits see their graph
    ens.train()
    with torch.no_grad():
        assert ens.fused() is None
    ens.eval()
    with torch.no_grad():
        ens.members[1].net_e1.decoder[0].weight.add_(0.5)  # an optimiser step changes a weight in place
        after = ens(batch).e1
        ens._fusable = False
        want = ens(batch).e1
    assert not torch.allclose(before, after, atol=1e-3) and torch.allclose(after, want, atol=1e-5)


def test_only_what_the_stack_computes_exactly_is_stacked():
    assert not fusable([make_model("mogaan", F, e1="rise") for _ in range(2)])  # attention layers, not GCN
    assert not fusable([make_model("mogan", F, e1="node") for _ in range(2)])
    assert not fusable([make_model("mogan", F, e1="geo"), make_model("mogan", F, e1="geo", hidden=16)])
    m = [make_model("mogan", F, e1="geo") for _ in range(2)]
    m[0].noise = torch.nn.Linear(1, 1)  # a noise head: its spread is not the members' alone
    assert not fusable(m)
