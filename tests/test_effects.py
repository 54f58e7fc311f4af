"""The effect formulas on numbers: signs are positive outward (the paper's s, read literally)."""

from __future__ import annotations

import numpy as np
import pytest

from mogan_sym.world import effects as fx


def box(x0, y0, z0, x1, y1, z1):
    return np.array([x0, y0, z0, x1, y1, z1], dtype=float)


def test_e1_on_top_and_inside():
    lower = box(-1, -1, 0, 1, 1, 1)
    on_top = fx.e1(box(-1, -1, 1, 1, 1, 2), lower[None])[0]
    assert on_top.tolist() == [1.0, -1.0]
    inside = fx.e1(box(-0.5, -0.5, 0.2, 0.5, 0.5, 0.8), lower[None])[0]
    assert inside == pytest.approx([-0.2, -0.2])
    cover = fx.e1(box(-2, -2, 0, 2, 2, 1.5), lower[None])[0]
    assert cover.tolist() == [0.5, 0.0]


def test_e2_signs_and_mask():
    # compound object faces (x+, x-, y+, y-) at +-2, the new object's at +-1: new inside -> negative
    faces = np.array([[2.0, -2.0, 2.0, -2.0], [0.0, 0.0, 0.0, 0.0]])
    hits = np.array([[True] * 4, [False] * 4])
    e2, mask = fx.e2_from_faces(np.array([1.0, -1.0, 1.0, -1.0]), faces, hits, np.array([True] * 4))
    assert e2[0].tolist() == [-1.0, -1.0, -1.0, -1.0]
    assert e2[1].tolist() == [0.0] * 4 and not mask[1].any()
    e2, _ = fx.e2_from_faces(np.array([3.0, -3.0, 3.0, -3.0]), faces, hits, np.array([True] * 4))
    assert e2[0].tolist() == [1.0, 1.0, 1.0, 1.0]


def test_tilt_against_commanded_orientation():
    up = np.array([0, 0, 0, 1.0])
    flipped = np.array([1.0, 0, 0, 0])
    assert fx.tilt_deg(up, 1.0) == pytest.approx(0.0)
    assert fx.tilt_deg(flipped, -1.0) == pytest.approx(0.0)
    assert fx.tilt_deg(flipped, 1.0) == pytest.approx(180.0)
    s, c = np.sin(np.radians(35)), np.cos(np.radians(35))
    assert fx.tilt_deg(np.array([s, 0, 0, c]), 1.0) == pytest.approx(70.0)
