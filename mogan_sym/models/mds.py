"""MDS, multi-object DeepSym (the paper's baseline): the compound's object features in
placement order, zero-padded to ``max_nodes`` (the paper's 14), with the new object's, through
one encoder-decoder MLP that outputs every effect of every padded position at once (no
Gumbel-sigmoid: no discrete symbols are sought).

``split=True`` makes it three such MLPs, one per effect (E1; E2 with its hit mask; E3), as
MOGAN's three networks are: each then keeps the epoch at which its own effect validated best.
One network has to keep one epoch for all of them, chosen on their summed validation loss, and
E3's part of it overfits early (a single MDS on the linear data keeps its epoch 20 of 150 while
its E1 goes on improving), so the split is how MDS is trained the same way as MOGAN."""

from __future__ import annotations

import torch
from torch_geometric.data import Batch
from torch_geometric.utils import to_dense_batch

from mogan_sym.models.base import EffectModel, Prediction, mlp


class Mds(EffectModel):
    name = "mds"

    def __init__(self, feat_dim: int, max_nodes: int = 14, hidden: int | None = None, latent: int | None = None,
                 split: bool = False) -> None:
        # about 49,000 parameters either way (one 136-64-136 network, or three 80-32-80 ones)
        hidden = hidden if hidden is not None else (80 if split else 136)
        latent = latent if latent is not None else (32 if split else 64)
        super().__init__(feat_dim, max_nodes=max_nodes, hidden=hidden, latent=latent, split=split)
        self.max_nodes = max_nodes
        self.split = split
        self.per_node = 2 + 4 + 4
        sizes = [feat_dim * (max_nodes + 1), hidden, latent, hidden]
        if split:
            self.net_e1 = mlp(sizes + [max_nodes * 2])
            self.net_e2 = mlp(sizes + [max_nodes * 8])
            self.net_e3 = mlp(sizes + [1])
        else:
            self.net = mlp(sizes + [max_nodes * self.per_node + 1])

    def stopping_groups(self) -> dict[str, tuple[str, ...]]:
        if self.split:
            return {"net_e1.": ("e1",), "net_e2.": ("e2", "hit"), "net_e3.": ("e3",)}
        return super().stopping_groups()

    def forward(self, batch: Batch) -> Prediction:
        x, new = self.normed(batch)
        dense, mask = to_dense_batch(x, batch.batch, max_num_nodes=self.max_nodes, batch_size=batch.num_graphs)
        if int(torch.bincount(batch.batch).max()) > self.max_nodes:
            raise ValueError(f"MDS takes compounds of at most {self.max_nodes} objects")
        flat = torch.cat([dense.flatten(1), new], dim=1)
        if self.split:
            e1 = self.net_e1(flat).view(-1, self.max_nodes, 2)[mask]
            e2 = self.net_e2(flat).view(-1, self.max_nodes, 8)[mask]
            return Prediction(e1, e2[:, :4], e2[:, 4:], self.net_e3(flat)[:, 0])
        out = self.net(flat)
        nodes = out[:, :-1].view(-1, self.max_nodes, self.per_node)[mask]
        return Prediction(nodes[:, :2], nodes[:, 2:6], nodes[:, 6:], out[:, -1])
