"""The verification's three verdicts: the goal met, the promise kept (measured = predicted within
the objective's tolerance) and, against the simulator, optimal."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from mogan_sym.oracles.sim import SimOracle
from mogan_sym.planning.oracle import Query
from mogan_sym.planning.search import SearchResult, SearchStats
from mogan_sym.planning.spec import load_spec, task_from_dict
from mogan_sym.planning.state import State
from mogan_sym.solve import Report, judge

ROOT = Path(__file__).resolve().parent.parent
POOR = ("cup_10_5", "cup_6_5", "ball_1", "pole", "ring_12")  # the ring slides down the pole: 0.27 m of 0.42


def predicted_by_sim(task, order: tuple[str, ...]) -> State:
    """``order`` with the simulator's own outcomes as its prediction (a faithful prediction)."""
    oracle = SimOracle(task.inventory, task.objects, seed=task.seed)
    a = task.actions[0]
    s = task.root()
    for name in order:
        s = s.then(name, a, oracle.predict([Query(s, name, a)])[0], task.info.identity)
    oracle.close()
    assert not s.collapsed
    return s


def report_of(task, state: State) -> Report:
    return Report(task, "hand", SearchResult("optimal", state, None, "", SearchStats(), graph=None))


def test_a_faithful_poor_order_keeps_its_promise_and_is_not_optimal():
    task = load_spec(ROOT / "domains" / "tallest.yaml")
    r = judge(report_of(task, predicted_by_sim(task, POOR)), against_sim=True)
    v = r.verifications[0]
    assert v.goal_met and v.promise_kept and v.success
    assert v.value == pytest.approx(0.27, abs=0.01)
    a = r.to_dict()["against_sim"]
    # the simulator's own optimum (0.39-0.42 m: a ball balanced on the pole is chaotic) is far above
    assert a["optimum"] > v.value + 0.05 and a["optimal"] is False and r.exit_code() == 1


def test_a_prediction_off_by_more_than_the_tolerance_is_not_a_success():
    task = load_spec(ROOT / "domains" / "tallest.yaml")
    s = predicted_by_sim(task, POOR)
    boxes = s.boxes.copy()
    boxes[boxes[:, 5].argmax(), [2, 5]] += 0.05  # promise a top 5 cm higher than the simulator makes it
    r = judge(report_of(task, replace(s, boxes=boxes, top=float(boxes[:, 5].max()))))
    v = r.verifications[0]
    assert v.goal_met and v.promise_kept is False and not v.success
    assert any(w.startswith("promise: height measured") for w in v.violated)
    d = r.to_dict()["verified"]
    assert d["success"] is False and d["goal_met"] is True and d["promise_kept"] is False
    assert r.exit_code() == 1


def test_a_spec_tolerance_widens_the_promise():
    task = task_from_dict({"objects": list(POOR), "objective": {"maximize": "height", "tolerance": 0.06}}, "t.yaml")
    s = predicted_by_sim(task, POOR)
    boxes = s.boxes.copy()
    boxes[boxes[:, 5].argmax(), [2, 5]] += 0.05
    v = judge(report_of(task, replace(s, boxes=boxes, top=float(boxes[:, 5].max())))).verifications[0]
    assert v.promise_kept and v.success


def test_default_tolerances_are_a_centimetre_for_lengths_and_exact_for_counts():
    objs = {"objects": ["ball_1", "cup_10_5"]}
    assert task_from_dict({**objs, "objective": {"maximize": "height"}}, "t").goal.objective.tolerance == 0.01
    assert task_from_dict({**objs, "objective": {"minimize": "occluded"}}, "t").goal.objective.tolerance == 0.0
