"""The executor seam: verification, the robust protocol and the closed loop execute by drop or by
arm through one interface; by arm the closed loop sees only the depth frame, and a planner plans
without the steps the arm cannot execute."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from mogan_sym.executor import inexecutable
from mogan_sym.oracles.executable import executable_oracle
from mogan_sym.planning.oracle import Oracle, Outcome
from mogan_sym.planning.search import SearchProblem, search
from mogan_sym.planning.spec import task_from_dict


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
