"""The mistakes new users make: one line on stderr naming the file and the key, exit code 2, no
traceback -- through scripts/solve.py, before the model or the simulator loads."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
INVENTORY = yaml.safe_load((ROOT / "domains" / "inventory.yaml").read_text())
BALL = {"kind": "ball", "height": 0.05, "width": 0.05, "depth": 0.05, "mass": 0.05}


def _spec(tmp: Path, **raw) -> Path:
    p = tmp / "spec.yaml"
    p.write_text(yaml.safe_dump({"objects": ["pole", "ring_12"], "objective": {"maximize": "height"}, **raw}))
    return p


def _raw(tmp: Path, data: bytes) -> Path:
    p = tmp / "spec.yaml"
    p.write_bytes(data)
    return p


def _inverted(tmp: Path) -> Path:
    inv = yaml.safe_load(yaml.safe_dump(INVENTORY))
    inv["scene"]["inventory_area"]["x"] = [0.88, 0.20]
    (tmp / "inv.yaml").write_text(yaml.safe_dump(inv))
    return _spec(tmp, inventory="inv.yaml")


def _misspelt_inventory(tmp: Path) -> Path:
    inv = yaml.safe_load(yaml.safe_dump(INVENTORY))
    inv["physcs"] = inv.pop("physics")
    (tmp / "inv.yaml").write_text(yaml.safe_dump(inv))
    return _spec(tmp, inventory="inv.yaml")


def _typo(tmp: Path) -> Path:
    p = tmp / "spec.yaml"
    p.write_text("objcts: [pole, ring_12]\nobjective: {maximize: height}\n")
    return p


CASES = {
    "binary file": (lambda t: _raw(t, bytes(range(256)) * 8), "spec.yaml: not a text file"),
    "deep nesting": (lambda t: _raw(t, b"objects: " + b"[" * 3000 + b"]" * 3000), "nested too deeply"),
    "17 objects": (lambda t: _spec(t, define=[{"name": "b", "count": 17, **BALL}],
                                   objects=[f"b_{i}" for i in range(1, 18)]),
                   "objects: 17 objects, but the inventory area of"),
    "inverted inventory area": (_inverted, "inv.yaml: scene.inventory_area.x: [0.88, 0.2] must go from low to high"),
    "ring 2 m wide": (lambda t: _spec(t, define=[{"name": "big", "kind": "ring", "height": 0.03, "width": 2.0,
                                                  "depth": 2.0, "hole_diameter": 1.9, "mass": 0.1}],
                                      objects=["pole", "big"]),
                      "define[0] (big).width: 2 m does not fit a spawn cell"),
    "1 mm ball": (lambda t: _spec(t, define=[{**BALL, "name": "tiny", "height": 0.001, "width": 0.001,
                                              "depth": 0.001}], objects=["pole", "tiny"]),
                  "define[0] (tiny).width: a 0.001 x 0.001 m footprint covers"),
    "min above max": (lambda t: _spec(t, constraints=[{"quantity": "height", "min": 0.3, "max": 0.1}]),
                      "constraints[0].min: 0.3 is above max 0.1"),
    "inventory as a spec": (lambda t: ROOT / "domains" / "inventory.yaml", "inventory.yaml: this is an object inventory"),
    "unknown quantity": (lambda t: _spec(t, objective={"maximize": "resting"}),
                         "objective.maximize: unknown quantity 'resting'"),
    "range no object set can reach": (lambda t: _spec(t, constraints=[{"quantity": "height", "min": 2.0}]),
                                      "constraints[0].min: 2 m is outside what these objects allow"),
    # a misspelt key is named, with the key it was meant to be (the key it leaves missing is not the mistake)
    "misspelt key": (_typo, "spec.yaml: objcts: unknown key 'objcts' (did you mean 'objects'?)"),
    "misspelt budget key": (lambda t: _spec(t, budget={"improve_expansion": 10}),
                            "budget.improve_expansion: unknown key 'improve_expansion' (did you mean "
                            "'improve_expansions'?)"),
    "misspelt inventory key": (_misspelt_inventory, "inv.yaml: physcs: unknown key 'physcs' (did you mean 'physics'?)"),
    "misspelt object key": (lambda t: _spec(t, define=[{**BALL, "name": "b", "colr": [1, 0, 0, 1]}], objects=["pole", "b"]),
                            "define[0] (b).colr: unknown key 'colr' (did you mean 'colour'?)"),
    "closest below zero": (lambda t: _spec(t, objective={"closest": "height", "value": -0.5}),
                           "objective.value: -0.5 m is below 0, and height is never negative"),
    # what the inventory's shapes alone rule out is refused before the model loads: only rings and cups
    # have an opening for something to pass into or over (a pole's plate and a cube enclose nothing)
    "occluding more than the rings": (lambda t: _spec(t, objects=["pole", "ring_12", "cube"],
                                                      constraints=[{"quantity": "occluding", "min": 2}]),
                                      "constraints[0].min: 2 objects is outside what these objects allow for "
                                      "occluding (0.000 to 1.000)"),
    "three balls inside nothing": (lambda t: _spec(t, objects=["cube", "ball_1", "ball_2", "ball_3"],
                                                   constraints=[{"quantity": "occluded", "min": 3}]),
                                   "constraints[0].min: 3 objects is outside what these objects allow for occluded"),
    "in a solid object": (lambda t: _spec(t, objects=["cube", "ball_1"], constraints=[{"in": ["ball_1", "cube"]}]),
                          "constraints[0].in.container: ball_1 (0.05 m across) cannot go inside cube: it is solid"),
}


def _one_line_before_the_model(r: subprocess.CompletedProcess, where: Path | str, expected: str) -> None:
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith(f"error: {where}"), r.stderr
    assert expected in r.stderr, r.stderr
    assert "pybullet build time" not in r.stderr + r.stdout  # refused before torch, PyG and PyBullet load


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_one_line_exit_2(tmp_path, case):
    make, expected = CASES[case]
    spec = make(tmp_path)
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "solve.py"), str(spec)], capture_output=True,
                       text=True, cwd=tmp_path, timeout=60)
    where = spec if r.stderr.startswith(f"error: {spec}") else tmp_path
    _one_line_before_the_model(r, where, expected)


@pytest.mark.parametrize("flag, path, expected", [
    ("--report", "taken", "taken: --report: is a file; --report names a folder"),
    ("--render", "taken/out.png", "taken/out.png: --render: taken is a file, not a folder"),
    ("--graph", "taken/deeper/g.graphml", "taken/deeper/g.graphml: --graph: taken is a file, not a folder"),
    ("--pddl", "taken", "taken: --pddl: is a file; --pddl names a folder"),
    ("--render", ".", ".: --render: is a folder; --render names a file"),
])
def test_an_output_that_cannot_be_written_is_refused_before_the_solve(tmp_path, flag, path, expected):
    (tmp_path / "taken").write_text("a file the user has")
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "solve.py"), str(ROOT / "domains" / "tallest.yaml"),
                        flag, path], capture_output=True, text=True, cwd=tmp_path, timeout=60)
    _one_line_before_the_model(r, path, expected)
    assert (tmp_path / "taken").read_text() == "a file the user has"


@pytest.mark.parametrize("script", ["calibrate.py", "fit_noise.py"])
def test_an_ensemble_script_given_no_checkpoint_says_so_in_one_line(tmp_path, script):
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / script), "--model", str(tmp_path / "model.pt")],
                       capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert r.returncode == 2 and "Traceback" not in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith(f"error: {tmp_path / 'card.json'}: no card beside"), r.stderr
