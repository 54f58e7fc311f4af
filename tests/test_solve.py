"""The main job end to end: every shipped domain solved with the shipped model, verified in
PyBullet, and within tolerance of the simulator oracle's own optimum."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from mogan_sym.planning.spec import load_spec
from mogan_sym.solve import solve
from tests.planning_helpers import without_wall_clock

ROOT = Path(__file__).resolve().parent.parent
DOMAINS = sorted(p for p in (ROOT / "domains").glob("*.yaml") if p.name != "inventory.yaml")


@pytest.mark.parametrize("path", DOMAINS, ids=lambda p: p.stem)
def test_domain_solves_verifies_and_matches_the_simulator(path):
    # the bridge's 10 s of looking for a safer plan, as 3,000 states (what it expands in 10 s here, the same
    # plan): under load the seconds held fewer states and a different plan (a flaky test)
    task = without_wall_clock(load_spec(path), improve_expansions=3000)
    has_objective = task.goal.objective.quantity is not None
    report = solve(task, "learned", against_sim=has_objective)
    d = report.to_dict()
    assert report.exit_code() == 0, d
    assert d["verified"]["success"]
    # the safest bridge is searched for 3,000 states after the first plan, rarely proven
    assert d["status"] == "optimal" or (not has_objective and d["status"] == "best-within-budget")
    if has_objective:
        tol = 0.01 if task.goal.objective.quantity.unit == "m" else 0.0
        assert d["against_sim"]["status"] == "optimal"
        if d["against_sim"]["optimum_holds"] is False:  # hidden.yaml: a ball balanced on the pole's rod
            assert d["against_sim"]["optimal"] is None
        else:
            assert d["against_sim"]["gap"] <= tol + 1e-9, d["against_sim"]


def test_solve_script_json_layout(tmp_path):
    png = tmp_path / "built.png"
    graph = tmp_path / "search.graphml"
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "solve.py"), str(ROOT / "domains" / "occluded.yaml"),
                        "--json", "--render", str(png), "--graph", str(graph)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert {"spec", "plan", "predicted", "verified", "stats"} <= set(d)
    assert set(d["plan"][0]) == {"object", "slot", "orientation"}
    assert {"success", "measured", "steps"} <= set(d["verified"])
    assert {"expanded", "generated", "oracle_calls", "seconds"} <= set(d["stats"])
    assert png.stat().st_size > 1000 and graph.read_text().startswith("<?xml")


def test_unreachable_target_is_no_plan_with_exit_2(tmp_path):
    spec = tmp_path / "tall.yaml"
    spec.write_text("objects: [ring_9, ring_8]\nobjective: {target: height, value: 0.03, tolerance: 0.002}\n")
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "solve.py"), str(spec), "--oracle", "sim"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "no plan" in r.stderr and "Traceback" not in r.stderr


def test_solve_closed_loop_json_reports_each_step():
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "solve.py"), str(ROOT / "domains" / "shortest.yaml"),
                        "--json", "--closed-loop"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    loop = d["closed_loop"][0]
    assert [s["object"] for s in loop["steps"]] == [p["object"] for p in d["plan"]]
    assert {"predicted_top", "observed_top", "measured_top", "plan_changed"} <= set(loop["steps"][0])
    assert loop["replans"] == len(d["plan"]) - 1
    assert abs(loop["steps"][0]["observed_top"] - loop["steps"][0]["measured_top"]) < 0.003
    assert d["verified"]["success"] and d["verified"]["promise_kept"]
