"""Predicted geometry: where a new object ends up, from its predicted E1 against the objects below.

E1_i = (top_new - top_i, bottom_i - bottom_new), so every compound object i gives one estimate
of the new object's top and one of its bottom. Their mean mid-height, with the object's own
height (from perception), places its box; x-y come from the slot and the perceived footprint.
The compound's height is then the highest top, never a sum of E1 (a ring that slides down a
pole has a negative top-E1). With an ensemble's spread of E1 each estimate carries a standard
deviation; the combined mid-height's spread is the weighted mean of them (the estimates come from
one compound and err together), and ``weights="inverse-variance"`` weights the estimates by it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Footprint:
    """What perception tells about one object on the table: height and half extents (m)."""

    height: float
    half_x: float
    half_y: float


def first_box(fp: Footprint, slot_x: float) -> np.ndarray:
    """The box of the first object, standing on the table at the slot."""
    return np.array([slot_x - fp.half_x, -fp.half_y, 0.0, slot_x + fp.half_x, fp.half_y, fp.height])


def boxes_from_e1(below: np.ndarray, e1: np.ndarray, offsets: np.ndarray, fps: list[Footprint],
                  slot_x: np.ndarray, tops: np.ndarray, e1_std: np.ndarray | None = None,
                  weights: str = "mean") -> tuple[np.ndarray, np.ndarray]:
    """Boxes (B, 6) of B new objects from their predicted E1 against the boxes below them, and
    the standard deviation (B,) of each new object's height (0 without ``e1_std``).

    ``below`` (N, 6) and ``e1`` (N, 2) stack the compound objects of all B queries; query b owns
    rows ``offsets[b]:offsets[b + 1]``. Each row gives one estimate of the new object's
    mid-height; their mean over the objects in its column (or weighted by the inverse of their
    variance, ``weights="inverse-variance"``) and the object's height place it (with nothing in its
    column it stands on the table, its box from perception like the first one's), never below the
    table and never resting above its compound's top ``tops[b]`` (a released object lands on something).
    """
    mid_est = ((below[:, 5] + e1[:, 0]) + (below[:, 2] - e1[:, 1])) / 2
    sd = np.zeros(len(e1)) if e1_std is None else (e1_std[:, 0] + e1_std[:, 1]) / 2
    h = np.array([f.height for f in fps])
    hx = np.array([f.half_x for f in fps])
    hy = np.array([f.half_y for f in fps])
    # the objects in the new object's column (x-overlap) are the ones it lands on or in; where
    # there are any, only their estimates count (those against other legs of a bridge are noise)
    q = np.repeat(np.arange(len(fps)), np.diff(offsets))
    lo, hi = (slot_x - hx)[q], (slot_x + hx)[q]
    column = ((below[:, 0] < hi) & (lo < below[:, 3])).astype(float)
    has = np.add.reduceat(column, offsets[:-1]) > 0
    w = np.where(has[q], column, 1.0)
    if weights == "inverse-variance" and e1_std is not None:
        w = w / np.maximum(sd, 1e-4) ** 2
    total = np.add.reduceat(w, offsets[:-1])
    mid = np.add.reduceat(mid_est * w, offsets[:-1]) / total
    spread = np.add.reduceat(sd * w, offsets[:-1]) / total
    # nothing in its column: it stands on the table, as the first object does (perception)
    mid = np.where(has, mid, h / 2)
    spread = np.where(has, spread, 0.0)
    bottom = np.clip(mid - h / 2, 0.0, tops)
    return np.stack([slot_x - hx, -hy, bottom, slot_x + hx, hy, bottom + h], axis=1), spread
