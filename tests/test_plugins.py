"""User goal types reach the command line in the three ways users try: ``--plugin file.py``,
``--plugin importable.module`` and a spec's ``plugins:`` key (relative to the spec); a broken or
clashing plugin is one line, exit 2."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PLUGIN = (ROOT / "domains" / "plugins" / "resting.py").read_text()
SPEC = "objects: [cube, ring_12, cup_10_5]\nobjective: {maximize: resting}\n"


def _solve(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "solve.py"), *args, "--no-verify", "--json"],
                          capture_output=True, text=True, cwd=cwd, timeout=300)


def _ok(r: subprocess.CompletedProcess) -> dict:
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["objective"] == "maximize resting" and out["predicted"]["value"] >= 1
    return out


def test_plugin_as_a_file(tmp_path):
    (tmp_path / "spec.yaml").write_text(SPEC)
    (tmp_path / "goals.py").write_text(PLUGIN)
    _ok(_solve(tmp_path, "spec.yaml", "--plugin", "goals.py"))


def test_plugin_as_a_module(tmp_path):
    (tmp_path / "spec.yaml").write_text(SPEC)
    (tmp_path / "mylab").mkdir()
    (tmp_path / "mylab" / "__init__.py").write_text("")
    (tmp_path / "mylab" / "goals.py").write_text(PLUGIN)
    _ok(_solve(tmp_path, "spec.yaml", "--plugin", "mylab.goals"))


def test_plugin_from_the_spec_relative_to_it(tmp_path):
    (tmp_path / "specs" / "lib").mkdir(parents=True)
    (tmp_path / "specs" / "lib" / "goals.py").write_text(PLUGIN)
    (tmp_path / "specs" / "spec.yaml").write_text("plugins: [lib/goals.py]\n" + SPEC)
    _ok(_solve(tmp_path, "specs/spec.yaml"))  # run from elsewhere: the path is the spec's


def test_without_the_plugin_the_quantity_is_unknown(tmp_path):
    (tmp_path / "spec.yaml").write_text(SPEC)
    r = _solve(tmp_path, "spec.yaml")
    assert r.returncode == 2 and "unknown quantity 'resting'" in r.stderr


@pytest.mark.parametrize("body, message", [
    ("raise RuntimeError('lab server\\ndown')", "plugins[0]: plugin bad.py failed while loading (RuntimeError: lab server down)"),
    ("from mogan_sym.planning import Quantity, register_quantity\n@register_quantity\nclass H(Quantity):\n"
     "    name = 'height'\n", "quantity 'height' is already registered by mogan_sym.planning.quantities.Height"),
])
def test_broken_plugins_are_one_line(tmp_path, body, message):
    (tmp_path / "bad.py").write_text(body)
    (tmp_path / "spec.yaml").write_text("plugins: [bad.py]\n" + SPEC)
    r = _solve(tmp_path, "spec.yaml")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr
    assert r.stderr.startswith("error: spec.yaml: ") and message in r.stderr, r.stderr


@pytest.mark.parametrize("method", ["value", "bounds"])
def test_a_plugin_that_fails_in_the_search_is_one_line_naming_it(tmp_path, method):
    body = {"value": "        return 1.0 / 0.0", "bounds": "        raise KeyError('no such sensor')"}
    (tmp_path / "boom.py").write_text(
        "from mogan_sym.planning import Quantity, register_quantity\n\n\n@register_quantity\nclass Boom(Quantity):\n"
        "    name = 'boom'\n\n    def value(self, s):\n" + (body["value"] if method == "value" else "        return 1.0")
        + "\n\n    def bounds(self, s, reach):\n" + (body["bounds"] if method == "bounds" else "        return 0.0, 1.0")
        + "\n")
    (tmp_path / "spec.yaml").write_text("plugins: [boom.py]\nobjects: [cube, ring_12]\nobjective: {maximize: boom}\n")
    r = _solve(tmp_path, "spec.yaml")
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    last = r.stderr.strip().splitlines()[-1]
    expected = {"value": "error: boom.py: line 9: Boom.value (quantity 'boom') raised ZeroDivisionError: float "
                         "division by zero",
                "bounds": "error: boom.py: line 12: Boom.bounds (quantity 'boom') raised KeyError: 'no such sensor'"}
    assert last == expected[method], r.stderr
    assert r.stderr.count("error:") == 1
