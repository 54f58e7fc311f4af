"""Risk-aware search on a rule oracle with graded collapse probabilities: the plan-risk limit,
the safest plan when there is no objective, and a confidence bound of the objective -- each
equal to exhaustive enumeration (the bound and pruning stay admissible)."""

from __future__ import annotations

import random
import pytest

from mogan_sym.planning.search import search
from mogan_sym.planning.spec import task_from_dict
from tests.planning_helpers import RiskyRuleOracle, brute_force

POOL = ["pole", "ring_12", "ring_9", "cup_10_5", "cup_7_5", "ball_1", "cube"]
KINDS = ("pole", "ring", "cup", "ball", "cube")


def risky(task, rng: random.Random | None = None, risk=None, spread=None) -> RiskyRuleOracle:
    sizes = {n: (task.info.sizes[n].height, task.info.sizes[n].width) for n in task.objects}
    kinds = {n: task.inventory.instance(n).kind for n in task.objects}
    if rng is not None:
        risk = {(a, b): rng.choice([0.0, 0.02, 0.1, 0.3]) for a in KINDS for b in KINDS}
        spread = {k: rng.choice([0.0, 0.005, 0.02]) for k in KINDS}
    return RiskyRuleOracle(sizes, kinds, risk or {}, spread or {})


def run(spec: dict, oracle_of):
    task = task_from_dict(spec, "risk.yaml")
    oracle = oracle_of(task)
    return task, oracle, search(task.root(), task.goal, oracle, task.actions, task.info.identity, task.budget)


@pytest.mark.parametrize("seed", range(10))
def test_risk_aware_search_equals_brute_force(seed):
    rng = random.Random(seed)
    objects = rng.sample(POOL, rng.randint(2, 4))
    objective = rng.choice([None, {"maximize": "height", "confidence": 0.9}, {"minimize": "height", "confidence": 0.95},
                            {"maximize": "height"}])
    spec = {"objects": objects, "use_all": rng.random() < 0.7, "max_plan_risk": rng.choice([1.0, 0.25, 0.1])}
    if objective:
        spec["objective"] = objective
    task, oracle, r = run(spec, lambda t: risky(t, rng))
    best, _ = brute_force(task, oracle)
    if best is None:
        assert r.status == "no-plan"
    else:
        assert r.status == "optimal" and r.score == pytest.approx(best)
        assert r.state.risk <= task.goal.max_plan_risk + 1e-9


def test_no_objective_gives_the_safest_plan_not_the_first():
    # a ring on the cube risks 0.3, the cube on the ring 0.01: the safe order is ring, cube
    spec = {"objects": ["cube", "ring_12"]}
    risk = {("cube", "ring"): 0.3, ("ring", "cube"): 0.01}
    _, _, r = run(spec, lambda t: risky(t, risk=risk))
    assert r.state.names == ("ring_12", "cube") and r.state.risk == pytest.approx(0.01)
    assert r.score == pytest.approx(-0.01)


def test_plan_risk_limit_cuts_bold_plans_and_says_so():
    # the tallest order puts the cube on the ball (a ball on the cube rolls off), at risk 0.4
    risk = {("ball", "cube"): 0.4}
    spec = {"objects": ["cube", "ball_1"], "objective": {"maximize": "height"}}
    _, _, bold = run(spec, lambda t: risky(t, risk=risk))
    assert bold.state.names == ("ball_1", "cube") and bold.state.risk == pytest.approx(0.4)
    _, _, safe = run({**spec, "max_plan_risk": 0.3}, lambda t: risky(t, risk=risk))
    assert safe.status == "no-plan" and "max_plan_risk" in safe.reason and safe.stats.cut_risk > 0
    _, _, part = run({**spec, "max_plan_risk": 0.3, "use_all": False}, lambda t: risky(t, risk=risk))
    assert part.state.size == 1 and part.state.risk == 0.0


def test_confidence_prefers_a_certain_height_to_a_doubtful_taller_one():
    # the pole alone is 17 cm for sure; on or under the cup it makes 27 cm, give or take 5 cm
    spec = {"objects": ["cup_10_5", "pole"], "use_all": False, "objective": {"maximize": "height"}}
    spread = {"pole": 0.05, "cup": 0.05}
    _, _, mean = run(spec, lambda t: risky(t, spread=spread))
    assert mean.state.size == 2
    task, _, conf = run({**spec, "objective": {"maximize": "height", "confidence": 0.99}},
                        lambda t: risky(t, spread=spread))
    assert conf.state.names == ("pole",)
    assert conf.score == pytest.approx(0.17) and task.goal.objective.score(mean.state) < 0.17


def test_improve_seconds_ends_the_search_soon_after_the_first_plan():
    from mogan_sym.planning.search import Budget

    rng = random.Random(5)
    spec = {"objects": ["pole", "ring_12", "ring_9", "cup_10_5", "cup_7_5"]}
    task = task_from_dict(spec, "risk.yaml")
    oracle = risky(task, rng)
    full = search(task.root(), task.goal, oracle, task.actions, task.info.identity, task.budget)
    quick = search(task.root(), task.goal, oracle, task.actions, task.info.identity,
                   Budget(improve_seconds=1e-9, width=1))
    assert full.status == "optimal" and quick.status == "best-within-budget"
    assert quick.stats.expanded < full.stats.expanded and quick.score <= full.score
