"""Goal specs: every shipped domain loads; each mistake is its own one-line error naming the key."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mogan_sym.errors import MoganError
from mogan_sym.planning.spec import SpecError, load_spec, task_from_dict

ROOT = Path(__file__).resolve().parent.parent
DOMAINS = sorted(p for p in (ROOT / "domains").glob("*.yaml") if p.name != "inventory.yaml")
GOOD = {"objects": ["pole", "ring_9"], "objective": {"maximize": "height"}}


def test_every_domain_loads():
    names = {p.stem for p in DOMAINS}
    assert {"tallest", "shortest", "occluded", "occluding", "height", "pair", "bridge"} <= names
    for p in DOMAINS:
        task = load_spec(p)
        assert task.objects and task.actions


@pytest.mark.parametrize("change,message", [
    ({"objectiv": {"maximize": "height"}}, "objectiv: unknown key"),
    ({"objects": ["pole", "ring_99"]}, "objects[1]: unknown object 'ring_99'"),
    ({"objects": ["pole", "pole"]}, "objects[1]: 'pole' is listed twice"),
    ({"objects": "pole"}, "objects: Input should be a valid list"),
    ({"objects": []}, "objects: List should have at least 1 item"),
    ({"objective": {"maximize": "heigth"}}, "objective.maximize: unknown quantity 'heigth'"),
    ({"objective": {"maximize": "height", "minimize": "height"}}, "objective: give exactly one of"),
    ({"objective": {"target": "height"}}, "objective.value: a target needs a value"),
    ({"objective": {"target": "height", "value": 0.9}}, "objective.value: 0.9 m is outside what these objects allow"),
    ({"objective": {"target": "height", "value": "tall"}}, "objective.value: Input should be a valid number"),
    ({"objective": {"maximize": "distance", "between": ["pole", "cube"]}},
     "objective.between[1]: 'cube' is not one of the spec's objects"),
    ({"objective": {"maximize": "distance"}}, "objective.between: Field required"),
    ({"objective": {"maximize": "height", "between": ["pole", "ring_9"]}}, "objective.between: unknown key"),
    ({"mode": "curvy"}, "mode: unknown mode 'curvy'"),
    ({"actions": {"slots": ["left"]}}, "actions.slots[0]: unknown slot 'left' in mode linear"),
    ({"actions": {"orientations": ["sideways"]}}, "actions.orientations[0]: Input should be 'up' or 'down'"),
    ({"constraints": [{"quantity": "height"}]}, "constraints[0]: a quantity constraint needs min or max"),
    ({"constraints": [{"quantity": "height", "max": "low"}]}, "constraints[0].max: Input should be a valid number"),
    ({"constraints": [{"arch": {}}]}, "constraints[0]: unknown constraint 'arch'"),
    ({"constraints": [{"bridge": {"legs": ["left", "right"]}}]}, "constraints[0].bridge.legs[0]: unknown slot 'left'"),
    ({"constraints": [{"bridge": {"span": 2}}]}, "constraints[0].bridge.span: unknown key"),
    ({"budget": {"seconds": -1}}, "budget.seconds: Input should be greater than 0"),
    ({"objective": {"maximize": "height", "slack": -0.01}}, "objective.slack: Input should be greater than or equal to 0"),
    ({"verify": {"seeds": [0]}}, "verify.seeds: 0 is the search's seed"),
    ({"define": [{"name": "pole", "kind": "cube", "height": 0.1, "width": 0.1, "depth": 0.1, "mass": 0.1}]},
     "define[0] (pole).name: 'pole' is already an inventory object"),
    ({"define": [{"name": "tiny", "kind": "cup", "height": 0.1, "width": 0.1, "depth": 0.1, "mass": 0.1,
                  "wall": 0.002, "base": 0.01}]}, "define[0] (tiny).wall: 0.002 m is thinner"),
])
def test_each_mistake_is_its_own_line(change, message):
    with pytest.raises(MoganError) as e:
        task_from_dict({**GOOD, **change}, "my.yaml")
    assert str(e.value).startswith("my.yaml: ") and message in str(e.value), str(e.value)
    assert "\n" not in str(e.value)


def test_inline_objects_are_usable():
    spec = {**GOOD, "objects": ["pole", "block"],
            "define": [{"name": "block", "kind": "cube", "height": 0.05, "width": 0.07, "depth": 0.07, "mass": 0.1}]}
    task = task_from_dict(spec, "my.yaml")
    assert task.info.sizes["block"].height == 0.05 and task.info.kinds["block"] == "block"


def test_bad_yaml_and_missing_file(tmp_path):
    p = tmp_path / "broken.yaml"
    p.write_text("objects: [pole\n")
    with pytest.raises(SpecError, match=r"broken.yaml: line \d+: not valid YAML"):
        load_spec(p)
    with pytest.raises(SpecError, match="cannot read"):
        load_spec(tmp_path / "absent.yaml")


def test_solve_script_exits_2_with_one_line(tmp_path):
    p = tmp_path / "typo.yaml"
    p.write_text(yaml.safe_dump({**GOOD, "objects": ["pole", "ring_99"]}))
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "solve.py"), str(p)], capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines()[-1] == f"error: {p}: objects[1]: unknown object 'ring_99' (inventory " \
                                                "instances are named like pole, ball_1, ball_2, ball_3, ...)"


# ---------------------------------------------------------------- fuzzing
_values = st.recursive(st.none() | st.booleans() | st.integers(-3, 3) | st.floats(-1, 2, allow_nan=False)
                       | st.sampled_from(["pole", "ring_9", "cube", "height", "left", "up", "x", "center"]),
                       lambda c: st.lists(c, max_size=3) | st.dictionaries(st.sampled_from(
                           ["maximize", "minimize", "target", "value", "tolerance", "between", "quantity", "min",
                            "max", "bridge", "legs", "top", "slots", "orientations", "seconds", "seeds"]), c,
                           max_size=3), max_leaves=8)
_keys = st.sampled_from(["objects", "objective", "constraints", "actions", "mode", "use_all", "budget", "model",
                         "define", "verify", "seed", "bogus"])


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(_keys, _values, max_size=5))
def test_fuzzed_specs_fail_only_with_a_one_line_error(tmp_path_factory, raw):
    spec = {**GOOD, **raw}
    p = tmp_path_factory.mktemp("fuzz") / "spec.yaml"
    p.write_text(yaml.safe_dump(spec))
    try:
        load_spec(p)
    except MoganError as e:
        text = str(e)
        assert text.startswith(f"{p}: ") and "\n" not in text
        key = text[len(str(p)) + 2:].split(":")[0].split(".")[0].split("[")[0].split(" ")[0]
        assert key in spec or key == "define" or key in ("objective", "constraints"), text


def test_a_quantity_given_as_a_list_is_one_line_naming_the_key():
    # found by the fuzzer: a list is no key to look up (it raised TypeError: unhashable type)
    with pytest.raises(SpecError, match=r"constraints\[0\].quantity: a quantity's name \(one of distance, .*\), not \[\]"):
        task_from_dict({"task": "q", "objects": ["cube", "pole"], "constraints": [{"quantity": []}]}, "q.yaml")
