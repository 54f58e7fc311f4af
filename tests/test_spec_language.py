"""The spec language users asked for: quantities about named objects (``of:``), the number of
placed objects, position constraints (first, last, on, order) and ``closest``. On a rule oracle
every one is solved exactly (equal to exhaustive enumeration: the bounds stay admissible), named
objects are never merged with identical ones, and the shipped example sentences verify in PyBullet."""

from __future__ import annotations

import random
from pathlib import Path

import pytest

from mogan_sym.planning.search import SearchProblem, search
from mogan_sym.planning.spec import SpecError, load_spec, task_from_dict
from tests.planning_helpers import brute_force
from tests.test_risk import risky

ROOT = Path(__file__).resolve().parents[1]
POOL = ["pole", "ring_12", "ring_9", "cup_10_5", "cup_7_5", "ball_1", "ball_2", "cube", "cube_6_1", "cube_6_2"]


def run(spec: dict):
    task = task_from_dict(spec, "lang.yaml")
    oracle = risky(task)
    return task, oracle, search(SearchProblem.of(task, oracle))


def _random_goal(rng: random.Random, objects: list[str]) -> dict:
    a, b = rng.sample(objects, 2)
    objective = rng.choice([
        {"maximize": "height"}, {"closest": "height", "value": round(rng.uniform(0.05, 0.4), 3)},
        {"maximize": "visible"}, {"minimize": "hidden"}, {"maximize": "height", "of": a},
        {"minimize": "height", "of": a}, {"maximize": "visible", "of": [a, b]}, None])
    constraint = rng.choice([
        {"quantity": "hidden", "of": a, "min": 1}, {"quantity": "visible", "of": a, "min": 1},
        {"quantity": "placed", "min": 2, "max": 3}, {"first": a}, {"last": a}, {"on": [a, b]},
        {"order": [a, b]}, {"quantity": "height", "of": a, "max": 0.15}])
    spec = {"objects": objects, "use_all": rng.random() < 0.6, "constraints": [constraint]}
    if objective:
        spec["objective"] = objective
    return spec


@pytest.mark.parametrize("seed", range(40))
def test_new_quantities_and_constraints_equal_brute_force(seed):
    rng = random.Random(1000 + seed)
    spec = _random_goal(rng, rng.sample(POOL, rng.randint(3, 4)))
    try:
        task, oracle, r = run(spec)
    except SpecError as e:  # e.g. at most 3 placed when every object must be: refused before searching
        assert "is outside what these objects allow" in str(e), str(e)
        return
    best, _ = brute_force(task, oracle)
    if best is None:
        assert r.status == "no-plan", (spec, r.plan)
    else:
        assert r.status == "optimal" and r.score == pytest.approx(best), (spec, r.plan)
        assert task.goal.accepts(r.state)


def test_named_objects_are_not_merged_with_identical_ones():
    # cube_6_1 and cube_6_2 are the same kind: merged, the search would only ever place cube_6_1 first
    for c in ({"last": "cube_6_1"}, {"first": "cube_6_2"}, {"order": ["cube_6_2", "cube_6_1"]}):
        task, _, r = run({"objects": ["cube", "cube_6_1", "cube_6_2"], "objective": {"maximize": "height"},
                          "constraints": [c]})
        assert r.status == "optimal" and task.goal.accepts(r.state), c
    _, _, r = run({"objects": ["cube", "cube_6_1", "cube_6_2"], "constraints": [{"last": "cube_6_1"}]})
    assert r.state.names[-1] == "cube_6_1"


def test_closest_prefers_the_nearest_where_a_target_accepts_the_window():
    spec = {"objects": ["cube", "cup_10_5", "ring_12"]}
    _, _, near = run({**spec, "objective": {"closest": "height", "value": 0.13}})
    _, _, window = run({**spec, "objective": {"target": "height", "value": 0.13, "tolerance": 0.2}})
    heights = []
    task = task_from_dict({**spec, "objective": {"maximize": "height"}}, "x")
    _, states = brute_force(task_from_dict({**spec, "objective": {"closest": "height", "value": 0.13}}, "x"),
                            risky(task))
    heights = [abs(s.height - 0.13) for s in states]
    assert abs(near.state.height - 0.13) == pytest.approx(min(heights))
    assert window.score == 0.0  # every order within 20 cm is as good as any other to a target


def test_rings_never_hide_and_placed_counts():
    _, _, r = run({"objects": ["cup_10_5", "ball_1", "ring_12"], "objective": {"maximize": "height"},
                   "constraints": [{"first": "cup_10_5"}, {"quantity": "hidden", "of": "ball_1", "min": 1}]})
    assert r.status == "no-plan"  # only the ring is left to go over the ball in the cup: the camera sees through it
    _, _, r = run({"objects": ["cup_10_5", "ball_1", "cup_7_5"], "objective": {"maximize": "height"},
                   "constraints": [{"quantity": "hidden", "of": "ball_1", "min": 1}]})
    assert r.status == "optimal" and r.state.names.index("ball_1") < r.state.names.index("cup_7_5")
    _, _, r = run({"objects": ["cube", "ring_12", "ring_9", "pole"], "use_all": False,
                   "objective": {"maximize": "height"}, "constraints": [{"quantity": "placed", "max": 2}]})
    assert r.state.size == 2


@pytest.mark.parametrize("bad, key", [
    ({"objective": {"closest": "height"}}, "objective.value: closest needs a value"),
    ({"constraints": [{"first": "ball_9"}]}, "constraints[0].first.object: 'ball_9' is not one of the spec's objects"),
    ({"constraints": [{"on": ["cube", "cube"]}]}, "constraints[0].on.support: an object cannot rest on itself"),
    ({"constraints": [{"order": ["cube"]}]}, "constraints[0].order.objects: an order needs at least two objects"),
    ({"constraints": [{"quantity": "hidden", "of": "nobody", "min": 1}]}, "constraints[0].of: 'nobody' is not"),
    ({"objective": {"maximize": "height", "of": "nobody"}}, "objective.of: 'nobody' is not one of"),
])
def test_new_keys_refuse_mistakes_in_one_line(bad, key):
    with pytest.raises(SpecError) as e:
        task_from_dict({"objects": ["cube", "ring_12"], **bad}, "spec.yaml")
    assert str(e.value).startswith("spec.yaml: " + key), str(e.value)


@pytest.mark.parametrize("domain", ["hidden", "five", "cube_bottom"])
def test_example_sentences_solve_and_verify(domain):
    from mogan_sym.solve import solve, text

    report = solve(load_spec(ROOT / "domains" / f"{domain}.yaml"))
    assert report.verified, text(report)
    checks = report.verifications[0].constraints
    assert checks and all(c["holds"] for c in checks)
    if domain != "cube_bottom":
        assert all(c["measured"] is not None for c in checks)  # the measured quantity is shown
    assert "constraint " in text(report) and "holds" in text(report)


def test_on_is_read_unquoted(tmp_path):
    # YAML 1.1 reads a bare `on` (like yes / no / off) as a boolean: the key of the README's example
    spec = tmp_path / "on.yaml"
    spec.write_text("objects: [cup_7_5, cup_10_5, ball_1]\nuse_all: yes\nconstraints:\n  - {on: [cup_10_5, cup_7_5]}\n")
    task = load_spec(spec)
    (c,) = task.goal.constraints
    assert c.describe() == "cup_10_5 directly on cup_7_5" and task.goal.use_all is True


CUPS = ["cup_10_5", "cup_7_5"]


@pytest.mark.parametrize("seed", range(16))
def test_in_equals_brute_force(seed):
    rng = random.Random(2000 + seed)
    container = rng.choice(CUPS)
    inner = rng.choice([n for n in POOL if n in ("ball_1", "ball_2", "cup_7_5") and n != container])
    rest = rng.sample([n for n in POOL if n not in (container, inner)], rng.randint(1, 2))
    objective = rng.choice([{"maximize": "height"}, {"minimize": "height"}, {"maximize": "visible"}, None])
    spec = {"objects": [container, inner, *rest], "use_all": rng.random() < 0.6,
            "constraints": [{"in": [inner, container]}]}
    if objective:
        spec["objective"] = objective
    task, oracle, r = run(spec)
    best, _ = brute_force(task, oracle)
    if best is None:
        assert r.status == "no-plan", (spec, r.plan)
    else:
        assert r.status == "optimal" and r.score == pytest.approx(best), (spec, r.plan)
        assert task.goal.accepts(r.state)
        assert r.state.index(inner) > r.state.index(container)


IN_TASK = {"objects": ["cube", "cup_10_5", "ball_1"], "use_all": False, "objective": {"maximize": "height"},
           "constraints": [{"in": ["ball_1", "cup_10_5"]}]}


def test_in_reaches_unified_planning_and_the_pddl(tmp_path):
    from mogan_sym.solve import make_oracle, solve
    from mogan_sym.symbols.bilevel import replay
    from mogan_sym.symbols.domain import build
    from mogan_sym.symbols.effects import discover
    from tests.test_symbols import _fd

    task = task_from_dict(IN_TASK, "in.yaml")
    # the tallest plan without the constraint does not put the ball in the cup
    free = solve(task_from_dict({**IN_TASK, "constraints": []}, "free.yaml"), verify=False)
    assert not task.goal.constraints[0].holds(free.result.state)
    report = solve(task, verify=False, via_up=True)
    assert report.result.up_valid and task.goal.accepts(report.result.state)
    oracle = make_oracle(task)
    sp = build(discover(task, oracle))
    steps = sp.steps(_fd(sp.problem))
    assert task.goal.constraints[0].holds(replay(task, oracle, steps)[-1]), steps
