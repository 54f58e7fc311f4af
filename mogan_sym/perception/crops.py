"""Per-object 32x32 crops of a fixed metric window, from a depth frame with or without a mask.

The depth image is re-projected to table coordinates before cropping, so a crop is a top-down
height map of one object: the same object gives the same crop wherever it lies on the table
(a perspective crop would show a tall pole's side at the image edge and not at its centre).

Normalisation (the paper's): over the object's own pixels (those at least 4 mm above the table), ``depth_min`` and ``depth_max`` are
kept as features and each occupied cell holds ``(depth_max - d) / (depth_max - depth_min)`` --
1 at the object's nearest point, 0 at its farthest; cells the object does not cover are 0.

Segmentation without the simulator's mask follows the paper: pixels standing above the table
(the lowest depth values) are grouped by their position, and each group is cropped around its
centre. It needs only the depth image and the camera model, so a real top-down camera feeds the
same pipeline.
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from scipy import ndimage

from mogan_sym.perception.camera import DepthFrame

K = TypeVar("K", bound=Hashable)  # how a caller names its segments

_EIGHT = np.ones((3, 3), dtype=bool)
MIN_HEIGHT = 0.004  # pixels lower than this over the table cannot be told from it by depth alone


@dataclass(frozen=True)
class ObjectCrop:
    """One object's normalised height-map crop and the depth range of its own pixels."""

    key: Hashable
    image: np.ndarray  # (size, size) float32 in [0, 1]
    depth_min: float
    depth_max: float
    centre: tuple[float, float]  # table x, y of the crop centre (footprint centroid)
    pixels: int

    @property
    def features(self) -> np.ndarray:
        """(depth_min, depth_max): the two features appended to the autoencoder latent."""
        return np.array([self.depth_min, self.depth_max], dtype=np.float32)


def segment_by_mask(frame: DepthFrame) -> dict[str, np.ndarray]:
    """Pixel masks of every labelled object in the simulator's segmentation image."""
    if frame.mask is None:
        raise ValueError("this depth frame has no segmentation mask")
    return masks_by_label(frame.mask, frame.labels)


def masks_by_label(mask: np.ndarray, labels: dict[int, str]) -> dict[str, np.ndarray]:
    """Pixel masks of every labelled object present in a label image (absent ones left out)."""
    out = {}
    for label, name in labels.items():
        m = mask == label
        if m.any():
            out[name] = m
    return out


def segment_by_depth(frame: DepthFrame, min_height: float = MIN_HEIGHT, cell: float = 0.004,
                     min_cells: int = 8) -> dict[int, np.ndarray]:
    """Pixel masks of the object groups found from depth alone, keyed 0, 1, ... by image order.

    Pixels at least ``min_height`` above the table are binned into ``cell``-sized table cells;
    8-connected groups of cells are objects (groups under ``min_cells`` cells are noise).
    """
    pts = frame.points
    fg = pts[..., 2] >= min_height
    if not fg.any():
        return {}
    xy = pts[fg][:, :2]
    lo = xy.min(0)
    ij = np.floor((xy - lo) / cell).astype(np.int64)
    grid = np.zeros(ij.max(0) + 1, dtype=bool)
    grid[ij[:, 0], ij[:, 1]] = True
    labels, n = ndimage.label(grid, structure=_EIGHT)
    sizes = np.bincount(labels.ravel(), minlength=n + 1)
    pixel_label = labels[ij[:, 0], ij[:, 1]]
    full = np.zeros(frame.depth.shape, dtype=np.int64)
    full[fg] = pixel_label
    out: dict[int, np.ndarray] = {}
    # order groups by their first pixel in row-major image order, a stable key for a given image
    order = []
    for lab in range(1, n + 1):
        if sizes[lab] < min_cells:
            continue
        m = full == lab
        order.append((int(np.flatnonzero(m)[0]), m))
    for key, (_, m) in enumerate(sorted(order, key=lambda t: t[0])):
        out[key] = m
    return out


def crop_one(frame: DepthFrame, mask: np.ndarray, window: float, size: int, key: Hashable = None) -> ObjectCrop:
    """The crop of the pixels in ``mask``: a ``window``-metre square around their footprint centre.

    Pixels within ``MIN_HEIGHT`` of the table are left out, with a mask as without one, so the
    two segmentations give the same crop and depth range.
    """
    mask = mask & (frame.points[..., 2] >= MIN_HEIGHT)
    pts = frame.points[mask]
    d = frame.depth[mask]
    cell = window / size
    # footprint centroid: the mean of occupied cells, not of pixels (near pixels are denser)
    fine = np.unique(np.floor(pts[:, :2] / cell).astype(np.int64), axis=0)
    centre = (fine.mean(0) + 0.5) * cell
    ij = np.floor((pts[:, :2] - (centre - window / 2)) / cell).astype(np.int64)
    inside = (ij >= 0).all(1) & (ij < size).all(1)
    dmin, dmax = float(d.min()), float(d.max())
    span = dmax - dmin
    val = np.ones(len(d)) if span < 1e-4 else (dmax - d) / span
    img = np.zeros((size, size), dtype=np.float64)
    # image row 0 is the +y edge, column 0 the -x edge, as the camera sees it
    rows = size - 1 - ij[inside, 1]
    cols = ij[inside, 0]
    np.maximum.at(img, (rows, cols), val[inside])
    return ObjectCrop(key, img.astype(np.float32), dmin, dmax, (float(centre[0]), float(centre[1])), int(mask.sum()))


def crop_objects(frame: DepthFrame, segments: Mapping[K, np.ndarray], window: float,
                 size: int = 32) -> dict[K, ObjectCrop]:
    """The crop of every segment, keyed as ``segments`` is."""
    return {k: crop_one(frame, m, window, size, k) for k, m in segments.items()}
