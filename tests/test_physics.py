"""Hand-built compounds behave physically and give the paper's effects with the right signs."""

from __future__ import annotations

import numpy as np
import pytest

RINGS = ["ring_12", "ring_10_5", "ring_9_7", "ring_9", "ring_8"]
CUPS = ["cup_10_5", "cup_7_5", "cup_6_5"]
MM = 0.001


@pytest.mark.parametrize("ring", RINGS)
def test_every_ring_passes_over_the_rod_to_the_base(build, inventory, ring):
    pole, p = build("pole", ring, mode="linear")
    base_top = inventory.spec("pole").base_height
    assert not p.e3 and p.settled
    assert p.after.states[1].aabb[2] == pytest.approx(base_top, abs=3 * MM)  # rests on the base
    top, bottom = p.e1[0]
    assert top < -0.1 and bottom == pytest.approx(-base_top, abs=3 * MM)
    assert p.e2_hit[0].all() and (p.e2[0] > 0).all()  # the ring's faces lie outside the rod's


def test_a_ring_rests_on_the_ring_below_when_its_hole_is_smaller(build, inventory):
    *_, lower, upper = build("pole", "ring_8", "ring_9_7", mode="linear")
    lower_top = lower.after.states[1].aabb[5]
    assert upper.after.states[2].aabb[2] == pytest.approx(lower_top, abs=3 * MM)
    assert not upper.e3
    # the bigger ring slides over the smaller one instead
    *_, big = build("pole", "ring_8", "ring_12", mode="linear")
    assert big.after.states[2].aabb[2] == pytest.approx(inventory.spec("pole").base_height, abs=3 * MM)


@pytest.mark.parametrize("cup", CUPS)
def test_a_ball_drops_into_every_cup(build, cup):
    _, p = build(cup, "ball_1", mode="linear")
    top, bottom = p.e1[0]
    assert not p.e3 and p.settled
    assert top < 0 and bottom < 0  # below the rim, above the cup's bottom
    assert p.e2_hit[0].all() and (p.e2[0] < 0).all()  # laterally inside the walls


@pytest.mark.parametrize("big,small", [("cup_10_5", "cup_7_5"), ("cup_10_5", "cup_6_5"), ("cup_7_5", "cup_6_5")])
def test_smaller_cups_nest_inside_larger_ones(build, big, small):
    _, p = build(big, small, mode="linear")
    assert not p.e3
    big_box, small_box = p.after.states[0].aabb, p.after.states[1].aabb
    assert small_box[2] < big_box[5] - 0.03  # its bottom sits well inside the big cup
    assert p.e1[0][1] < 0  # ... above the big cup's bottom
    assert p.e2_hit[0].all() and (p.e2[0] < 0).all()


def test_cubes_stack(build, inventory):
    _, p = build("cube_6_1", "cube", mode="nonlinear")
    assert not p.e3
    assert p.e1[0] == pytest.approx([0.10, -0.06], abs=3 * MM)
    assert not p.e2_hit.any() and (p.e2 == 0).all()  # rays at the new cube's centre miss the lower one


def test_a_cube_on_a_ball_topples(build):
    _, p = build("ball_1", "cube", mode="linear")
    assert p.e3 and p.fell


def test_a_ball_on_a_cube_stays_and_settles(build):
    _, p = build("cube", "ball_1", mode="linear")
    assert not p.e3 and p.settled
    assert p.e1[0] == pytest.approx([0.05, -0.10], abs=3 * MM)


def test_a_bridge_across_legs_at_the_outer_slots(build):
    left, right, top = build(("cube_6_1", "left"), ("cube_6_2", "right"), ("cube", "center"))
    assert not top.e3
    assert top.after.states[2].aabb[2] == pytest.approx(0.06, abs=3 * MM)
    assert top.e1 == pytest.approx(np.array([[0.10, -0.06], [0.10, -0.06]]), abs=3 * MM)


def test_an_object_at_the_middle_with_one_leg_falls(build):
    *_, p = build(("cube_6_1", "left"), ("cube", "center"))
    assert p.e3


def test_an_upside_down_cup_covers_a_small_cup(build):
    _, p = build(("cup_6_5", "center", "up"), ("cup_10_5", "center", "down"))
    assert not p.e3
    top, bottom = p.e1[0]
    assert top > 0 and bottom == pytest.approx(0.0, abs=3 * MM)
    assert p.e2_hit[0].all() and (p.e2[0] > 0).all()  # the cover's walls lie outside


def test_identical_scenes_give_identical_results(build):
    a = build("pole", "ring_9", "ball_2", "ring_8", mode="linear", seed=5)
    b = build("pole", "ring_9", "ball_2", "ring_8", mode="linear", seed=5)
    for pa, pb in zip(a, b):
        assert np.array_equal(pa.e1, pb.e1) and np.array_equal(pa.e2, pb.e2) and pa.e3 == pb.e3
