"""Sizes measured from an object's depth crop, beside its autoencoder latent: what the latent of 4 resolves only to
a few millimetres (docs/learning.md, "Sizes from the crop").

The crop is a ``window``-metre square of ``size`` x ``size`` cells, each the normalised height of the highest
point in it (0: the lowest point of the object, or no point). Three equivalent diameters (of a disc of the same
area), each in decimetres like the effects:

- ``outer``: the footprint with its holes filled;
- ``hole``: the footprint's holes (a ring's, the floor of a cup where it is the object's lowest point);
- ``opening``: the footprint less its top level (cells within 10 % of the top): a ring's hole, a cup's mouth.

An area is a count of cells, so its diameter is resolved far finer than a cell (5.6 mm on the shipped camera):
about a millimetre on the families' balls and rings.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

NAMES = ("outer", "hole", "opening")
TOP_LEVEL = 0.9  # cells at least this high (normalised) are the object's top level
DM = 10.0  # metres -> decimetres


def _diameter(cells: np.ndarray, cell: float) -> np.ndarray:
    return 2.0 * np.sqrt(np.clip(cells, 0, None) / np.pi) * cell * DM


def crop_geometry(crops: np.ndarray, window: float) -> np.ndarray:
    """(N, 3) float32 [outer, hole, opening] diameters in dm of (N, S, S) crops of a ``window``-metre side."""
    crops = np.asarray(crops)
    if crops.ndim != 3 or crops.shape[1] != crops.shape[2]:
        raise ValueError(f"crops must be (N, S, S), not {crops.shape}")
    cell = window / crops.shape[-1]
    occupied = crops > 0
    filled = np.stack([ndimage.binary_fill_holes(o) for o in occupied]) if len(crops) else occupied
    area, foot = filled.sum((1, 2)), occupied.sum((1, 2))
    top = (crops >= TOP_LEVEL).sum((1, 2))
    return np.stack([_diameter(area, cell), _diameter(area - foot, cell), _diameter(area - top, cell)],
                    axis=1).astype(np.float32)
