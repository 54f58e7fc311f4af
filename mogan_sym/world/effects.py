"""The paper's effects of one placement, measured on the simulated state.

Signs follow the paper's function ``s``, read literally: positive when the new object's face
lies *outside* the compound object's face along that direction, negative when inside.

* E1_i = (z+_new - z+_i,  z-_i - z-_new): top/top and bottom/bottom from bounding boxes.
  A cube on a cube: (+h, -h); a ring slid down a pole: (negative, negative); a ball inside a
  cup: (negative, negative); a big cup turned over a small one: (positive, ~0).
* E2_i = (x+_new - x+_i,  x-_i - x-_new,  y+_new - y+_i,  y-_i - y-_new), where the faces are
  where horizontal rays through the new object's centre (along +-x and +-y) enter each object
  first, found with ``rayTestBatch`` restricted to one body at a time by its collision-filter
  group. A component is 0 where the ray misses object i (or the new object); the hit mask
  tells that miss apart from a flush face.
* E3 = 1 (collapse) when any compound object moves >= ``collapse_drift`` in x-y from its own
  pose before the placement, or tilts >= ``collapse_tilt_deg`` from its commanded orientation
  (balls never tilt: rolling is not a tilt), or when the new object falls: it comes to rest on
  the table beside the compound, that is, it was released over something, touches the table,
  and its centre lies outside every compound object's footprint.
"""

from __future__ import annotations

import math

import numpy as np


def e1(aabb_new: np.ndarray, aabbs: np.ndarray) -> np.ndarray:
    """(k, 2) top and bottom height differences; AABBs are rows (xmin, ymin, zmin, xmax, ymax, zmax)."""
    top = aabb_new[5] - aabbs[:, 5]
    bottom = aabbs[:, 2] - aabb_new[2]
    return np.stack([top, bottom], axis=1)


def e2_from_faces(new_faces: np.ndarray, faces: np.ndarray, hits: np.ndarray, new_hits: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """(k, 4) lateral differences and their hit mask from ray-entry faces.

    ``faces`` rows are (x+, x-, y+, y-) entry points of each compound object on the rays
    through the new object's centre; ``new_faces`` the same for the new object.
    """
    sign = np.array([1.0, -1.0, 1.0, -1.0])
    mask = hits & new_hits[None, :]
    diff = (new_faces[None, :] - faces) * sign[None, :]
    return np.where(mask, diff, 0.0), mask


def tilt_deg(quat: np.ndarray, commanded_up: float) -> float:
    """Angle between an object's own z axis and its commanded direction (+z or -z), degrees."""
    x, y, z, w = quat
    axis_z = 1.0 - 2.0 * (x * x + y * y)  # z component of the body's z axis in world frame
    c = float(np.clip(axis_z * commanded_up, -1.0, 1.0))
    return math.degrees(math.acos(c))


def footprint_contains(aabb: np.ndarray, xy: np.ndarray, margin: float = 0.0) -> bool:
    """Whether the x-y point lies inside the box's footprint (grown by ``margin``)."""
    return bool(aabb[0] - margin <= xy[0] <= aabb[3] + margin and aabb[1] - margin <= xy[1] <= aabb[4] + margin)
