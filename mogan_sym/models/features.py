"""Object features and compound samples: crops -> autoencoder latent + depth range -> node
features -> one PyG ``Data`` per data point (the graph builder training and planning share).

Node layout: ``[latent (4), depth_min, depth_max]`` (the paper's 6 features), then, with an autoencoder that
measures them, the crop's sizes ``[outer, hole, opening]`` (``models/crop_geometry.py``); in a mode with
several slots or orientations, ``+ [orientation (+1 up / -1 down), one-hot slot]``. The new
object's vector has the same layout, with the slot and orientation of the action being
evaluated -- that is how the x-slot conditions the decoder's latent input.
Effects are stored in decimetres (the paper's unit for its tables), collapse as 0/1.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from torch_geometric.data import Data

from mogan_sym.actions import Action
from mogan_sym.data.format import DataPoint, Dataset
from mogan_sym.models.autoencoder import AutoEncoder
from mogan_sym.models.crop_geometry import crop_geometry
from mogan_sym.models.graph import compound_edges

DM = 10.0  # metres -> decimetres


def action_layout(actions: Sequence[Action]) -> tuple[tuple[str, ...], bool]:
    """The slots (in order) and whether orientation varies, for a mode's action list."""
    slots = tuple(dict.fromkeys(a.slot.name for a in actions))
    flips = len({a.orientation for a in actions}) > 1
    return slots, flips


def feature_dim(actions: Sequence[Action], code: int = 4) -> int:
    """The node width for a mode's actions and an object code of ``code`` (``AutoEncoder.code_dim``)."""
    slots, flips = action_layout(actions)
    return code + 2 + (1 + len(slots) if (len(slots) > 1 or flips) else 0)


def encode_objects(ae: AutoEncoder, crops: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """(N, code_dim + 2) object features: the autoencoder latent, the depth range, and the crop's sizes where the
    autoencoder measures them."""
    crops = np.asarray(crops, dtype=np.float32)
    with torch.no_grad():
        z = ae.encode(torch.as_tensor(crops)).numpy()
    parts = [z, np.asarray(depth, dtype=np.float32).reshape(len(z), 2)]
    if ae.geometry_window is not None:
        parts.append(crop_geometry(crops, ae.geometry_window))
    return np.concatenate(parts, axis=1).astype(np.float32)


def with_actions(obj: np.ndarray, action_idx: Sequence[int] | np.ndarray, actions: Sequence[Action]) -> np.ndarray:
    """Append orientation and one-hot slot to object features, where the mode has them."""
    slots, flips = action_layout(actions)
    if len(slots) == 1 and not flips:
        return obj
    extra = np.zeros((len(obj), 1 + len(slots)), dtype=np.float32)
    for r, a in enumerate(action_idx):
        act = actions[int(a)]
        extra[r, 0] = act.orientation.sign
        extra[r, 1 + slots.index(act.slot.name)] = 1.0
    return np.concatenate([obj, extra], axis=1)


def compound_offsets_from_boxes(boxes: np.ndarray) -> np.ndarray:
    """(k, 2) dm: each object's (T - top_i, bottom_i - T), T the compound's top -- where every
    object of a compound sits below its top (boxes (k, 6): xmin, ymin, zmin, xmax, ymax, zmax in m)."""
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 6)
    top = boxes[:, 5].max() if len(boxes) else 0.0
    return np.stack([top - boxes[:, 5], boxes[:, 2] - top], axis=1) * DM


def make_graph(nodes: np.ndarray, new: np.ndarray, rule: str, boxes: np.ndarray | None = None,
               **targets: np.ndarray | torch.Tensor) -> Data:
    """One compound sample: node features (k, F), the new object's (F,), edges by ``rule``."""
    k = len(nodes)
    d = Data(x=torch.as_tensor(nodes, dtype=torch.float32),
             edge_index=torch.as_tensor(compound_edges(k, rule, boxes)),
             new=torch.as_tensor(new, dtype=torch.float32).view(1, -1))
    for key, val in targets.items():
        setattr(d, key, torch.as_tensor(val))
    return d


def dataset_graphs(ds: Dataset, ae: AutoEncoder, actions: Sequence[Action], rule: str) -> list[Data]:
    """Every data point of ``ds`` as a graph with its targets (e1, e2 in dm; hit, e3 as 0/1)."""
    points: list[DataPoint] = list(ds)
    crops = np.concatenate([np.concatenate([p.crops, p.new_crop[None]]) for p in points])
    depth = np.concatenate([np.concatenate([p.depth, p.new_depth[None]]) for p in points])
    feats = encode_objects(ae, crops, depth)
    out, r = [], 0
    for p in points:
        f = feats[r:r + p.k + 1]
        r += p.k + 1
        nodes = with_actions(f[:p.k], p.actions, actions)
        new = with_actions(f[p.k:], [p.action], actions)[0]
        g = make_graph(nodes, new, rule, p.aabb,
                       e1=(p.e1 * DM).astype(np.float32), e2=(p.e2 * DM).astype(np.float32),
                       hit=p.e2_hit.astype(np.float32), e3=np.array([float(p.e3)], dtype=np.float32),
                       tower=torch.tensor([p.k]), episode=torch.tensor([p.episode]),
                       geo=compound_offsets_from_boxes(p.aabb).astype(np.float32))
        out.append(g)
    return out
