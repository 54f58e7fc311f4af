"""The evaluation's novel-object tier: sets mixing inventory objects with family members outside the
inventory's sizes, defined in every task's spec, enumerated and judged like the paper tier's."""

from __future__ import annotations

import numpy as np
import pytest

from mogan_sym.collection.families import draws_rng, novel_object_set, novel_set_rng, pick_instances
from mogan_sym.evaluation import draws as dr
from mogan_sym.evaluation.plan_protocol import ObjectSet, candidate_sets, sample_sets, task_specs
from mogan_sym.evaluation.plan_report import beside_inventory, by_drawn, drawn_text
from mogan_sym.evaluation.plan_runs import OPTIMUM, PlanRun, draw_tables, json_results, run_plans
from mogan_sym.evaluation.tiers import TIERS
from mogan_sym.inventory import extend_inventory, is_inventory_size, load_inventory, outside_family
from mogan_sym.planning.spec import task_from_dict

SHARE = TIERS["novel"].novel_share


@pytest.fixture(scope="module")
def inventory():
    return load_inventory()


def test_a_novel_sets_drawn_objects_are_outside_the_inventorys_sizes_and_of_the_kinds_they_replace(inventory):
    drawn = 0
    for size in TIERS["novel"].sizes:
        cands = candidate_sets(size, 5, 10, SHARE)
        for index, (objects, define) in enumerate(cands):
            picked = pick_instances(inventory, "linear", size, novel_set_rng(5, size, index))
            s = novel_object_set(inventory, "linear", size, 5, index, SHARE)
            assert (objects, define) == (tuple(sorted(s["objects"])), tuple(s["define"]))  # what the tier draws
            assert len(define) >= 1
            ext = extend_inventory(inventory, list(define), "novel")  # buildable, as a spec's define: is checked
            names = {d["name"] for d in define}
            for was, now in zip(picked, s["objects"]):
                if now not in names:
                    assert now == was
                    continue
                spec = ext.instance(now).spec
                assert spec.kind == inventory.instance(was).kind
                assert not is_inventory_size(spec, inventory)
                assert outside_family(spec, inventory.families.of(spec.kind).spans()) == []
                drawn += 1
    assert drawn > 30  # half of 90 objects, at least one of each set


def test_the_same_seed_gives_the_same_novel_sets_on_a_stream_apart_from_collections():
    first = candidate_sets(3, 11, 6, SHARE)
    assert first == candidate_sets(3, 11, 6, SHARE)
    assert first[2:] == candidate_sets(3, 11, 4, SHARE, start=2)  # a retry draws the next sets, not new ones
    assert first != candidate_sets(3, 12, 6, SHARE)
    # set (seed, size, 0) and a collection's episode ``size`` of that seed draw from different streams
    assert not np.allclose(novel_set_rng(5, 2, 0).random(4), draws_rng(5, 2).random(4))


def test_a_novel_task_spec_loads_and_its_defined_objects_build_in_the_scene(inventory):
    (s,) = sample_sets([2], 1, seed=5, workers=1, novel_share=SHARE)
    assert s.define and s.orders  # enumerated: at least one order stands under every draw
    defined = {d["name"]: d for d in s.define}
    for name, spec in task_specs(s, 5).items():
        task = task_from_dict(spec, name)
        for n, d in defined.items():
            assert task.inventory.instance(n).spec.height == d["height"]
    for draws in s.orders:
        for state in draws:
            for n, box in zip(state.names, state.boxes):
                if n in defined:  # the scene built the defined object at its own size, not an inventory one's
                    assert box[5] - box[2] == pytest.approx(defined[n]["height"], abs=0.002)


def _heights_of(tab: dr.DrawTable, name: str) -> list[float]:
    """The measured height of object ``name`` in every order of the table (its first draw)."""
    out = []
    for runs in tab.runs.values():
        if name in runs[0].names:
            box = runs[0].boxes[runs[0].names.index(name)]
            out.append(float(box[5] - box[2]))
    return sorted(out)


def test_the_robust_draws_are_kept_under_the_sets_definitions(tmp_path):
    (s,) = sample_sets([2], 1, seed=5, workers=1, novel_share=SHARE)
    first = s.define[0]
    lo, hi = load_inventory().families.of(first["kind"]).spans()["height"]
    step = 0.005 if first["height"] + 0.005 <= hi else -0.005
    taller = {**first, "height": round(first["height"] + step, 4)}
    other = ObjectSet(2, 1, s.objects, [], True, 0, (taller, *s.define[1:]))  # the same names, another size
    tabs = draw_tables([s, other], (1000,), 1, tmp_path)
    assert len(list(tmp_path.glob("draw-*.pkl"))) == 2
    a, b = _heights_of(tabs[(2, 0)], first["name"]), _heights_of(tabs[(2, 1)], first["name"])
    assert a and len(a) == len(b)
    assert np.allclose(np.subtract(b, a), step, atol=0.002)
    again = draw_tables([other], (1000,), 1, tmp_path)[(2, 1)]  # read back under its own definitions
    assert _heights_of(again, first["name"]) == b and len(list(tmp_path.glob("draw-*.pkl"))) == 2


def _cells(rates: dict[int, tuple[int, int]]) -> dict:
    return {t: {str(k): {"success": s, "total": n} for k, (s, n) in rates.items()} for t in ("tallest", "pair")}


def test_the_novel_figures_stand_beside_the_inventorys_at_the_tiers_sizes():
    novel = {"mogan": _cells({2: (5, 5), 3: (4, 5), 4: (3, 5)}), "sim": _cells({2: (5, 5), 3: (5, 5), 4: (5, 5)})}
    inv = {"mogan": _cells({2: (5, 5), 3: (5, 5), 4: (5, 5), 5: (0, 5)}), "mds": _cells({2: (1, 5)})}
    (row,) = beside_inventory(novel, inv, (2, 3, 4))  # sim has no inventory row, mds no novel one
    assert row["model"] == "mogan"
    assert (row["novel"]["successes"], row["novel"]["total"]) == (24, 30)
    assert (row["inventory"]["successes"], row["inventory"]["total"]) == (30, 30)  # size 5 left out
    assert row["points"] == pytest.approx(-20.0)
    assert 0.0 < row["p_value"] < 0.05


def test_success_is_broken_down_by_the_objects_a_set_drew():
    def row(model, success, drawn):
        return {"model": model, "success": success, "drawn": drawn}

    plans = [row("mogan", True, {"ball_f0": "ball"}), row("mogan", False, {"ball_f0": "ball", "cup_f1": "cup"}),
             row("mogan", True, {"ball_f0": "ball", "ball_f1": "ball"}), row("mogan", None, {"cup_f0": "cup"}),
             row("mds", True, {}), row("mds", False, {"ring_f0": "ring"})]
    b = by_drawn(plans)  # no reference (None) and inventory-only sets ({}) are left out
    assert {k: (c["successes"], c["total"]) for k, c in b["mogan"]["count"].items()} == {"1": (1, 1), "2": (1, 2)}
    assert {k: (c["successes"], c["total"]) for k, c in b["mogan"]["kind"].items()} == {"ball": (2, 3),
                                                                                         "cup": (0, 1)}
    assert {k: (c["successes"], c["total"]) for k, c in b["mds"]["count"].items()} == {"1": (0, 1)}
    text = drawn_text(b)
    assert "mogan by objects drawn outside the inventory in the set: 1: 1/1" in text and "ball: 2/3" in text
    assert by_drawn([row("mogan", True, {})]) == {}


@pytest.mark.slow
def test_a_novel_tier_run_plans_judges_and_lists_its_definitions(tmp_path):
    """One 2-object novel set under both protocols: MOGAN plans it from the depth camera, the optimum order and
    random orders are executed, every task is counted once, and the run lists the set's defined objects."""
    for protocol in ("robust", "one-draw"):
        r = run_plans(PlanRun(("mogan", OPTIMUM, "random"), (2,), 1, seed=5, protocol=protocol, draws=2, workers=1,
                              cache=tmp_path, novel_share=SHARE))
        (s,) = r["sets"]
        assert s["define"] and {d["name"] for d in s["define"]} <= set(s["objects"])
        for m in ("mogan", OPTIMUM, "random"):
            cells = [c["2"] for c in r["results"][m].values()]
            assert len(cells) == 6 and all(c["total"] + c.get("no_reference", 0) == 1 for c in cells)
        assert sum(c["2"]["success"] for c in r["results"][OPTIMUM].values()) >= 5
        drawn = {d["name"]: d["kind"] for d in s["define"]}
        assert all(p["drawn"] == drawn for p in r["plans"])
        counted = sum(p["success"] is not None for p in r["plans"] if p["model"] == "mogan")
        assert json_results(r)["mogan"]["by_drawn"]["count"][str(len(drawn))]["total"] == counted
