"""The main job end to end: every shipped domain solved with the shipped model, verified in
PyBullet, and within tolerance of the simulator oracle's own optimum."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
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


def test_every_shipped_spec_budgets_in_states_not_seconds():
    # a wall-clock budget gives another plan on a slower or busier machine; seconds stay a user's cap
    for path in DOMAINS:
        b = load_spec(path).budget
        assert b.improve_seconds is None, path.name


def test_the_bridge_gives_the_same_plan_on_three_runs():
    from mogan_sym.solve import make_oracle, plan

    task = load_spec(ROOT / "domains" / "bridge.yaml")
    plans = [plan(task, make_oracle(task)).plan for _ in range(3)]
    assert plans[0] and plans[1] == plans[0] and plans[2] == plans[0]


def _started(args: list[str], cwd: Path | None = None) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=cwd, start_new_session=True)


def test_the_loading_line_comes_before_the_slow_imports_and_the_total_counts_them():
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-X", "importtime", str(ROOT / "scripts" / "solve.py"),
                        str(ROOT / "domains" / "occluded.yaml"), "--no-verify", "--json"], capture_output=True,
                       text=True)
    wall = time.perf_counter() - t0
    assert r.returncode == 0, r.stderr
    lines = r.stderr.splitlines()
    loading = next(i for i, line in enumerate(lines) if "loading the model" in line)
    torch = next(i for i, line in enumerate(lines) if re.search(r"\|\s+torch(\.|$)", line))  # its first module
    assert loading < torch  # said at once, before torch, PyG and PyBullet load
    seconds = json.loads(r.stdout)["seconds"]
    assert 0.7 * wall < seconds < wall, (seconds, wall)  # the wall time from the start, the imports included


SLOW = ("import time\nfrom pathlib import Path\nfrom mogan_sym.planning import Quantity, register_quantity\n\n\n"
        "@register_quantity\nclass Slow(Quantity):\n    name = 'slow'\n\n    def value(self, s):\n        return 0.0\n\n"
        "    def bounds(self, s, reach):\n        Path('searching').touch()\n        time.sleep(0.05)\n"
        "        return 0.0, 1.0\n")


MUTED = ("import os, signal, time\nfrom mogan_sym.cli import run_main\nfrom mogan_sym.world.client import muted\n\n\n"
         "def main():\n    with muted(2):  # as around PyBullet's import\n"
         "        os.kill(os.getpid(), signal.SIGINT)\n        time.sleep(5)\n    return 0\n\n\n"
         "run_main(main, 'nothing was finished', where=lambda: 'spec.yaml')\n")


def test_ctrl_c_while_stderr_is_muted_still_prints_its_line(tmp_path):
    (tmp_path / "muted.py").write_text(MUTED)
    r = subprocess.run([sys.executable, "muted.py"], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert r.returncode == 130, r.stderr
    assert r.stderr.strip().splitlines()[-1] == "error: spec.yaml: interrupted (nothing was finished)", r.stderr


@pytest.mark.parametrize("when", ["importing", "searching"])
def test_ctrl_c_leaves_within_a_second_with_one_error_line(tmp_path, when):
    (tmp_path / "slow.py").write_text(SLOW)
    spec = tmp_path / "spec.yaml"
    spec.write_text("plugins: [slow.py]\nobjects: [cube, ring_12, cup_10_5, ball_1]\nobjective: {maximize: slow}\n")
    p = _started([str(ROOT / "scripts" / "solve.py"), str(spec)], cwd=tmp_path)
    if when == "importing":
        assert "loading the model" in p.stderr.readline()
        time.sleep(0.5)  # torch is loading
    else:
        deadline = time.perf_counter() + 120
        while not (tmp_path / "searching").exists() and time.perf_counter() < deadline:
            time.sleep(0.05)
    t0 = time.perf_counter()
    os.killpg(p.pid, signal.SIGINT)  # what Ctrl-C at a terminal does
    _, err = p.communicate(timeout=30)
    assert time.perf_counter() - t0 < 1.0
    assert p.returncode == 130, err
    assert err.strip().splitlines()[-1].startswith(f"error: {spec}: interrupted"), err
    assert "Traceback" not in err
