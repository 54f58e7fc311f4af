"""A top-down pinhole depth camera: intrinsics, pose, and pixel <-> table coordinates.

The camera looks straight down from ``height`` metres above the table point ``target``; image
columns run along +x and rows along -y. Depth is metric distance along the optical axis (what a
real RealSense reports, and what PyBullet's z-buffer linearises to), so the table plane has one
depth everywhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mogan_sym.errors import MoganError


@dataclass(frozen=True)
class CameraModel:
    """Fixed intrinsics (fx, fy, cx, cy in pixels) and the top-down pose of the camera."""

    width: int
    height_px: int
    fx: float
    fy: float
    cx: float
    cy: float
    target: tuple[float, float]
    height: float  # metres above the table

    @classmethod
    def from_fov(cls, width: int, height_px: int, fov_deg: float, target: tuple[float, float],
                 height: float) -> CameraModel:
        """The camera whose vertical field of view is ``fov_deg`` (square pixels)."""
        f = (height_px / 2) / math.tan(math.radians(fov_deg) / 2)
        return cls(width, height_px, f, f, width / 2, height_px / 2, (float(target[0]), float(target[1])), height)

    @property
    def metres_per_pixel(self) -> float:
        """Pixel footprint on the table plane."""
        return self.height / self.fx

    def to_dict(self) -> dict[str, float | int | list[float]]:
        return {"width": self.width, "height_px": self.height_px, "fx": self.fx, "fy": self.fy,
                "cx": self.cx, "cy": self.cy, "target": list(self.target), "height": self.height}

    def points(self, depth: np.ndarray) -> np.ndarray:
        """World (x, y, z) of every pixel of a depth image, shape (H, W, 3); z is height over the table."""
        v, u = np.mgrid[0:depth.shape[0], 0:depth.shape[1]].astype(np.float64)
        x = self.target[0] + (u + 0.5 - self.cx) / self.fx * depth
        y = self.target[1] - (v + 0.5 - self.cy) / self.fy * depth
        return np.stack([x, y, self.height - depth], axis=-1)


@dataclass
class DepthFrame:
    """One depth image (metres along the optical axis), optionally with the simulator's mask.

    ``mask`` holds an integer label per pixel (``labels`` maps label -> object name; other
    values are background).
    """

    depth: np.ndarray
    camera: CameraModel
    mask: np.ndarray | None = None
    labels: dict[int, str] = field(default_factory=dict)
    rgb: np.ndarray | None = None  # (H, W, 3) uint8 where the camera gives colour
    _points: np.ndarray | None = field(default=None, repr=False)

    @property
    def points(self) -> np.ndarray:
        """Table coordinates of every pixel (H, W, 3), computed once per frame."""
        if self._points is None:
            self._points = self.camera.points(self.depth)
        return self._points


def load_depth(path: str | Path, camera: CameraModel) -> DepthFrame:
    """A depth frame read from ``.npy`` (float metres) or a 16-bit ``.png`` (millimetres)."""
    path = Path(path)
    where = str(path)
    try:
        if path.suffix == ".npy":
            depth = np.load(path, allow_pickle=False).astype(np.float64)
        elif path.suffix == ".png":
            from PIL import Image

            with Image.open(path) as img:
                if img.mode not in ("I;16", "I;16B", "I"):
                    raise MoganError(where, f"expected a 16-bit depth PNG in mm, got mode {img.mode}")
                depth = np.asarray(img, dtype=np.float64) / 1000.0
        else:
            raise MoganError(where, "depth images must be .npy (metres) or 16-bit .png (millimetres)")
    except (OSError, ValueError) as e:
        raise MoganError(where, f"cannot read depth image ({e})") from None
    if depth.ndim != 2:
        raise MoganError(where, f"a depth image has 2 dimensions, this one has {depth.ndim}")
    if depth.shape != (camera.height_px, camera.width):
        raise MoganError(where, f"image is {depth.shape[1]}x{depth.shape[0]}, the camera model is "
                                f"{camera.width}x{camera.height_px}")
    return DepthFrame(depth=depth, camera=camera)


def save_depth_png(path: str | Path, depth: np.ndarray) -> None:
    """Write depth (metres) as a 16-bit PNG in millimetres, the format real depth cameras give."""
    from PIL import Image

    mm = np.clip(np.round(depth * 1000.0), 0, 65535).astype(np.uint16)
    Image.fromarray(mm).save(path)
