"""The arm: its reach and IK precision, its gear-coupled gripper, its planner, pick-and-place by
depth perception alone in a sealed scene, the failures it names, and what it cannot execute."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mogan_sym.actions import Action, Orientation
from mogan_sym.executor import ArmExecutor, CannotExecute, can_execute
from mogan_sym.world import ur10
from mogan_sym.world.pick_place import NO_IK, PLACED, PickPlace
from mogan_sym.world.robot_model import Box, RobotModel
from mogan_sym.world.scene import Scene, SealedError


@pytest.fixture(scope="module")
def model(inventory):
    m = RobotModel(inventory.arm)
    yield m
    m.close()


def _centre(inventory):
    return Action(inventory.slots("linear")[0])


def test_refined_ik_reaches_the_layout_to_micrometres_where_null_space_ik_stops_short(inventory, model):
    poses = [((-0.06, 0.0, 0.05), 0.0), ((0.06, 0.0, 0.70), 1.0), ((0.795, 0.255, 0.033), 2.0),
             ((0.285, -0.255, 0.135), -1.0)]
    raw = []
    for pos, yaw in poses:
        q = model.ik(pos, yaw)
        assert q is not None, pos
        err, ang = model.error(pos, yaw)
        assert err < 5e-5 and ang < 0.01, pos
        assert all(lo <= v <= hi for v, lo, hi in zip(q, model.lower, model.upper))
        model.ik(pos, yaw, refine=False)
        raw.append(model.error(pos, yaw)[0])
    assert max(raw) > 5e-4  # null-space rounds alone leave half a millimetre and more


def test_the_park_pose_is_out_of_the_top_cameras_view(inventory, model):
    assert model.in_view(inventory.camera, inventory.arm.park) < 0


def test_the_planner_goes_around_a_tower_the_straight_line_hits(inventory, model):
    """From over a 0.45 m tower down to a low pick beside it: the straight joint line sweeps through it."""
    pytest.importorskip("ompl")
    a = model.ik((0.0, 0.0, 0.62), 0.0)
    b = model.ik((0.30, 0.0, 0.05), 0.0)
    model.believe([Box((-0.06, -0.06, 0.0, 0.06, 0.06, 0.45))])
    try:
        assert not model.segment_free(a, b)
        path = model.connect(a, b, seconds=2.0)
        assert path is not None and len(path) > 2
        assert all(model.segment_free(p, q) for p, q in zip(path, path[1:]))
    finally:
        model.believe([])


def test_the_gear_keeps_the_pads_symmetric_about_an_off_centre_object(inventory):
    """The pads close on a cube lying 3 cm off the tool axis: the gear moves both, so the cube ends centred."""
    with Scene(inventory, ["cube"], seed=0, park=False) as scene:
        driver = scene.arm_driver()
        arm, model, c = driver.arm, driver.model, scene.client
        uid = scene._bodies["cube"].uid
        x, y = (0.55, 0.0)
        c.resetBasePositionAndOrientation(uid, (x + 0.03, y, 0.05), (0, 0, 0, 1))
        q_above = model.ik((x, y, 0.20), 0.0)
        q_down = model.ik((x, y, 0.065), 0.0, seed=q_above)  # the palm 5 mm over the cube's top
        arm.open_to(0.17, c.stepSimulation)
        arm.follow([arm.joints(), q_above], c.stepSimulation)
        arm.follow([q_above, q_down], c.stepSimulation)
        arm.squeeze(c.stepSimulation)
        left, right = (c.getJointState(arm.uid, f)[0] for f in ur10.FINGERS)
        assert left == pytest.approx(right, abs=0.002)
        assert c.getBasePositionAndOrientation(uid)[0][0] == pytest.approx(x, abs=0.004)


def test_a_sealed_scene_refuses_the_simulators_state_and_looks_by_depth_only(inventory):
    with Scene(inventory, ["cube", "ball_1"], seed=1, park=False) as scene:
        with scene.sealed():
            for read in (lambda: scene.state("cube"), scene.snapshot, scene.render,
                         lambda: scene.touching_table("cube")):
                with pytest.raises(SealedError):
                    read()
            frame = scene.look()
            assert frame.mask is None and not frame.labels
        scene.state("cube")  # readable again once unsealed


def test_depth_alone_tells_the_objects_apart_at_any_yaw(inventory):
    names = ["pole", "cube", "ring_12", "ring_10_5", "ring_9_7", "ring_8", "cup_10_5", "cup_6_5", "ball_1", "cube_8_1"]
    ex = ArmExecutor(inventory, names)
    with Scene(inventory, names, seed=21, park=False, spawn_yaw_deg=180.0) as scene:
        with scene.sealed():
            seen = ex.observe(scene.look())
        for name, f in seen.items():
            assert np.hypot(*(scene.state(name).position[:2] - np.asarray(f.centre))) < 0.015, name


def _cube_on_table(inventory, seed: int, attach: bool = False):
    names = ["cube", "ball_1", "ring_8"]
    ex = ArmExecutor(inventory, names, attach=attach)
    with Scene(inventory, names, seed=seed, park=False, spawn_yaw_deg=180.0) as scene:
        pl = ex.step(scene, "cube", _centre(inventory), 0.0)
        new = pl.after.states[-1]
    return pl, new


def test_the_arm_places_a_cube_where_the_drop_would_from_depth_alone(inventory):
    pl, new = _cube_on_table(inventory, seed=3)
    with Scene(inventory, ["cube", "ball_1", "ring_8"], seed=3, park=False, spawn_yaw_deg=180.0) as scene:
        ref = scene.place("cube", _centre(inventory))
    assert pl.arm is not None and pl.arm.outcome == PLACED and not pl.e3
    assert new.aabb[5] == pytest.approx(ref.after.states[-1].aabb[5], abs=0.01)
    assert np.hypot(*new.position[:2]) < 0.012  # at the slot, within the release noise and the grasp's offset
    # released turned back to yaw 0 modulo the cube's quarter turn, as the drop releases it
    yaw = math.degrees(2 * math.atan2(new.orientation[2], new.orientation[3])) % 90
    assert min(yaw, 90 - yaw) < 5


def test_an_unreachable_release_is_named_and_fails_the_step(inventory):
    names = ["cube"]
    ex = ArmExecutor(inventory, names)
    with Scene(inventory, names, seed=2, park=False) as scene:
        with scene.sealed():
            ex.observe(scene.look())
            cmd = ex.command("cube", _centre(inventory), 0.0)
        far = PickPlace(cmd.pick, cmd.pick_yaw, cmd.opening, cmd.top, cmd.held_half, (2.5, 0.0, 0.3),
                        cmd.release_yaw, cmd.target, cmd.obstacles)
        pl = scene.place_by_arm("cube", _centre(inventory), far)
    assert pl.arm.outcome == NO_IK and pl.e3


def test_upside_down_only_for_kinds_that_look_the_same_turned_over(inventory):
    down = Action(inventory.slots("nonlinear")[1], Orientation.DOWN)
    assert can_execute(inventory, "cube", down) and can_execute(inventory, "ring", down)
    assert not can_execute(inventory, "cup", down) and not can_execute(inventory, "pole", down)
    ex = ArmExecutor(inventory, ["cup_6_5"])
    ex.seen = {}
    with pytest.raises(CannotExecute):
        ex.command("cup_6_5", down, 0.0)


def test_the_arm_section_leaves_the_inventory_digest_alone(inventory):
    from mogan_sym.inventory import Inventory, InventoryFile, _digest

    moved = inventory.data.model_copy(update={"arm": inventory.arm.model_copy(update={"joint_speed": 1.0})})
    assert isinstance(moved, InventoryFile)
    assert _digest(moved) == inventory.digest
    assert isinstance(inventory, Inventory)


@pytest.mark.slow
def test_a_tallest_plan_executed_by_arm_in_a_sealed_scene_gets_the_drops_verdict(inventory):
    """The seam: a plan of tallest.yaml (the learned model's order, predicted here by the simulator)
    executed by arm from depth alone, judged as the drop's execution is."""
    from pathlib import Path

    from mogan_sym.oracles.sim import SimOracle
    from mogan_sym.planning.oracle import Query
    from mogan_sym.planning.spec import load_spec
    from mogan_sym.verify import execute

    task = load_spec(Path(__file__).resolve().parent.parent / "domains" / "tallest.yaml")
    oracle = SimOracle(task.inventory, task.objects, seed=task.seed)
    plan, a = task.root(), task.actions[0]
    for name in ("cup_6_5", "cup_10_5", "ring_12", "pole", "ball_1"):
        plan = plan.then(name, a, oracle.predict([Query(plan, name, a)])[0], task.info.identity)
    oracle.close()
    drop = execute(task, plan, task.seed)
    arm = execute(task, plan, task.seed, execution="arm")
    assert arm.execution == "arm" and [s.arm["outcome"] for s in arm.steps] == [PLACED] * 5
    assert (arm.success, arm.goal_met, arm.promise_kept) == (drop.success, drop.goal_met, drop.promise_kept)
    assert arm.value == pytest.approx(drop.value, abs=0.01)


def test_an_unknown_grasp_kind_is_one_line_naming_the_key(tmp_path):
    from pathlib import Path

    from mogan_sym.errors import InventoryError
    from mogan_sym.inventory import DEFAULT_INVENTORY, load_inventory

    text = Path(DEFAULT_INVENTORY).read_text().replace("    ball: {at: 0.5,", "    bal: {at: 0.5,")
    (tmp_path / "inv.yaml").write_text(text)
    with pytest.raises(InventoryError, match=r"arm\.grasps\.bal: unknown kind"):
        load_inventory(tmp_path / "inv.yaml")


def test_a_collapse_is_seen_in_the_depth_frame_and_a_standing_compound_is_not(inventory):
    from mogan_sym.perception.compound import SITE_WINDOW, collapse_seen

    slot = _centre(inventory)
    with Scene(inventory, ["cube", "cube_8_1"], seed=4) as scene:
        scene.place("cube", slot)
        before = np.array([s.aabb for s in scene.snapshot().states])
        scene.place("cube_8_1", slot)
        assert not collapse_seen(scene.render(), before, (0.0, 0.0, 0.04), SITE_WINDOW)
        # knock the top cube off onto the table beside the compound
        c, uid = scene.client, scene._bodies["cube_8_1"].uid
        c.resetBasePositionAndOrientation(uid, (0.0, 0.16, 0.04), (0, 0, 0, 1))
        assert collapse_seen(scene.render(), before, (0.0, 0.0, 0.04), SITE_WINDOW)
        # or the bottom one gone from under its believed top
        c.resetBasePositionAndOrientation(scene._bodies["cube"].uid, (0.0, -0.2, 0.05), (0, 0, 0, 1))
        c.resetBasePositionAndOrientation(uid, (-0.12, 0.16, 0.04), (0, 0, 0, 1))
        assert collapse_seen(scene.render(), before, (0.0, 0.0, 0.04), (-0.25, -0.1, 0.17, 0.1))
