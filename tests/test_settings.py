"""The planners' defaults come from mogan_sym.settings, and overriding them reaches a task."""

from mogan_sym.planning.search import Budget
from mogan_sym.planning.spec import task_from_dict
from mogan_sym.settings import overridden, settings

SPEC = {"objects": ["cube", "cup_10_5", "ball_1"], "objective": {"maximize": "height"}}


def test_a_task_takes_the_defaults_in_force_and_its_own_keys_first():
    task = task_from_dict(SPEC, "t.yaml")
    assert task.goal.max_plan_risk == settings().max_plan_risk
    assert task.goal.objective.slack == settings().slack * task.goal.objective.tolerance
    assert task.budget == Budget() and task.budget.width == settings().width
    with overridden(max_plan_risk=0.3, slack=0.0, width=8):
        inside = task_from_dict(SPEC, "t.yaml")
        own = task_from_dict({**SPEC, "max_plan_risk": 0.7, "budget": {"width": 2}}, "t.yaml")
    assert inside.goal.max_plan_risk == 0.3 and inside.goal.objective.slack == 0.0 and inside.budget.width == 8
    assert own.goal.max_plan_risk == 0.7 and own.budget.width == 2
    assert task_from_dict(SPEC, "t.yaml").goal.max_plan_risk == task.goal.max_plan_risk  # restored
