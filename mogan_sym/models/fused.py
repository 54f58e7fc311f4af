"""An ensemble's networks run as one: the members' effect networks stacked along a leading axis.

An ensemble of K MOGANs is 3K small networks (E1, E2, E3 per member). Called one by one on a
planner's batch (a few hundred nodes), each layer is a fraction of a millisecond of framework
work for little arithmetic, and a search spends most of its oracle time there. Here every layer
of the 3K networks is one batched matrix product (``torch.baddbmm`` over stacked weights), their
graph aggregation one ``index_add_`` and their max pooling one segment reduction, and each decoder's
first layer is applied where its inputs live (per query, compound, node) before the rows are
gathered: the same functions and weights, summed in another order (the predictions agree with the
members' to float32 rounding, ~1e-8 m; ``tests/test_fused.py``).

:func:`fusable` says which ensembles it serves (MOGANs with GCN layers and ``geo`` or ``rise``
E1, no noise heads); :class:`~mogan_sym.models.ensemble.Ensemble` uses it at
inference and its members everywhere else (training, calibration fits, anything with gradients).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn
from torch.nn import functional as F

from mogan_sym.models.mogan import GraphEffectNet, Mogan, gcn_edges
from mogan_sym.models.prefix import QueryRows, graph_layout, prefixes, query_rows, rollout, telescope

SLOPE = 0.01  # nn.LeakyReLU's default, as every MOGAN layer uses it


def fusable(members: Sequence[nn.Module]) -> bool:
    """Whether :class:`FusedEnsemble` computes exactly what ``members`` compute one by one."""
    first = members[0]
    return all(type(m) is Mogan and m.config == first.config for m in members) and (
        first.e1_mode in ("geo", "rise") and all(m.noise is None for m in members))


def _stack(layers: Sequence[nn.Linear], out: int | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """(G, in, out) weights and (G, 1, out) biases of G linear layers (torch's or PyG's; zero columns past a
    layer's own out)."""
    width = out or layers[0].weight.shape[0]
    w = torch.zeros(len(layers), layers[0].weight.shape[1], width)
    b = torch.zeros(len(layers), 1, width)
    for g, lin in enumerate(layers):
        n = lin.weight.shape[0]
        w[g, :, :n] = lin.weight.detach().T
        if lin.bias is not None:
            b[g, 0, :n] = lin.bias.detach()
    return w, b


def _linears(seq: nn.Sequential) -> list[nn.Linear]:
    return [m for m in seq if isinstance(m, nn.Linear)]


def _embedding(net: GraphEffectNet) -> nn.Sequential:
    assert net.embed is not None  # fused members share one configuration: all embed, or none
    return net.embed


class StackedEncoders(nn.Module):
    """G ``GraphEffectNet`` encoders (embedding, GCN layers, mean and max pooling) as one."""

    def __init__(self, nets: list[GraphEffectNet]) -> None:
        super().__init__()
        self.embed = None
        if nets[0].embed is not None:
            self.embed = [_stack([_linears(_embedding(n))[i] for n in nets]) for i in range(2)]
        self.convs = []
        for j in range(2 + len(nets[0].more)):
            convs = [(n.conv1, n.conv2, *n.more)[j] for n in nets]
            w, _ = _stack([c.lin for c in convs])
            self.convs.append((w, torch.stack([c.bias.detach() for c in convs])[:, None, :]))

    def forward(self, x: torch.Tensor, batch) -> tuple[torch.Tensor, torch.Tensor]:
        """``x`` (G, N, f) normed features (with geo offsets); (node latents (G, N, H), pooled (G, B, 2H))."""
        b, n_graphs = batch.batch, batch.num_graphs
        if self.embed is not None:
            (w1, b1), (w2, b2) = self.embed
            x = x + torch.baddbmm(b2, F.leaky_relu(torch.baddbmm(b1, x, w1), SLOPE), w2)
        ei, ew = gcn_edges(batch)
        src, dst = ei
        h = x
        for w, bias in self.convs:
            hw = torch.bmm(h, w)
            agg = torch.zeros_like(hw).index_add_(1, dst, hw.index_select(1, src) * ew[None, :, None])
            h = F.leaky_relu(agg + bias, SLOPE)
        sizes, _ = graph_layout(b, n_graphs)
        total = h.new_zeros((h.shape[0], n_graphs, h.shape[2])).index_add_(1, b, h)
        mean = total / sizes.clamp_min(1)[None, :, None].to(h.dtype)
        # nodes are grouped by graph (graph_layout and every batch here rely on it): a segment max, ~6x faster
        # than a scatter
        top = torch.segment_reduce(h.permute(1, 0, 2), "max", lengths=sizes, axis=0).permute(1, 0, 2)
        return h, torch.cat([mean, top], dim=2)


class StackedDecoders(nn.Module):
    """G decoder MLPs as one; each output padded to the widest. The first layer reads [new object, pooled
    summary, node latent] and is applied to each part where it lives (per query, graph, node) before the
    rows are gathered: the same sum, without forming the (query, node) rows' inputs."""

    def __init__(self, nets: list[GraphEffectNet], parts: tuple[int, int, int]) -> None:
        super().__init__()
        n_layers = len(_linears(nets[0].decoder))
        out = max(_linears(n.decoder)[-1].weight.shape[0] for n in nets)
        layers = [_stack([_linears(n.decoder)[i] for n in nets], out if i == n_layers - 1 else None)
                  for i in range(n_layers)]
        w1, self.b1 = layers[0]
        self.w_new, self.w_pool, self.w_node = torch.split(w1, list(parts), dim=1)
        self.rest = layers[1:]

    def forward(self, new: torch.Tensor, pooled: torch.Tensor, node: torch.Tensor, rows: QueryRows,
                per_graph: bool) -> torch.Tensor:
        """(G, Q, out) per query at its compound's last node (``per_graph``), else (G, M, out) per row."""
        pq = torch.baddbmm(self.b1, new, self.w_new) + torch.bmm(pooled, self.w_pool).index_select(1, rows.graph)
        at_node = torch.bmm(node, self.w_node)
        if per_graph:
            h = pq + at_node.index_select(1, rows.last)
        else:
            h = pq.index_select(1, rows.query) + at_node.index_select(1, rows.node)
        for w, b in self.rest:
            h = torch.baddbmm(b, F.leaky_relu(h, SLOPE), w)
        return h


class FusedEnsemble(nn.Module):
    """The members' raw predictions, computed at once: E1 (K, M, 2), E2 (K, M, 4), hit (K, M, 4),
    E3 logits (K, Q) and, in geo mode, each member's place (K, Q, 2)."""

    def __init__(self, members: list[Mogan]) -> None:
        super().__init__()
        self.k = len(members)
        self.mode = members[0].e1_mode
        self.x_mean, self.x_std = members[0].x_mean, members[0].x_std
        self._norm: list[tuple[torch.Tensor, torch.Tensor]] | None
        if any(not torch.equal(m.x_mean, self.x_mean) or not torch.equal(m.x_std, self.x_std) for m in members):
            self._norm = [(m.x_mean, m.x_std) for m in members]  # members normalise on their own statistics
        else:
            self._norm = None
        self.first_member = members[0]  # its perceived height of each compound's first object starts every rollout
        e1 = [m.net_e1 for m in members]
        rest = [m.net_e2 for m in members] + [m.net_e3 for m in members]
        self.enc_all = StackedEncoders(e1 + rest)
        self.enc_e1 = StackedEncoders(e1)  # the rollout and the prefixes need the E1 networks alone
        feat, hidden = members[0].feat_dim, members[0].hidden
        self.dec_e1 = StackedDecoders(e1, (feat, 2 * hidden, hidden))
        self.dec_rest = StackedDecoders(rest, (feat, 2 * hidden, hidden))

    def _normed(self, t: torch.Tensor) -> torch.Tensor:
        """(K, n, F) each member's normalisation of ``t`` (n, F)."""
        if self._norm is None:
            return ((t - self.x_mean) / self.x_std).expand(self.k, -1, -1)
        return torch.stack([(t - m) / s for m, s in self._norm])

    def _e1_nets(self, x: torch.Tensor, new: torch.Tensor, batch, rows: QueryRows) -> torch.Tensor:
        """(K, Q, out) the E1 networks' answer per query, from normed inputs (K, N, f) and (K, Q, F)."""
        node, pooled = self.enc_e1(x, batch)
        return self.dec_e1(new, pooled, node, rows, per_graph=True)

    def compound_offsets(self, batch, known: torch.Tensor | None = None) -> torch.Tensor:
        """(N, K, 2): what ``Mogan.compound_offsets`` gives for each member."""
        x = self._normed(batch.x)
        if self.mode == "geo":
            height0 = self.first_member.first_heights(batch, x[0])
            xs = x.permute(1, 0, 2)  # (N, K, F): rollout indexes nodes first

            def step(g, off):
                return self._e1_nets(torch.cat([g.x.permute(1, 0, 2), off.permute(1, 0, 2)], 2),
                                     g.new.permute(1, 0, 2), g, query_rows(g))[..., :2].permute(1, 0, 2)

            return rollout(step, xs, batch.edge_index, batch.batch, batch.num_graphs, height0, known, members=self.k)
        pref, g_of, j_of = prefixes(x.permute(1, 0, 2), batch.edge_index, batch.batch, batch.num_graphs)
        if pref.num_graphs:
            rise_pref = self._e1_nets(pref.x.permute(1, 0, 2), pref.new.permute(1, 0, 2), pref, query_rows(pref))
        else:
            rise_pref = x.new_zeros((self.k, 0, 2))
        zero = x.new_zeros((batch.num_graphs, 2))
        return torch.stack([telescope(zero, rise_pref[m], g_of, j_of, batch.batch, batch.num_graphs)
                            for m in range(self.k)], dim=1)

    def forward(self, batch, offsets: torch.Tensor, rows: QueryRows) -> dict[str, torch.Tensor]:
        """``offsets`` (N, K, 2): each member's compound offsets (:meth:`compound_offsets`)."""
        x, new = self._normed(batch.x), self._normed(batch.new)
        off = offsets.permute(1, 0, 2)  # (K, N, 2)
        xg = torch.cat([x, off], dim=2) if self.mode == "geo" else x
        node, pooled = self.enc_all(xg.repeat(3, 1, 1), batch)
        k = self.k
        out1 = self.dec_e1(new, pooled[:k], node[:k], rows, per_graph=True)
        out = self.dec_rest(new.repeat(2, 1, 1), pooled[k:], node[k:], rows, per_graph=False)
        e3_rows = out[k:, :, 0]
        e3 = e3_rows.new_zeros((k, rows.num_queries)).index_add_(1, rows.query, e3_rows)
        e3 = e3 / torch.bincount(rows.query, minlength=rows.num_queries).clamp_min(1).to(e3.dtype)
        u = out1[..., :2]
        res = {"e1": u.index_select(1, rows.query) + off.index_select(1, rows.node), "e2": out[:k, :, :4],
               "hit": out[:k, :, 4:8], "e3": e3}
        if self.mode == "geo":
            res["place"] = u
        return res

