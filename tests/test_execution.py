"""The executor seam: verification, the robust protocol and the closed loop execute by drop or by
arm through one interface; by arm the closed loop sees only the depth frame, and a planner plans
without the steps the arm cannot execute. The interface: ``solve(..., execution="arm")`` and
``scripts/solve.py --execute arm|drop`` (JSON, text, the report's animation)."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from mogan_sym.executor import inexecutable
from mogan_sym.oracles.executable import executable_oracle
from mogan_sym.planning.oracle import Oracle, Outcome
from mogan_sym.planning.search import SearchProblem, search
from mogan_sym.planning.spec import task_from_dict

ROOT = Path(__file__).resolve().parents[1]


class Stacker(Oracle):
    """Every object lands on the compound's top; upside-down it stands twice as tall (a stub)."""

    name = "stacker"

    def predict(self, queries):
        out = []
        for q in queries:
            k, top = q.state.size, (q.state.top if q.state.size else 0.0)
            h = 0.2 if q.action.orientation.value == "down" else 0.1
            box = np.array([q.action.slot.x - 0.05, -0.05, top, q.action.slot.x + 0.05, 0.05, top + h])
            out.append(Outcome(np.zeros((k, 2)), np.zeros((k, 4)), np.zeros((k, 4), bool), 0.0, box))
        return out


def test_by_arm_the_planner_plans_without_the_upside_down_cups_it_cannot_execute():
    task = task_from_dict({"mode": "nonlinear", "objects": ["cup_10_5", "cube_6_1"],
                           "objective": {"maximize": "height"}}, "t")
    banned = inexecutable(task.inventory, task.objects, task.actions, "arm")
    assert banned and {n for n, _ in banned} == {"cup_10_5"}  # the cube looks the same turned over
    assert all(a.orientation.value == "down" for _, a in banned)
    assert inexecutable(task.inventory, task.objects, task.actions, "drop") == []
    free = search(SearchProblem.of(task, Stacker())).state
    assert ("cup_10_5", "down") in {(n, a.orientation.value) for n, a in zip(free.names, free.actions)}
    arm = search(SearchProblem.of(task, executable_oracle(Stacker(), task.inventory, task.objects, task.actions,
                                                          "arm"))).state
    steps = {(n, a.orientation.value) for n, a in zip(arm.names, arm.actions)}
    assert ("cup_10_5", "up") in steps and arm.size == 2
    assert executable_oracle(Stacker(), task.inventory, task.objects, task.actions, "drop").name == "stacker"


def _pole_on_ball(inventory):
    """ball_1, then the pole on it (it topples), then the cube: predicted by the simulator oracle."""
    from mogan_sym.oracles.sim import SimOracle
    from mogan_sym.planning.oracle import Query

    task = task_from_dict({"objects": ["ball_1", "pole", "cube"], "objective": {"maximize": "height"}}, "t")
    oracle = SimOracle(task.inventory, task.objects, seed=task.seed)
    plan, a = task.root(), task.actions[0]
    for name in ("ball_1", "pole", "cube"):
        plan = plan.then(name, a, oracle.predict([Query(plan, name, a)])[0], task.info.identity)
    return task, plan, oracle


def test_by_arm_the_closed_loop_stops_on_the_collapse_it_sees_not_on_the_simulators_flag(inventory, monkeypatch):
    """The pole put on a ball topples. With the simulator's collapse flag hidden from the loop (every
    placement by arm reports e3 False), the loop still stops after the pole: the depth frame shows it
    lying beside the ball. The judge, which reads the simulator, fails the run."""
    import mogan_sym.closed_loop as cl
    from mogan_sym.world.scene import Scene

    task, plan, oracle = _pole_on_ball(inventory)
    monkeypatch.setattr(cl, "search", lambda *a, **k: SimpleNamespace(state=None))  # keep to the plan
    real = Scene.place_by_arm
    monkeypatch.setattr(Scene, "place_by_arm", lambda self, *a, **k: replace(real(self, *a, **k), e3=False))
    try:
        run = cl.run_closed_loop(task, oracle, seed=1000, first=plan, execution="arm")
    finally:
        oracle.close()
    assert [s.object for s in run.steps] == ["ball_1", "pole"]
    assert run.verification.execution == "arm" and not run.verification.goal_met
    assert [s.arm["outcome"] for s in run.verification.steps] == ["placed", "placed"]


@pytest.mark.slow
def test_a_plan_executed_by_arm_is_measured_as_the_same_plan_dropped():
    """The robust protocol's execution path by arm: the same measured state as the drop's (within a
    centimetre) for a cup, a cube on it and a ring over both, under the same seed."""
    from mogan_sym.evaluation.plan_protocol import plan_state
    from mogan_sym.verify import executed, measure

    task = task_from_dict({"objects": ["cup_10_5", "cube", "ring_12"], "objective": {"maximize": "height"}}, "t")
    plan = plan_state(task, [("cup_10_5", "center/up"), ("cube", "center/up"), ("ring_12", "center/up")])
    drop = measure(task, plan.names, plan.actions, 1001)
    arm = executed(task, plan.names, plan.actions, 1001, "arm")
    assert [r["outcome"] for r in arm.arm] == ["placed"] * 3
    assert np.abs(arm.state.boxes[:, 5] - drop.boxes[:, 5]).max() < 0.01 and not arm.state.collapsed


# ------------------------------------------------------------------------------------- the interface
# by drop the model's best plan turns the cup over (cubes on its base); the arm cannot, so it stacks the cubes first
THREE = {"mode": "nonlinear", "objects": ["cup_10_5", "cube_6_1", "cube_6_2"], "objective": {"maximize": "height"}}


@pytest.fixture(scope="module")
def by_arm(tmp_path_factory):
    """``THREE`` solved with the shipped model, executed by arm, its report written."""
    from mogan_sym.solve import solve

    folder = tmp_path_factory.mktemp("by_arm")
    return solve(task_from_dict(THREE, "three"), execution="arm", report_dir=folder), folder


def test_solve_by_arm_plans_what_the_arm_executes_and_records_each_step_in_the_json(by_arm):
    report, _ = by_arm
    d = json.loads(json.dumps(report.to_dict()))
    assert ("cup_10_5", "down") not in {(p["object"], p["orientation"]) for p in d["plan"]}
    v = d["verified"]
    assert v["execution"] == "arm" and all(sd["execution"] == "arm" for sd in v["seeds"])
    assert len(v["steps"]) == 3 and v["success"]
    for step in v["steps"]:
        arm = step["arm"]
        assert arm["outcome"] == "placed" and arm["seconds"] > arm["ik_seconds"] + arm["path_seconds"] > 0
        assert {"pick", "yaw_deg", "opening"} <= set(arm["grasp"]) and 0 < arm["grasp"]["opening"] <= 0.17


def test_the_text_names_the_execution_and_a_step_the_arm_failed(by_arm, monkeypatch):
    from mogan_sym.solve import text

    report, _ = by_arm
    out = text(report)
    assert "executed by arm" in out and "3/3 pick-and-places placed" in out and "by arm: GRASP" not in out
    step = report.verifications[0].steps[1]
    monkeypatch.setattr(step, "arm", {**step.arm, "outcome": "grasp slipped", "phase": "lift"})
    lines = text(report).splitlines()
    at = next(i for i, line in enumerate(lines) if line.split()[:2] == ["2", step.object])
    assert lines[at + 1].strip() == "by arm: GRASP SLIPPED (in lift)"
    assert "2/3 pick-and-places placed" in text(report)


def test_the_report_by_arm_animates_the_arm_and_gives_each_steps_record(by_arm):
    import html5lib
    from PIL import Image

    report, folder = by_arm
    gif = folder / "arm.gif"
    with Image.open(gif) as im:
        assert im.n_frames > 1 and im.size == (320, 240)
        im.seek(0)
        first = np.asarray(im.convert("RGB"), float)
        im.seek(im.n_frames // 2)
        assert np.abs(np.asarray(im.convert("RGB"), float) - first).mean() > 1  # the frames move
    assert gif in report.files and gif.stat().st_size < 2_000_000
    page = (folder / "index.html").read_text()
    html5lib.HTMLParser(strict=True).parse(page)
    assert 'src="arm.gif"' in page and "<th>by arm</th>" in page and page.count(">placed</span>") == 3


def _solve_json(*args: str) -> dict:
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "solve.py"), *args, "--json"], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def _timeless(d):
    """``d`` without its wall and CPU times (every key ending in ``seconds``)."""
    if isinstance(d, dict):
        return {k: _timeless(v) for k, v in d.items() if not k.endswith("seconds")}
    return [_timeless(v) for v in d] if isinstance(d, list) else d


def test_by_drop_the_default_json_is_unchanged(tmp_path):
    spec = tmp_path / "two.yaml"
    spec.write_text("objects: [cube, ring_12]\nobjective: {maximize: height}\n")
    plain = _solve_json(str(spec), "--oracle", "sim")
    dropped = _solve_json(str(spec), "--oracle", "sim", "--execute", "drop")
    assert _timeless(plain) == _timeless(dropped)
    assert plain["verified"]["execution"] == "drop" and all("arm" not in s for s in plain["verified"]["steps"])


def test_a_bad_execute_value_is_argparses_one_line_and_exit_2():
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "solve.py"), str(ROOT / "domains" / "tallest.yaml"),
                        "--execute", "robot"], capture_output=True, text=True)
    errors = [line for line in r.stderr.splitlines() if "error" in line]
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert errors == ["solve.py: error: argument --execute: invalid choice: 'robot' (choose from 'drop', 'arm')"]
