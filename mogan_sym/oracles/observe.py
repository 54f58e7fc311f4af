"""What the robot sees of the objects on the table before it plans: a depth frame, their crops
(for the model's features) and their footprints (for the first object's geometry)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from mogan_sym.inventory import Inventory
from mogan_sym.perception.camera import DepthFrame
from mogan_sym.perception.crops import MIN_HEIGHT, ObjectCrop, crop_objects, segment_by_mask
from mogan_sym.planning.geometry import Footprint
from mogan_sym.world.scene import Scene


def photograph(inventory: Inventory, objects: Sequence[str], seed: int) -> DepthFrame:
    """A render of the objects waiting on the table, as the planner's camera sees them."""
    with Scene(inventory, objects, seed=seed) as scene:
        return scene.render()


def object_crops(inventory: Inventory, frame: DepthFrame, segments: Mapping[str, np.ndarray] | None = None
                 ) -> dict[str, ObjectCrop]:
    cam = inventory.camera
    return crop_objects(frame, segment_by_mask(frame) if segments is None else segments, cam.crop_window,
                        cam.crop_size)


def footprints(frame: DepthFrame, segments: Mapping[str, np.ndarray]) -> dict[str, Footprint]:
    """Each object's height (its highest point over the table) and half extents, from depth."""
    pts = frame.points
    out = {}
    for name, mask in segments.items():
        p = pts[mask & (pts[..., 2] >= MIN_HEIGHT)]
        lo, hi = p[:, :2].min(0), p[:, :2].max(0)
        out[name] = Footprint(float(p[:, 2].max()), float(hi[0] - lo[0]) / 2, float(hi[1] - lo[1]) / 2)
    return out
