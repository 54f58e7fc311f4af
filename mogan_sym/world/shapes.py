"""Procedural objects as compound shapes of primitive pieces (boxes, cylinders, spheres).

Primitive compounds behave far better in Bullet than convex-hull meshes of concave objects.
Each object is described in its own frame: x-y centred, z = 0 at its bottom. The body is then
created with its base frame at the centre of mass (PyBullet's base position is the centre of
mass), so :class:`Shape` also reports where the bottom and top sit relative to it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mogan_sym.inventory import BallSpec, CubeSpec, CupSpec, PoleSpec, RingSpec

MAX_PIECES = 16  # createCollisionShapeArray silently keeps only the first 16


@dataclass(frozen=True)
class Piece:
    """One primitive: ``geom`` is box (half extents), cylinder (radius, length) or sphere (radius)."""

    geom: str
    size: tuple[float, ...]
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)

    @property
    def volume(self) -> float:
        if self.geom == "box":
            return 8.0 * self.size[0] * self.size[1] * self.size[2]
        if self.geom == "cylinder":
            return math.pi * self.size[0] ** 2 * self.size[1]
        return 4.0 / 3.0 * math.pi * self.size[0] ** 3


@dataclass(frozen=True)
class Shape:
    """An object's pieces in its own frame, its centre of mass, and its height."""

    pieces: tuple[Piece, ...]
    com: tuple[float, float, float]
    height: float

    @property
    def bottom_from_com(self) -> float:
        """z of the object's bottom relative to its centre of mass (negative)."""
        return -self.com[2]

    @property
    def top_from_com(self) -> float:
        return self.height - self.com[2]


def _quat_z(theta: float) -> np.ndarray:
    return np.array([0.0, 0.0, math.sin(theta / 2), math.cos(theta / 2)])


def _quat_y(phi: float) -> np.ndarray:
    return np.array([0.0, math.sin(phi / 2), 0.0, math.cos(phi / 2)])


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a*b of (x, y, z, w) quaternions."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ])


def _ring_segments(r_in: float, r_out: float, z0: float, z1: float, n: int, taper: float = 0.0) -> list[Piece]:
    """``n`` box segments whose inner faces are tangent to radius ``r_in`` (at mid-height).

    With ``taper`` > 0 the segments lean outwards (the radius grows by ``taper`` per metre up),
    as the walls of stacking cups do.
    """
    wall = r_out - r_in
    h = z1 - z0
    phi = math.atan(taper)
    slant = h / math.cos(phi)
    half_len = r_out * math.tan(math.pi / n) + 0.0005  # close the outer corners
    if taper:
        half_len += taper * h / 2 * math.tan(math.pi / n)  # the wider top needs longer segments
    r_mid = r_in + wall / 2
    pieces = []
    for k in range(n):
        theta = 2 * math.pi * k / n
        q = quat_mul(_quat_z(theta), _quat_y(phi))
        pieces.append(Piece(
            "box",
            (wall / 2 * math.cos(phi), half_len, slant / 2),
            (r_mid * math.cos(theta), r_mid * math.sin(theta), z0 + h / 2),
            (float(q[0]), float(q[1]), float(q[2]), float(q[3])),
        ))
    return pieces


def build_shape(spec: PoleSpec | RingSpec | CupSpec | BallSpec | CubeSpec, segments: int) -> Shape:
    """The pieces of one object spec (validated by the inventory) and its centre of mass."""
    h = spec.height
    if isinstance(spec, CubeSpec):
        pieces = [Piece("box", (spec.width / 2, spec.depth / 2, h / 2), (0.0, 0.0, h / 2))]
    elif isinstance(spec, BallSpec):
        pieces = [Piece("sphere", (spec.width / 2,), (0.0, 0.0, h / 2))]
    elif isinstance(spec, PoleSpec):
        rod_len = h - spec.base_height
        pieces = [
            Piece("box", (spec.width / 2, spec.depth / 2, spec.base_height / 2), (0.0, 0.0, spec.base_height / 2)),
            Piece("cylinder", (spec.rod_diameter / 2, rod_len), (0.0, 0.0, spec.base_height + rod_len / 2)),
        ]
    elif isinstance(spec, RingSpec):
        pieces = _ring_segments(spec.hole_diameter / 2, spec.width / 2, 0.0, h, segments)
    elif isinstance(spec, CupSpec):
        r_top = spec.width / 2
        r_mid_out = r_top - spec.taper * h / 2  # outer radius at mid-height
        walls = _ring_segments(r_mid_out - spec.wall, r_mid_out, 0.0, h, segments, spec.taper)
        r_bottom_in = r_top - spec.taper * h - spec.wall
        base = Piece("cylinder", (r_bottom_in + spec.wall / 2, spec.base), (0.0, 0.0, spec.base / 2))
        pieces = [base, *walls]
    else:  # pragma: no cover - the inventory's discriminated union admits no other kind
        raise TypeError(f"no builder for {type(spec).__name__}")
    if len(pieces) > MAX_PIECES:
        raise ValueError(f"{spec.name}: {len(pieces)} pieces; Bullet keeps only {MAX_PIECES}")
    vols = np.array([pc.volume for pc in pieces])
    centres = np.array([pc.position for pc in pieces])
    com = tuple(float(v) for v in (vols[:, None] * centres).sum(0) / vols.sum())
    com = (0.0, 0.0, com[2])  # every object here is symmetric about its axis
    return Shape(tuple(pieces), com, h)
