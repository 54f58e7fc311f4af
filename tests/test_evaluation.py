"""The plan-success protocol's pieces: enumeration, the robust optimum, the judge, the table."""

from __future__ import annotations

import pytest

from mogan_sym.evaluation.plan_protocol import (
    VERIFY_SEEDS,
    ObjectSet,
    _enumerate_job,
    best_order,
    enumerate_set,
    judged,
    optimum,
    plan_state,
    task_specs,
    tolerance,
)
from mogan_sym.evaluation.plan_report import plan_rows
from mogan_sym.evaluation.plan_runs import OPTIMUM, PlanRun, json_results, pooled, run_plans
from mogan_sym.inventory import load_inventory
from mogan_sym.planning.spec import task_from_dict


def test_enumeration_finds_every_standing_order():
    fin, placements = enumerate_set(load_inventory(), ("pole", "ring_9"), seed=0)
    heights = sorted(round(s.height, 2) for s in fin)
    assert heights == [0.17, 0.19] and placements == 4  # ring over the pole, or the pole on the ring


def test_cube_on_ball_is_no_standing_order():
    orders, _ = _enumerate_job(("ball_1", "cube"), 0)
    assert [[s.names for s in o][0] for o in orders] == [("cube", "ball_1")]


def test_optimum_judge_and_tolerances():
    orders, _ = _enumerate_job(("pole", "ring_9"), 0)
    obj_set = ObjectSet(2, 0, ("pole", "ring_9"), orders)
    specs = task_specs(obj_set, 0)
    tall = task_from_dict(specs["tallest"], "t")
    short = task_from_dict(specs["shortest"], "s")
    assert optimum(tall, orders) == pytest.approx(0.19, abs=0.005)
    assert optimum(short, orders) == pytest.approx(0.17, abs=0.005)
    assert tolerance(tall) == 0.01 and tolerance(task_from_dict(specs["occluding"], "o")) == 0.0
    assert judged(tall, 0.185, True, 0.19) and not judged(tall, 0.17, True, 0.19)
    assert not judged(tall, 0.19, False, 0.19)  # a collapse never succeeds
    assert judged(short, 0.175, True, 0.17) and not judged(short, 0.19, True, 0.17)
    assert specs["height"]["objective"]["value"] in (pytest.approx(0.17, abs=0.005), pytest.approx(0.19, abs=0.005))
    assert plan_state(tall, [("ring_9", "center/up"), ("pole", "center/up")]).names == ("ring_9", "pole")


def test_run_plans_counts_every_task_once():
    r = run_plans(PlanRun(("mogan", "random"), (2,), 1, seed=3, workers=1))
    for model in ("mogan", "random"):
        cells = [c["2"] for c in r["results"][model].values()]
        assert len(cells) == 6 and all(c["total"] == 1 for c in cells)
        assert all(c["success"] + c["no_plan"] + c["failure"] == 1 for c in cells)
    rows = plan_rows(r["results"])
    assert rows[0][:2] == ["mogan", "2"] and rows[-1][1] == "all"
    # every plan's outcome is listed, and agrees with the cells
    for model in ("mogan", "random"):
        mine = [p for p in r["plans"] if p["model"] == model]
        assert sorted(p["task"] for p in mine) == sorted(r["results"][model])
        assert sum(p["success"] for p in mine) == sum(c["2"]["success"] for c in r["results"][model].values())


def test_closed_loop_rows_have_the_open_loop_layout():
    opened = run_plans(PlanRun(("mogan", "random"), (2,), 1, seed=3, workers=1))
    closed = run_plans(PlanRun(("mogan", "random"), (2,), 1, seed=3, workers=1, closed_loop=True))
    assert closed["execution"]["closed_loop"] and closed["execution"]["runs"] == 6 * len(VERIFY_SEEDS)
    assert closed["execution"]["replans"] >= 6  # one re-plan after the first of two placements, per run
    for model in ("mogan", "random"):
        for task, cells in closed["results"][model].items():
            assert set(cells) == set(opened["results"][model][task])
            assert set(cells["2"]) == set(opened["results"][model][task]["2"])
    assert closed["results"]["random"] == opened["results"]["random"]  # random orders stay open loop


def test_the_simulator_row_open_and_closed_loop():
    """``sim`` plans with the simulator oracle (the protocol's seed, apart from the verification
    seeds); closed loop it is the ceiling, re-planning over the executed scene."""
    opened = run_plans(PlanRun(("sim",), (2,), 1, seed=3, workers=1))
    closed = run_plans(PlanRun(("sim",), (2,), 1, seed=3, workers=1, closed_loop=True))
    for r in (opened, closed):
        cells = [c["2"] for c in r["results"]["sim"].values()]
        assert len(cells) == 6 and sum(c["success"] for c in cells) >= 5
        assert sum(c.get("within_budget", 0) for c in cells) == 0  # every search proved its plan
    assert closed["execution"]["runs"] == 6 * len(VERIFY_SEEDS) and closed["execution"]["replans"] >= 6 * len(VERIFY_SEEDS)


def test_the_optimum_row_executes_the_enumerated_best_order():
    """``optimum`` is the enumeration's best robust order itself (what an open-loop plan can reach
    under this protocol); failures split into a goal not met and a value short of the optimum."""
    orders, _ = _enumerate_job(("pole", "ring_9"), 0)
    specs = task_specs(ObjectSet(2, 0, ("pole", "ring_9"), orders), 0)
    tall, short = task_from_dict(specs["tallest"], "t"), task_from_dict(specs["shortest"], "s")
    assert best_order(tall, orders)[0][0].names == ("ring_9", "pole")  # the pole stands on the ring
    assert best_order(short, orders)[0][0].names == ("pole", "ring_9")  # the ring slides over the pole
    assert best_order(tall, []) is None
    r = run_plans(PlanRun(("optimum", "random"), (2,), 2, seed=3, workers=1))
    cells = [c["2"] for c in r["results"]["optimum"].values()]
    assert sum(c["success"] for c in cells) >= 11 and sum(c["no_plan"] for c in cells) == 0
    for per in r["results"].values():
        for c in per.values():
            assert c["2"]["failure"] == c["2"]["goal_not_met"] + c["2"]["short_of_optimum"]
    with pytest.raises(ValueError, match="optimum"):
        PlanRun(("optimum",), (2,), 1, seed=3, workers=1, exhaustive=False)


def test_the_bridge_protocol_budget_counts_states_not_seconds():
    from mogan_sym.evaluation.bridge_runs import bridge_specs

    new, old = bridge_specs(3, 0), bridge_specs(3, 0, budget_seconds=10.0)
    assert [s["objects"] for s in new] == [s["objects"] for s in old]  # the same ten tasks as before
    b = task_from_dict(new[0], "bridge_0").budget
    assert (b.improve_expansions, b.expansions, b.improve_seconds) == (13_000, 150_000, None)
    assert task_from_dict(old[0], "bridge_0").budget.improve_seconds == 10.0
    assert task_from_dict(bridge_specs(1, 0, improve_expansions=50)[0], "b").budget.improve_expansions == 50
    assert task_from_dict(bridge_specs(1, 0, constraint_doubt=True)[0], "b").goal.constraint_doubt
    assert not task_from_dict(new[0], "bridge_0").goal.constraint_doubt  # the protocol counts collapses only


def test_the_simulator_row_of_the_bridge_ablation():
    """``sim`` in the bridge ablation plans with the simulator oracle (its first plan is as safe as
    any: risks are 0 or 1) and is judged like every model; seed 1's first bridge it finds at once."""
    from mogan_sym.evaluation.bridge_runs import BridgeRun, run_bridges

    r = run_bridges(BridgeRun(("sim",), 1, seed=1, workers=1))
    assert r["results"]["sim"]["success"] == 1 and r["results"]["sim"]["total"] == 1
    (p,) = r["plans"]
    assert len(p["plan"]) == 6 and p["expanded"] < 100
    assert {a.split("/")[0] for _, a in p["plan"]} == {"left", "right", "center"}


def test_an_evaluation_run_sets_the_risk_limit_and_confidence_of_every_task():
    from mogan_sym.evaluation.plan_protocol import sample_sets, task_specs
    from mogan_sym.evaluation.plan_runs import overridden
    from mogan_sym.planning.spec import task_from_dict

    specs = task_specs(sample_sets([2], 1, 3, workers=1)[0], 3)
    assert overridden(specs) == specs
    for name, spec in overridden(specs, max_plan_risk=0.3, confidence=0.9).items():
        goal = task_from_dict(spec, name).goal
        assert goal.max_plan_risk == 0.3 and goal.objective.confidence == 0.9
        assert goal.objective.z > 1.28
    assert "confidence" not in specs["tallest"]["objective"]  # the protocol's own specs are left as they are


def test_the_robust_protocol_judges_every_plan_on_the_same_draws(tmp_path):
    """Robust protocol on one set of two objects, 4 draws: the tasks' references come from every
    order's draws, the open-loop plans reuse them (nothing executed again), the optimum order and
    MOGAN succeed, and the layout carries the intervals and the paired tests; a second run reads the
    enumeration from the cache and gives the same table."""
    run = PlanRun(("mogan", OPTIMUM, "random"), (2,), 1, seed=3, protocol="robust", draws=4, workers=1,
                  cache=tmp_path)
    r = run_plans(run)
    assert r["protocol"] == "robust" and r["draws"] == 4
    cells = {m: [c["2"] for c in r["results"][m].values()] for m in ("mogan", OPTIMUM, "random")}
    for cs in cells.values():
        assert all(c["total"] + c["no_reference"] == 1 for c in cs)
        assert all(c["failure"] == c["goal_not_met"] + c["short_of_reference"] for c in cs)
    assert sum(c["success"] for c in cells[OPTIMUM]) >= 5 and sum(c["success"] for c in cells["mogan"]) >= 5
    assert r["seconds"]["verify"] < 5  # every plan is an enumerated order: looked up, not executed
    wins = [p["wins"] for p in r["plans"] if p["wins"] is not None]
    assert wins and all(0 <= w <= 4 for w in wins)
    j = json_results(r)
    assert set(j["mogan"]["wilson"]) >= {"low", "high", "successes", "total"}
    assert {(p["a"], p["b"]) for p in j["mogan"]["mcnemar"]} == {("mogan", OPTIMUM), ("mogan", "random")}
    assert any(tmp_path.glob("draw-*.pkl")) and any(tmp_path.glob("sets-*.pkl"))
    again = run_plans(run)
    timeless = lambda res: {m: {t: {k: {f: v for f, v in c.items() if f != "seconds"} for k, c in cs.items()}  # noqa: E731
                                for t, cs in per.items()} for m, per in res["results"].items()}
    assert timeless(again) == timeless(r) and again["seconds"]["enumerate"] < r["seconds"]["enumerate"]
    other = {**again, "seed": 4, "plans": [{**p, "seed": 4} for p in again["plans"]]}  # as if another seed's
    both = pooled([r, other])
    assert both["results"]["mogan"]["tallest"]["2"]["total"] == 2 * r["results"]["mogan"]["tallest"]["2"]["total"]
    assert both["stats"]["wilson"]["mogan"]["total"] == 2 * r["stats"]["wilson"]["mogan"]["total"]


def test_a_finished_run_of_the_report_is_kept_and_a_changed_tree_keeps_nothing(tmp_path, monkeypatch):
    from mogan_sym.evaluation import suite

    calls = []
    monkeypatch.setattr(suite, "run_plans", lambda run: calls.append(run.seed) or {"seed": run.seed})
    monkeypatch.setattr(suite, "_code_digest", lambda: "c0ffee")
    cache = tmp_path / "draws"
    run = PlanRun(("mogan",), (2,), 1, seed=4, cache=cache)
    assert suite._kept(cache, run) == {"seed": 4} and suite._kept(cache, run) == {"seed": 4}
    assert calls == [4]  # the second report resumed with the kept run
    assert suite._kept(cache, PlanRun(("mogan",), (2,), 1, seed=5, cache=cache)) == {"seed": 5} and calls == [4, 5]
    monkeypatch.setattr(suite, "_code_digest", lambda: "beef")  # other code: computed again
    suite._kept(cache, run)
    monkeypatch.setattr(suite, "_code_digest", lambda: None)  # code with changes: never kept
    suite._kept(cache, run)
    suite._kept(cache, run)
    assert calls == [4, 5, 4, 4, 4]


def test_the_kept_runs_key_follows_the_code_not_the_docs(tmp_path):
    import subprocess

    from mogan_sym.evaluation import suite

    def git(*args: str) -> None:
        subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=tmp_path, check=True,
                       capture_output=True)

    (tmp_path / "mogan_sym").mkdir()
    (tmp_path / "docs").mkdir()
    (tmp_path / "mogan_sym" / "a.py").write_text("x = 1\n")
    (tmp_path / "docs" / "a.md").write_text("a\n")
    git("init", "-q")
    git("add", ".")
    git("commit", "-qm", "one")
    first = suite._code_digest(tmp_path)
    assert first is not None
    (tmp_path / "docs" / "a.md").write_text("b\n")
    git("commit", "-qam", "docs")
    assert suite._code_digest(tmp_path) == first  # a docs-only commit keeps the runs
    (tmp_path / "mogan_sym" / "a.py").write_text("x = 2\n")
    assert suite._code_digest(tmp_path) is None  # uncommitted code: nothing kept
    git("commit", "-qam", "code")
    assert suite._code_digest(tmp_path) not in (None, first)


def test_a_stopped_report_leaves_the_tables_it_finished(tmp_path, monkeypatch):
    from mogan_sym.evaluation import suite

    class Stop(Exception):
        pass

    def kept(cache, run):
        raise Stop  # the run is stopped at its first plan run, after the prediction stage

    monkeypatch.setattr(suite, "_kept", kept)
    monkeypatch.setattr(suite, "DEFAULT_TEST", tmp_path / "no_test_sets")
    with pytest.raises(Stop):
        suite.report(tmp_path / "out")
    text = (tmp_path / "out" / "results.md").read_text()
    assert "## Prediction error on the fixed test sets" in text and "collect_testset.py" in text
    assert "## Not run yet" in text and "paper tier (robust), paper tier (one draw), sizes 6-8" in text
