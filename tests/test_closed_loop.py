"""Closed-loop execution: the observer reads object tops from a recorded depth PNG (no scene, no
mask), and a closed-loop run re-plans from what it saw and is judged like open-loop verification."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from mogan_sym.closed_loop import observed, run_closed_loop
from mogan_sym.inventory import load_inventory
from mogan_sym.oracles.sim import SceneSimOracle, SimOracle, _path, noise_rng
from mogan_sym.perception.camera import CameraModel, load_depth
from mogan_sym.perception.compound import observe_tops, with_observed_tops
from mogan_sym.planning.oracle import Query
from mogan_sym.planning.spec import load_spec, task_from_dict
from mogan_sym.solve import make_oracle
from mogan_sym.world.scene import Scene

ROOT = Path(__file__).resolve().parent.parent
FIX = ROOT / "tests" / "fixtures" / "compound_depth"


def recorded(case: str):
    cam = load_inventory().camera
    model = CameraModel.from_fov(cam.image_size[0], cam.image_size[1], cam.fov_deg, cam.target, cam.height)
    meta = json.loads((FIX / f"{case}.json").read_text())
    return load_depth(FIX / f"{case}.png", model), np.array(meta["boxes"])


def test_the_observer_reads_the_top_of_a_cube_on_a_cup_from_a_depth_png():
    frame, truth = recorded("cube_on_cup")
    assert frame.mask is None  # a plain depth image: nothing else to go by
    believed = truth.copy()
    believed[1, [2, 5]] -= 0.04  # the plan thought the cube 4 cm lower
    tops = observe_tops(frame, believed)
    assert tops[1] == pytest.approx(truth[1, 5], abs=0.003)
    assert tops[0] is None  # the cup under the cube shows only its rim: not read
    moved = with_observed_tops(believed, tops)
    assert moved[1, 5] == pytest.approx(truth[1, 5], abs=0.003)
    assert moved[1, 5] - moved[1, 2] == pytest.approx(believed[1, 5] - believed[1, 2])  # its height kept
    assert np.array_equal(moved[0], believed[0])


def test_a_ring_around_a_pole_is_hidden_by_the_pole_not_read_as_the_pole_top():
    frame, truth = recorded("ring_over_pole")
    tops = observe_tops(frame, truth, which=[1])
    assert tops == [None, None]
    assert observe_tops(frame, truth[:1])[0] == pytest.approx(truth[0, 5], abs=0.003)  # the pole's own top


def test_closed_loop_with_the_simulator_oracle_builds_the_optimum():
    task = task_from_dict({"objects": ["pole", "ring_9"], "objective": {"minimize": "height"}}, "t.yaml")
    run = run_closed_loop(task, SimOracle(task.inventory, task.objects, seed=task.seed), seed=1000)
    assert run.verification.success and run.replans == 1
    assert [s.object for s in run.steps] == ["pole", "ring_9"]
    assert run.steps[0].observed_top == pytest.approx(0.17, abs=0.003) and run.steps[1].observed_top is None
    assert run.verification.value == pytest.approx(0.17, abs=0.005)


def test_closed_loop_replans_from_what_it_saw(monkeypatch):
    """A plan whose first step is mispredicted by 5 cm is corrected by the observation: the
    belief the re-plan starts from holds the observed top, not the predicted one."""
    import mogan_sym.closed_loop as cl

    task = load_spec(ROOT / "domains" / "height.yaml")
    oracle = make_oracle(task)
    first = cl.search(cl.SearchProblem.of(task, oracle)).state
    boxes = first.boxes.copy()
    boxes[0, [2, 5]] += 0.05
    from dataclasses import replace

    wrong = replace(first, boxes=boxes, top=float(boxes[:, 5].max()))
    roots = []
    real = cl.search
    monkeypatch.setattr(cl, "search", lambda problem, *a: roots.append(problem.root) or real(problem, *a))
    run = cl.run_closed_loop(task, oracle, seed=1000, first=wrong)
    assert roots[0].boxes[0, 5] == pytest.approx(run.steps[0].measured_top, abs=0.003)
    assert roots[0].seen == (True,)  # marked as seen: a geo model builds on it, not on its own place
    assert run.steps[0].predicted_top == pytest.approx(boxes[0, 5])
    assert run.verification.goal_met and run.verification.success


def test_observed_keeps_a_hidden_objects_belief():
    frame, truth = recorded("ring_over_pole")
    task = task_from_dict({"objects": ["pole", "ring_9"], "objective": {"minimize": "height"}}, "t.yaml")
    a = task.actions[0]
    s = task.root()
    for j, name in enumerate(["pole", "ring_9"]):
        s = s.child(name, a, truth[j] + [0, 0, 0.01, 0, 0, 0.01], np.zeros((j, 2)), np.zeros((j, 4)),
                    np.zeros((j, 4), bool), False, 0.0, task.info.identity, 0.002)
    belief, tops = observed(s, frame)
    assert tops[-1] is None and np.array_equal(belief.boxes, s.boxes) and belief.sigma == s.sigma
    assert belief.seen == (False, False)


def _placed(task, scene, j: int):
    """``task.root()`` grown by the scene's first ``j`` placed objects, with their measured boxes."""
    s = task.root()
    snap = scene.snapshot()
    for k in range(j):
        s = s.child(snap.names[k], snap.actions[k], snap.states[k].aabb, np.zeros((k, 2)), np.zeros((k, 4)),
                    np.zeros((k, 4), bool), False, 0.0, task.info.identity)
    return s


def test_the_ceilings_oracle_answers_from_the_executed_scene_not_from_a_replay():
    """Rebased on a scene where the cup was placed with the execution's own noise, the oracle's
    cube lands where the scene's would (a replay of the cup under the oracle's noise: 1 mm off),
    and resume() gives the scene back as it was."""
    task = task_from_dict({"objects": ["cup_10_5", "cube", "ring_12"], "objective": {"maximize": "height"}}, "t")
    a = task.actions[0]
    with Scene(task.inventory, list(task.objects), seed=5, park=False) as scene:
        scene.place("cup_10_5", a)
        here = _placed(task, scene, 1)
        oracle = SceneSimOracle(scene, seed=9)
        oracle.rebase(here.names, here.actions)
        cube, ring = oracle.predict([Query(here, "cube", a), Query(here, "ring_12", a)])
        oracle.resume()
        assert scene.placed == ("cup_10_5",)
        real = scene.place("cube", a, rng=noise_rng(9, _path(("cup_10_5", "cube"), (a, a))))
        assert np.abs(cube.box - real.after.states[-1].aabb).max() < 1e-4
        oracle.close()
    replay = SimOracle(task.inventory, task.objects, seed=9).predict([Query(here, "cube", a)])[0]
    assert np.abs(replay.box - cube.box).max() > 3e-4  # the test tells the two apart


def test_the_simulator_closed_loop_ceiling_predicts_each_step_and_keeps_the_executions_noise():
    """The ceiling (oracle "sim") re-plans after every placement over the executed scene: its
    plan's prediction of each step is what then happens, to 2 mm (a cup, a cube and a ring have
    one way to land), and the execution's result is the open loop's of the same plan under the
    same seed (the searches between placements do not draw from the execution's noise)."""
    from mogan_sym.verify import execute

    task = task_from_dict({"objects": ["cup_10_5", "cube", "ring_12"], "objective": {"maximize": "height"}}, "t")
    run = run_closed_loop(task, "sim", seed=1003)
    assert run.verification.success and run.replans == 2
    for step in run.steps:
        assert step.predicted_top == pytest.approx(step.measured_top, abs=0.002)
    opened = execute(task, run.final_plan, 1003)
    assert run.verification.value == pytest.approx(opened.value, abs=0.001)
