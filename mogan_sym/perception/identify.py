"""Which depth group is which object, and where to grasp it: footprints measured from a depth frame
alone, and their assignment to the objects a task names.

A group (``segment_by_depth``) is described by what a top-down depth camera measures of it: its
footprint centre, its top, the area it covers, the height at its centre (a cube's top, a cup's
floor, the table through a ring's hole), its yaw modulo a symmetry (the phase of the footprint
outline's n-th harmonic: 4 for a square, the segment count for a polygon) and its width at a
height. Matching is an assignment (``scipy.optimize.linear_sum_assignment``) over distances
between these measurements plus the depth crop's autoencoder features (computed by the caller, where
models may be loaded) and those of each object's reference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from mogan_sym.perception.camera import DepthFrame
from mogan_sym.perception.crops import MIN_HEIGHT

GRID = 0.002  # m: the table grid footprints are measured on
CENTRE = 0.006  # m: radius of the footprint's centre patch


@dataclass(frozen=True)
class Footprint:
    """One depth group as measured: table x-y of the centre (the middle of its extent), top, covered
    area, height at the centre, and its points (table x, y, z; for outline harmonics and widths)."""

    centre: tuple[float, float]
    top: float
    area: float
    centre_height: float
    points: np.ndarray  # (n, 3) the group's pixels in table coordinates

    @property
    def box(self) -> np.ndarray:
        """(xmin, ymin, 0, xmax, ymax, top): the box the group occupies on the table."""
        lo, hi = self.points[:, :2].min(0), self.points[:, :2].max(0)
        return np.array([lo[0], lo[1], 0.0, hi[0], hi[1], self.top])

    def yaw(self, n: int) -> float:
        """The footprint's yaw modulo 360 / ``n`` degrees (rad, in [0, 2 pi / n)): the angle of a face
        normal of a regular n-gon outline, from the phase of the outline's n-th harmonic (its
        corners stand out)."""
        xy = self.points[:, :2] - np.asarray(self.centre)
        phi = np.arctan2(xy[:, 1], xy[:, 0])
        rho = np.hypot(xy[:, 0], xy[:, 1])
        bins = 180
        k = np.floor((phi + math.pi) / (2 * math.pi) * bins).astype(int) % bins
        outline = np.zeros(bins)
        np.maximum.at(outline, k, rho)
        seen = outline > 0
        angles = -math.pi + (np.arange(bins) + 0.5) * 2 * math.pi / bins
        f = np.sum((outline[seen] - outline[seen].mean()) * np.exp(-1j * n * angles[seen]))
        # the outline peaks at the corners, phi0 = -arg(f) / n, half a face from the face normals
        return float((-np.angle(f) / n - math.pi / n) % (2 * math.pi / n))

    def width(self, height: float, direction: float) -> float:
        """The footprint's extent along the world ``direction`` (rad), over its points at least
        ``height`` above the table (a pole's rod near its top; a ball's full width at its equator)."""
        p = self.points[self.points[:, 2] >= height]
        if len(p) == 0:
            p = self.points
        d = (p[:, 0] - self.centre[0]) * math.cos(direction) + (p[:, 1] - self.centre[1]) * math.sin(direction)
        return float(d.max() - d.min())


def measure(frame: DepthFrame, mask: np.ndarray) -> Footprint:
    """The footprint of the pixels in ``mask`` (those at least ``MIN_HEIGHT`` over the table)."""
    pts = frame.points[mask & (frame.points[..., 2] >= MIN_HEIGHT)]
    cells = np.unique(np.floor(pts[:, :2] / GRID).astype(np.int64), axis=0)
    # every object here is centrally symmetric: the middle of its extent is its centre, whatever of its
    # inside the perspective hides (a cup's far floor behind its near wall)
    centre = (cells.min(0) + cells.max(0) + 1) / 2 * GRID
    rows, cols = np.nonzero(mask)
    window = frame.points[rows.min():rows.max() + 1, cols.min():cols.max() + 1]  # the group's image box
    near = np.hypot(window[..., 0] - centre[0], window[..., 1] - centre[1]) <= CENTRE
    centre_height = float(np.median(window[..., 2][near])) if near.any() else 0.0
    return Footprint((float(centre[0]), float(centre[1])), float(pts[:, 2].max()), len(cells) * GRID * GRID,
                     centre_height, pts)


def descriptor(f: Footprint) -> np.ndarray:
    """What identifies an object from above, whatever its yaw and place: (top, sqrt of area, centre height), m."""
    return np.array([f.top, math.sqrt(f.area), f.centre_height])


SCALES = np.array([0.004, 0.004, 0.01])  # m: the descriptor's spread for one object across places and yaws


def assign(groups: np.ndarray, refs: np.ndarray, group_latent: np.ndarray | None = None,
           ref_latent: np.ndarray | None = None, latent_scale: float = 1.0) -> list[int]:
    """For each reference (row of ``refs``: an object to find), the index of its group (row of
    ``groups``), or -1 when there are fewer groups (the references matched worst go without);
    the assignment of least total distance."""
    cost = np.abs(groups[:, None, :] - refs[None, :, :]) / SCALES
    cost = np.sqrt((cost ** 2).sum(-1))
    if group_latent is not None and ref_latent is not None:
        cost = cost + np.linalg.norm(group_latent[:, None, :] - ref_latent[None, :, :], axis=-1) / latent_scale
    rows, cols = linear_sum_assignment(cost)
    out = [-1] * len(refs)
    for r, c in zip(rows, cols):
        out[c] = int(r)
    return out
