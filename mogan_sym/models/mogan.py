"""MOGAN: graph convolutions over the compound; mean and max of the node latents;
[new object, pooled, queried node latent] through a 3-layer linear decoder; LeakyReLU.

The paper's network is ``Mogan(embed=False, layers=2)`` trained with MSE (``--paper``). What is
added, each measured against it on the same data and budget (README, "Learning"):

* ``embed``: a small residual per-node layer (features + MLP(features)) before the graph
  layers. A GCN layer adds a node's features to its neighbours' with one weight matrix, which
  blurs which object is which.
* ``position``: each node also carries its depth below the compound's top and its index from
  the bottom (/10), so a node knows where in the compound it is.
* ``readout="gru"``: a bidirectional GRU over the node latents in placement order beside the
  pooling; each node's decoder input then sums up everything above and below it.
* ``readout="attn"``: beside the pooling, the new object attends over its compound's node latents
  (query from its features, keys and values from the nodes'), so the decoder reads the node it
  will come to rest on or slide down to, however deep -- two graph layers see two nodes down.
* ``e1="rise"``: the E1 network predicts only the new object's rise over the compound's last
  object, and every node's E1 is the telescoped sum of rises over the compound's prefixes
  (:mod:`mogan_sym.models.prefix`); trained on the last node of every placement.
* ``e1="geo"``: every network also reads, per node, where the object sits below the compound's
  top T, (T - top_i, bottom_i - T) in dm; the E1 network predicts only the new object's place
  (top_n - T, T - bottom_n), and E1_i is that plus node i's place -- exact for every node once
  the compound's geometry is known. Trained on the measured geometry before each placement;
  when predicting, the model rolls the compound out itself from the first object's perceived
  height (:func:`~mogan_sym.models.prefix.rollout`), so the test error uses no more than the
  object features and the order (``geo_train="rollout"`` trains on that rollout too, every node's
  E1 against its target, instead of on the measured geometry and the last node; ``"both"``: the
  two losses together); in closed loop what the camera observed replaces its own places in that
  rollout (``known``), and the objects above build on it.
* ``stack_prior`` (with ``e1="rise"``; the camera's height in m): the rise is predicted as a
  residual over "rests on top of the last object", (h_new, -h_last), each object's height read
  from its perceived ``depth_min`` (column ``depth_col``) as camera height - depth_min. The
  network then learns only where objects nest, slide or tip, not the heights themselves.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F
from torch.nn.utils.rnn import pack_padded_sequence, pad_packed_sequence
from torch_geometric.data import Batch
from torch_geometric.nn import GCNConv, global_max_pool, global_mean_pool
from torch_geometric.nn.conv.gcn_conv import gcn_norm
from torch_geometric.utils import scatter, softmax, to_dense_batch

from mogan_sym.models.base import CompoundNet, Prediction, ThreeNetModel, mlp
from mogan_sym.models.features import DM
from mogan_sym.models.noise import MIN_SCALE, SQRT2
from mogan_sym.models.prefix import GraphBatch, QueryRows, graph_layout, prefixes, query_rows, rollout, telescope

READOUTS = ("pool", "gru", "attn")
E1_MODES = ("node", "rise", "geo")
# geo mode's training geometry: the measured one (the last node's E1), the model's own rollout (every node's), or both
GEO_TRAIN = ("measured", "rollout", "both")


def node_positions(batch_vec: torch.Tensor, num_graphs: int) -> torch.Tensor:
    """(N, 2): each node's depth below its compound's top and its index from the bottom, /10."""
    sizes, first = graph_layout(batch_vec, num_graphs)
    idx = torch.arange(batch_vec.numel()) - first[batch_vec]
    return torch.stack([sizes[batch_vec] - 1 - idx, idx], dim=1).float() / 10.0


def gcn_edges(batch) -> tuple[torch.Tensor, torch.Tensor]:
    """(edge index with self-loops, symmetric degree weights): what every ``GCNConv`` would compute
    from ``batch.edge_index`` (``gcn_norm``); kept on a :class:`GraphBatch`, which an ensemble's
    members and their three networks share."""
    edges = getattr(batch, "gcn_edges", None)
    if edges is None:
        edges = gcn_norm(batch.edge_index, None, batch.batch.numel(), add_self_loops=True, dtype=batch.x.dtype)
        if isinstance(batch, GraphBatch):
            batch.gcn_edges = edges
    return edges


class NewObjectAttention(nn.Module):
    """One head of scaled dot-product attention from each query's new object over its compound's nodes."""

    def __init__(self, feat_dim: int, node_dim: int, width: int) -> None:
        super().__init__()
        self.q, self.k, self.v = nn.Linear(feat_dim, width), nn.Linear(node_dim, width), nn.Linear(node_dim, width)
        self.scale = width ** -0.5

    def forward(self, new: torch.Tensor, node: torch.Tensor, rows: QueryRows) -> torch.Tensor:
        """(Q, width): per query, its nodes' values weighted by softmax(q . k)."""
        score = (self.q(new)[rows.query] * self.k(node)[rows.node]).sum(1) * self.scale
        w = softmax(score, rows.query, num_nodes=rows.num_queries)
        return scatter(w[:, None] * self.v(node)[rows.node], rows.query, dim=0, dim_size=rows.num_queries,
                       reduce="sum")


class GraphEffectNet(CompoundNet):
    """One effect network; ``conv`` builds each graph layer (GCNConv here, GATConv in MOGAAN).

    ``per_graph`` answers once per graph, from its last node (the rise), instead of per node.
    """

    def __init__(self, feat_dim: int, out_dim: int, hidden: int, decoder: tuple[int, int], conv=GCNConv,
                 layers: int = 2, embed: bool = True, position: bool = False, readout: str = "pool",
                 per_graph: bool = False, extra: int = 0) -> None:
        super().__init__()
        self.position, self.readout, self.per_graph = position, readout, per_graph
        f = feat_dim + extra + (2 if position else 0)
        self.embed = mlp([f, hidden, f]) if embed else None
        # GCN layers are handed the batch's normalised edges (gcn_edges: once per batch, not once per layer)
        self.gcn = issubclass(conv, GCNConv)
        make = (lambda a, b: conv(a, b, normalize=False)) if self.gcn else conv
        self.conv1 = make(f, hidden)  # named as in the first shipped checkpoints
        self.conv2 = make(hidden, hidden)
        self.more = nn.ModuleList([make(hidden, hidden) for _ in range(layers - 2)])
        self.act = nn.LeakyReLU()
        self.gru = nn.GRU(hidden, hidden // 2, batch_first=True, bidirectional=True) if readout == "gru" else None
        self.attend = NewObjectAttention(feat_dim, hidden, hidden) if readout == "attn" else None
        width = feat_dim + 3 * hidden + (hidden if readout in ("gru", "attn") else 0)
        self.decoder = mlp([width, decoder[0], decoder[1], out_dim])

    def per_query(self, new: torch.Tensor, node: torch.Tensor, rows: QueryRows) -> tuple[torch.Tensor, ...]:
        return () if self.attend is None else (self.attend(new, node, rows),)

    def encode(self, x: torch.Tensor, batch: Batch) -> tuple[torch.Tensor, torch.Tensor]:
        b, n_graphs = batch.batch, batch.num_graphs
        if self.position:
            x = torch.cat([x, node_positions(b, n_graphs)], dim=1)
        if self.embed is not None:
            x = x + self.embed(x)
        h = x
        edges = gcn_edges(batch) if self.gcn else (batch.edge_index,)
        for conv in (self.conv1, self.conv2, *self.more):
            h = self.act(conv(h, *edges))
        pooled = torch.cat([global_mean_pool(h, b, n_graphs), global_max_pool(h, b, n_graphs)], dim=1)
        parts = [h]
        if self.gru is not None:
            dense, mask = to_dense_batch(h, b, batch_size=n_graphs)
            sizes = mask.sum(1)
            packed = pack_padded_sequence(dense, sizes.cpu(), batch_first=True, enforce_sorted=False)
            seq, _ = pad_packed_sequence(self.gru(packed)[0], batch_first=True, total_length=dense.shape[1])
            parts.append(seq[mask])
        return torch.cat(parts, dim=1), pooled


class Mogan(ThreeNetModel):
    """Three GCN effect networks of ~16.4k parameters each (~49k in all; the paper's: 46,786)."""

    name = "mogan"
    conv = GCNConv

    def __init__(self, feat_dim: int, hidden: int = 32, decoder: tuple[int, int] = (96, 48), layers: int = 2,
                 embed: bool = True, position: bool = False, readout: str = "pool", e1: str = "node",
                 stack_prior: float | None = None, depth_col: int = 4, camera: float = 1.0,
                 geo_train: str = "measured", e1_nll: float | None = None) -> None:
        if e1_nll is not None and (e1 != "geo" or geo_train != "measured" or not 0.0 <= e1_nll <= 1.0):
            raise ValueError(f"e1_nll {e1_nll!r}: a beta in [0, 1], only with e1='geo' trained on the measured geometry")
        if geo_train not in GEO_TRAIN or (geo_train != "measured" and e1 != "geo"):
            raise ValueError(f"geo_train {geo_train!r}: one of {GEO_TRAIN}, other than 'measured' only with e1='geo'")
        if readout not in READOUTS or e1 not in E1_MODES or layers < 2:
            raise ValueError(f"readout {readout!r} / e1 {e1!r}: expected one of {READOUTS} / {E1_MODES}, "
                             f"and at least 2 layers")
        super().__init__(feat_dim, hidden=hidden, decoder=list(decoder), layers=layers, embed=embed,
                         position=position, readout=readout, e1=e1, stack_prior=stack_prior, depth_col=depth_col,
                         **({"camera": camera} if e1 == "geo" else {}),
                         **({"geo_train": geo_train} if geo_train != "measured" else {}),
                         **({"e1_nll": e1_nll} if e1_nll is not None else {}))
        if stack_prior is not None and e1 != "rise":
            raise ValueError("stack_prior needs e1='rise'")
        self.stack_prior, self.depth_col, self.camera = stack_prior, depth_col, camera
        self.hidden, self.decoder = hidden, tuple(decoder)
        self.opts = {"layers": layers, "embed": embed, "position": position, "readout": readout}
        self.e1_mode, self.geo_train, self.e1_nll = e1, geo_train, e1_nll
        self.build()
        self.noise: nn.Module | None = None  # a fitted noise head (models/noise.py), attached when loaded

    def make_net(self, out_dim: int) -> nn.Module:
        return GraphEffectNet(self.feat_dim, out_dim, self.hidden, self.decoder, type(self).conv,
                              extra=2 if self.e1_mode == "geo" else 0, **self.opts)

    def build(self) -> None:
        super().build()
        if self.e1_mode in ("rise", "geo"):
            self.net_e1 = GraphEffectNet(self.feat_dim, 2 if self.e1_nll is None else 4, self.hidden, self.decoder,
                                         type(self).conv,
                                         per_graph=True, extra=2 if self.e1_mode == "geo" else 0, **self.opts)

    def rise(self, x: torch.Tensor, new: torch.Tensor, batch, rows: QueryRows | None = None) -> torch.Tensor:
        """(Q, 2) rise of each query's new object over its compound's last node, in dm (normed inputs)."""
        rows = query_rows(batch) if rows is None else rows
        out = self.net_e1(x, new, batch, rows)
        if self.stack_prior is None:
            return out
        c = self.depth_col
        height = lambda f: (self.stack_prior - (f[:, c] * self.x_std[c] + self.x_mean[c])) * DM
        return out + torch.stack([height(new), -height(x[rows.last])], dim=1)

    def compound_offsets(self, batch, known: torch.Tensor | None = None) -> torch.Tensor:
        """(N, 2): for each node i of each compound, the sum of its prefixes' rises above i --
        what a new object's rise is added to (rise mode); in geo mode where each node sits below
        the compound's top, (T - top_i, bottom_i - T) dm, as the model built the compound itself
        (:func:`~mogan_sym.models.prefix.rollout`; ``known``: the (bottom, top) dm of nodes whose
        place was observed, NaN elsewhere; a rise model has no places and ignores it). Compounds shared by many queries (a planner's
        children of one state) need it once; pass it to :meth:`forward`."""
        x, _ = self.normed(batch)
        if self.e1_mode == "geo":
            return rollout(lambda g, off: self.net_e1(torch.cat([g.x, off], 1), g.new, g)[:, :2], x, batch.edge_index,
                           batch.batch, batch.num_graphs, self.first_heights(batch, x), known)
        pref, g_of, j_of = prefixes(x, batch.edge_index, batch.batch, batch.num_graphs)
        rise_pref = self.rise(pref.x, pref.new, pref) if pref.num_graphs else x.new_zeros((0, 2))
        return telescope(x.new_zeros((batch.num_graphs, 2)), rise_pref, g_of, j_of, batch.batch, batch.num_graphs)

    def first_heights(self, batch, x: torch.Tensor) -> torch.Tensor:
        """(B,) dm: each compound's first object stands on the table, its height perceived (camera - depth_min),
        read from the normed features ``x`` of ``batch``."""
        _, first = graph_layout(batch.batch, batch.num_graphs)
        c = self.depth_col
        return (self.camera - (x[first, c] * self.x_std[c] + self.x_mean[c])) * DM

    def forward(self, batch: Batch, offsets: torch.Tensor | None = None, rows: QueryRows | None = None) -> Prediction:
        """Effects of each query's new object (one per graph, or ``batch.query_graph``'s); ``offsets``
        (rise and geo modes: :meth:`compound_offsets` of the batch's compounds, (N, 2)) skips
        recomputing the prefixes or the rollout; ``rows``: the batch's :func:`query_rows` (an
        ensemble's members share them)."""
        if self.e1_mode == "node":
            return super().forward(batch, rows)
        rows = query_rows(batch) if rows is None else rows
        if self.e1_mode == "geo":
            return self._forward_geo(batch, offsets, rows)
        x, new = self.normed(batch)
        e2, e3 = self.e2_e3(x, new, batch, rows)
        rise = self.rise(x, new, batch, rows)
        if self.training:  # the rise is learned on each placement's last node
            return Prediction(rise, e2[:, :4], e2[:, 4:], e3, e1_index=rows.last)
        if offsets is None:
            offsets = self.compound_offsets(batch)
        return Prediction(rise[rows.query] + offsets[rows.node], e2[:, :4], e2[:, 4:], e3)

    def _forward_geo(self, batch, offsets: torch.Tensor | None, rows: QueryRows) -> Prediction:
        """Geo mode: every network also reads each node's place below the compound's top; the E1
        network predicts the new object's (top_n - T, T - bottom_n), and E1_i is that plus node
        i's offsets. Training reads the measured places (``batch.geo``); prediction those of
        ``offsets`` (from :meth:`compound_offsets`, or given) or of the model's own rollout."""
        x, new = self.normed(batch)
        own = self.training and self.geo_train == "rollout"
        if not self.training:
            offsets = self.compound_offsets(batch) if offsets is None else offsets
        elif own:  # trained where it predicts: on the compound as it rolls it out itself (no gradient through it)
            with torch.no_grad():
                offsets = self.compound_offsets(batch)
        else:
            offsets = batch.geo
        xg = torch.cat([x, offsets], 1)
        e2, e3 = self.e2_e3(xg, new, batch, rows)
        inp = self.net_e1.decoder_input(xg, new, batch, rows)
        out = self.net_e1.decoder(inp)
        u = out[:, :2]
        scale = None if self.e1_nll is None else F.softplus(out[:, 2:]) + MIN_SCALE  # (Q, 2) Laplace scales, dm
        if self.training and not own:  # the last node on the measured places
            e1, index = u + offsets[rows.last], rows.last
            if self.geo_train == "both":  # and every node on the model's own rollout
                with torch.no_grad():
                    rolled = self.compound_offsets(batch)
                ur = self.net_e1(torch.cat([x, rolled], 1), new, batch, rows)
                e1 = torch.cat([e1, ur[rows.query] + rolled[rows.node]])
                index = torch.cat([index, torch.arange(rolled.shape[0])])
            return Prediction(e1, e2[:, :4], e2[:, 4:], e3, e1_index=index, e1_scale=scale,
                              e1_beta=self.e1_nll or 0.0)
        noise = None if self.training else (
            self.noise.std(inp)[rows.query] if self.noise is not None else
            None if scale is None else SQRT2 * scale[rows.query])
        return Prediction(u[rows.query] + offsets[rows.node], e2[:, :4], e2[:, 4:], e3, place=u, e1_noise=noise)
