"""The inventory file: the paper's Table I, instance names, and one-line errors for bad input."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from mogan_sym.errors import InventoryError
from mogan_sym.inventory import DEFAULT_INVENTORY, load_inventory
from mogan_sym.world import Scene
from mogan_sym.world.shapes import build_shape

ROOT = Path(__file__).resolve().parent.parent

TABLE_I_CM = {  # (height, width, depth), count
    "pole": ((17, 14, 14), 1), "ball": ((5, 5, 5), 5), "cube": ((10, 10, 10), 1),
    "ring_12": ((3, 12, 12), 1), "ring_10_5": ((2.5, 10.5, 10.5), 1), "ring_9_7": ((2.4, 9.7, 9.7), 1),
    "ring_9": ((2, 9, 9), 1), "ring_8": ((1.5, 8, 8), 1), "cup_10_5": ((10, 10.5, 10.5), 1),
    "cup_7_5": ((8.5, 7.5, 7.5), 1), "cup_6_5": ((7.5, 6.5, 6.5), 1),
}


def test_table_one_in_metres(inventory):
    linear = inventory.data.sets["linear"]
    assert set(linear) == set(TABLE_I_CM)
    for name, ((h, w, d), count) in TABLE_I_CM.items():
        s = inventory.spec(name)
        assert (s.height, s.width, s.depth) == pytest.approx((h / 100, w / 100, d / 100))
        assert s.count == count
    names = [i.name for i in inventory.instances("linear")]
    assert len(names) == 15 and len(set(names)) == 15
    assert [n for n in names if n.startswith("ball")] == [f"ball_{i}" for i in range(1, 6)]


def test_bridge_set_and_slots(inventory):
    kinds = {i.kind for i in inventory.instances("bridge")}
    assert kinds == {"cube", "cup"}
    sizes = {round(i.spec.width, 3) for i in inventory.instances("bridge") if i.kind == "cube"}
    assert len(sizes) >= 3
    xs = [s.x for s in inventory.slots("nonlinear")]
    assert xs == sorted(xs) and len(xs) == 3 and xs[1] == 0.0
    assert len(inventory.actions("nonlinear")) == 6 and len(inventory.actions("linear")) == 1


def test_recorded_physical_values(inventory):
    ph = inventory.physics
    assert ph.min_base >= 0.01 and ph.min_wall >= 0.006
    assert inventory.spec("ball").rolling_friction > 0
    for i in inventory.instances():
        s = i.spec
        if s.kind == "cup":
            assert s.base >= ph.min_base and s.wall >= ph.min_wall
        if s.kind == "ring":
            assert s.hole_diameter > inventory.spec("pole").rod_diameter


def _write(tmp_path, mutate) -> Path:
    raw = yaml.safe_load(DEFAULT_INVENTORY.read_text())
    mutate(raw)
    path = tmp_path / "inv.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def _obj(raw, name):
    return next(o for o in raw["objects"] if o["name"] == name)


def test_user_adds_a_ring_and_a_cup_in_yaml(tmp_path):
    def add(raw):
        raw["objects"].append({"name": "ring_11", "kind": "ring", "height": 0.028, "width": 0.11, "depth": 0.11,
                               "mass": 0.05, "hole_diameter": 0.07})
        raw["objects"].append({"name": "cup_9", "kind": "cup", "height": 0.09, "width": 0.09, "depth": 0.09,
                               "mass": 0.08, "wall": 0.006, "base": 0.01, "taper": 0.05})
        raw["sets"]["linear"] += ["ring_11", "cup_9"]
    inv = load_inventory(_write(tmp_path, add))
    assert "ring_11" in [i.name for i in inv.instances("linear")]
    assert len(build_shape(inv.spec("ring_11"), inv.physics.segments).pieces) == inv.physics.segments


BAD = [
    ("unknown kind", lambda r: _obj(r, "cube").update(kind="pyramid"), "objects[2] (cube).kind", "unknown kind"),
    ("unknown key", lambda r: _obj(r, "cube").update(colour_name="blue"), "objects[2] (cube).colour_name", "unknown key"),
    ("unknown top key", lambda r: r.update(lights=1), "lights", "unknown key"),
    ("hole under rod", lambda r: _obj(r, "ring_8").update(hole_diameter=0.02), "hole_diameter", "pole rod"),
    ("thin ring wall", lambda r: _obj(r, "ring_8").update(hole_diameter=0.075), "hole_diameter", "min_wall"),
    ("thin cup base", lambda r: _obj(r, "cup_7_5").update(base=0.006), "base", "fall through"),
    ("thin cup wall", lambda r: _obj(r, "cup_7_5").update(wall=0.003), "wall", "min_wall"),
    ("cup too narrow", lambda r: _obj(r, "cup_6_5").update(width=0.055, depth=0.055), "width", "ball"),
    ("negative size", lambda r: _obj(r, "cube").update(height=-0.1), "objects[2] (cube).height", "greater than 0"),
    ("ball not round", lambda r: _obj(r, "ball").update(height=0.06), "height", "ball"),
    ("set of unknown", lambda r: r["sets"]["linear"].append("teapot"), "sets.linear", "teapot"),
    ("camera short of the table", lambda r: r["camera"].update(far=0.5), "camera.far", "does not reach the table"),
]


@pytest.mark.parametrize("label,mutate,key,words", BAD, ids=[b[0] for b in BAD])
def test_bad_inventory_is_one_line_naming_file_and_key(tmp_path, label, mutate, key, words):
    path = _write(tmp_path, mutate)
    with pytest.raises(InventoryError) as e:
        load_inventory(path)
    msg = str(e.value)
    assert "\n" not in msg
    assert msg.startswith(str(path)) and key in msg and words in msg, msg


def test_bad_yaml_syntax_and_missing_file(tmp_path):
    p = tmp_path / "broken.yaml"
    p.write_text("objects: [\n  - name: x")
    with pytest.raises(InventoryError, match="broken.yaml: line"):
        load_inventory(p)
    with pytest.raises(InventoryError, match="cannot read"):
        load_inventory(tmp_path / "missing.yaml")


def test_cli_bad_inventory_exit_2_without_traceback(tmp_path):
    path = _write(tmp_path, lambda r: _obj(r, "cube").update(kind="pyramid"))
    out = tmp_path / "ds"
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "collect.py"), "--points", "5", "--out", str(out),
                        "--inventory", str(path), "--quiet"], capture_output=True, text=True)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if not ln.startswith("pybullet build time")]
    assert len(lines) == 1 and "objects[2] (cube).kind" in lines[0] and "Traceback" not in r.stderr


def test_scene_refuses_unknown_object(inventory):
    with pytest.raises(InventoryError, match="teapot"):
        Scene(inventory, ["teapot"])
