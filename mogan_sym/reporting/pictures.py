"""Labelled pictures of a built compound: the top camera's view (what perception sees) and a side
view with each object's name, its measured top (solid) and the plan's predicted top (dashed)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from mogan_sym.outputs import side_path
from mogan_sym.perception.camera import DepthFrame
from mogan_sym.perception.crops import segment_by_mask
from mogan_sym.planning.state import State
from mogan_sym.world.scene import SideFrame

MEASURED, PREDICTED, INK, COLLAPSED = (20, 140, 40), (200, 30, 30), (20, 20, 20), (200, 0, 0)


@dataclass
class Pictures:
    """The frames one verification took: the top camera's after the last placement, and a side
    view after each placement (all framed alike, on the plan's predicted compound)."""

    top: DepthFrame
    sides: list[SideFrame]


def view_box(plan: State) -> np.ndarray:
    """What the side camera frames: the plan's predicted compound from the table up, at least
    25 cm wide and 20 cm tall (a collapse may still throw objects out of it)."""
    lo, hi = plan.boxes[:, :3].min(0), plan.boxes[:, 3:].max(0)
    lo[2] = 0.0
    centre = (lo + hi) / 2
    half = np.maximum((hi - lo) / 2, (0.125, 0.05, 0.10))
    lo, hi = centre - half, centre + half
    lo[2] = 0.0
    return np.r_[lo, hi]


def _label(draw: ImageDraw.ImageDraw, xy: tuple[float, float], text: str, ink=INK) -> None:
    x0, y0, x1, y1 = draw.textbbox(xy, text, anchor="mm")
    draw.rectangle((x0 - 2, y0 - 1, x1 + 2, y1 + 1), fill=(255, 255, 255))
    draw.text(xy, text, fill=ink, anchor="mm")


def label_size(draw: ImageDraw.ImageDraw, text: str) -> tuple[float, float]:
    """The (width, height) in pixels of a label of ``text``, its white box and a margin of 2 px included."""
    x0, y0, x1, y1 = draw.textbbox((0, 0), text, anchor="mm")
    return x1 - x0 + 8, y1 - y0 + 6


def inside(image: tuple[int, int], size: tuple[float, float], xy: tuple[float, float]) -> tuple[float, float]:
    """``xy`` moved so that a box of ``size`` centred there lies wholly inside an ``image`` of (width, height)."""
    half_w, half_h = size[0] / 2, size[1] / 2
    return (min(max(xy[0], half_w), image[0] - half_w), min(max(xy[1], half_h), image[1] - half_h))


def top_labels(frame: DepthFrame, names: tuple[str, ...]) -> list[tuple[str, float, float]]:
    """(text, column, row) in ``frame`` of a label per placed object the top camera sees, at its
    pixels' centre (an object seen only in part, at the edge of the camera's view -- the top of a
    tall tower -- is labelled so)."""
    out = []
    for n, m in segment_by_mask(frame).items():
        if n not in names:
            continue
        rows, cols = np.nonzero(m)
        cut = rows.min() == 0 or cols.min() == 0 or rows.max() == m.shape[0] - 1 or cols.max() == m.shape[1] - 1
        out.append((f"{n} (partly out of view)" if cut else n, float(cols.mean()), float(rows.mean())))
    return out


def top_view(frame: DepthFrame, names: tuple[str, ...], pad: int = 30, scale: int = 3) -> Image.Image:
    """The top camera's image around the placed objects, enlarged, each visible one labelled
    (:func:`top_labels`) inside the picture."""
    masks = {n: m for n, m in segment_by_mask(frame).items() if n in names}
    rgb = frame.rgb
    assert rgb is not None  # the top camera's render has colour
    r0, c0, r1, c1 = 0, 0, rgb.shape[0], rgb.shape[1]
    if masks:
        rows, cols = np.nonzero(np.any(list(masks.values()), axis=0))
        r0, r1 = max(rows.min() - pad, 0), min(rows.max() + pad + 1, rgb.shape[0])
        c0, c1 = max(cols.min() - pad, 0), min(cols.max() + pad + 1, rgb.shape[1])
    img = Image.fromarray(np.kron(rgb[r0:r1, c0:c1], np.ones((scale, scale, 1), dtype=rgb.dtype)))
    draw = ImageDraw.Draw(img)
    labels = top_labels(frame, names)
    for k, (text, col, row) in enumerate(labels):
        # labels of stacked objects share a centre: spread them down the image
        xy = ((col - c0) * scale, (row - r0) * scale + 14 * (k - len(labels) / 2))
        _label(draw, inside(img.size, label_size(draw, text), xy), text)
    return img


def side_labels(side: SideFrame, plan: State, measured: State | None,
                upto: int) -> list[tuple[str, float, float, float, bool]]:
    """(text, left, right, row) per one of the first ``upto`` objects of ``plan`` in ``side``, and
    whether it is the object whose placement collapsed: its pixels' extent, or where its box is when
    the side camera cannot see it ("(hidden)": a ball in a cup) or the execution never placed it
    ("(not placed)": it stops at a collapse)."""
    masks = side.masks()
    fell = collapsed_at(measured, upto)
    out = []
    for j in range(upto):
        name = plan.names[j]
        placed = measured is None or j < measured.size
        m = masks.get(name) if placed else None
        if m is not None:
            rows, cols = np.nonzero(m)
            left, right, y = float(cols.min()), float(cols.max()), float(rows.mean())
        else:
            box = measured.boxes[j] if measured is not None and placed else plan.boxes[j]
            (left, y), (right, _) = side.pixel(box[0], (box[2] + box[5]) / 2, box[1]), side.pixel(box[3], 0, box[1])
            name = f"{name} (hidden)" if placed else f"{name} (not placed)"
        if j == fell:
            name = f"{name}: collapsed"
        out.append((name, left, right, y, j == fell))
    return out


def collapsed_at(measured: State | None, upto: int) -> int | None:
    """The index of the placement that collapsed (the execution's last), if among the first ``upto``."""
    if measured is None or not measured.collapsed or measured.size > upto:
        return None
    return measured.size - 1


def side_view(side: SideFrame, plan: State, measured: State | None = None, upto: int | None = None) -> Image.Image:
    """``side`` with the first ``upto`` objects labelled (:func:`side_labels`) and their measured
    (solid) and predicted (dashed) tops drawn across their width; a collapse among them is marked:
    a red frame, a banner naming the step, the object that fell labelled in red."""
    img = Image.fromarray(side.rgb)
    draw = ImageDraw.Draw(img)
    k = plan.size if upto is None else upto
    for j in range(k):
        pb = plan.boxes[j]
        _dashed(draw, side.pixel(pb[0], pb[5], pb[1]), side.pixel(pb[3], pb[5], pb[1]), PREDICTED)
        if measured is not None and j < measured.size:
            mb = measured.boxes[j]
            draw.line((side.pixel(mb[0], mb[5], mb[1]), side.pixel(mb[3], mb[5], mb[1])), fill=MEASURED, width=2)
    for name, left, right, y, fell in side_labels(side, plan, measured, k):
        w, _ = label_size(draw, name)
        # beside the object, on the side of the frame it stands on (legs of a bridge face outwards)
        x = left - 8 - w / 2 if (left + right) / 2 < img.width / 2 - 20 else right + 8 + w / 2
        _label(draw, inside(img.size, label_size(draw, name), (x, y)), name, COLLAPSED if fell else INK)
    draw.line((8, 10, 30, 10), fill=MEASURED, width=2)
    draw.text((34, 10), "measured top", fill=INK, anchor="lm")
    _dashed(draw, (8, 24), (30, 24), PREDICTED)
    draw.text((34, 24), "predicted top", fill=INK, anchor="lm")
    fell_at = collapsed_at(measured, k)
    if measured is not None and fell_at is not None:
        draw.rectangle((0, 0, img.width - 1, img.height - 1), outline=COLLAPSED, width=4)
        banner = f"COLLAPSED at step {fell_at + 1} ({measured.names[fell_at]})"
        w, _ = label_size(draw, banner)
        _label(draw, inside(img.size, label_size(draw, banner), (img.width - 10 - w / 2, 14)), banner, COLLAPSED)
    return img


def _dashed(draw: ImageDraw.ImageDraw, a: tuple[float, float], b: tuple[float, float], colour, dash: float = 5) -> None:
    length = max(float(np.hypot(b[0] - a[0], b[1] - a[1])), 1e-9)
    n = max(int(length // dash), 1)
    for i in range(0, n, 2):
        t0, t1 = i / n, min((i + 1) / n, 1.0)
        draw.line(((a[0] + (b[0] - a[0]) * t0, a[1] + (b[1] - a[1]) * t0),
                   (a[0] + (b[0] - a[0]) * t1, a[1] + (b[1] - a[1]) * t1)), fill=colour, width=2)


def write_render(path: str | Path, pictures: Pictures, plan: State, measured: State) -> list[Path]:
    """The top view at ``path`` and the side view beside it (:func:`side_path`); the paths written."""
    top = Path(path)
    top_view(pictures.top, measured.names).save(top)
    side = side_path(top)
    side_view(pictures.sides[-1], plan, measured).save(side)
    return [top, side]
