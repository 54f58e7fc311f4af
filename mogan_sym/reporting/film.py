"""The report's animation: a film's frames written as a looping GIF (Pillow), kept small."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

MAX_FRAMES = 160  # a longer film keeps every k-th frame


def write_gif(path: str | Path, frames: Sequence[np.ndarray], seconds_per_frame: float = 0.1) -> Path:
    """``frames`` (H, W, 3 uint8) as a looping GIF at ``path`` (one shared palette; the last frame held)."""
    from PIL import Image

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    step = max(1, int(np.ceil(len(frames) / MAX_FRAMES)))
    kept = list(frames[::step]) + ([frames[-1]] if (len(frames) - 1) % step else [])
    first = Image.fromarray(kept[0]).quantize(colors=128, method=Image.Quantize.MEDIANCUT)
    images = [first] + [Image.fromarray(f).quantize(palette=first, dither=Image.Dither.NONE) for f in kept[1:]]
    durations = [int(1000 * seconds_per_frame)] * (len(images) - 1) + [1500]
    images[0].save(path, save_all=True, append_images=images[1:], duration=durations, loop=0, optimize=True)
    return path
