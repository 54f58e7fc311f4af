"""Risk-aware search on a rule oracle with graded collapse probabilities: the plan-risk limit,
the safest plan when there is no objective, and a confidence bound of the objective -- each
equal to exhaustive enumeration (the bound and pruning stay admissible)."""

from __future__ import annotations

import random
from dataclasses import replace
from statistics import NormalDist

import pytest

from mogan_sym.planning.search import SearchProblem, search
from mogan_sym.planning.spec import task_from_dict
from mogan_sym.symbols.bilevel import replay
from tests.planning_helpers import RiskyRuleOracle, brute_force, every_plan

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
    return task, oracle, search(SearchProblem.of(task, oracle))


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
    full = search(SearchProblem.of(task, oracle))
    quick = search(SearchProblem.of(task, oracle, Budget(improve_seconds=1e-9, width=1)))
    assert full.status == "optimal" and quick.status == "best-within-budget"
    assert quick.stats.expanded < full.stats.expanded and quick.score <= full.score


def test_improve_expansions_ends_the_search_a_fixed_number_of_states_after_the_first_plan():
    from mogan_sym.planning.search import Budget

    rng = random.Random(5)
    task = task_from_dict({"objects": ["pole", "ring_12", "ring_9", "cup_10_5", "cup_7_5"]}, "risk.yaml")
    oracle = risky(task, rng)
    runs = [search(SearchProblem.of(task, oracle, Budget(improve_expansions=n, width=1))) for n in (1, 5, 5)]
    assert all(r.status == "best-within-budget" for r in runs)
    assert runs[1].stats.expanded - runs[0].stats.expanded == 4  # counted from the first plan, not the start
    assert runs[0].stats.expanded == runs[0].stats.first_plan_expanded + 1
    untimed = [replace(r.stats, seconds=0, oracle_seconds=0) for r in runs[1:]]
    assert untimed[0] == untimed[1]  # the machine's speed plays no part


def test_slack_returns_the_safest_plan_near_the_best_as_brute_force_does():
    # 60 random tasks, narrow and wide rounds; in two of them (36, 59) a search that stops at the
    # best score's bound instead of the window's misses the safer plan
    telling = 0
    for seed in range(60):
        rng = random.Random(100 + seed)
        objects = rng.sample(POOL, rng.randint(3, 6))
        slack = rng.choice([0.01, 0.03, 0.1])
        spec = {"objects": objects, "use_all": rng.random() < 0.3, "budget": {"width": rng.choice([1, 4, 64])},
                "objective": {rng.choice(["maximize", "minimize"]): "height", "slack": slack}}
        task, oracle, r = run(spec, lambda t, rng=rng: risky(t, rng))
        plans = every_plan(task, oracle)
        best = max(sc for _, sc in plans)
        safest = min(s.risk for s, sc in plans if sc >= best - slack - 1e-9)
        assert r.status == "optimal" and r.state.risk == pytest.approx(safest), seed
        assert task.goal.objective.score(r.state) >= best - slack - 1e-9
        telling += safest < min(s.risk for s, sc in plans if sc >= best - 1e-9) - 1e-9
    assert telling >= 10  # tasks where the best plan is not the safest near it


class NamedRisk(RiskyRuleOracle):
    """Collapse risk by the names of the object below and the one placed."""

    def _one(self, q):
        o = super()._one(q)
        p = self.risk.get((q.state.names[-1], q.name), 0.0) if q.state.size else 0.0
        return type(o)(o.e1, o.e2, o.hit, max(o.p_collapse, p), o.box)


def test_slack_trades_a_little_height_for_a_safer_plan():
    # rings stacked under the pole make 22 cm at risk 0.4; the pole on ring_12 alone 20 cm at
    # risk 0.3; on ring_9 alone 19 cm at no risk
    spec = {"objects": ["pole", "ring_12", "ring_9"], "use_all": False, "budget": {"width": 1}}
    risk = {("ring_12", "ring_9"): 0.4, ("ring_9", "ring_12"): 0.4, ("ring_12", "pole"): 0.3}

    def oracle_of(t):
        base = risky(t)
        return NamedRisk(base.sizes, base.kinds, risk, {})

    got = {}
    for slack in (0.0, 0.02, 0.03):
        _, _, r = run({**spec, "objective": {"maximize": "height", "slack": slack}}, oracle_of)
        got[slack] = (round(r.state.height, 3), round(r.state.risk, 3))
    assert got == {0.0: (0.22, 0.4), 0.02: (0.2, 0.3), 0.03: (0.19, 0.0)}


def test_slack_defaults_to_the_tolerance_and_a_target_has_none():
    objs = {"objects": ["ball_1", "cup_10_5"]}
    of = lambda objective: task_from_dict({**objs, "objective": objective}, "t").goal.objective.slack  # noqa: E731
    assert of({"maximize": "height"}) == 0.01 and of({"maximize": "height", "tolerance": 0.02}) == 0.02
    assert of({"minimize": "occluded"}) == 0.0 and of({"maximize": "height", "slack": 0.0}) == 0.0
    assert of({"target": "height", "value": 0.1}) == 0.0 and of({"closest": "height", "value": 0.1}) == 0.01


def test_a_bridge_whose_legs_may_be_uneven_is_not_the_safest():
    """With ``constraint_doubt`` and no objective the search returns the plan least likely to fail:
    a collapse, or legs that the prediction's spread may leave further apart than the tolerance. Legs of a cup (spread 1 cm)
    and an 8 cm cube 0.5 cm apart risk no collapse but miss the tolerance 38 % of the time; two 6 cm
    cubes risk a 5 % collapse and nothing else."""
    spec = {"mode": "nonlinear", "objects": ["cube_6_1", "cube_6_2", "cup_6_5", "cube_8_1"], "use_all": False,
            "constraints": [{"bridge": {"legs": ["left", "right"], "top": "center"}}], "constraint_doubt": True}

    def oracle_of(t):
        return risky(t, risk={("cube", "cube"): 0.05}, spread={"cup": 0.01})

    task, oracle, r = run(spec, oracle_of)
    goal = task.goal
    acts = {str(a): a for a in task.actions}
    bold = replay(task, oracle, [(n, acts[a]) for n, a in
                                 [("cube_8_1", "left/up"), ("cup_6_5", "right/up"), ("cube_6_1", "center/up")]])[-1]
    assert goal.accepts(bold) and bold.risk == 0.0
    (bridge,) = goal.constraints
    assert bridge.doubt(bold) == pytest.approx(1 - (NormalDist().cdf(0.5) - NormalDist().cdf(-1.5)), abs=1e-6)
    assert goal.failure_risk(bold) == pytest.approx(bridge.doubt(bold))
    assert r.status == "optimal" and r.state.risk == pytest.approx(0.05)
    assert goal.failure_risk(r.state) == pytest.approx(0.05) and r.score == pytest.approx(-0.05)
    # a certain oracle (no spread) has no doubt: the bold plan is as safe as it looks; nor has a
    # search that does not count it (the default)
    _, _, certain = run(spec, lambda t: risky(t, risk={("cube", "cube"): 0.05}))
    assert certain.state.risk == 0.0
    task, _, default = run({**spec, "constraint_doubt": False}, oracle_of)
    assert default.state.risk == 0.0 and task.goal.failure_risk(bold) == 0.0
    # with an objective, the least likely to fail within the slack (here every plan is within it)
    _, _, wide = run({**spec, "objective": {"maximize": "height", "slack": 0.5}}, oracle_of)
    assert wide.state.risk == pytest.approx(0.05) and task.goal.failure_risk(wide.state) == pytest.approx(0.05)


def test_a_plan_found_again_with_float_noise_in_its_risk_does_not_displace_the_first():
    """A learned model's float32 collapse probability for the same compound differs by ~1e-8 between
    batch compositions: such a difference is a tie (the incumbent stays), a real one is not."""
    from mogan_sym.planning.search import Choice

    first, again, safer = object(), object(), object()
    c = Choice(slack=0.01)
    c.offer(first, 0.42, 0.21021833)
    c.offer(again, 0.42, 0.21021832)
    assert c.chosen is first
    assert c.useless(0.42, 0.21021832)  # a branch no safer than the incumbent, up to the noise, cannot change it
    c.offer(safer, 0.42, 0.2)
    assert c.chosen is safer
