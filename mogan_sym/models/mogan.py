"""MOGAN: graph convolutions over the compound; mean and max of the node latents;
[new object, pooled, queried node latent] through a 3-layer linear decoder; LeakyReLU.

The paper's network is ``Mogan(embed=False, layers=2)`` trained with MSE (``--paper``). What is
added, each measured against it on the same data and budget (README, "Learning"):

* ``embed``: a small residual per-node layer (features + MLP(features)) before the graph
  layers. A GCN layer adds a node's features to its neighbours' with one weight matrix, which
  blurs which object is which.
* ``e1="rise"``: the E1 network predicts only the new object's rise over the compound's last
  object, and every node's E1 is the telescoped sum of rises over the compound's prefixes
  (:mod:`mogan_sym.models.prefix`); trained on the last node of every placement.
* ``e1="geo"``: every network also reads, per node, where the object sits below the compound's
  top T, (T - top_i, bottom_i - T) in dm; the E1 network predicts only the new object's place
  (top_n - T, T - bottom_n), and E1_i is that plus node i's place -- exact for every node once
  the compound's geometry is known. Trained on the measured geometry before each placement;
  when predicting, the model rolls the compound out itself from the first object's perceived
  height (:func:`~mogan_sym.models.prefix.rollout`), so the test error uses no more than the
  object features and the order; in closed loop what the camera observed replaces its own
  places in that rollout (``known``), and the objects above build on it.

Options measured and not shipped (node depth/index features, a GRU or attention readout, a
stacking prior on the rise, geo training on the model's own rollout, an NLL-trained E1 scale)
are not built here: ``scripts/compare_models.py`` compares the variants that are
(:mod:`mogan_sym.learning.variants`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import torch
from torch import nn
from torch_geometric.data import Batch
from torch_geometric.nn import GCNConv, global_max_pool, global_mean_pool
from torch_geometric.nn.conv.gcn_conv import gcn_norm

from mogan_sym.models.base import CompoundNet, Prediction, ThreeNetModel, mlp
from mogan_sym.models.features import DM
from mogan_sym.models.prefix import GraphBatch, QueryRows, graph_layout, prefixes, query_rows, rollout, telescope

if TYPE_CHECKING:
    from mogan_sym.models.noise import PlaceNoise

E1_MODES = ("node", "rise", "geo")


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


class GraphEffectNet(CompoundNet):
    """One effect network; ``conv`` builds each graph layer (GCNConv here, GATConv in MOGAAN).

    ``per_graph`` answers once per graph, from its last node (the rise), instead of per node.
    """

    decoder: nn.Sequential

    def __init__(self, feat_dim: int, out_dim: int, hidden: int, decoder: Sequence[int], conv=GCNConv,
                 layers: int = 2, embed: bool = True, per_graph: bool = False, extra: int = 0) -> None:
        super().__init__()
        self.per_graph = per_graph
        f = feat_dim + extra
        self.embed = mlp([f, hidden, f]) if embed else None
        # GCN layers are handed the batch's normalised edges (gcn_edges: once per batch, not once per layer)
        self.gcn = issubclass(conv, GCNConv)
        make = (lambda a, b: conv(a, b, normalize=False)) if self.gcn else conv
        self.conv1 = make(f, hidden)  # named as in the first shipped checkpoints
        self.conv2 = make(hidden, hidden)
        self.more = nn.ModuleList([make(hidden, hidden) for _ in range(layers - 2)])
        self.act = nn.LeakyReLU()
        self.decoder = mlp([feat_dim + 3 * hidden, decoder[0], decoder[1], out_dim])

    def encode(self, x: torch.Tensor, batch: Batch) -> tuple[torch.Tensor, torch.Tensor]:
        b, n_graphs = batch.batch, batch.num_graphs
        if self.embed is not None:
            x = x + self.embed(x)
        h = x
        edges = gcn_edges(batch) if self.gcn else (batch.edge_index,)
        for conv in (self.conv1, self.conv2, *self.more):
            h = self.act(conv(h, *edges))
        pooled = torch.cat([global_mean_pool(h, b, n_graphs), global_max_pool(h, b, n_graphs)], dim=1)
        return h, pooled


class Mogan(ThreeNetModel):
    """Three GCN effect networks of ~16.4k parameters each (~49k in all; the paper's: 46,786)."""

    name = "mogan"
    conv = GCNConv
    net_e1: GraphEffectNet
    net_e2: GraphEffectNet
    net_e3: GraphEffectNet

    def __init__(self, feat_dim: int, hidden: int = 32, decoder: tuple[int, int] = (96, 48), layers: int = 2,
                 embed: bool = True, e1: str = "node", depth_col: int = 4, camera: float = 1.0) -> None:
        if e1 not in E1_MODES or layers < 2:
            raise ValueError(f"e1 {e1!r}: expected one of {E1_MODES}, and at least 2 layers")
        super().__init__(feat_dim, hidden=hidden, decoder=list(decoder), layers=layers, embed=embed, e1=e1,
                         depth_col=depth_col, **({"camera": camera} if e1 == "geo" else {}))
        self.depth_col, self.camera = depth_col, camera
        self.hidden, self.decoder = hidden, tuple(decoder)
        self.opts: dict[str, Any] = {"layers": layers, "embed": embed}
        self.e1_mode = e1
        self.build()
        self.noise: PlaceNoise | None = None  # a fitted noise head (models/noise.py), attached when loaded

    def make_net(self, out_dim: int) -> GraphEffectNet:
        return GraphEffectNet(self.feat_dim, out_dim, self.hidden, self.decoder, type(self).conv,
                              extra=2 if self.e1_mode == "geo" else 0, **self.opts)

    def build(self) -> None:
        super().build()
        if self.e1_mode in ("rise", "geo"):
            self.net_e1 = GraphEffectNet(self.feat_dim, 2, self.hidden, self.decoder, type(self).conv,
                                         per_graph=True, extra=2 if self.e1_mode == "geo" else 0, **self.opts)

    def rise(self, x: torch.Tensor, new: torch.Tensor, batch, rows: QueryRows | None = None) -> torch.Tensor:
        """(Q, 2) rise of each query's new object over its compound's last node, in dm (normed inputs)."""
        rows = query_rows(batch) if rows is None else rows
        return self.net_e1(x, new, batch, rows)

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

    def forward(self, batch: Batch, offsets: torch.Tensor | None = None, *, rows: QueryRows | None = None) -> Prediction:
        """Effects of each query's new object (one per graph, or ``batch.query_graph``'s); ``offsets``
        (rise and geo modes: :meth:`compound_offsets` of the batch's compounds, (N, 2)) skips
        recomputing the prefixes or the rollout; ``rows``: the batch's :func:`query_rows` (an
        ensemble's members share them)."""
        if self.e1_mode == "node":
            return super().forward(batch, rows=rows)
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
        if self.training:
            offsets = batch.geo
        elif offsets is None:
            offsets = self.compound_offsets(batch)
        xg = torch.cat([x, offsets], 1)
        e2, e3 = self.e2_e3(xg, new, batch, rows)
        inp = self.net_e1.decoder_input(xg, new, batch, rows)
        u = self.net_e1.decoder(inp)
        if self.training:  # the last node on the measured places
            return Prediction(u + offsets[rows.last], e2[:, :4], e2[:, 4:], e3, e1_index=rows.last)
        noise = self.noise.std(inp)[rows.query] if self.noise is not None else None
        return Prediction(u[rows.query] + offsets[rows.node], e2[:, :4], e2[:, 4:], e3, place=u, e1_noise=noise)
