"""Object families: the inventory's ranges per kind, seeded draws the builder can make, exploration and crops
drawn from them (recorded, rebuildable, deterministic), the novel-object sets, and the warning for objects
outside what a model was trained on."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from mogan_sym.collection.exploration import collect, run_episode
from mogan_sym.collection.families import Draws, novel_object_set, replace_with_members, scene_objects
from mogan_sym.data import load_dataset
from mogan_sym.data.stats import dataset_stats
from mogan_sym.errors import DatasetError, InventoryError
from mogan_sym.inventory import (
    DEFAULT_INVENTORY,
    draw_member,
    drawn_name,
    extend_inventory,
    family_spans,
    is_inventory_size,
    load_inventory,
    outside_family,
)
from mogan_sym.learning.coverage import Coverage, card_coverage, coverage_warning, training_coverage, why_untrained
from mogan_sym.planning.spec import task_from_dict

ROOT = Path(__file__).resolve().parent.parent
KINDS = ("pole", "ring", "cup", "ball", "cube")


def _draws(inventory, n: int = 40, seed: int = 3, novel: bool = False):
    rng = np.random.default_rng(seed)
    return [draw_member(inventory, k, rng, drawn_name(k, j), novel) for j in range(n) for k in KINDS]


def test_every_inventory_object_is_a_member_of_its_kinds_family(inventory):
    assert inventory.families.kinds() == KINDS
    for o in inventory.data.objects:
        assert outside_family(o, inventory.families.of(o.kind).spans()) == [], o.name


def test_drawn_objects_lie_in_their_ranges_and_the_builder_makes_them_beside_each_other(inventory):
    drawn = _draws(inventory)
    for s in drawn:
        assert outside_family(s, inventory.families.of(s.kind).spans()) == [], s
    # all of them together with the inventory: rods pass every hole, balls fit every cup, every one is seen
    extended = extend_inventory(inventory, [s.model_dump() for s in drawn], "test")
    assert len(extended.data.objects) == len(inventory.data.objects) + len(drawn)
    # the ranges are spanned, not one corner of them
    widths = [s.width for s in drawn if s.kind == "ring"]
    lo, hi = inventory.families.ring.width
    assert min(widths) < lo + 0.25 * (hi - lo) and max(widths) > hi - 0.25 * (hi - lo)


def test_draws_are_a_pure_function_of_the_seed(inventory):
    assert _draws(inventory, 5, seed=11) == _draws(inventory, 5, seed=11)
    assert _draws(inventory, 5, seed=11) != _draws(inventory, 5, seed=12)


def test_novel_draws_have_none_of_the_inventorys_sizes(inventory):
    for s in _draws(inventory, 20, novel=True):
        assert not is_inventory_size(s, inventory)
    ring_12 = inventory.spec("ring_12").model_copy(update={"name": "copy", "mass": 0.07})
    assert is_inventory_size(ring_12, inventory)
    assert not is_inventory_size(ring_12.model_copy(update={"hole_diameter": 0.074}), inventory)


def _family_file(tmp_path, mutate) -> Path:
    raw = yaml.safe_load(DEFAULT_INVENTORY.read_text())
    mutate(raw["families"])
    tmp_path.mkdir(exist_ok=True)
    path = tmp_path / "inv.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


@pytest.mark.parametrize("mutate,words", [
    (lambda f: f["ring"].update(width=[0.09, 0.13]), "families.ring.width: [0.09, 0.13] leaves out ring_8"),
    (lambda f: f["ball"].update(width=[0.03, 0.06]), "families.ball.width: up to 0.06 m does not fit"),
    (lambda f: f["pole"].update(rod_diameter=[0.02, 0.05]), "families.pole.rod_diameter"),
    (lambda f: f["cup"].update(taper=[0.07, 0.03]), "must go from low to high"),
    (lambda f: f["cube"].update(height="tall"), "families.cube.height"),
    (lambda f: f["cube"].update(shine=1), "families.cube.shine: unknown key"),
])
def test_a_bad_family_is_one_line_naming_the_key(tmp_path, mutate, words):
    path = _family_file(tmp_path, mutate)
    with pytest.raises(InventoryError) as e:
        load_inventory(path)
    assert "\n" not in str(e.value) and str(e.value).startswith(str(path)) and words in str(e.value), str(e.value)


def test_the_families_do_not_change_the_digest_datasets_record(tmp_path):
    whole = load_inventory(_family_file(tmp_path / "a", lambda f: None))
    without = load_inventory(_family_file(tmp_path / "b", lambda f: f.clear()))
    assert without.digest == whole.digest and without.families_digest != whole.families_digest


def test_an_episode_drawn_from_the_families_records_every_objects_spec(inventory):
    draws = Draws(0.3)
    rec = run_episode(inventory, "linear", 2, 5, draws=draws)
    names = [str(n) for n in rec.objects["obj_name"]]
    drawn = [n for n in names if "_f" in n]
    assert drawn and len(drawn) < len(names)
    assert rec.objects["obj_kind"].tolist() == [inventory.instance(n).kind if n not in drawn else n.split("_f")[0]
                                                for n in names]
    again = run_episode(inventory, "linear", 2, 5, draws=draws)
    assert np.array_equal(rec.objects["obj_spec"], again.objects["obj_spec"], equal_nan=True)
    assert np.array_equal(rec.rows["e1"], again.rows["e1"])
    # a repeat replays the same drawn objects under other noise
    rep = run_episode(inventory, "linear", 2, 5, draws=draws, repeat=1)
    assert np.array_equal(rep.objects["obj_spec"], rec.objects["obj_spec"], equal_nan=True)
    # inventory objects only (share 1): exactly today's episode
    plain, kept = run_episode(inventory, "linear", 2, 5), run_episode(inventory, "linear", 2, 5, draws=Draws(1.0))
    assert "obj_spec" not in kept.objects and np.array_equal(plain.rows["e1"], kept.rows["e1"])


def test_a_drawn_folder_rebuilds_its_objects_from_the_specs_it_recorded(tmp_path, inventory):
    from mogan_sym.perception import crop_objects, segment_by_mask
    from mogan_sym.world import Scene

    out = tmp_path / "drawn"
    r = collect(out, 12, seed=4, workers=1, chunk_episodes=2, progress=False, draws=Draws(0.0))
    ds = load_dataset(out)
    assert ds.manifest["families"]["inventory_share"] == 0.0 and len(ds) == r.points == 12
    p = ds[0]
    assert p.new_kind and len(p.kinds) == p.k
    specs = ds.specs(0)
    assert p.new in specs and all(n in specs for n in p.names)
    # the spec alone makes the object the camera saw: its crop again, wherever the scene puts it
    inv = extend_inventory(inventory, [specs[p.new]], "rebuilt")
    with Scene(inv, [p.new], seed=0) as scene:
        frame = scene.render()
    crop = crop_objects(frame, segment_by_mask(frame), inventory.camera.crop_window)[p.new]
    assert np.abs(crop.image - p.new_crop).mean() < 0.05
    assert crop.depth_min == pytest.approx(float(p.new_depth[0]), abs=0.003)
    stats = dataset_stats(ds, inventory)
    assert sum(v["points"] for v in stats["pairs"].values()) == 12
    with pytest.raises(DatasetError, match="families"):  # the same folder with another share is refused
        collect(out, 12, seed=4, workers=1, chunk_episodes=2, progress=False, draws=Draws(0.5))
    assert training_coverage([ds])["families"]["ring"]["width"] == list(inventory.families.ring.width)


def test_a_scenes_draws_keep_the_inventory_share(inventory):
    names = [i.name for i in inventory.instances("linear")] * 20
    _, out = replace_with_members(inventory, names[:15], Draws(0.25), np.random.default_rng(0))
    kept = [sum(n in set(names) for n in scene_objects(inventory, names[:15], Draws(0.25), 1, s)[1]) for s in range(40)]
    assert 0.15 < np.mean(kept) / 15 < 0.35
    assert scene_objects(inventory, names[:15], Draws(), 1, 0)[1] == names[:15]


def test_a_novel_object_set_is_a_goal_specs_define_and_objects(inventory):
    s = novel_object_set(inventory, "linear", 5, seed=3, index=1)
    assert s == novel_object_set(inventory, "linear", 5, seed=3, index=1)
    assert s != novel_object_set(inventory, "linear", 5, seed=3, index=2)
    assert len(s["objects"]) == 5 and 1 <= len(s["define"]) <= 5
    task = task_from_dict({"objects": s["objects"], "define": s["define"], "objective": {"maximize": "height"}},
                          "novel.yaml")
    for d in s["define"]:
        assert not is_inventory_size(task.inventory.instance(d["name"]).spec, inventory)
    assert any(n in {i.name for i in inventory.instances("linear")} for n in
               novel_object_set(inventory, "linear", 8, seed=3)["objects"])
    assert [len(novel_object_set(inventory, "linear", 4, seed=s, novel_share=0.0)["define"]) for s in range(5)] == [1] * 5


def _card_with_ranges(inventory) -> Coverage:
    members = {i.spec.name: {"kind": i.kind, **family_spans(i.spec)} for i in inventory.instances("linear")}
    ranges = {k: inventory.families.of(k).spans() for k in KINDS}
    return card_coverage({"coverage": Coverage("linear", members, ranges).to_dict(), "data": {"mode": "linear"}})


def test_the_warning_fires_on_every_object_outside_the_cards_ranges_and_on_none_inside(inventory):
    cov = _card_with_ranges(inventory)
    rng = np.random.default_rng(5)
    inside = _draws(inventory, 30, seed=8)
    assert [why_untrained(s, cov, defined=True) for s in inside] == [None] * len(inside)
    fired = 0
    for s in inside:  # the same object with one parameter pushed past its range, each parameter in turn
        for param, (lo, hi) in inventory.families.of(s.kind).spans().items():
            v = hi * 1.05 + 1e-4 if rng.random() < 0.5 or lo == 0 else lo * 0.95 - 1e-5
            d = s.model_dump() | {param: v}
            if s.kind == "ball" and param == "width":
                d |= {"height": v, "depth": v}
            out = s.model_validate(d) if v >= 0 else None
            if out is None:
                continue
            why = why_untrained(out, cov, defined=True)
            assert why is not None and why.startswith(param), (s.name, param, why)
            fired += 1
    assert fired > 100
    assert why_untrained(inventory.spec("cube_6").model_copy(update={"name": "x"}), cov) is None  # in the cube range
    assert why_untrained(inventory.spec("cube").model_copy(update={"depth": 0.07}), cov).startswith("depth")


def test_a_card_without_ranges_knows_only_its_modes_set(inventory):
    cov = card_coverage({"data": {"mode": "linear"}})
    assert not cov.recorded and not cov.ranges
    assert why_untrained(inventory.spec("ring_12"), cov) is None
    assert why_untrained(inventory.spec("cube_6"), cov) == "not in the linear set"
    assert why_untrained(inventory.spec("ring_12"), cov, defined=True) == "defined in the spec"


SPEC = {"objects": ["pole", "ring_x", "cup_6_5"], "objective": {"maximize": "height"},
        "define": [{"name": "ring_x", "kind": "ring", "height": 0.027, "width": 0.11, "depth": 0.11, "mass": 0.05,
                    "hole_diameter": 0.074}]}


def test_solve_warns_on_stderr_before_the_model_loads(tmp_path):
    model = tmp_path / "m" / "model.pt"  # a card and no checkpoint: the warning must come before loading it
    model.parent.mkdir()
    (model.parent / "card.json").write_text(json.dumps({"data": {"mode": "linear"}}))
    spec = tmp_path / "novel.yaml"
    spec.write_text(yaml.safe_dump({**SPEC, "model": str(model)}))
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "solve.py"), str(spec), "--no-verify"],
                       capture_output=True, text=True, timeout=120)
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("warning:")]
    assert len(lines) == 1 and "ring_x (defined in the spec)" in lines[0] and "cup_6_5" not in lines[0], r.stderr
    assert r.returncode == 2 and "no such checkpoint" in r.stderr  # the missing checkpoint, after the warning
    plain = task_from_dict({"objects": ["pole", "ring_8"], "model": str(model), "objective": {"maximize": "height"}},
                           str(tmp_path / "plain.yaml"))
    assert coverage_warning(plain) is None
