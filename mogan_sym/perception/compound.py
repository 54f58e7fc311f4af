"""Observing a built compound from one top-down depth frame: the top of each placed object.

The observer gets only the depth image with its camera model and the placed objects' boxes in
placement order (predicted, or as last observed); it never sees a scene, a simulator or a mask.
Object j's top is the highest surface over the pixels of its x-y footprint that no other object
claims: a later object whose footprint overlaps j's covers those pixels (a cube on j, a ball in
a cup j), and an earlier object whose top stands above j's keeps its footprint (a pole through a
ring j: only boxes are known, so the whole pole). Footprints shrink a little (placements land a few millimetres off their slot) and claimed
footprints grow by ``CLAIM``. Fewer than ``min_pixels`` unclaimed pixels, or a top that would lie
outside the image (a tall tower's top leaves the frame in perspective): j is hidden (None), and
keeps the box it had.
"""

from __future__ import annotations

import numpy as np

from mogan_sym.perception.camera import DepthFrame
from mogan_sym.perception.crops import MIN_HEIGHT

MARGIN = 0.003  # m: footprints shrink by at least this much, so that pixels at an edge do not mix neighbours
SHRINK = 0.15  # ... or by this share of their half extent
CLAIM = 0.01  # m: a claimed footprint grows by this much (placement noise moves objects off their boxes)


def _inside(xy: np.ndarray, box: np.ndarray, margin: float) -> np.ndarray:
    return ((xy[..., 0] >= box[0] + margin) & (xy[..., 0] <= box[3] - margin)
            & (xy[..., 1] >= box[1] + margin) & (xy[..., 1] <= box[4] - margin))


def _overlap(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(a[0] < b[3] and b[0] < a[3] and a[1] < b[4] and b[1] < a[4])


def observe_tops(frame: DepthFrame, boxes: np.ndarray, which: list[int] | None = None,
                 min_pixels: int = 20) -> list[float | None]:
    """The observed top (m over the table) of each box in ``boxes`` (k, 6) listed in ``which``
    (default all), or None where hidden or not asked.

    Boxes are all that is known of a shape: an object under a later one shows only the rim of its
    box (a pole's base beside the ring on it), so a closed loop asks for the object just placed.
    """
    cam = frame.camera
    pts = DepthFrame(frame.depth, cam).points  # depth and camera only
    xy, z = pts[..., :2], pts[..., 2]
    boxes = np.asarray(boxes, dtype=float)
    out: list[float | None] = []
    for j, b in enumerate(boxes):
        if which is not None and j not in which:
            out.append(None)
            continue
        half = min(b[3] - b[0], b[4] - b[1]) / 2
        free = _inside(xy, b, max(MARGIN, SHRINK * half))
        for i, other in enumerate(boxes):
            if i > j or (other[5] > b[5] + MARGIN and _overlap(other, b)):
                free &= ~_inside(xy, other, -CLAIM)  # covered by a later object / one standing through it
        if free.sum() < min_pixels or not _in_frame(cam, b, z[free].max()):
            out.append(None)
        else:
            out.append(float(z[free].max()))
    return out


def _in_frame(cam, box: np.ndarray, top: float) -> bool:
    """Whether the box's footprint at height ``top`` projects inside the image (with a pixel to spare)."""
    d = cam.height - top
    us = (np.array([box[0], box[3]]) - cam.target[0]) * cam.fx / d + cam.cx
    vs = -(np.array([box[1], box[4]]) - cam.target[1]) * cam.fy / d + cam.cy
    return bool(us.min() >= 1 and us.max() <= cam.width - 1 and vs.min() >= 1 and vs.max() <= cam.height_px - 1)


def with_observed_tops(boxes: np.ndarray, tops: list[float | None]) -> np.ndarray:
    """``boxes`` moved vertically so that each observed top is where it was seen (heights kept)."""
    out = np.array(boxes, dtype=float)
    for j, t in enumerate(tops):
        if t is not None:
            out[j, [2, 5]] += t - out[j, 5]
    return out


SITE_WINDOW = (-0.25, -0.35, 0.17, 0.35)  # m: the build site's part of the table, short of the inventory area
FALLEN = 0.03  # m: a compound object seen this much lower than believed has fallen
BESIDE = 0.03  # m: pixels this far outside the compound's footprints lie beside it ...
BESIDE_PIXELS = 30  # ... and this many of them are an object there


def collapse_seen(frame: DepthFrame, boxes: np.ndarray, new: tuple[float, float, float],
                  site: tuple[float, float, float, float]) -> bool:
    """Whether the depth frame after a placement shows a collapse: an object of the compound as it
    stood before (``boxes`` (k, 6), as observed or predicted) now seen ``FALLEN`` lower than its top,
    or ``BESIDE_PIXELS`` pixels above the table inside ``site`` (xmin, ymin, xmax, ymax) outside the
    compound's footprints, grown by ``BESIDE`` and by as much as the new object (``new`` = (x, y, half
    extent), released at x, y) overhangs the top one; on an empty table, outside the new object's.
    Only depth, the camera and the boxes are used."""
    boxes = np.asarray(boxes, dtype=float).reshape(-1, 6)
    pts = DepthFrame(frame.depth, frame.camera).points
    xy, z = pts[..., :2], pts[..., 2]
    for b in boxes:
        half = min(b[3] - b[0], b[4] - b[1]) / 2
        foot = _inside(xy, b, max(MARGIN, SHRINK * half))
        if foot.any() and z[foot].max() < b[5] - FALLEN:
            return True
    x, y, h = new
    if len(boxes):
        top = boxes[int(np.argmax(boxes[:, 5]))]
        grow = BESIDE + max(0.0, h - min(top[3] - top[0], top[4] - top[1]) / 2)
        claimed = np.zeros(z.shape, dtype=bool)
        for b in boxes:
            claimed |= _inside(xy, b, -grow)
    else:
        claimed = _inside(xy, np.array([x - h, y - h, 0.0, x + h, y + h, 0.0]), -BESIDE)
    fg = (z >= MIN_HEIGHT) & ~claimed & (xy[..., 0] >= site[0]) & (xy[..., 0] <= site[2]) \
        & (xy[..., 1] >= site[1]) & (xy[..., 1] <= site[3])
    return int(fg.sum()) >= BESIDE_PIXELS
