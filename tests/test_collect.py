"""Collection: deterministic whatever the workers, resumable after SIGKILL, exact point counts."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mogan_sym.collection.exploration import collect, run_episode
from mogan_sym.data import load_dataset
from mogan_sym.data.stats import dataset_stats
from mogan_sym.errors import DatasetError
from tests.collect_helpers import kill_after_chunks

ROOT = Path(__file__).resolve().parent.parent
POINTS = 40


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ref") / "ds"
    return folder, collect(folder, POINTS, seed=7, workers=1, chunk_episodes=2, progress=False)


def test_exact_points_and_format(reference, inventory):
    folder, r = reference
    ds = load_dataset(folder)
    assert r.points == len(ds) == POINTS
    n_actions = len(inventory.actions("linear"))
    for p in ds:
        assert p.k == len(p.names) >= 1 and p.new not in p.names
        assert p.e1.shape == (p.k, 2) and p.e2.shape == (p.k, 4) and p.e2_hit.shape == (p.k, 4)
        assert p.crops.shape == (p.k, 32, 32) and 0 <= p.action < n_actions
        assert (p.e2[~p.e2_hit] == 0).all()
    # an episode's points grow the compound one object at a time and stop at a collapse
    by_ep: dict[int, list] = {}
    for p in ds:
        by_ep.setdefault(p.episode, []).append(p)
    for pts in by_ep.values():
        assert [p.k for p in pts] == list(range(1, len(pts) + 1))
        assert not any(p.e3 for p in pts[:-1])
        for a, b in zip(pts, pts[1:]):
            assert b.names == (*a.names, a.new)


def test_same_seed_same_hash_whatever_the_workers(reference, tmp_path):
    _, ref = reference
    r = collect(tmp_path / "two", POINTS, seed=7, workers=2, chunk_episodes=2, progress=False)
    assert (r.points, r.sha256) == (ref.points, ref.sha256)
    other = collect(tmp_path / "other", POINTS, seed=8, workers=2, chunk_episodes=2, progress=False)
    assert other.sha256 != ref.sha256


def test_episode_is_a_pure_function_of_seed_and_id(inventory):
    a, b = run_episode(inventory, "nonlinear", 3, 11), run_episode(inventory, "nonlinear", 3, 11)
    for key in a.rows:
        assert np.array_equal(a.rows[key], b.rows[key])
    assert np.array_equal(a.objects["obj_crop"], b.objects["obj_crop"])


def test_resume_after_sigkill(reference, tmp_path):
    _, ref = reference
    out = tmp_path / "killed"
    cmd = [sys.executable, "-c",
           "from mogan_sym.collection.exploration import collect; "
           f"collect({str(out)!r}, {POINTS}, seed=7, workers=1, chunk_episodes=2, progress=False)"]
    have = kill_after_chunks(cmd, out)
    assert len(have) >= 2 and sum(c["points"] for c in have.values()) < POINTS  # killed mid-way
    r = collect(out, POINTS, seed=7, workers=2, chunk_episodes=2, progress=False)
    assert (r.points, r.sha256) == (ref.points, ref.sha256)


def test_more_points_extend_and_fewer_points_are_a_prefix(reference, tmp_path):
    folder, ref = reference
    small = collect(tmp_path / "s", POINTS // 2, seed=7, workers=1, chunk_episodes=2, progress=False)
    grown = collect(tmp_path / "s", POINTS, seed=7, workers=1, chunk_episodes=2, progress=False)
    assert grown.sha256 == ref.sha256 and small.sha256 != ref.sha256
    again = collect(tmp_path / "s", POINTS, seed=7, workers=1, chunk_episodes=2, progress=False)
    assert again.chunks_run == 0 and again.sha256 == ref.sha256


def test_a_different_configuration_in_the_same_folder_is_refused(reference):
    folder, _ = reference
    with pytest.raises(DatasetError, match="manifest.json: seed: this folder was collected with seed=7"):
        collect(folder, POINTS, seed=8, workers=1, chunk_episodes=2, progress=False)


def test_a_corrupt_chunk_is_named(reference, tmp_path):
    folder, _ = reference
    import shutil

    copy = tmp_path / "corrupt"
    shutil.copytree(folder, copy)
    chunk = sorted(copy.glob("chunk-*.npz"))[0]
    chunk.write_bytes(chunk.read_bytes()[:100])
    with pytest.raises(DatasetError, match=chunk.name):
        load_dataset(copy)


def test_cli_prints_points_and_hash(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "collect.py"), "--points", "5", "--seed", "7",
                        "--out", str(tmp_path / "cli"), "--workers", "1", "--quiet"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    line = r.stdout.strip().splitlines()[-1]
    words = line.split()
    assert words[0] == "dataset" and words[1] == "5" and words[2:4] == ["points", "sha256"] and len(words[4]) == 64


def test_stats(reference, inventory):
    folder, _ = reference
    s = dataset_stats(load_dataset(folder), inventory)
    assert s["points"] == POINTS and sum(s["points_per_size"].values()) == POINTS
    assert 0 < s["collapse_rate"] < 1
    assert sum(s["placed_kind_share"].values()) == pytest.approx(1.0)


def test_policy_undo_keeps_collapses_as_points_and_builds_on_the_standing_compound():
    from mogan_sym.collection.exploration import run_episode
    from mogan_sym.inventory import DEFAULT_INVENTORY, load_inventory

    inv = load_inventory(DEFAULT_INVENTORY)
    eps = [run_episode(inv, "linear", 5, e, "undo") for e in range(3)]
    tall = max(int(ep.points["pt_k"].max()) for ep in eps)
    assert tall >= 6  # random exploration rarely passes 4 (README: 46 of 5000 points at size 8)
    collapsed = [ep for ep in eps if ep.points["pt_e3"][:-1].any()]
    assert collapsed, "some try collapsed before the end of an episode and was undone"
    for ep in collapsed:
        k = ep.points["pt_k"]
        rows = np.concatenate([[0], np.cumsum(k)])
        for p in np.flatnonzero(ep.points["pt_e3"][:-1]):
            # the next try starts from the compound before the collapse: same objects, same boxes
            assert k[p + 1] == k[p]
            here, nxt = slice(rows[p], rows[p + 1]), slice(rows[p + 1], rows[p + 2])
            assert ep.rows["cp_obj"][here].tolist() == ep.rows["cp_obj"][nxt].tolist()
            assert np.allclose(ep.rows["cp_aabb"][here], ep.rows["cp_aabb"][nxt], atol=2e-3)
    assert run_episode(inv, "linear", 5, 1, "undo").points["pt_k"].tolist() == eps[1].points["pt_k"].tolist()


def test_a_repeat_replays_the_same_objects_and_order_under_other_noise():
    from mogan_sym.collection.exploration import run_episode
    from mogan_sym.inventory import DEFAULT_INVENTORY, load_inventory
    inv = load_inventory(DEFAULT_INVENTORY)
    a, b = run_episode(inv, "linear", 9, 3), run_episode(inv, "linear", 9, 3, repeat=1)
    n = min(len(a.points["pt_k"]), len(b.points["pt_k"]))
    assert n >= 1
    assert a.points["pt_new"][:n].tolist() == b.points["pt_new"][:n].tolist()
    assert np.array_equal(a.objects["obj_crop"], b.objects["obj_crop"])
    assert not np.array_equal(a.points["pt_release"][:n], b.points["pt_release"][:n])


def test_the_floor_is_the_spread_between_repeats_of_the_same_placements():
    from types import SimpleNamespace

    from mogan_sym.collection.testset import floor_by_size

    def point(e1, names=("pole",), e3=False):
        return SimpleNamespace(episode=0, k=len(names), names=names, new="ring_8", action=0, e3=e3,
                               e1=np.array(e1, dtype=float))

    same = [point([[0.01, 0.02]])]
    assert floor_by_size([same, same, same])[1]["floor_dm"] == 0.0
    shifted = [point([[0.01 + 0.002, 0.02 - 0.002]])]
    assert np.isclose(floor_by_size([same, shifted])[1]["floor_dm"], 0.02 / np.sqrt(2))
    # a repeat that collapsed, or placed other objects, is not compared
    assert floor_by_size([same, [point([[0.5, 0.5]], e3=True)]]) == {}
    assert floor_by_size([same, [point([[0.5, 0.5]], names=("cube",))]]) == {}
