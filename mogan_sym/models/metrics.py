"""Test errors by tower size, the paper's Table IV layout: mean absolute error of E1 and E2
(decimetres) and of E3 (predicted collapse probability against 0/1)."""

from __future__ import annotations

from collections import defaultdict

import torch
from torch_geometric.loader import DataLoader

from mogan_sym.models.base import EffectModel


@torch.no_grad()
def errors_by_size(model: EffectModel, graphs: list, batch_size: int = 256) -> dict[int, dict[str, float]]:
    """{tower size k: {e1_dm, e2_dm, e3, n}} over ``graphs``.

    E1/E2 errors are over the placements that did not collapse (what a collapsed placement's
    objects measure is where they tumbled to); E2 counts 0 where no hit is predicted. E3 is
    over every placement; ``n`` counts placements.
    """
    model.eval()
    acc: dict[int, dict[str, float]] = defaultdict(lambda: {"e1": 0.0, "e2": 0.0, "e3": 0.0, "n": 0, "nodes": 0})
    for batch in DataLoader(graphs, batch_size=batch_size):
        p = model(batch)
        e2 = torch.where(p.hit > 0, p.e2, torch.zeros_like(p.e2))
        e1_err = (p.e1 - batch.e1).abs().mean(1)
        e2_err = (e2 - batch.e2).abs().mean(1)
        e3_err = (torch.sigmoid(p.e3) - batch.e3).abs()
        sizes = batch.tower.tolist()
        node_graph = batch.batch.tolist()
        for g, k in enumerate(sizes):
            acc[k]["e3"] += float(e3_err[g])
            acc[k]["n"] += 1
        collapsed = batch.e3.tolist()
        for i, g in enumerate(node_graph):
            if collapsed[g] > 0.5:
                continue
            k = sizes[g]
            acc[k]["e1"] += float(e1_err[i])
            acc[k]["e2"] += float(e2_err[i])
            acc[k]["nodes"] += 1
    # E1/E2 are None for a size where every test placement collapsed
    return {k: {"e1_dm": v["e1"] / v["nodes"] if v["nodes"] else None,
                "e2_dm": v["e2"] / v["nodes"] if v["nodes"] else None, "e3": v["e3"] / v["n"], "n": int(v["n"])}
            for k, v in sorted(acc.items())}


def overall(table: dict[int, dict[str, float]]) -> dict[str, float]:
    """Point-weighted means over sizes."""
    n = sum(v["n"] for v in table.values())
    out: dict[str, float] = {}
    for key in ("e1_dm", "e2_dm", "e3"):
        rows = [v for v in table.values() if v[key] is not None]
        w = sum(v["n"] for v in rows)
        out[key] = sum(v[key] * v["n"] for v in rows) / w if w else float("nan")
    return out | {"n": n}
