"""What an object's features (autoencoder latent + depth min/max, what every model reads) say about its size:
the nearest neighbour of an unseen object's features among reference crops, and how far the neighbour's
sizes are from its own (mm) -- if features tell a 9 cm cup from a 10 cm one, the neighbour has about its size.

The crops are :func:`mogan_sym.collection.single_crops.collect_single_crops`'s (each with its object's kind
and spec). Only upright crops are compared: waiting objects, the only ones a model's features come from, stand
upright.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from mogan_sym.data.format import SPEC_FIELDS
from mogan_sym.models.autoencoder import AutoEncoder
from mogan_sym.models.features import encode_objects

SIZES = ("height", "width", "depth", "hole_diameter", "rod_diameter")  # compared where the kind has them
OUTER = ("height", "width", "depth")  # "the size": the worst of these per object
TARGET_MEDIAN_MM = 3.0


def load_crops(path: str | Path) -> dict[str, np.ndarray]:
    """Crops with their objects' kinds and specs: a crops file (scripts/collect_crops.py), or a dataset folder
    drawn from the families (every episode's objects, as photographed where they waited)."""
    path = Path(path)
    if path.is_dir():
        from mogan_sym.data import load_dataset

        obj = load_dataset(path).object_arrays()
        if "obj_spec" not in obj:
            raise ValueError(f"{path}: a folder that records no object specs (not drawn from the families)")
        return {"crop": obj["obj_crop"], "depth": obj["obj_depth"], "name": obj["obj_name"], "kind": obj["obj_kind"],
                "spec": obj["obj_spec"], "upside_down": np.zeros(len(obj["obj_name"]), dtype=bool)}
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    if "spec" not in arrays:
        raise ValueError(f"{path}: no object specs in it (collect it again with scripts/collect_crops.py)")
    return arrays


def _sizes(arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    fields = [str(f) for f in arrays.get("spec_fields", SPEC_FIELDS)]
    return {k: arrays["spec"][:, fields.index(k)] for k in SIZES}


def size_retrieval(ae: AutoEncoder, reference: dict[str, np.ndarray], query: dict[str, np.ndarray],
                   camera_height: float = 1.0) -> dict:
    """Nearest-neighbour retrieval of each upright query crop's sizes from the reference crops' features
    (each feature standardised by the reference's spread): per size and kind, the median, 90th percentile
    and mean |error| in mm; ``size`` is the worst of height, width and depth per crop; ``kind`` the share of
    neighbours of the query's kind. The query's objects should be unseen: drawn with another seed, as
    ``collect_crops.py --inventory-share 0 --novel`` does. ``height_from_depth`` is the error of the height read
    from one feature alone, ``camera_height - depth_min`` (the top's height over the table)."""
    ref = ~reference["upside_down"]
    qry = ~query["upside_down"]
    f_ref = encode_objects(ae, reference["crop"][ref], reference["depth"][ref])
    f_qry = encode_objects(ae, query["crop"][qry], query["depth"][qry])
    mu, sd = f_ref.mean(0), f_ref.std(0) + 1e-9
    _, nn = cKDTree((f_ref - mu) / sd).query((f_qry - mu) / sd)
    s_ref = {k: v[ref][nn] for k, v in _sizes(reference).items()}
    s_qry = {k: v[qry] for k, v in _sizes(query).items()}
    kinds_q, kinds_r = query["kind"][qry], reference["kind"][ref][nn]
    errors = {k: np.abs(s_ref[k] - s_qry[k]) * 1000.0 for k in SIZES}  # NaN where either kind lacks it
    errors["size"] = np.nanmax(np.stack([errors[k] for k in OUTER]), axis=0)

    def summary(e: np.ndarray) -> dict | None:
        e = e[~np.isnan(e)]
        if not len(e):
            return None
        return {"median_mm": float(np.median(e)), "p90_mm": float(np.percentile(e, 90)), "mean_mm": float(e.mean()),
                "n": int(len(e))}

    errors["height_from_depth"] = np.abs(camera_height - query["depth"][qry][:, 0] - s_qry["height"]) * 1000.0
    out: dict = {"all": {k: summary(v) for k, v in errors.items()}, "kind_match": float((kinds_q == kinds_r).mean()),
                 "by_kind": {}, "reference_crops": int(ref.sum()), "query_crops": int(qry.sum()),
                 "target_median_mm": TARGET_MEDIAN_MM}
    for kind in sorted(set(kinds_q.tolist())):
        m = kinds_q == kind
        out["by_kind"][kind] = {"kind_match": float((kinds_r[m] == kind).mean()),
                                **{k: summary(v[m]) for k, v in errors.items() if summary(v[m]) is not None}}
    return out
