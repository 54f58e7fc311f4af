"""Prediction error on the fixed test sets (:mod:`mogan_sym.collection.testset`): per size beside the data's
floor, by depth below the top, and by (object below, object placed) kind pair."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mogan_sym.collection.testset import DEFAULT_TEST, floor_keys, floors, placement_keys, scored_parts, size_rule
from mogan_sym.data.format import Dataset, dataset_inventory
from mogan_sym.evaluation.bootstrap import e1_intervals
from mogan_sym.models.autoencoder import AutoEncoder, state_sha256
from mogan_sym.models.calibration import coverage, reliability
from mogan_sym.models.checkpoint import load_autoencoder
from mogan_sym.models.ensemble import load_effect_model
from mogan_sym.models.features import dataset_graphs
from mogan_sym.models.metrics import NodeErrors, by_depth, node_errors, table_from
from mogan_sym.models.paths import AE_PATH

# the interactions that decide plans: a ring over a ball, pole or cup, a ball into a cup, a cup on a ring
KEY_PAIRS = ("ball|ring", "pole|ring", "cup|ring", "cup|ball", "ring|cup")


class TestGraphs:
    """The scored test graphs of one mode, built once per edge rule, with each graph's kind pair."""

    def __init__(self, mode: str, test: str | Path = DEFAULT_TEST, ae: AutoEncoder | None = None) -> None:
        self.mode = mode
        self.ae = ae or load_autoencoder(AE_PATH)
        self.parts: dict[str, Dataset] = scored_parts(test, mode)
        self.floor = floors(test, mode)
        self._floor_keys = floor_keys(test, mode)
        self._graphs: dict[str, tuple[list, list[str]]] = {}
        self.on_floor: np.ndarray | None = None  # per scored graph: one of the floor's placements

    def graphs(self, edges: str) -> tuple[list, list[str]]:
        if edges not in self._graphs:
            graphs, pairs, on_floor = [], [], []
            for part, ds in self.parts.items():
                inv = dataset_inventory(ds)
                keys = self._floor_keys.get(part, set())
                for (key, p), g in zip(placement_keys(ds), dataset_graphs(ds, self.ae, inv.actions(ds.mode), edges)):
                    if size_rule(self.mode, part, p.k):
                        graphs.append(g)
                        pairs.append(f"{inv.instance(p.names[-1]).kind}|{inv.instance(p.new).kind}")
                        on_floor.append(key in keys)
            self._graphs[edges] = (graphs, pairs)
            self.on_floor = np.array(on_floor, dtype=bool)
        return self._graphs[edges]


def pair_table(err: NodeErrors, pairs: list[str]) -> dict[str, dict[str, float]]:
    """{"below|placed": {e1_dm, n}}: |E1 error| against the object placed on (stable placements)."""
    top = (err.depth == 0) & ~err.collapsed
    kinds = np.array(pairs)[err.graph[top]]
    e1 = err.e1[top]
    return {k: {"e1_dm": float(e1[kinds == k].mean()), "n": int((kinds == k).sum())} for k in sorted(set(kinds))}


def score(model_path: str | Path, tg: TestGraphs, ensemble: bool = True) -> dict:
    """{"table": {size: {e1_dm, e1_ci_dm, e2_dm, e3, brier, n, floor_dm, e1_floor_set_dm}}, "depth": ...,
    "pairs": ..., "calibration": {"e3": reliability, "e1_coverage": ...}, "errors": NodeErrors} of the
    checkpoint (with ``ensemble``, of its ensemble, as the planner uses it); ``e1_ci_dm`` is E1's 95 % bootstrap
    interval (:mod:`mogan_sym.evaluation.bootstrap`)."""
    net, meta = load_effect_model(model_path, state_sha256(tg.ae), ensemble)
    graphs, pairs = tg.graphs(meta["edges"])
    err = node_errors(net, graphs)
    table: dict[int, dict] = dict(table_from(err))
    for k, iv in e1_intervals(err).items():
        table[k]["e1_ci_dm"] = iv
    assert tg.on_floor is not None  # (graphs sets it)
    like = tg.on_floor[err.graph] & ~err.collapsed  # the nodes the floor is measured on
    for k, row in table.items():
        row["floor_dm"] = tg.floor.get(k, {}).get("floor_dm")
        m = like & (err.size == k)
        row["e1_floor_set_dm"] = float(err.e1[m].mean()) if row["floor_dm"] is not None and m.any() else None
    return {"name": net.name, "members": len(meta.get("members", [model_path])), "table": table,
            "depth": by_depth(err), "pairs": pair_table(err, pairs), "calibration": calibration(err), "errors": err}


def calibration(err: NodeErrors) -> dict:
    """E3 reliability (10 equal-width bins, ECE, Brier) over every placement, from the
    probabilities the planner uses; with an ensemble, the coverage of E1 intervals over the
    stable placements' nodes."""
    out = {"e3": reliability(err.p3, err.e3)}
    if err.e1_ratio is not None:
        out["e1_coverage"] = coverage(err.e1_ratio[~err.collapsed])
    return out


def worst_pairs(pairs: dict[str, dict[str, float]], n: int = 6, least: int = 10) -> list[tuple[str, dict]]:
    rows = [(k, v) for k, v in pairs.items() if v["n"] >= least]
    return sorted(rows, key=lambda kv: -kv[1]["e1_dm"])[:n]
