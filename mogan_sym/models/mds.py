"""MDS, multi-object DeepSym (the paper's baseline): the compound's object features in
placement order, zero-padded to ``max_nodes`` (the paper's 14), with the new object's, through
one encoder-decoder MLP that outputs every effect of every padded position at once (no
Gumbel-sigmoid: no discrete symbols are sought)."""

from __future__ import annotations

import torch
from torch_geometric.data import Batch
from torch_geometric.utils import to_dense_batch

from mogan_sym.models.base import EffectModel, Prediction, mlp


class Mds(EffectModel):
    name = "mds"

    def __init__(self, feat_dim: int, max_nodes: int = 14, hidden: int = 136, latent: int = 64) -> None:
        super().__init__(feat_dim, max_nodes=max_nodes, hidden=hidden, latent=latent)
        self.max_nodes = max_nodes
        self.per_node = 2 + 4 + 4
        self.net = mlp([feat_dim * (max_nodes + 1), hidden, latent, hidden, max_nodes * self.per_node + 1])

    def forward(self, batch: Batch) -> Prediction:
        x, new = self.normed(batch)
        dense, mask = to_dense_batch(x, batch.batch, max_num_nodes=self.max_nodes, batch_size=batch.num_graphs)
        if int(torch.bincount(batch.batch).max()) > self.max_nodes:
            raise ValueError(f"MDS takes compounds of at most {self.max_nodes} objects")
        out = self.net(torch.cat([dense.flatten(1), new], dim=1))
        nodes = out[:, :-1].view(-1, self.max_nodes, self.per_node)[mask]
        return Prediction(nodes[:, :2], nodes[:, 2:6], nodes[:, 6:], out[:, -1])
