"""MOGAN: two graph convolutions over the compound; mean and max of the node latents;
[new object, pooled, queried node latent] through a 3-layer linear decoder; LeakyReLU.

One deliberate addition to the paper: a small residual per-node layer (features + MLP(features))
before the graph layers. A GCN layer adds a node's features to its neighbours' with one weight
matrix, which blurs which object is which; re-mapping the features first let the layers keep
them apart: measured on the linear data (same budget), test E1 at tower sizes 2/5/6 went from
0.140/0.419/0.502 dm to 0.101/0.318/0.374 (README, "Learning").
"""

from __future__ import annotations

import torch
from torch import nn
from torch_geometric.data import Batch
from torch_geometric.nn import GCNConv, global_max_pool, global_mean_pool

from mogan_sym.models.base import ThreeNetModel, mlp


class GraphEffectNet(nn.Module):
    """One effect network; ``conv`` builds each graph layer (GCNConv here, GATConv in MOGAAN)."""

    def __init__(self, feat_dim: int, out_dim: int, hidden: int, decoder: tuple[int, int], conv=GCNConv) -> None:
        super().__init__()
        self.embed = mlp([feat_dim, hidden, feat_dim])
        self.conv1 = conv(feat_dim, hidden)
        self.conv2 = conv(hidden, hidden)
        self.act = nn.LeakyReLU()
        self.decoder = mlp([feat_dim + 3 * hidden, decoder[0], decoder[1], out_dim])

    def forward(self, x: torch.Tensor, new: torch.Tensor, batch: Batch) -> torch.Tensor:
        x = x + self.embed(x)
        h = self.act(self.conv1(x, batch.edge_index))
        h = self.act(self.conv2(h, batch.edge_index))
        pooled = torch.cat([global_mean_pool(h, batch.batch), global_max_pool(h, batch.batch)], dim=1)
        return self.decoder(torch.cat([new[batch.batch], pooled[batch.batch], h], dim=1))


class Mogan(ThreeNetModel):
    """Three GCN effect networks of ~16.4k parameters each (~49k in all; the paper's: 46,786)."""

    name = "mogan"
    conv = GCNConv

    def __init__(self, feat_dim: int, hidden: int = 32, decoder: tuple[int, int] = (96, 48)) -> None:
        super().__init__(feat_dim, hidden=hidden, decoder=list(decoder))
        self.hidden, self.decoder = hidden, tuple(decoder)
        self.build()

    def make_net(self, out_dim: int) -> nn.Module:
        return GraphEffectNet(self.feat_dim, out_dim, self.hidden, self.decoder, type(self).conv)
