"""MOFFAN: linear layers over the compound's features concatenated in selection order (zero
padded) in place of the graph layers; the same decoder as MOGAN (the paper's ablation)."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn
from torch_geometric.data import Batch
from torch_geometric.utils import to_dense_batch

from mogan_sym.models.base import CompoundNet, Prediction, ThreeNetModel, mlp
from mogan_sym.models.prefix import QueryRows


class FlatEffectNet(CompoundNet):
    def __init__(self, feat_dim: int, out_dim: int, hidden: int, decoder: Sequence[int], max_nodes: int) -> None:
        super().__init__()
        self.max_nodes = max_nodes
        self.compound = mlp([feat_dim * max_nodes, 2 * hidden])
        self.node = nn.Linear(feat_dim, hidden)
        self.act = nn.LeakyReLU()
        self.decoder = mlp([feat_dim + 3 * hidden, decoder[0], decoder[1], out_dim])

    def encode(self, x: torch.Tensor, batch: Batch) -> tuple[torch.Tensor, torch.Tensor]:
        dense, _ = to_dense_batch(x, batch.batch, max_num_nodes=self.max_nodes, batch_size=batch.num_graphs)
        return self.act(self.node(x)), self.act(self.compound(dense.flatten(1)))


class Moffan(ThreeNetModel):
    name = "moffan"

    def __init__(self, feat_dim: int, hidden: int = 24, decoder: tuple[int, int] = (96, 48), max_nodes: int = 14) -> None:
        super().__init__(feat_dim, hidden=hidden, decoder=list(decoder), max_nodes=max_nodes)
        self.hidden, self.decoder, self.max_nodes = hidden, tuple(decoder), max_nodes
        self.build()

    def make_net(self, out_dim: int) -> FlatEffectNet:
        return FlatEffectNet(self.feat_dim, out_dim, self.hidden, self.decoder, self.max_nodes)

    def forward(self, batch: Batch, *, rows: QueryRows | None = None) -> Prediction:
        if int(torch.bincount(batch.batch).max()) > self.max_nodes:
            raise ValueError(f"MOFFAN takes compounds of at most {self.max_nodes} objects")
        return super().forward(batch, rows=rows)
