"""The search, goals and predicates on a hand-made rule oracle (fast, exact)."""

from __future__ import annotations

import random
from dataclasses import replace

import pytest

from mogan_sym.planning import predicates as pr
from mogan_sym.planning.oracle import Oracle
from mogan_sym.planning.search import Budget, SearchProblem, search
from mogan_sym.planning.spec import task_from_dict
from tests.planning_helpers import RuleOracle, brute_force


def rule_oracle(task):
    sizes = {n: (task.info.sizes[n].height, task.info.sizes[n].width) for n in task.objects}
    kinds = {n: task.inventory.instance(n).kind for n in task.objects}
    return RuleOracle(sizes, kinds)


def run(spec: dict, budget: Budget | None = None):
    task = task_from_dict(spec, "test.yaml")
    if budget is not None:
        task = replace(task, budget=budget)
    oracle = rule_oracle(task)
    return task, oracle, search(SearchProblem.of(task, oracle))


def test_tallest_stacks_rings_under_the_pole_and_shortest_passes_them_over():
    _, _, tall = run({"objects": ["pole", "ring_9", "ring_12"], "objective": {"maximize": "height"}})
    assert tall.status == "optimal" and tall.state.names[-1] == "pole"
    assert tall.state.height == pytest.approx(0.17 + 0.03 + 0.02)
    _, _, short = run({"objects": ["pole", "ring_9", "ring_12"], "objective": {"minimize": "height"}})
    assert short.state.names[0] == "pole" and short.state.height == pytest.approx(0.17)
    s = short.state
    assert [pr.occluding(s, j) for j in range(1, 3)] == [True, True]


def test_collapsing_branches_are_cut_and_no_plan_says_why():
    task, _, r = run({"objects": ["ball_1", "ball_2", "cube"], "objective": {"maximize": "height"}})
    assert r.status == "no-plan" and r.state is None
    assert "collapse" in r.reason and r.stats.cut_collapse > 0
    assert r.graph.number_of_nodes() == r.stats.generated + 1


def test_occluded_puts_the_ball_inside_the_cup():
    _, _, r = run({"objects": ["cup_10_5", "ball_1"], "objective": {"maximize": "occluded"}})
    s = r.state
    assert s.names == ("cup_10_5", "ball_1") and pr.inserted(s, 1, 0) and r.score == 1


def test_identical_objects_in_swapped_order_are_one_state():
    task, _, r = run({"objects": ["cup_10_5", "cup_7_5", "ball_1", "ball_2"], "objective": {"maximize": "height"}})
    exhaustive = 4 + 4 * 3 + 4 * 3 * 2 + 4 * 3 * 2 * 1
    assert r.stats.generated < exhaustive
    keys = [d["plan"] for _, d in r.graph.nodes(data=True)]
    assert not any("ball_2" in k and "ball_1" not in k for k in keys)  # ball_2 never stands in for ball_1


@pytest.mark.parametrize("seed", range(12))
def test_branch_and_bound_is_optimal_against_brute_force(seed):
    rng = random.Random(seed)
    pool = ["pole", "ring_12", "ring_9", "ring_8", "cup_10_5", "cup_7_5", "cup_6_5", "ball_1", "ball_2", "cube"]
    objects = rng.sample(pool, rng.randint(2, 5))
    objective = rng.choice([{"maximize": "height"}, {"minimize": "height"}, {"maximize": "occluded"},
                            {"maximize": "occluding"}, {"maximize": "distance", "between": objects[:2]}])
    spec = {"objects": objects, "objective": objective, "use_all": rng.random() < 0.7}
    task, oracle, r = run(spec)
    best, _ = brute_force(task, oracle)
    if best is None:
        assert r.status == "no-plan"
    else:
        assert r.status == "optimal" and r.score == pytest.approx(best)
        assert task.goal.accepts(r.state)


@pytest.mark.parametrize("seed", range(12))
def test_a_dive_keeps_the_optimum(seed):
    rng = random.Random(seed)
    pool = ["pole", "ring_12", "ring_9", "ring_8", "cup_10_5", "cup_7_5", "cup_6_5", "ball_1", "ball_2", "cube"]
    objects = rng.sample(pool, rng.randint(2, 6))
    objective = rng.choice([{"maximize": "height"}, {"minimize": "height"}, {"maximize": "occluded"}])
    spec = {"objects": objects, "objective": objective, "use_all": rng.random() < 0.7}
    _, _, r = run(spec)
    _, _, d = run({**spec, "budget": {"dive": True}})
    assert d.status == r.status and d.score == pytest.approx(r.score)


def test_a_dive_has_a_plan_where_best_bound_first_has_none_yet():
    """Best bound first opens ~7,700 states of this tallest task before its first plan (the optimum); a dive
    finds one in 8 (one object a step), then proves the same optimum."""
    spec = {"objects": ["pole", "ring_12", "ring_9", "ring_8", "cup_10_5", "cup_7_5", "ball_1", "cube"],
            "objective": {"maximize": "height"}, "budget": {"expansions": 200, "width": 1}}
    _, _, r = run(spec)
    assert r.status == "no-plan"
    task, _, d = run({**spec, "budget": {**spec["budget"], "dive": True}})
    assert d.status == "best-within-budget" and d.stats.first_plan_expanded <= 10 and d.state.size == 8
    assert task.goal.accepts(d.state)
    _, _, full = run({**spec, "budget": {"width": 1, "dive": True}})
    _, _, best = run({**spec, "budget": {"width": 1}})
    # the dive's first plan is already of the optimum's height here (0.57 m; a later plan scoring 1e-16 more is a tie)
    assert full.status == best.status == "optimal" and full.score == pytest.approx(best.score)
    assert full.score >= d.score - 1e-9


def test_a_dive_places_the_hard_objects_first():
    """Two balls and one cup among ten objects, all to be placed: under the rules a ball stands only on the table
    or in the cup, so the cup must come right before the balls. Deepest-then-highest-bound kept the balls for
    last, behind whatever it had put on the cup, and tried 1,966 states before its first plan; learning that
    the balls are the placements that get cut, the dive places them as soon as it can and finds a plan with one
    state a step (10). (That a dive keeps the optimum: the test above.)"""
    spec = {"objects": ["ring_10_5", "ring_9_7", "cube", "ring_8", "ring_9", "pole", "cup_7_5", "ball_2", "ring_12",
                        "ball_3"], "objective": {"maximize": "height"},
            "budget": {"width": 1, "dive": True, "improve_expansions": 1}}
    task, _, d = run(spec)
    assert d.stats.first_plan_expanded <= 12 and d.state.size == 10 and task.goal.accepts(d.state)


@pytest.mark.parametrize("seed", range(6))
def test_a_cap_on_the_objects_placed_tightens_the_height_bound_and_keeps_it_admissible(seed, monkeypatch):
    """"Exactly k of these" (domains/five.yaml): the bound adds the largest rises of the k - placed objects that
    may still come, not of all left; still the brute-force optimum, with fewer states opened."""
    rng = random.Random(100 + seed)
    pool = ["pole", "ring_12", "ring_9", "ring_8", "cup_10_5", "cup_7_5", "cup_6_5", "ball_1", "cube"]
    objects = rng.sample(pool, 5)
    spec = {"objects": objects, "objective": {"maximize": "height"}, "use_all": False,
            "constraints": [{"quantity": "placed", "min": 3, "max": 3}]}
    task, oracle, r = run(spec)
    best, _ = brute_force(task, oracle)
    assert r.status == "optimal" and r.score == pytest.approx(best) and r.state.size == 3
    reach = task.goal.reach(True)
    assert reach.most == 3
    root = task.root()
    rises = sorted((reach.rise[n] for n in objects), reverse=True)
    assert task.goal.objective.bound(root, reach) == pytest.approx(sum(rises[:3]))
    monkeypatch.setattr(type(task.goal), "reach", lambda goal, exact: goal.info.reach(exact))  # no cap
    loose = search(SearchProblem.of(task, rule_oracle(task), root=root))
    assert loose.score == pytest.approx(best) and loose.stats.expanded > r.stats.expanded


def test_target_height_accepts_the_first_plan_within_tolerance():
    _, _, r = run({"objects": ["pole", "ring_9"], "objective": {"target": "height", "value": 0.17, "tolerance": 0.005}})
    assert r.status == "optimal" and r.state.height == pytest.approx(0.17)
    _, _, r = run({"objects": ["pole", "ring_9"], "objective": {"target": "height", "value": 0.18, "tolerance": 0.001}})
    assert r.status == "no-plan" and "height = 0.18" in r.reason


def test_use_all_false_lets_one_object_be_the_shortest():
    _, _, r = run({"objects": ["pole", "ring_9", "cube"], "use_all": False, "objective": {"minimize": "height"}})
    assert r.state.names == ("ring_9",)


def test_budget_gives_an_honest_status():
    spec = {"objects": ["pole", "ring_12", "ring_9", "ring_8", "cube"], "objective": {"maximize": "height"}}
    _, _, r = run(spec, Budget(expansions=3, seconds=60, width=1))
    assert r.status in ("best-within-budget", "no-plan")
    assert r.stats.expanded <= 3 and ("budget" in r.reason)


def test_quantity_constraint_prunes_and_holds():
    spec = {"objects": ["pole", "ring_9", "cube"], "objective": {"maximize": "height"},
            "constraints": [{"quantity": "occluding", "min": 1}]}
    _, _, r = run(spec)
    assert any(pr.occluding(r.state, j) for j in range(1, 3))
    assert r.state.names.index("pole") < r.state.names.index("ring_9")


def test_bridge_constraint_finds_legs_and_a_top():
    spec = {"mode": "nonlinear", "objects": ["cube_8_1", "cube_8_2", "cube"],
            "constraints": [{"bridge": {"legs": ["left", "right"], "top": "center"}}]}
    task, _, r = run(spec)
    s = r.state
    assert r.status == "optimal" and s.actions[-1].slot.name == "center" and s.names[-1] == "cube"
    assert {a.slot.name for a in s.actions[:2]} == {"left", "right"}
    assert pr.bridge_tops(s, ("left", "right"), "center", 0.01) == [2]


def test_readme_example_goal_type_plugs_in():
    from mogan_sym.planning import QUANTITIES, Quantity, register_quantity

    shipped = QUANTITIES.pop("resting", None)  # domains/resting.yaml's plugin, if a test loaded it before

    @register_quantity
    class RestingPairs(Quantity):
        name, unit = "resting", "objects"

        def value(self, s):
            return float(sum(pr.resting_on(s, j, j - 1) for j in range(1, s.size)))

        def bounds(self, s, reach):
            v = self.value(s)
            return v, v + len(s.left)

    try:
        _, _, r = run({"objects": ["cube", "cube_8_1", "cube_6_1"], "objective": {"maximize": "resting"}})
        assert r.status == "optimal" and r.score == 2
    finally:
        QUANTITIES.pop("resting")
        if shipped is not None:
            QUANTITIES["resting"] = shipped


def test_the_time_budget_holds_inside_a_round_for_a_slow_oracle():
    import time

    from mogan_sym.planning.search import Budget

    class Slow(Oracle):
        name, chunk = "slow", 2

        def __init__(self, inner):
            self.inner = inner

        def predict(self, queries):
            time.sleep(0.05 * len(queries))
            return self.inner.predict(queries)

    task = task_from_dict({"objects": ["pole", "ring_12", "ring_9", "cup_10_5", "cup_7_5"],
                           "objective": {"maximize": "height"}}, "t.yaml")
    t0 = time.perf_counter()
    r = search(SearchProblem.of(task, Slow(rule_oracle(task)), Budget(seconds=0.3, width=64)))
    assert time.perf_counter() - t0 < 0.3 + 0.2  # one chunk past the budget at most
    assert r.status in ("best-within-budget", "no-plan") and r.stats.oracle_calls > 1


def test_progress_is_reported_every_round():
    calls = []
    task = task_from_dict({"objects": ["pole", "ring_12", "ring_9", "cup_10_5"], "objective": {"maximize": "height"},
                           "budget": {"width": 2}}, "progress.yaml")
    oracle = rule_oracle(task)
    r = search(SearchProblem.of(task, oracle),
               progress=lambda stats, best: calls.append((stats.expanded, best)))
    assert len(calls) >= 3 and [c[0] for c in calls] == sorted(c[0] for c in calls)
    assert calls[0][1] is None and calls[-1][1] == pytest.approx(r.score)


def test_bridge_heuristic_steers_an_oracle_without_risks(monkeypatch):
    # every placement is safe under the rule oracle (as under the simulator): only the legs' evenness
    # tells equally safe branches apart
    spec = {"mode": "nonlinear", "objects": ["cube_6_1", "cube_8_1", "cube_8_2", "cube_6_2", "cube"],
            "actions": {"orientations": ["up"]}, "constraints": [{"bridge": {}}], "budget": {"width": 2}}
    task = task_from_dict(spec, "bridge.yaml")
    steered = search(SearchProblem.of(task, rule_oracle(task)))
    assert steered.status == "optimal" and task.goal.accepts(steered.state)
    from mogan_sym.planning.goals import Bridge

    monkeypatch.setattr(Bridge, "distance", lambda self, s: 0.0)
    blind = search(SearchProblem.of(task, rule_oracle(task)))
    assert blind.status == "optimal"
    assert steered.stats.expanded * 3 < blind.stats.expanded, (steered.stats.expanded, blind.stats.expanded)
