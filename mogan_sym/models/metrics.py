"""Test errors by tower size, the paper's Table IV layout: mean absolute error of E1 and E2
(decimetres) and of E3 (predicted collapse probability against 0/1, plus the Brier score), and
the per-node records behind the breakdowns (by depth below the top, by kind pair)."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import nn
from torch_geometric.loader import DataLoader


@dataclass
class NodeErrors:
    """One row per compound node (``graph``, ``size``, ``depth`` below the top, |E1|, |E2| error
    in dm, whether its placement collapsed) and one per graph (``p3``, ``e3`` label, size)."""

    graph: np.ndarray
    size: np.ndarray
    depth: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    collapsed: np.ndarray
    p3: np.ndarray
    e3: np.ndarray
    graph_size: np.ndarray
    e1_ratio: np.ndarray | None = None  # (nodes, 2): |E1 error| / predicted E1 spread (ensembles)


@torch.no_grad()
def node_errors(model: nn.Module, graphs: list, batch_size: int = 256) -> NodeErrors:
    """Every node's and graph's errors over ``graphs`` of an effect model or an ensemble of them (E2 counts 0 where
    no hit is predicted)."""
    model.eval()
    cols: dict[str, list[np.ndarray]] = defaultdict(list)
    base = 0
    for batch in DataLoader(graphs, batch_size=batch_size):
        p = model(batch)
        e2 = torch.where(p.hit > 0, p.e2, torch.zeros_like(p.e2))
        sizes = batch.tower.numpy()
        g = batch.batch.numpy()
        first = np.concatenate([[0], np.cumsum(np.bincount(g, minlength=batch.num_graphs))[:-1]])
        cols["graph"].append(g + base)
        cols["size"].append(sizes[g])
        cols["depth"].append(sizes[g] - 1 - (np.arange(len(g)) - first[g]))
        cols["e1"].append((p.e1 - batch.e1).abs().mean(1).numpy())
        cols["e2"].append((e2 - batch.e2).abs().mean(1).numpy())
        cols["collapsed"].append(batch.e3.numpy()[g] > 0.5)
        cols["p3"].append(torch.sigmoid(p.e3).numpy())
        cols["e3"].append(batch.e3.numpy())
        cols["graph_size"].append(sizes)
        if p.e1_std is not None:
            cols["e1_ratio"].append(((p.e1 - batch.e1).abs() / p.e1_std.clamp_min(1e-6)).numpy())
        base += batch.num_graphs
    return NodeErrors(**{k: np.concatenate(v) for k, v in cols.items()})


def table_from(err: NodeErrors) -> dict[int, dict[str, float | None]]:
    """{tower size k: {e1_dm, e2_dm, e3, brier, n}}.

    E1/E2 errors are over the placements that did not collapse (what a collapsed placement's
    objects measure is where they tumbled to); E3 (mean |p - label|, the paper's) and the Brier
    score are over every placement, from the raw probabilities the planner uses; ``n`` counts
    placements. E1/E2 are None for a size where every placement collapsed.
    """
    out: dict[int, dict[str, float | None]] = {}
    for k in sorted(set(err.graph_size.tolist())):
        g = err.graph_size == k
        nodes = (err.size == k) & ~err.collapsed
        out[int(k)] = {"e1_dm": float(err.e1[nodes].mean()) if nodes.any() else None,
                       "e2_dm": float(err.e2[nodes].mean()) if nodes.any() else None,
                       "e3": float(np.abs(err.p3[g] - err.e3[g]).mean()),
                       "brier": float(((err.p3[g] - err.e3[g]) ** 2).mean()), "n": int(g.sum())}
    return out


def of_graphs(err: NodeErrors, keep: np.ndarray) -> NodeErrors:
    """The rows of the graphs where ``keep`` (one bool per graph, in order) holds."""
    keep = np.asarray(keep, dtype=bool)
    nodes = keep[err.graph]
    ratio = None if err.e1_ratio is None else err.e1_ratio[nodes]
    return NodeErrors(err.graph[nodes], err.size[nodes], err.depth[nodes], err.e1[nodes], err.e2[nodes],
                      err.collapsed[nodes], err.p3[keep], err.e3[keep], err.graph_size[keep], ratio)


def errors_by_size(model: nn.Module, graphs: list, batch_size: int = 256) -> dict[int, dict[str, float | None]]:
    """{tower size k: {e1_dm, e2_dm, e3, brier, n}} over ``graphs`` (see :func:`table_from`)."""
    return table_from(node_errors(model, graphs, batch_size))


def by_depth(err: NodeErrors, deepest: int = 6) -> dict[int, dict[str, float]]:
    """Mean |E1 error| of stable nodes by depth below the top object (0 = the object placed on)."""
    out = {}
    for d in range(deepest + 1):
        m = (err.depth == d) & ~err.collapsed
        if m.any():
            out[d] = {"e1_dm": float(err.e1[m].mean()), "nodes": int(m.sum())}
    return out


def overall(table: Mapping[int, Mapping[str, Any]]) -> dict[str, float]:
    """Point-weighted means over sizes (of :func:`table_from`'s rows: a size's E1, E2 may be None)."""
    n = sum(v["n"] for v in table.values())
    out: dict[str, float] = {}
    for key in ("e1_dm", "e2_dm", "e3", "brier"):
        rows = [v for v in table.values() if v.get(key) is not None]
        w = sum(v["n"] for v in rows)
        out[key] = sum(v[key] * v["n"] for v in rows) / w if w else float("nan")
    return out | {"n": n}
