"""The judges of every figure: a collapse fails verification, the closed loop keeps the first
promise and believes the camera, the robust protocol's draws, reference and statistics."""

from __future__ import annotations

import numpy as np
import pytest

import mogan_sym.closed_loop as cl
from mogan_sym.evaluation import draws as dr
from mogan_sym.evaluation.plan_protocol import plan_state
from mogan_sym.evaluation.stats import mcnemar, wilson
from mogan_sym.oracles.sim import SimOracle
from mogan_sym.perception.camera import DepthFrame
from mogan_sym.perception.crops import MIN_HEIGHT
from mogan_sym.planning.oracle import Oracle, Outcome
from mogan_sym.planning.search import SearchProblem
from mogan_sym.planning.spec import task_from_dict
from mogan_sym.verify import execute, measure
from mogan_sym.world.scene import Scene


def _task(objects, objective=None, **more):
    return task_from_dict({"objects": list(objects), "objective": objective or {"maximize": "height"}, **more}, "t")


# ------------------------------------------------------------------ verification

def test_a_plan_whose_last_placement_collapses_fails_verification():
    """A cube dropped on a ball topples it: the goal is not met, and "collapse" says why (the collapse is
    the last step, so only the simulator's collapse flag can tell: the compound is complete)."""
    task = _task(["ball_1", "cube"])
    plan = plan_state(task, [("ball_1", "center/up"), ("cube", "center/up")])
    v = execute(task, plan, seed=1000)
    assert not v.goal_met and not v.success and "collapse" in v.violated and v.value is None
    assert v.state.size == 2  # nothing left to cut short: the flag alone tells
    j = dr.judge(task, [measure(task, plan.names, plan.actions, 1000)])
    assert j.met == (False,) and not j.robust


# ------------------------------------------------------------------ closed loop

class Biased(Oracle):
    """The simulator oracle, but every predicted box 8 cm higher than the simulator puts it."""

    name = "biased"

    def __init__(self, task) -> None:
        self.sim = SimOracle(task.inventory, task.objects, seed=task.seed)

    def predict(self, queries):
        out = []
        for o in self.sim.predict(queries):
            box = o.box + np.array([0, 0, 0.08, 0, 0, 0.08])
            out.append(Outcome(o.e1 + np.array([0.08, -0.08]), o.e2, o.hit, o.p_collapse, box))
        return out

    def close(self) -> None:
        self.sim.close()


def test_an_oracle_8_cm_too_high_is_no_closed_loop_success():
    """Re-planned from what the camera saw, the last plan's prediction ends right (as re-planned: kept),
    but the promise made at the start was 8 cm too high: not kept, no success (open loop: the same)."""
    task = _task(["cup_10_5", "cube", "ring_12"])
    oracle = Biased(task)
    try:
        run = cl.run_closed_loop(task, oracle, seed=1000)
    finally:
        oracle.close()
    v = run.verification
    assert v.goal_met and v.value == pytest.approx(v.predicted - 0.08, abs=0.01)
    assert v.promise_kept is False and not v.success
    assert v.replanned_kept is True and v.to_dict()["as_replanned"]["promise_kept"] is True
    opened = execute(task, _first_plan(task), 1000)
    assert opened.promise_kept is False


def _first_plan(task):
    oracle = Biased(task)
    try:
        return cl.search(SearchProblem.of(task, oracle)).state
    finally:
        oracle.close()


def test_the_closed_loops_belief_comes_from_the_depth_frame_not_from_the_simulator(monkeypatch):
    """Every frame the closed loop sees shows the objects 2 cm taller than they are: its belief (the
    boxes each re-plan starts from) follows the camera, 2 cm above what the simulator measures."""
    real = Scene.render

    def taller(self):
        f = real(self)
        depth = f.depth.copy()
        above = f.points[..., 2] >= MIN_HEIGHT
        depth[above] -= 0.02
        return DepthFrame(depth, f.camera, f.mask, f.labels, f.rgb)

    monkeypatch.setattr(Scene, "render", taller)
    roots = []
    search = cl.search
    monkeypatch.setattr(cl, "search", lambda problem, *a: roots.append(problem.root) or search(problem, *a))
    task = _task(["cup_10_5", "cube", "ring_12"])
    oracle = SimOracle(task.inventory, task.objects, seed=task.seed)
    try:
        run = cl.run_closed_loop(task, oracle, seed=1000)
    finally:
        oracle.close()
    assert len(roots) == 3  # the first plan, then a re-plan after each of the first two placements
    for k, root in enumerate(roots[1:], start=1):
        seen = run.steps[k - 1]
        assert seen.observed_top == pytest.approx(seen.measured_top + 0.02, abs=0.004)
        assert root.boxes[k - 1, 5] == pytest.approx(seen.measured_top + 0.02, abs=0.004)


# ------------------------------------------------------------------ the robust protocol

def test_identical_objects_swapped_give_the_same_draws_bit_for_bit():
    """What lets a plan reuse an enumerated order's draws: ball_2 where the enumeration put ball_1
    (and ball_3 where it put ball_2) is the same execution."""
    task = _task(["ball_1", "ball_2", "ball_3", "cup_10_5", "ring_9"])
    a = [("cup_10_5", "center/up"), ("ball_1", "center/up"), ("ring_9", "center/up"), ("ball_2", "center/up")]
    b = [("cup_10_5", "center/up"), ("ball_2", "center/up"), ("ring_9", "center/up"), ("ball_3", "center/up")]
    for seed in (1000, 1001):
        sa, sb = (measure(task, *zip(*[(n, act) for n, act in zip(p.names, p.actions)]), seed)
                  for p in (plan_state(task, a), plan_state(task, b)))
        assert np.array_equal(sa.boxes, sb.boxes) and sa.collapsed == sb.collapsed


def test_an_order_table_answers_a_plan_under_its_own_names():
    task = _task(["ball_1", "ball_2", "cup_10_5"])
    per = {sd: dr.enumerate_draw(task, sd) for sd in (1000, 1001)}
    tab = dr.table(task, per)
    assert len(tab.runs) == 3  # ball ball cup, ball cup ball, cup ball ball
    plan = plan_state(task, [("cup_10_5", "center/up"), ("ball_2", "center/up"), ("ball_1", "center/up")])
    runs = tab.draws_of(plan.names, plan.actions)
    assert [s.names for s in runs] == [plan.names[:s.size] for s in runs]
    fresh = [measure(task, plan.names, plan.actions, sd) for sd in (1000, 1001)]
    assert all(np.array_equal(r.boxes, f.boxes) for r, f in zip(runs, fresh))
    # a ball first makes the rest topple: the orders after that collapsed prefix were not executed again
    assert per[1000][1] < sum(len(k) for k in tab.runs)


def test_the_robust_reference_and_success_rule():
    tall = _task(["pole", "ring_9"])
    short = _task(["pole", "ring_9"], {"minimize": "height"})
    steady = dr.Judged((True,) * 8, (0.19,) * 8)
    lucky = dr.Judged((True,) * 3 + (False,) * 5, (0.25,) * 3 + (None,) * 5)  # high, but stands in 3 of 8
    half = dr.Judged((True,) * 4 + (False,) * 4, (0.20,) * 4 + (None,) * 4)  # stands in half: robust
    assert not lucky.robust and half.robust and dr.majority(8) == 4
    ref = dr.reference(tall, [steady, lucky, half])
    assert ref == pytest.approx(0.20)
    assert dr.succeeds(tall, steady, ref, 0.01) and not dr.succeeds(tall, lucky, ref, 0.01)
    assert not dr.succeeds(tall, dr.Judged((True,) * 8, (0.185,) * 8), ref, 0.01)
    assert dr.reference(short, [steady, half]) == pytest.approx(0.19)
    assert dr.reference(tall, [lucky]) is None


# ------------------------------------------------------------------ statistics

def test_wilson_interval_and_exact_mcnemar():
    iv = wilson(179, 198)
    assert (round(100 * iv.low, 1), round(100 * iv.high, 1)) == (85.5, 93.8)
    assert wilson(0, 0).total == 0
    a = {i: i < 10 for i in range(20)}  # solves tasks 0-9
    b = {i: 2 <= i < 10 or i == 15 for i in range(20)}  # 2-9 and 15: discordant 0, 1 (a) and 15 (b)
    p = mcnemar("a", "b", a, b)
    assert (p.only_a, p.only_b, p.tasks) == (2, 1, 20)
    assert p.p_value == pytest.approx(1.0) and not p.significant  # 3 discordant: binomial two-sided
    c = {i: True for i in range(20)}
    d = {i: i >= 9 for i in range(20)}  # 9 discordant, all for c
    assert mcnemar("c", "d", c, d).p_value == pytest.approx(2 * 0.5 ** 9)
