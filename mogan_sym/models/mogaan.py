"""MOGAAN: MOGAN with graph attention (GATConv) in place of GCNConv (the paper's ablation)."""

from __future__ import annotations

from torch_geometric.nn import GATConv

from mogan_sym.models.mogan import Mogan


class Mogaan(Mogan):
    name = "mogaan"
    conv = GATConv
