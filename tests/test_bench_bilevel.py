"""The large-task benchmark's verdict against the simulator's best plan (mogan_sym/evaluation/bench_bilevel.py)."""

from mogan_sym.evaluation.bench_bilevel import judged as judge_with
from mogan_sym.evaluation.bench_bilevel import object_sets, spec
from mogan_sym.planning.spec import task_from_dict

_, _, OBJECTS = next(object_sets([10], 1, 1))
TASK = {name: task_from_dict(spec(name, OBJECTS, True, 20.0), "bench") for name in ("tallest", "shortest")}
TALL = {"task": "tallest", "measured": 0.30, "verified": True}
SHORT = {"task": "shortest", "measured": 0.20, "verified": True}


def judged(row, best):
    """The verdict under the row's own task (its objective's tolerance: 1 cm for heights)."""
    return judge_with(row, best, TASK[row.get("task", "tallest")])


def best(value, holds=True):
    return {"status": "best-within-budget", "value": value, "holds": holds, "placed": 10, "seconds": 1.0}


def test_within_tolerance_of_the_best_found_meets_it():
    assert judged(TALL, best(0.305))["meets_best"] is True
    assert judged(TALL, best(0.32))["meets_best"] is False  # 2 cm short of a taller tower
    assert judged(SHORT, best(0.195))["meets_best"] is True
    assert judged(SHORT, best(0.18))["meets_best"] is False  # 2 cm above a shorter one
    assert judged(TALL, best(0.32))["gap"] == 0.02


def test_a_plan_that_failed_in_simulation_never_meets_the_best():
    assert judged({**TALL, "verified": False}, best(0.29))["meets_best"] is False
    assert judged({**TALL, "measured": None, "verified": False}, best(0.29))["meets_best"] is False
    assert judged({"placed": 0}, best(0.29))["meets_best"] is False  # we found no plan, the simulator did


def test_no_yardstick_when_the_simulators_best_does_not_hold():
    assert judged(TALL, best(0.40, holds=False))["meets_best"] is None
    assert judged(TALL, {"status": "no-plan", "value": None, "holds": None})["meets_best"] is True
