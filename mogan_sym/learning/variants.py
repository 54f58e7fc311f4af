"""Named model configurations compared on the same data and budget (``scripts/compare_models.py``;
README "Learning" reports what each measures): the paper's MOGAN, the shipped E1 modes and their
wider forms, and the paper's baselines."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Variant:
    model: str
    options: dict = field(default_factory=dict)
    regression: str = "l1"
    note: str = ""


VARIANTS: dict[str, Variant] = {
    "paper": Variant("mogan", {"embed": False}, "mse", "the paper's MOGAN: 2 GCNConv, mean+max pooling, MSE"),
    "mogan-v1": Variant("mogan", {}, note="+ a residual per-node layer, L1"),
    "rise": Variant("mogan", {"e1": "rise"}, note="E1 as telescoped rises over the compound's prefixes"),
    "rise-wide": Variant("mogan", {"e1": "rise", "hidden": 64, "decoder": (192, 96)},
                         note="telescoped rises, graph layers 64 wide, decoder 192-96 (~4x parameters)"),
    "geo": Variant("mogan", {"e1": "geo"},
                   note="every network reads where each node sits below the compound's top (rolled out by the model "
                        "itself when predicting); E1 = the new object's place below the top + the node's"),
    "geo-wide": Variant("mogan", {"e1": "geo", "hidden": 64, "decoder": (192, 96)},
                        note="geo, graph layers 64 wide, decoder 192-96 (~4x parameters)"),
    "mds": Variant("mds", note="the paper's baseline (padded MLP)"),
    "mds-split": Variant("mds", {"split": True},
                         note="the paper's baseline as three padded MLPs, one per effect, each early-stopped on its own"),
    "mogaan": Variant("mogaan", {"e1": "rise"}, note="the paper's MOGAAN (GATConv) with the shipped rise"),
    "moffan": Variant("moffan", note="the paper's MOFFAN (linear layer over the padded features)"),
}
