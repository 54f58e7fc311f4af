"""Labelled pictures of a built compound: the top camera's view (what perception sees) and a side
view with each object's name, its measured top (solid) and the plan's predicted top (dashed)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from mogan_sym.perception.camera import DepthFrame
from mogan_sym.perception.crops import segment_by_mask
from mogan_sym.planning.state import State
from mogan_sym.world.scene import SideFrame

MEASURED, PREDICTED, INK = (20, 140, 40), (200, 30, 30), (20, 20, 20)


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


def _label(draw: ImageDraw.ImageDraw, xy: tuple[float, float], text: str) -> None:
    x0, y0, x1, y1 = draw.textbbox(xy, text, anchor="mm")
    draw.rectangle((x0 - 2, y0 - 1, x1 + 2, y1 + 1), fill=(255, 255, 255))
    draw.text(xy, text, fill=INK, anchor="mm")


def top_view(frame: DepthFrame, names: tuple[str, ...], pad: int = 30, scale: int = 3) -> Image.Image:
    """The top camera's image around the placed objects, enlarged, each visible one labelled."""
    masks = {n: m for n, m in segment_by_mask(frame).items() if n in names}
    rgb = frame.rgb
    r0, c0, r1, c1 = 0, 0, rgb.shape[0], rgb.shape[1]
    if masks:
        rows, cols = np.nonzero(np.any(list(masks.values()), axis=0))
        r0, r1 = max(rows.min() - pad, 0), min(rows.max() + pad + 1, rgb.shape[0])
        c0, c1 = max(cols.min() - pad, 0), min(cols.max() + pad + 1, rgb.shape[1])
    img = Image.fromarray(np.kron(rgb[r0:r1, c0:c1], np.ones((scale, scale, 1), dtype=rgb.dtype)))
    draw = ImageDraw.Draw(img)
    for k, (n, m) in enumerate(masks.items()):
        rows, cols = np.nonzero(m)
        # labels of stacked objects share a centre: spread them down the image
        _label(draw, ((cols.mean() - c0) * scale, (rows.mean() - r0) * scale + 14 * (k - len(masks) / 2)), n)
    return img


def side_view(side: SideFrame, plan: State, measured: State | None = None, upto: int | None = None) -> Image.Image:
    """``side`` with the first ``upto`` objects labelled and their measured (solid) and predicted
    (dashed) tops drawn across their width."""
    img = Image.fromarray(side.rgb)
    draw = ImageDraw.Draw(img)
    k = plan.size if upto is None else upto
    masks = side.masks()
    for j in range(k):
        name = plan.names[j]
        pb = plan.boxes[j]
        _dashed(draw, side.pixel(pb[0], pb[5], pb[1]), side.pixel(pb[3], pb[5], pb[1]), PREDICTED)
        if measured is not None and j < measured.size:
            mb = measured.boxes[j]
            a, b = side.pixel(mb[0], mb[5], mb[1]), side.pixel(mb[3], mb[5], mb[1])
            draw.line((a, b), fill=MEASURED, width=2)
        m = masks.get(name)
        if m is not None:
            rows, cols = np.nonzero(m)
            left, right, y = cols.min(), cols.max(), rows.mean()
        else:  # hidden from this side (a ball in a cup): where its box is
            box = measured.boxes[j] if measured is not None and j < measured.size else pb
            (left, y), (right, _) = side.pixel(box[0], (box[2] + box[5]) / 2, box[1]), side.pixel(box[3], 0, box[1])
            name = f"{name} (hidden)"
        half = 3.5 * len(name) + 4
        # beside the object, on the side of the frame it stands on (legs of a bridge face outwards)
        x = left - 8 - half if (left + right) / 2 < img.width / 2 - 20 else right + 8 + half
        _label(draw, (min(max(x, half), img.width - half), y), name)
    draw.line((8, 10, 30, 10), fill=MEASURED, width=2)
    draw.text((34, 10), "measured top", fill=INK, anchor="lm")
    _dashed(draw, (8, 24), (30, 24), PREDICTED)
    draw.text((34, 24), "predicted top", fill=INK, anchor="lm")
    return img


def _dashed(draw: ImageDraw.ImageDraw, a: tuple[float, float], b: tuple[float, float], colour, dash: float = 5) -> None:
    length = max(float(np.hypot(b[0] - a[0], b[1] - a[1])), 1e-9)
    n = max(int(length // dash), 1)
    for i in range(0, n, 2):
        t0, t1 = i / n, min((i + 1) / n, 1.0)
        draw.line(((a[0] + (b[0] - a[0]) * t0, a[1] + (b[1] - a[1]) * t0),
                   (a[0] + (b[0] - a[0]) * t1, a[1] + (b[1] - a[1]) * t1)), fill=colour, width=2)


def side_path(path: str | Path) -> Path:
    """Where ``--render out.png`` puts the side view: ``out_side.png`` beside it."""
    p = Path(path)
    return p.with_name(f"{p.stem}_side{p.suffix or '.png'}")


def write_render(path: str | Path, pictures: Pictures, plan: State, measured: State) -> list[Path]:
    """The top view at ``path`` and the side view beside it (:func:`side_path`); the paths written."""
    top = Path(path)
    top_view(pictures.top, measured.names).save(top)
    side = side_path(top)
    side_view(pictures.sides[-1], plan, measured).save(side)
    return [top, side]
