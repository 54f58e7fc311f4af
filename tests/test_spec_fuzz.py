"""Fuzzed goal specs (the shipped domains, mutated, with inline objects of any size) either load
and build a scene the camera sees whole, or fail with one SpecError/InventoryError line that
names the file -- never a traceback, never a scene that perception cannot read."""

from __future__ import annotations

import copy
from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_inventory_fuzz import VALUES, _paths, assert_scene_builds

from mogan_sym.errors import MoganError
from mogan_sym.planning.spec import load_spec

DOMAINS = Path(__file__).resolve().parents[1] / "domains"
SPECS = {p.name: yaml.safe_load(p.read_text()) for p in sorted(DOMAINS.glob("*.yaml")) if p.name != "inventory.yaml"}
SIZES = st.floats(0.0005, 2.5)
DEFINE = st.fixed_dictionaries({
    "name": st.just("fz"), "kind": st.sampled_from(["pole", "ring", "cup", "ball", "cube"]),
    "height": SIZES, "width": SIZES, "depth": SIZES, "mass": st.floats(0.01, 1.0)})


@settings(max_examples=120, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(name=st.sampled_from(sorted(SPECS)), data=st.data())
def test_mutated_specs_load_and_build_or_fail_in_one_line(tmp_path, name, data):
    raw = copy.deepcopy(SPECS[name])
    if data.draw(st.booleans()):
        obj = data.draw(DEFINE)
        if obj["kind"] == "ball":
            obj["height"] = obj["depth"] = obj["width"]
        elif obj["kind"] != "cube":
            obj["depth"] = obj["width"]
        raw["define"] = [obj]
        raw["objects"] = list(raw["objects"]) + ["fz"]
    paths = [p for p in _paths(raw) if p]
    for path, op, value in data.draw(st.lists(st.tuples(st.sampled_from(paths), st.sampled_from(["set", "delete"]),
                                                        VALUES), max_size=2)):
        node = raw
        try:
            for p in path[:-1]:
                node = node[p]
            if op == "set":
                node[path[-1]] = value
            else:
                del node[path[-1]]
        except (KeyError, IndexError, TypeError):
            continue
    f = tmp_path / name
    f.write_text(yaml.safe_dump(raw))
    try:
        task = load_spec(f)
    except MoganError as e:
        msg = str(e)
        assert msg.startswith(str(f)) and "\n" not in msg, msg
        return
    assert_scene_builds(task.inventory, list(task.objects))
