"""Objects no model was trained on: the fixed novel-object test set scored by size (E1/E2/E3, the layout of
:mod:`mogan_sym.evaluation.prediction`), beside the inventory test set's random part, and whether an
ensemble's E1 spread tells novel predictions from inventory ones (AUROC).

The novel part (``<test>/<mode>/novel``, :data:`mogan_sym.collection.testset.NOVEL`) is random exploration
whose every object is drawn from the inventory's families with none of the inventory's sizes.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import torch
from scipy.stats import rankdata, spearmanr
from torch_geometric.loader import DataLoader

from mogan_sym.collection.testset import DEFAULT_TEST, NOVEL_PART, load_part
from mogan_sym.data.format import DataPoint, dataset_inventory
from mogan_sym.evaluation.bootstrap import ratio_intervals
from mogan_sym.models.autoencoder import AutoEncoder, state_sha256
from mogan_sym.models.checkpoint import load_autoencoder
from mogan_sym.models.ensemble import load_effect_model
from mogan_sym.models.features import dataset_graphs
from mogan_sym.models.metrics import NodeErrors, node_errors, of_graphs, table_from
from mogan_sym.models.paths import AE_PATH, LEARNED

# the shipped models scored, as evaluate.py prediction lays them out: panel -> (folder under learned/, models)
PANELS = {"linear": ("linear", ("mogan", "mds")), "bridge": ("nonlinear", ("mogan", "mogaan", "moffan"))}
INVENTORY_PART = "random"  # the inventory test set's part the novel one is compared with (sizes 1-8)
TARGET_RATIO = 1.25  # the target: novel E1 at every size <= 1.25 x the inventory's
TARGET_AUROC = 0.8


def has_part(test: str | Path, mode: str, part: str = NOVEL_PART) -> bool:
    return (Path(test) / mode / part / "manifest.json").exists()


SANK = 0.005  # m: a placement sank when the new object's bottom came to rest this far below the compound's top


def sank(points: Iterable[DataPoint]) -> np.ndarray:
    """Per placement, whether the new object came to rest inside or around the compound rather than on it: its
    bottom more than :data:`SANK` below the compound's top (into a cup, over a pole or a cup, off to the table)."""
    return np.array([p.new_aabb.reshape(-1)[2] < p.aabb.reshape(-1, 6)[:, 5].max() - SANK for p in points], dtype=bool)


def sank_split(err: NodeErrors, sunk: np.ndarray) -> dict[str, dict]:
    """:func:`table_from` of the placements that sank and of those that stacked on the compound's top."""
    return {"sank": table_from(of_graphs(err, sunk)), "stacked": table_from(of_graphs(err, ~sunk))}


def part_graphs_sank(test: str | Path, mode: str, part: str, ae: AutoEncoder, edges: str) -> tuple[list, np.ndarray]:
    """The graphs of one part of the fixed test sets and which of their placements sank (:func:`sank`); built once
    per process for each part (as its manifest stands), autoencoder (by its weights' hash) and edge rule: an
    ensemble's scores and its spread read the same graphs, which no caller changes (the flags are read-only)."""
    manifest = Path(test) / mode / part / "manifest.json"
    key = (str(Path(test).resolve()), mode, part, state_sha256(ae), edges,
           manifest.stat().st_mtime_ns if manifest.exists() else None)
    if key not in _PART_GRAPHS:
        ds = load_part(test, mode, part)
        sunk = sank(ds)
        sunk.flags.writeable = False
        while len(_PART_GRAPHS) >= 4:
            _PART_GRAPHS.pop(next(iter(_PART_GRAPHS)))
        _PART_GRAPHS[key] = (dataset_graphs(ds, ae, dataset_inventory(ds).actions(ds.mode), edges), sunk)
    graphs, sunk = _PART_GRAPHS[key]
    return list(graphs), sunk


_PART_GRAPHS: dict[tuple, tuple[list, np.ndarray]] = {}  # part_graphs_sank's, the oldest dropped past four


def part_graphs(test: str | Path, mode: str, part: str, ae: AutoEncoder, edges: str) -> list:
    return part_graphs_sank(test, mode, part, ae, edges)[0]


def novel_score(model_path: str | Path, test: str | Path = DEFAULT_TEST, mode: str = "linear",
                ae: AutoEncoder | None = None, ensemble: bool = True, part: str = NOVEL_PART) -> dict:
    """{"name", "members", "table": {size: {e1_dm, e2_dm, e3, brier, n}}, "split": {"sank": table, "stacked":
    table}, "errors": NodeErrors} of the checkpoint (with ``ensemble``, of its ensemble) on the test set's novel
    part of ``mode`` (or another ``part``); ``split`` divides the placements by :func:`sank`."""
    ae = ae or load_autoencoder(AE_PATH)
    net, meta = load_effect_model(model_path, state_sha256(ae), ensemble)
    graphs, sunk = part_graphs_sank(test, mode, part, ae, meta["edges"])
    err = node_errors(net, graphs)
    return {"name": net.name, "members": len(meta.get("members", [model_path])), "table": table_from(err),
            "split": sank_split(err, sunk), "errors": err}


def novel_tables(learned: Path = LEARNED, test: str | Path = DEFAULT_TEST) -> dict | None:
    """The novel part's tables of every shipped model in ``evaluate.py prediction --json``'s layout --
    ``{"mogan": {SIZE: {e1_dm, ...}}, "mogan-single": ..., "mds": ..., "bridge": {"mogan": ..., ...}}`` --
    or None where no novel part is collected; a mode without one is left out."""
    ae = load_autoencoder(AE_PATH)
    out: dict = {}
    for panel, (folder, models) in PANELS.items():
        if not has_part(test, folder):
            continue
        rows: dict = {}
        for m in models:
            path = learned / folder / m / "model.pt"
            s = novel_score(path, test, folder, ae)
            rows[s["name"]] = {str(k): v for k, v in s["table"].items()}
            if s["members"] > 1:
                rows[f"{s['name']}-single"] = {str(k): v for k, v in novel_score(path, test, folder, ae, False)["table"].items()}
        if panel == "linear":
            out.update(rows)
        else:
            out[panel] = rows
    return out or None


@torch.no_grad()
def node_spread(model, graphs: list, batch_size: int = 256) -> dict[str, np.ndarray]:
    """Per stable node: its placement's size, |E1 error| and the ensemble's E1 spread (dm, mean of top and
    bottom), and the placement it belongs to."""
    model.eval()
    cols: dict[str, list[np.ndarray]] = defaultdict(list)
    base = 0
    for batch in DataLoader(graphs, batch_size=batch_size):
        p = model(batch)
        if p.e1_std is None:
            raise ValueError(f"{model.name}: not an ensemble; it has no spread")
        g = batch.batch.numpy()
        stable = batch.e3.numpy()[g] < 0.5
        cols["size"].append(batch.tower.numpy()[g][stable])
        cols["error"].append((p.e1 - batch.e1).abs().mean(1).numpy()[stable])
        cols["spread"].append(p.e1_std.mean(1).numpy()[stable])
        cols["graph"].append((g + base)[stable])
        base += batch.num_graphs
    return {k: np.concatenate(v) for k, v in cols.items()}


def auroc(positive: np.ndarray, negative: np.ndarray) -> float | None:
    """P(a positive's score > a negative's), ties counted half (the Mann-Whitney statistic)."""
    if len(positive) == 0 or len(negative) == 0:
        return None
    ranks = rankdata(np.concatenate([positive, negative]))
    n1, n0 = len(positive), len(negative)
    return float((ranks[:n1].sum() - n1 * (n1 + 1) / 2) / (n1 * n0))


def _per_placement(d: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The mean over each placement's nodes of spread and error, with the placement's size."""
    graphs, inv = np.unique(d["graph"], return_inverse=True)
    n = np.bincount(inv)
    return {"size": np.bincount(inv, d["size"]) / n, "error": np.bincount(inv, d["error"]) / n,
            "spread": np.bincount(inv, d["spread"]) / n}


def spread_separation(model_path: str | Path, test: str | Path = DEFAULT_TEST, mode: str = "linear",
                      sizes: range = range(1, 9), ae: AutoEncoder | None = None) -> dict:
    """How well the ensemble's E1 spread tells its predictions on the novel part from those on the inventory
    test set's random part: per size, E1 on both, their ratio, and the AUROC of the spread (novel = positive)
    over the placements that stood, per placement (mean over its nodes) and per node; ``where_worse`` pools the
    sizes where the novel E1 is the larger."""
    ae = ae or load_autoencoder(AE_PATH)
    net, meta = load_effect_model(model_path, state_sha256(ae), True)
    novel = node_spread(net, part_graphs(test, mode, NOVEL_PART, ae, meta["edges"]))
    inv = node_spread(net, part_graphs(test, mode, INVENTORY_PART, ae, meta["edges"]))
    novel_p, inv_p = _per_placement(novel), _per_placement(inv)
    rows, worse = {}, []
    for k in sizes:
        a, b = novel["size"] == k, inv["size"] == k
        if not a.any() or not b.any():
            continue
        e_n, e_i = float(novel["error"][a].mean()), float(inv["error"][b].mean())
        pa, pb = novel_p["size"] == k, inv_p["size"] == k
        rows[k] = {"e1_novel_dm": e_n, "e1_inventory_dm": e_i, "ratio": e_n / e_i if e_i > 0 else None,
                   "spread_novel_dm": float(novel["spread"][a].mean()), "spread_inventory_dm": float(inv["spread"][b].mean()),
                   "auroc_placement": auroc(novel_p["spread"][pa], inv_p["spread"][pb]),
                   "auroc_node": auroc(novel["spread"][a], inv["spread"][b]),
                   "placements_novel": int(pa.sum()), "placements_inventory": int(pb.sum())}
        if e_n > e_i:
            worse.append(k)
    pa, pb = np.isin(novel_p["size"], worse), np.isin(inv_p["size"], worse)
    na, nb = np.isin(novel["size"], worse), np.isin(inv["size"], worse)
    pooled = {"sizes": worse, "auroc_placement": auroc(novel_p["spread"][pa], inv_p["spread"][pb]),
              "auroc_node": auroc(novel["spread"][na], inv["spread"][nb])}
    both = {k: np.concatenate([novel_p[k], inv_p[k]]) for k in ("spread", "error")}
    rho = spearmanr(both["spread"], both["error"]).statistic if len(both["error"]) > 2 else None
    return {"model": str(model_path), "members": len(meta.get("members", [model_path])), "by_size": rows,
            "where_worse": pooled, "spread_error_spearman": None if rho is None else float(rho),
            "target_auroc": TARGET_AUROC, "target_ratio": TARGET_RATIO}


def compare_tables(model_path: str | Path, test: str | Path = DEFAULT_TEST, mode: str = "linear",
                   ensemble: bool = True, ae: AutoEncoder | None = None) -> dict:
    """{size: {e1_novel_dm, e1_inventory_dm, ratio, ratio_ci, e3_novel, e3_inventory, n_novel, n_inventory}}: the
    checkpoint on the novel part beside the inventory test set's random part."""
    return compare_split(model_path, test, mode, ensemble, ae)["all"]


def compare_split(model_path: str | Path, test: str | Path = DEFAULT_TEST, mode: str = "linear",
                  ensemble: bool = True, ae: AutoEncoder | None = None) -> dict[str, dict]:
    """{"all", "sank", "stacked"}: :func:`compare_tables` of all placements and of those that sank into or
    around the compound and those that stacked on its top (:func:`sank`), each part divided alike; each size of
    ``all`` also holds ``ratio_ci``, the ratio's 95 % bootstrap interval (each part's placements resampled)."""
    ae = ae or load_autoencoder(AE_PATH)
    new = novel_score(model_path, test, mode, ae, ensemble)
    old = novel_score(model_path, test, mode, ae, ensemble, part=INVENTORY_PART)
    rows = side_by_side(new["table"], old["table"])
    ci = ratio_intervals(new["errors"], old["errors"])
    for k, r in rows.items():
        r["ratio_ci"] = ci.get(k)
    return {"all": rows,
            **{how: side_by_side(new["split"][how], old["split"][how]) for how in ("sank", "stacked")}}


def side_by_side(new: dict, old: dict) -> dict:
    """Two tables by size (``errors_by_size``'s rows: e1_dm, e3, n), the novel part's and the inventory part's,
    joined on the sizes both have: {size: {e1_novel_dm, e1_inventory_dm, ratio, e3_novel, e3_inventory, n_novel,
    n_inventory}}."""
    out = {}
    for k in sorted(set(new) & set(old), key=int):
        a, b = new[k], old[k]
        ratio = a["e1_dm"] / b["e1_dm"] if a["e1_dm"] is not None and b["e1_dm"] else None
        out[k] = {"e1_novel_dm": a["e1_dm"], "e1_inventory_dm": b["e1_dm"], "ratio": ratio, "e3_novel": a["e3"],
                  "e3_inventory": b["e3"], "n_novel": a["n"], "n_inventory": b["n"]}
    return out
