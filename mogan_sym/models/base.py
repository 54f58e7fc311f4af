"""What every effect model shares: input normalisation, the output contract, a parameter count.

A model maps a batch of compound graphs to, per compound node i (the queried object),
``e1`` (N, 2) and ``e2`` (N, 4) in decimetres and ``hit`` (N, 4) logits of the E2 ray masks,
and per graph ``e3`` (B,) collapse logits.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn
from torch_geometric.data import Batch
from torch_geometric.utils import scatter

from mogan_sym.models.prefix import QueryRows, query_rows


@dataclass
class Prediction:
    e1: torch.Tensor
    e2: torch.Tensor
    hit: torch.Tensor
    e3: torch.Tensor
    # nodes ``e1`` answers for when it does not answer for every node (a rise model in training)
    e1_index: torch.Tensor | None = None
    e1_std: torch.Tensor | None = None  # (N, 2) dm: an ensemble's spread of E1
    # (B, 2) dm, geo mode: each new object's place (top_n - T, T - bottom_n) below its compound's top T;
    # an ensemble's (B, K, 2), one per member (prefix.extend: the compound's rollout one object longer)
    place: torch.Tensor | None = None
    # (N, 2) dm: each E1 row's aleatoric standard deviation (a geo member's noise head, models/noise.py)
    e1_noise: torch.Tensor | None = None


class EffectModel(nn.Module):
    """Base: holds the feature statistics (buffers, saved with the weights)."""

    name = "base"
    # answers a batch whose queries share compounds (GraphBatch.query_graph); else one graph per query
    shares_compounds = False
    x_mean: torch.Tensor  # buffers (register_buffer)
    x_std: torch.Tensor

    def __init__(self, feat_dim: int, **config) -> None:
        super().__init__()
        self.feat_dim = feat_dim
        self.config = {"feat_dim": feat_dim, **config}
        self.register_buffer("x_mean", torch.zeros(feat_dim))
        self.register_buffer("x_std", torch.ones(feat_dim))

    def set_stats(self, mean: torch.Tensor, std: torch.Tensor) -> None:
        self.x_mean.copy_(mean)
        self.x_std.copy_(std.clamp_min(1e-3))

    def normed(self, batch: Batch) -> tuple[torch.Tensor, torch.Tensor]:
        return (batch.x - self.x_mean) / self.x_std, (batch.new - self.x_mean) / self.x_std

    def parameter_count(self) -> int:
        return sum(p.numel() for p in self.parameters())

    def stopping_groups(self) -> dict[str, tuple[str, ...]]:
        """Weight-name prefix -> the loss parts that judge it: each group is early-stopped on
        its own validation loss (one group, all parts, for a single network)."""
        return {"": ("e1", "e2", "hit", "e3")}


class ThreeNetModel(EffectModel):
    """The paper's arrangement: one network per effect (E1; E2 with its hit mask; E3).

    Each network outputs per queried node; E3 per placement is the mean of its per-node
    logits (every node votes on whether the placement collapses the compound).
    """

    shares_compounds = True  # its networks are CompoundNets
    net_e1: CompoundNet
    net_e2: CompoundNet
    net_e3: CompoundNet

    def make_net(self, out_dim: int) -> CompoundNet:  # pragma: no cover - subclasses define it
        raise NotImplementedError

    def stopping_groups(self) -> dict[str, tuple[str, ...]]:
        # the three networks share nothing, so each keeps the epoch its own effect validated best
        return {"net_e1.": ("e1",), "net_e2.": ("e2", "hit"), "net_e3.": ("e3",)}

    def build(self) -> None:
        self.net_e1 = self.make_net(2)
        self.net_e2 = self.make_net(8)
        self.net_e3 = self.make_net(1)

    def e2_e3(self, x: torch.Tensor, new: torch.Tensor, batch: Batch,
              rows: QueryRows | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """(E2 with its hit logits (M, 8), E3 logits per query (Q,)) from normed inputs."""
        rows = query_rows(batch) if rows is None else rows
        e3_rows = self.net_e3(x, new, batch, rows)[:, 0]
        e3 = scatter(e3_rows, rows.query, dim=0, dim_size=rows.num_queries, reduce="mean")
        return self.net_e2(x, new, batch, rows), e3

    def forward(self, batch: Batch, *, rows: QueryRows | None = None) -> Prediction:
        x, new = self.normed(batch)
        rows = query_rows(batch) if rows is None else rows
        e2, e3 = self.e2_e3(x, new, batch, rows)
        return Prediction(self.net_e1(x, new, batch, rows), e2[:, :4], e2[:, 4:], e3)


class CompoundNet(nn.Module):
    """One effect network in two halves: ``encode`` reads the compound alone (per node a latent,
    per graph a summary), ``decoder`` reads [new object, summary, node latent] per query and
    node (``per_graph``: per query, at its compound's last node). The new object enters only the
    decoder, so the children of one planner state run the encoder once (:class:`QueryRows`)."""

    per_graph = False
    decoder: nn.Module

    def encode(self, x: torch.Tensor, batch: Batch) -> tuple[torch.Tensor, torch.Tensor]:  # pragma: no cover
        raise NotImplementedError

    def per_query(self, new: torch.Tensor, node: torch.Tensor, rows: QueryRows) -> tuple[torch.Tensor, ...]:
        """More decoder inputs, one row per query, read from the new object and the node latents (none here)."""
        return ()

    def decoder_input(self, x: torch.Tensor, new: torch.Tensor, batch: Batch,
                      rows: QueryRows | None = None) -> torch.Tensor:
        """What the decoder reads: one row per query (``per_graph``) or per (query, node)."""
        rows = query_rows(batch) if rows is None else rows
        node, summary = self.encode(x, batch)
        more = self.per_query(new, node, rows)
        if self.per_graph:
            return torch.cat([new, summary[rows.graph], node[rows.last], *more], dim=1)
        return torch.cat([new[rows.query], summary[rows.graph][rows.query], node[rows.node],
                          *(m[rows.query] for m in more)], dim=1)

    def forward(self, x: torch.Tensor, new: torch.Tensor, batch: Batch, rows: QueryRows | None = None) -> torch.Tensor:
        return self.decoder(self.decoder_input(x, new, batch, rows))


def mlp(sizes: list[int]) -> nn.Sequential:
    """Linear layers with LeakyReLU between them (none after the last)."""
    layers: list[nn.Module] = []
    for a, b in zip(sizes, sizes[1:]):
        layers += [nn.Linear(a, b), nn.LeakyReLU()]
    return nn.Sequential(*layers[:-1])
