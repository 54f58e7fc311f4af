"""Objects the models never saw: the novel test-set part scored by size beside the inventory's, the ensemble
spread's AUROC, and size retrieval from object features."""

from __future__ import annotations

import numpy as np
import pytest

from mogan_sym.collection.exploration import collect
from mogan_sym.collection.families import Draws, scene_objects
from mogan_sym.collection.testset import NOVEL, PARTS
from mogan_sym.data.format import spec_row
from mogan_sym.learning.descriptors import size_retrieval
from mogan_sym.learning.novel import auroc, compare_split, novel_tables, spread_separation
from mogan_sym.models.checkpoint import load_autoencoder
from mogan_sym.models.paths import AE_PATH, LEARNED
from mogan_sym.perception import crop_objects, segment_by_mask
from mogan_sym.world import Scene


def test_auroc_is_the_chance_a_positive_scores_above_a_negative():
    assert auroc(np.array([2.0, 3.0]), np.array([0.0, 1.0])) == 1.0
    assert auroc(np.array([0.0, 1.0]), np.array([2.0, 3.0])) == 0.0
    assert auroc(np.array([1.0, 1.0]), np.array([1.0])) == 0.5
    assert auroc(np.array([3.0, 0.5]), np.array([1.0, 2.0])) == 0.5
    assert auroc(np.array([]), np.array([1.0])) is None


def test_the_novel_part_is_drawn_objects_of_none_of_the_inventorys_sizes():
    for mode in ("linear", "nonlinear"):
        part = next(p for p in PARTS[mode] if p.name == "novel")
        assert part.draws == NOVEL and part.draws.inventory_share == 0.0 and part.draws.novel
        assert part.seed not in {p.seed for p in PARTS[mode] if p.name != "novel"}


@pytest.fixture(scope="module")
def small_test(tmp_path_factory):
    """A few placements of the novel part and of the inventory's random part, with their own seeds."""
    out = tmp_path_factory.mktemp("test")
    collect(out / "linear" / "novel", 20, seed=77, workers=1, chunk_episodes=2, progress=False, draws=NOVEL)
    collect(out / "linear" / "random", 20, seed=78, workers=1, chunk_episodes=2, progress=False)
    return out


def test_the_novel_part_is_scored_by_size_beside_the_inventorys(small_test, tmp_path):
    assert novel_tables(test=tmp_path) is None  # nothing collected there
    tables = novel_tables(test=small_test)
    assert set(tables) == {"mogan", "mogan-single", "mds"}  # no nonlinear novel part: no bridge panel
    rows = tables["mogan"]
    assert sum(r["n"] for r in rows.values()) == 20 and all(r["e3"] >= 0 for r in rows.values())
    split = compare_split(LEARNED / "linear" / "mogan" / "model.pt", small_test, "linear")
    cmp = split["all"]
    assert cmp[1]["e1_novel_dm"] == pytest.approx(rows["1"]["e1_dm"])
    assert cmp[1]["ratio"] == pytest.approx(cmp[1]["e1_novel_dm"] / cmp[1]["e1_inventory_dm"])
    assert cmp[1]["n_novel"] <= 10 and cmp[1]["ratio_ci"] is None  # under 10 stood here: too few for an interval
    # every placement either sank or stacked, and the size-1 error (a mean over nodes) lies between the two parts'
    for side in ("novel", "inventory"):
        parts = [split[how][1] for how in ("sank", "stacked") if 1 in split[how]]
        assert sum(p[f"n_{side}"] for p in parts) == cmp[1][f"n_{side}"]
        e1 = [p[f"e1_{side}_dm"] for p in parts]
        assert min(e1) - 1e-9 <= cmp[1][f"e1_{side}_dm"] <= max(e1) + 1e-9


def test_evaluate_novel_scores_a_checkpoint_of_ones_own(small_test, tmp_path):
    import json
    import subprocess
    import sys

    model = LEARNED / "linear" / "mogan" / "model.pt"
    run = subprocess.run([sys.executable, "scripts/evaluate_novel.py", "--model", str(model), "--test", str(small_test),
                          "--json"], capture_output=True, text=True, check=True)
    rec = json.loads(run.stdout)["linear"][str(model)]
    assert set(rec) == {"by_size", "sank", "stacked", "spread"} and rec["spread"]["members"] == 5
    assert rec["by_size"]["1"]["n_novel"] == sum(rec[h]["1"]["n_novel"] for h in ("sank", "stacked") if "1" in rec[h])
    bad = subprocess.run([sys.executable, "scripts/evaluate_novel.py", "--model", str(model), "--test", str(tmp_path)],
                         capture_output=True, text=True)
    assert bad.returncode != 0 and "novel part" in bad.stderr and "Traceback" not in bad.stderr


def test_the_spread_separation_compares_novel_and_inventory_placements(small_test):
    sep = spread_separation(LEARNED / "linear" / "mogan" / "model.pt", small_test, "linear")
    assert sep["members"] == 5 and 1 in sep["by_size"]
    row = sep["by_size"][1]
    assert 0.0 <= row["auroc_placement"] <= 1.0 and row["spread_novel_dm"] > 0 and row["spread_inventory_dm"] > 0
    assert set(sep["where_worse"]["sizes"]) == {k for k, r in sep["by_size"].items()
                                                if r["e1_novel_dm"] > r["e1_inventory_dm"]}


def _crops_of(inventory, names, seed):
    with Scene(inventory, names, seed=seed) as scene:
        frame = scene.render()
    crops = crop_objects(frame, segment_by_mask(frame), inventory.camera.crop_window, inventory.camera.crop_size)
    return {"crop": np.stack([crops[n].image for n in names]), "depth": np.stack([crops[n].features for n in names]),
            "kind": np.array([inventory.instance(n).kind for n in names]), "upside_down": np.zeros(len(names), bool),
            "spec": np.stack([spec_row(inventory.instance(n).spec) for n in names])}


def test_an_objects_features_find_it_again_elsewhere_on_the_table(inventory):
    names = [i.name for i in inventory.instances("linear")][:12]
    inv, drawn = scene_objects(inventory, names, Draws(0.0), seed=5, scene=0)
    ae = load_autoencoder(AE_PATH)
    ref = {k: np.concatenate([a[k], b[k]]) for a, b in [(_crops_of(inv, drawn, 1), _crops_of(inv, drawn[::-1], 3))]
           for k in a}
    r = size_retrieval(ae, ref, _crops_of(inv, drawn, 2))
    assert r["kind_match"] == 1.0 and r["query_crops"] == 12
    assert r["all"]["size"]["median_mm"] < 1.0, r["all"]


def test_a_share_candidate_reports_the_test_set_beside_validation_and_the_choice_reads_only_validation(small_test,
                                                                                                      tmp_path):
    from dataclasses import replace as with_

    from mogan_sym.learning.share import candidate, choose
    from mogan_sym.models.config import TrainConfig

    fam = tmp_path / "fam"
    collect(fam, 40, seed=79, workers=1, chunk_episodes=2, progress=False, draws=Draws(0.5))
    cfg = with_(TrainConfig(), max_epochs=2, patience=2, max_seconds=60.0)
    novel_val = small_test / "linear" / "novel"
    alone = candidate("tests/fixtures/linear_shard", None, novel_val, cfg, 60)
    row = candidate("tests/fixtures/linear_shard", fam, novel_val, cfg, 60, 30, test=small_test, e1="geo")
    assert "test_novel" not in alone and alone["family_points"] is None and alone["inventory_share"] == 1.0
    assert row["family_points"] == 30 and row["inventory_share"] == 0.5
    assert sum(r["n"] for r in row["test_novel"].values()) == 20  # the whole novel part, by size
    assert sum(r["n"] for r in row["test_inventory"].values()) == 20
    assert sum(r["n"] for r in row["novel_val"].values()) == 20
    for k, c in row["test_compare"].items():  # the ratio the script prints, from the two tables
        assert c["ratio"] == pytest.approx(row["test_novel"][k]["e1_dm"] / row["test_inventory"][k]["e1_dm"])
    assert row["test_compare"]
    for part in ("test_novel", "test_inventory"):  # every placement either sank or stacked
        split = row["test_sank"][part]
        assert {k: split["sank"].get(k, {"n": 0})["n"] + split["stacked"].get(k, {"n": 0})["n"]
                for k in row[part]} == {k: r["n"] for k, r in row[part].items()}
        assert split["sank"] and split["stacked"]
    # the choice is made on validation alone: a test table that flatters the other candidate changes nothing
    pick = choose([alone, row])
    flattered = {**(row if pick is alone else alone), "test_novel": {"1": {"e1_dm": 0.0}}}
    assert choose([pick, flattered])["family"] == pick["family"]


def test_a_placement_sinks_into_a_cup_or_over_a_pole_and_stacks_on_a_cube():
    """``sank`` on recorded single placements: a ring over the pole and a ball or cup into a cup come to rest below
    the compound's top; a ball or ring on the cube rests on it."""
    from mogan_sym.data import load_dataset
    from mogan_sym.learning.novel import sank

    pts = [p for p in load_dataset("tests/fixtures/linear_shard") if p.k == 1 and not p.e3]
    pair = {(p.names[0].split("_")[0], p.new.split("_")[0]): [] for p in pts}
    for p, s in zip(pts, sank(pts)):
        pair[(p.names[0].split("_")[0], p.new.split("_")[0])].append(bool(s))
    assert pair[("pole", "ring")] == [True] and set(pair[("cup", "ball")] + pair[("cup", "cup")]) == {True}
    assert set(pair[("cube", "ball")] + pair[("cube", "ring")]) == {False}
