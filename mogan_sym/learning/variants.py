"""Named model configurations tried against each other on the same data and budget
(``scripts/compare_models.py``); README "Learning" reports what each measured."""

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
    "deep4": Variant("mogan", {"layers": 4, "position": True}, note="4 GCN layers, depth/index node features"),
    "gru": Variant("mogan", {"position": True, "readout": "gru"},
                   note="depth/index features, bidirectional GRU readout along the compound"),
    "rise": Variant("mogan", {"e1": "rise"}, note="E1 as telescoped rises over the compound's prefixes"),
    "rise-gru": Variant("mogan", {"e1": "rise", "position": True, "readout": "gru"},
                        note="telescoped rises + depth/index features + GRU readout"),
    "rise-wide": Variant("mogan", {"e1": "rise", "hidden": 64, "decoder": (192, 96)},
                         note="telescoped rises, graph layers 64 wide, decoder 192-96 (~4x parameters)"),
    "rise-gru-wide": Variant("mogan", {"e1": "rise", "position": True, "readout": "gru", "hidden": 64,
                                       "decoder": (192, 96)}, note="rise-gru, 64 wide, decoder 192-96"),
    "rise-stack": Variant("mogan", {"e1": "rise", "stack_prior": 1.0},
                          note="telescoped rises as residuals over 'rests on top' (heights from depth_min)"),
    "rise-gru-stack": Variant("mogan", {"e1": "rise", "stack_prior": 1.0, "position": True, "readout": "gru"},
                              note="rise-stack + depth/index features + GRU readout"),
    "geo": Variant("mogan", {"e1": "geo"},
                   note="every network reads where each node sits below the compound's top (rolled out by the model "
                        "itself when predicting); E1 = the new object's place below the top + the node's"),
    "geo-wide": Variant("mogan", {"e1": "geo", "hidden": 64, "decoder": (192, 96)},
                        note="geo, graph layers 64 wide, decoder 192-96 (~4x parameters)"),
    "geo-pos": Variant("mogan", {"e1": "geo", "position": True}, note="geo + depth/index node features"),
    "geo-roll": Variant("mogan", {"e1": "geo", "geo_train": "rollout"},
                        note="geo trained on its own rollout of the compound, every node's E1"),
    "geo-both": Variant("mogan", {"e1": "geo", "geo_train": "both"},
                        note="geo trained on the measured geometry (last node) and on its own rollout (every node)"),
    "geo-attn": Variant("mogan", {"e1": "geo", "readout": "attn"},
                        note="geo + attention from the new object over the compound's nodes"),
    "geo-nll": Variant("mogan", {"e1": "geo", "e1_nll": 0.0},
                       note="geo whose E1 network also predicts its place's Laplace scale, trained by the NLL"),
    "geo-nll5": Variant("mogan", {"e1": "geo", "e1_nll": 0.5},
                        note="geo-nll with the NLL weighted by scale^0.5 (beta-NLL; 1 would be L1's gradient)"),
    "geo-attn-pos": Variant("mogan", {"e1": "geo", "readout": "attn", "position": True},
                            note="geo-attn + depth/index node features"),
    "geo-attn-nll5": Variant("mogan", {"e1": "geo", "readout": "attn", "e1_nll": 0.5},
                             note="geo-attn with geo-nll5's E1 loss"),
    "geo-gru": Variant("mogan", {"e1": "geo", "position": True, "readout": "gru"},
                       note="geo + depth/index node features + bidirectional GRU readout along the compound"),
    "mds": Variant("mds", note="the paper's baseline (padded MLP)"),
    "mds-split": Variant("mds", {"split": True},
                         note="the paper's baseline as three padded MLPs, one per effect, each early-stopped on its own"),
    "mogaan": Variant("mogaan", {"e1": "rise"}, note="the paper's MOGAAN (GATConv) with the shipped rise"),
    "moffan": Variant("moffan", note="the paper's MOFFAN (linear layer over the padded features)"),
}
