"""The unified-planning bridge: every shipped domain solved through UP gives the native plan and
passes UP's validator; the validator rejects a plan the model says collapses; position
constraints are symbolic goals (the learned symbols' real PDDL: tests/test_symbols.py)."""

from __future__ import annotations

from pathlib import Path

import pytest
from unified_planning.engines import ValidationResultStatus
from unified_planning.io import PDDLWriter
from unified_planning.plans import ActionInstance, SequentialPlan
from unified_planning.shortcuts import PlanValidator

from mogan_sym.oracles.sim import SimOracle
from mogan_sym.planning.spec import load_spec, task_from_dict
from mogan_sym.solve import make_oracle, plan, solve
from mogan_sym.up.engine import solve_with_up
from mogan_sym.up.problem import build_problem
from tests.planning_helpers import without_wall_clock

ROOT = Path(__file__).resolve().parent.parent
DOMAINS = sorted(p for p in (ROOT / "domains").glob("*.yaml") if p.name != "inventory.yaml")


@pytest.mark.parametrize("path", DOMAINS, ids=lambda p: p.stem)
def test_every_domain_through_up_gives_the_native_plan_and_validates(path):
    task = load_spec(path)
    task = without_wall_clock(task, expansions=2000)  # two wall-clock runs on a loaded machine differ
    oracle = make_oracle(task, "learned")
    native = plan(task, oracle)
    via_up = solve_with_up(task, oracle)
    assert via_up.up_valid is True, via_up.reason
    assert via_up.plan == native.plan and via_up.status == native.status
    assert via_up.state.height == pytest.approx(native.state.height)


def test_solve_with_up_on_the_distance_domain_exits_0():
    report = solve(load_spec(ROOT / "domains" / "pair.yaml"), via_up=True, verify=False)
    assert report.result.up_valid is True and report.exit_code() == 0


def test_up_validator_rejects_a_cube_dropped_on_a_ball():
    task = task_from_dict({"objects": ["ball_1", "cube"], "objective": {"maximize": "height"}}, "pair.yaml")
    problem = build_problem(task, SimOracle(task.inventory, task.objects, seed=task.seed))
    place = problem.action("place_up")
    slot = problem.object(task.actions[0].slot.name)

    def validate(order):
        p = SequentialPlan([ActionInstance(place, (problem.object(n), slot)) for n in order])
        with PlanValidator(problem_kind=problem.kind, plan_kind=p.kind) as v:
            return v.validate(problem, p).status

    assert validate(["cube", "ball_1"]) is ValidationResultStatus.VALID
    assert validate(["ball_1", "cube"]) is ValidationResultStatus.INVALID


def test_position_constraints_are_symbolic_goals_and_closest_is_a_metric():
    task = task_from_dict({"objects": ["cube", "ring_12", "cup_10_5"], "objective": {"closest": "height", "value": 0.2},
                           "constraints": [{"first": "cup_10_5"}, {"order": ["cube", "ring_12"]}]}, "pos.yaml")
    problem = build_problem(task, SimOracle(task.inventory, task.objects, seed=task.seed))
    text = PDDLWriter(problem).get_problem()
    assert "(= (order cup_10_5) 1)" in text and "(< (order cube) (order ring_12))" in text
    assert [type(m).__name__ for m in problem.quality_metrics] == ["MinimizeExpressionOnFinalState"]
    place, slot = problem.action("place_up"), problem.object(task.actions[0].slot.name)

    def validate(order):
        p = SequentialPlan([ActionInstance(place, (problem.object(n), slot)) for n in order])
        with PlanValidator(problem_kind=problem.kind, plan_kind=p.kind) as v:
            return v.validate(problem, p).status

    assert validate(["cup_10_5", "cube", "ring_12"]) is ValidationResultStatus.VALID
    assert validate(["cube", "cup_10_5", "ring_12"]) is ValidationResultStatus.INVALID
    assert validate(["cup_10_5", "ring_12", "cube"]) is ValidationResultStatus.INVALID
