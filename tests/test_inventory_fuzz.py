"""Fuzzed inventory files never raise anything but the one-line InventoryError, and every one that
loads builds a scene whose waiting objects the top camera sees."""

from __future__ import annotations

import copy

import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from mogan_sym.errors import InventoryError
from mogan_sym.inventory import DEFAULT_INVENTORY, MIN_PIXELS, Inventory, load_inventory
from mogan_sym.perception.crops import segment_by_mask
from mogan_sym.world.scene import Scene

BASE = yaml.safe_load(DEFAULT_INVENTORY.read_text())
VALUES = st.one_of(st.none(), st.booleans(), st.integers(-5, 5), st.floats(-1, 1), st.just(float("nan")),
                   st.text(max_size=6), st.lists(st.integers(-2, 2), max_size=3), st.just({}))


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*prefix, i))


PATHS = [p for p in _paths(BASE) if p]


@settings(max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(edits=st.lists(st.tuples(st.sampled_from(PATHS), st.sampled_from(["set", "delete", "extra"]), VALUES),
                      min_size=1, max_size=3))
@example(edits=[(("objects", 4, "colour", 3), "set", False)])  # fresh-ci found it: a transparent ring, unseen
def test_mutated_inventories_fail_cleanly(tmp_path, edits):
    raw = copy.deepcopy(BASE)
    for path, op, value in edits:
        node = raw
        try:
            for p in path[:-1]:
                node = node[p]
            key = path[-1]
            if op == "set":
                node[key] = value
            elif op == "delete":
                del node[key]
            elif isinstance(node, dict):
                node[f"extra_{key}"] = value
        except (KeyError, IndexError, TypeError):
            continue  # an earlier edit removed or replaced this path
    f = tmp_path / "inv.yaml"
    f.write_text(yaml.safe_dump(raw))
    try:
        inv = load_inventory(f)
    except InventoryError as e:
        msg = str(e)
        assert msg.startswith(str(f)) and "\n" not in msg
        return
    assert_scene_builds(inv, [i.name for i in inv.instances()][: inv.capacity])


def assert_scene_builds(inv: Inventory, names: list[str]) -> None:
    """A scene of ``names`` builds, and the top camera sees each of them (perception's input)."""
    with Scene(inv, names, seed=0) as scene:
        seen = segment_by_mask(scene.render())
    missing = [n for n in names if seen.get(n) is None or seen[n].sum() < MIN_PIXELS]
    assert not missing, f"loaded, but the camera does not see {missing}"
