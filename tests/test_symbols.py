"""Symbols learned from an oracle: effect codes on hand-built physics, categories, the real PDDL
(read back by UP's PDDLReader, solved by Fast Downward, the plan verified in PyBullet), goals
that encode the constraints, and the bilevel planner against the direct search."""

from __future__ import annotations

import contextlib
import tempfile
from dataclasses import replace
from pathlib import Path

import pytest
import unified_planning.model as upm
from unified_planning.io import PDDLReader, PDDLWriter
from unified_planning.shortcuts import OneshotPlanner, get_environment

from mogan_sym.oracles.sim import SimOracle
from mogan_sym.planning.search import Budget, Choice, SearchProblem, search
from mogan_sym.planning.spec import load_spec, task_from_dict
from mogan_sym.solve import make_oracle, plan
from mogan_sym.symbols.bilevel import checked_domain, plan_bilevel, replay
from mogan_sym.symbols.domain import build, write_pddl
from mogan_sym.symbols.effects import GRID, discover
from mogan_sym.verify import execute

DOMAINS = sorted(p.resolve() for p in Path("domains").glob("*.yaml") if p.name != "inventory.yaml")
# Fast Downward's cheapest plan of the raw discovered symbols that PyBullet knocks over: its last placement
# (cup_10_5) is stable in the short contexts, and the full model predicts it to collapse (p = 0.99). The
# exported domain leaves out what the model refuted on the task's own proposals (checked_domain).
RAW_PLAN_COLLAPSES = {"hidden"}


def _code(ab, below: str, new: str) -> str:
    r = next(r for r in ab.records if r.kind == "bare" and r.context[0][0] == below and r.name == new)
    return r.summary.code


def test_effect_codes_from_the_simulator_on_hand_built_pairs():
    task = task_from_dict({"objects": ["cube", "cup_10_5", "ball_1", "pole", "ring_12"],
                           "objective": {"maximize": "height"}}, "pairs.yaml")
    ab = discover(task, SimOracle(task.inventory, task.objects, seed=task.seed))
    assert _code(ab, "cup_10_5", "ball_1") == "r0e1c0"  # a ball drops into a cup: the top stays
    assert _code(ab, "pole", "ring_12") == "r0e1c0"  # a ring passes over the pole
    assert _code(ab, "ball_1", "cube").endswith("c1")  # a cube on a ball topples
    stack = next(r for r in ab.records if r.kind == "bare" and r.context[0][0] == "cube" and r.name == "cup_10_5")
    assert stack.summary.code == "r1e0c0"
    assert stack.summary.rise * GRID == pytest.approx(task.info.sizes["cup_10_5"].height, abs=0.006)
    assert len(set(ab.category.values())) == 5  # five objects that behave differently


def test_identical_objects_share_a_category_until_the_goal_names_one():
    spec = {"objects": ["cube", "cup_10_5", "ball_1", "ball_2"], "objective": {"maximize": "height"}}
    task = task_from_dict(spec, "same.yaml")
    oracle = make_oracle(task)
    ab = discover(task, oracle)
    assert ab.category["ball_1"] == ab.category["ball_2"] != ab.category["cube"]
    named = task_from_dict({**spec, "constraints": [{"last": "ball_1"}]}, "named.yaml")
    ab = discover(named, make_oracle(named))
    assert ab.category["ball_1"] != ab.category["ball_2"]


def _fd(problem):
    """Fast Downward's cheapest plan (A* with LM-cut) through unified-planning (in a folder of its
    own: the driver writes output.sas into the working directory)."""
    get_environment().credits_stream = None
    with tempfile.TemporaryDirectory() as scratch, contextlib.chdir(scratch):
        with OneshotPlanner(name="fast-downward-opt") as planner:
            return planner.solve(problem).plan


@pytest.mark.parametrize("path", DOMAINS, ids=lambda p: p.stem)
def test_every_shipped_domain_exports_a_real_pddl_that_fast_downward_solves(path, tmp_path):
    task = load_spec(path)
    oracle = make_oracle(task)
    sp = checked_domain(task, oracle)  # what solve.py --pddl writes
    assert sp.removed or path.stem not in RAW_PLAN_COLLAPSES  # the model refutes the raw plan that collapses
    domain, problem = write_pddl(sp, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["domain.pddl", "problem.pddl"]
    text = domain.read_text()
    assert ":action-costs" in text and "(:functions" in text and text.count("(total-cost)") >= 1
    assert "number" not in text.split("(:functions")[1].split(")")[0]  # no numeric fluent but the cost
    back = PDDLReader().parse_problem(str(domain), str(problem))
    assert {o.name for o in back.all_objects} >= set(task.objects)
    plan_ = _fd(back)
    assert plan_ is not None
    steps = sp.steps(plan_)
    names = [n for n, _ in steps]
    assert len(names) == len(set(names)) and (len(names) == len(task.objects) or not task.goal.use_all)
    v = execute(task, replay(task, oracle, steps)[-1], seed=task.verify_seeds[0])
    assert v.goal_met, f"{path.stem}: Fast Downward's plan {names} in PyBullet: {v.violated}"


def test_a_built_problem_derives_its_kind_once_and_writes_the_same_pddl(monkeypatch):
    task = task_from_dict({"objects": ["cube", "cup_10_5", "ball_1", "ring_12", "pole"], "use_all": False,
                           "objective": {"maximize": "height"}}, "sealed.yaml")
    sp = build(discover(task, make_oracle(task)))
    plain = sp.problem.clone()  # UP's own Problem: derives everything afresh
    assert type(plain) is upm.Problem
    assert sp.problem.kind == plain.kind
    assert sp.problem.get_static_fluents() == plain.get_static_fluents()
    assert sp.problem.get_unused_fluents() == plain.get_unused_fluents()
    derived = []
    factory = upm.Problem._kind_factory
    monkeypatch.setattr(upm.Problem, "_kind_factory", lambda self: derived.append(self) or factory(self))
    sealed, fresh = PDDLWriter(sp.problem), PDDLWriter(plain)
    assert sealed.get_domain() == fresh.get_domain() and sealed.get_problem() == fresh.get_problem()
    assert derived and all(p is plain for p in derived)  # the writer asked the plain problem, never the built one


def _fd_order(spec: dict) -> list[str]:
    task = task_from_dict(spec, "c.yaml")
    sp = build(discover(task, make_oracle(task)))
    return [n for n, _ in sp.steps(_fd(sp.problem))]


def test_the_goal_encodes_position_and_count_constraints():
    base = {"objects": ["cube", "cup_10_5", "cup_7_5", "ring_12", "ball_1", "ball_2"], "use_all": False,
            "objective": {"maximize": "height"}}
    free = _fd_order(base)  # the cheapest plan without constraints; each constraint below contradicts it
    first = next(n for n in base["objects"] if n != free[0] and n != "ball_2")
    names = _fd_order({**base, "constraints": [{"first": first}, {"last": "ball_2"},
                                               {"quantity": "placed", "min": 4, "max": 4}]})
    assert names[0] == first and names[-1] == "ball_2" and len(names) == 4
    three = {"objects": ["cube", "cup_10_5", "ring_12"], "objective": {"maximize": "height"}}
    wanted = _fd_order(three)[::-1]
    assert _fd_order({**three, "constraints": [{"order": wanted}]}) == wanted


@pytest.mark.parametrize("name", ["tallest", "shortest", "occluded", "height", "five", "hidden"])
def test_bilevel_plans_as_well_as_the_search(name):
    task = load_spec(f"domains/{name}.yaml")
    oracle = make_oracle(task)
    direct, bilevel = plan(task, oracle), plan_bilevel(task, oracle)
    assert bilevel.planner["proposals"] >= 1 and bilevel.planner["level"] in ("symbolic", "refined")
    # both choose the least risky plan within the objective's slack of the best; identical objects
    # (ball_1, ball_2), which the search merges, differ in the oracle by perception noise only
    slack = task.goal.objective.slack
    assert bilevel.score == pytest.approx(direct.score, abs=slack + 1e-6)
    assert bilevel.state.risk <= direct.state.risk + 1e-3
    assert bilevel.stats.seconds >= bilevel.planner["symbolic_seconds"] > 0


def test_without_a_held_proposal_the_search_alone_plans():
    task = load_spec("domains/tallest.yaml")
    oracle = make_oracle(task)
    r = plan_bilevel(task, oracle, proposals=0)
    assert r.planner["level"] == "search" and r.planner["proposals"] == 0
    assert r.state is not None and r.score == pytest.approx(plan(task, oracle).score, abs=1e-9)


def test_without_a_held_proposal_the_first_plan_is_refined_for_the_refinement_budget_only():
    """The fallback dives for a first plan and refines it for refine_seconds only, instead of spending the whole
    budget on proving it optimal (12 objects: 20 s); beyond six objects by the hill climb, and with more time asked
    for, by the search after it, which here proves the plan optimal."""
    task = task_from_dict({"task": "tallest8", "objects": ["pole", "ring_12", "ring_9", "ring_8", "cup_10_5", "cup_7_5",
                                                          "ball_1", "cube"],
                           "objective": {"maximize": "height"}}, "test")  # the proof opens thousands of states
    oracle = make_oracle(task)
    quick = plan_bilevel(task, oracle, proposals=0, refine_seconds=0.0)
    assert quick.planner["level"] == "search" and quick.status == "best-within-budget"
    assert quick.stats.first_plan_expanded is not None and quick.state is not None
    full = plan_bilevel(task, oracle, proposals=0, refine_seconds=60.0)  # room for the proof
    assert full.status == "optimal" and full.stats.expanded > 10 * quick.stats.expanded
    assert full.planner["local"]["local_optimum"] and full.stats.first_plan_expanded == quick.stats.first_plan_expanded


def test_beyond_six_objects_fast_downward_proposes_only_when_asked():
    """Twelve objects: by default no proposal, whether every object must be placed or not (the dive finds the
    plan, and the symbols are not even discovered); asked for ``proposals=4`` where all must be placed, the model
    refutes Fast Downward's plan and the plans it proposes after each ban (four refuted); asked for one with
    ``use_all: false``, it holds."""
    objects = ["ball_1", "ball_4", "ball_5", "cube", "cup_10_5", "cup_6_5", "pole", "ring_10_5", "ring_12", "ring_8",
               "ring_9", "ring_9_7"]
    raw = {"task": "all12", "objects": objects, "objective": {"maximize": "height"}, "budget": {"seconds": 8}}
    task = task_from_dict(raw, "test")
    oracle = make_oracle(task)
    some = task_from_dict({**raw, "use_all": False}, "test")
    for t, budget in ((task, replace(task.budget, expansions=1)), (some, some.budget)):  # (a dive of all 12 is slow)
        none = plan_bilevel(t, oracle, budget=budget, refine_seconds=0.0)
        assert none.planner["proposals"] == 0 and none.planner["level"] == "search"
        assert none.planner["categories"] is None
    assert none.state is not None
    # four Fast Downward calls need their share of the budget even on a loaded machine (the count is what is tested)
    four = plan_bilevel(task, oracle, budget=replace(task.budget, seconds=30.0), proposals=4, refine_seconds=0.0)
    assert four.planner["proposals"] == 4 and len(four.planner["banned"]) == 4 and four.planner["level"] == "search"
    once = plan_bilevel(some, oracle, proposals=1, refine_seconds=0.0)
    assert once.planner["proposals"] == 1 and once.planner["level"] in ("symbolic", "refined")


def test_beyond_six_objects_the_written_pddl_is_checked_on_the_tasks_own_proposals(tmp_path, monkeypatch):
    """Eight objects, ``use_all: false``: the bilevel plan proposes nothing, so ``solve(pddl_dir=...)`` leaves the
    model's check of the written domain to checked_domain, which proposes and checks itself (had it been handed
    the plan's empty bans, the written file would hold operators nothing checked)."""
    import mogan_sym.symbols.bilevel as bilevel
    from mogan_sym.solve import solve

    checks: list[int] = []
    real = bilevel.checked_proposal

    def counted(*args, **kwargs):
        found = real(*args, **kwargs)
        checks.append(found.info["proposals"])
        return found

    monkeypatch.setattr(bilevel, "checked_proposal", counted)
    task = task_from_dict({"task": "tallest8", "objects": ["ball_1", "ball_4", "cube", "cup_10_5", "cup_6_5", "pole",
                                                           "ring_12", "ring_9_7"],
                           "objective": {"maximize": "height"}, "use_all": False}, "test")
    report = solve(task, verify=False, planner="bilevel", pddl_dir=tmp_path / "pddl")
    assert report.result.planner["proposals"] == 0 and report.result.state is not None
    assert checks and checks[0] >= 1  # checked_domain's own proposals, the only call
    assert sorted(p.name for p in (tmp_path / "pddl").iterdir()) == ["domain.pddl", "problem.pddl"]


def test_beyond_six_objects_the_default_refinement_is_a_budget_in_rounds():
    """All 15 objects of the linear set, the tallest tower of any of them (its climb needs more than four rounds to
    its local optimum): by default the dive's plan is climbed for ``Settings.climb_rounds`` rounds, so two runs give
    the same plan; unbounded, the climb goes on."""
    from mogan_sym.evaluation.bench_bilevel import linear_objects
    from mogan_sym.settings import overridden, settings

    objects = sorted(linear_objects())
    task = task_from_dict({"task": "tallest15", "objects": objects, "objective": {"maximize": "height"},
                           "use_all": False}, "test")
    oracle = make_oracle(task)
    first, again = plan(task, oracle, "auto"), plan(task, make_oracle(task), "auto")  # (again: nothing cached)
    assert first.planner is not None and first.planner["proposals"] == 0
    how = first.planner["local"]
    assert how["rounds"] == settings().climb_rounds == 4 and not how["local_optimum"] and how["improved"] == 4
    assert (first.state.names, first.state.actions) == (again.state.names, again.state.actions)
    assert again.planner["local"]["predictions"] == how["predictions"]
    with overridden(climb_rounds=None):
        longer = plan(task, oracle, "auto")
    assert longer.planner["local"]["rounds"] > 4 and longer.planner["local"]["local_optimum"]


def test_beyond_six_objects_the_dives_plan_is_refined_by_the_hill_climb():
    """Twelve objects, all placed, no proposal: the dive's first plan is refined by the plan-space hill climb
    (planning/improve.py) to a local optimum, which the search's own choice prefers to the dive's plan; the search
    graph marks the climbed plan as the chosen branch."""
    objects = ["ball_1", "ball_4", "ball_5", "cube", "cup_10_5", "cup_6_5", "pole", "ring_10_5", "ring_12", "ring_8",
               "ring_9", "ring_9_7"]
    task = task_from_dict({"task": "all12", "objects": objects, "objective": {"maximize": "height"},
                           "budget": {"seconds": 20}}, "test")
    oracle = make_oracle(task)
    dive = plan_bilevel(task, oracle, refine_seconds=0.0)  # no time to refine: the dive's plan
    climbed = plan_bilevel(task, oracle, refine_seconds=10.0)
    how = climbed.planner["local"]
    assert how["local_optimum"] and how["improved"] >= 1 and how["neighbours"] > 100
    choice = Choice(task.goal.objective.slack)
    choice.offer(dive.state, dive.score, task.goal.failure_risk(dive.state))
    choice.offer(climbed.state, climbed.score, task.goal.failure_risk(climbed.state))
    assert choice.chosen is climbed.state and climbed.state.size == 12 and task.goal.accepts(climbed.state)
    chosen = [n for n, d in climbed.graph.nodes(data=True) if d["chosen"]]
    assert max(climbed.graph.nodes[n]["size"] for n in chosen) == 12
    leaf = max(chosen, key=lambda n: climbed.graph.nodes[n]["size"])
    assert climbed.graph.nodes[leaf]["plan"].split() == [f"{n}@{a}" for n, a in zip(climbed.state.names,
                                                                                     climbed.state.actions)]


def test_an_incumbent_prunes_the_search_and_is_kept_when_nothing_beats_it():
    task = load_spec("domains/tallest.yaml")
    oracle = make_oracle(task)
    best = plan(task, oracle)
    again = search(SearchProblem.of(task, oracle), incumbent=best.state)
    assert again.state is best.state and again.status == "optimal"
    assert again.stats.generated < best.stats.generated
    frozen = search(SearchProblem.of(task, oracle, Budget(expansions=0)),
                    incumbent=best.state)
    assert frozen.state is best.state and frozen.status == "best-within-budget"


def test_solve_script_plans_bilevel_and_writes_the_pddl(tmp_path):
    import json
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "scripts/solve.py", "domains/shortest.yaml", "--planner", "bilevel",
                          "--pddl", str(tmp_path / "pddl"), "--json"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    assert report["planner"]["level"] in ("symbolic", "refined") and report["verified"]["success"]
    assert sorted(p.name for p in (tmp_path / "pddl").iterdir()) == ["domain.pddl", "problem.pddl"]
    assert f"wrote {tmp_path / 'pddl' / 'domain.pddl'}" in out.stderr

