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
from tests.collect_helpers import chunk_files, kill_after_chunks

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
    files = chunk_files(out, have)
    r = collect(out, POINTS, seed=7, workers=2, chunk_episodes=2, progress=False)
    assert (r.points, r.sha256) == (ref.points, ref.sha256)
    assert {f: chunk_files(out, have)[f] for f in files} == files  # the finished chunks kept, not computed again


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
    assert sum(s["standing_per_size"].values()) == round(POINTS * (1 - s["collapse_rate"]))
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

    from mogan_sym.collection.testset import _repeated, floor_by_size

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
    # the placements it is measured on: the first part's, by (episode, index in the episode)
    two = [point([[0.01, 0.02]]), point([[0.01, 0.02], [0.0, 0.0]], names=("pole", "cup_10_5"))]
    fell = [two[0], point([[0.01, 0.02], [0.0, 0.0]], names=("pole", "cup_10_5"), e3=True)]
    assert [key for key, _ in _repeated([two, two])] == [(0, 0), (0, 1)]
    assert [key for key, _ in _repeated([two, fell])] == [(0, 0)]


def test_two_step_risk_prefers_a_try_that_something_can_stand_on():
    """Greedy retries walk into dead ends (a ball on top, nothing left that stands on it): the
    steering risk counts the safest next placement too."""
    from mogan_sym.actions import Action, Orientation, Slot
    from mogan_sym.collection.steering import two_step_risk
    from mogan_sym.planning.oracle import Oracle, Outcome
    from mogan_sym.planning.state import State

    # p(collapse) of placing the second name on the first (None: the empty table)
    p = {("cube", "ball"): 0.05, ("cube", "ring"): 0.2, ("ball", "ring"): 0.9, ("ball", "cup"): 0.9,
         ("ring", "cup"): 0.1, ("ring", "ball"): 0.6}

    class Table(Oracle):
        name = "table"

        def predict(self, queries):
            out = []
            for q in queries:
                below = q.state.names[-1] if q.state.names else None
                k = q.state.size
                out.append(Outcome(np.zeros((k, 2)), np.zeros((k, 4)), np.zeros((k, 4), bool),
                                   p.get((below, q.name), 0.0) if below else 0.0, np.zeros(6)))
            return out

    kinds = {n: n for n in ("cube", "ball", "ring", "cup")}
    act = [Action(Slot("center", 0.0), Orientation.UP)]
    state = State.empty(list(kinds), kinds).child("cube", act[0], np.zeros(6), np.zeros((0, 2)), np.zeros((0, 4)),
                                                   np.zeros((0, 4), bool), False, 0.0, kinds)
    risk = two_step_risk(Table(), state, [("ball", 0), ("ring", 0)], act, kinds)
    # the ball alone is safer (0.05 < 0.2), but only a ring on top leaves a safe next step (a cup, 0.1)
    assert risk[1] < risk[0]
    assert risk[0] == pytest.approx(1 - 0.95 * 0.1)
    assert risk[1] == pytest.approx(1 - 0.8 * 0.9)


def test_policy_steer_collapses_less_than_random_retries_and_is_deterministic(monkeypatch):
    """With every step steered by the frozen model, tries collapse less often than undo's random
    tries, with the same episodes; an episode is a pure function of (seed, episode, model)."""
    import torch

    import mogan_sym.collection.steering as steering
    from mogan_sym.inventory import DEFAULT_INVENTORY, load_inventory

    inv = load_inventory(DEFAULT_INVENTORY)
    model = ROOT / "learned/linear/steer/model.pt"

    def collapse_share(share: float) -> float:
        monkeypatch.setattr(steering, "STEER_SHARE", share)
        e3 = np.concatenate([run_episode(inv, "linear", 3, e, "steer", steer_model=model).points["pt_e3"]
                             for e in range(2)])
        return float(e3.mean())

    steered, random_tries = collapse_share(1.0), collapse_share(0.0)
    assert steered < random_tries - 0.15, (steered, random_tries)
    monkeypatch.setattr(steering, "STEER_SHARE", 0.5)
    threads = torch.get_num_threads()
    a = run_episode(inv, "linear", 3, 4, "steer", steer_model=model)
    torch.set_num_threads(2)
    try:
        b = run_episode(inv, "linear", 3, 4, "steer", steer_model=model)
    finally:
        torch.set_num_threads(threads)
    assert a.points["pt_new"].tolist() == b.points["pt_new"].tolist()
    assert np.array_equal(a.points["pt_new_aabb"], b.points["pt_new_aabb"])


def test_a_steered_folder_keeps_its_models_hash_and_refuses_another(tmp_path):
    import shutil

    model = ROOT / "learned/linear/steer/model.pt"
    out = tmp_path / "ds"
    collect(out, 10, seed=2, workers=1, chunk_episodes=1, progress=False, policy="steer", steer_model=model)
    manifest = load_dataset(out).manifest
    assert manifest["policy"] == "steer" and len(manifest["steer_sha256"]) == 64
    other = tmp_path / "other" / "model.pt"
    other.parent.mkdir()
    shutil.copy(model, other)
    with other.open("ab") as f:
        f.write(b"\0")  # another file: another hash
    with pytest.raises(DatasetError, match="steer_sha256"):
        collect(out, 20, seed=2, workers=1, chunk_episodes=1, progress=False, policy="steer", steer_model=other)
    with pytest.raises(DatasetError, match="--steer-model"):
        collect(tmp_path / "none", 10, seed=2, workers=1, progress=False, policy="steer")
    with pytest.raises(DatasetError, match="--steer-model"):
        collect(tmp_path / "none", 10, seed=2, workers=1, progress=False, steer_model=model)
    with pytest.raises(DatasetError, match="not mode nonlinear"):
        collect(tmp_path / "nl", 10, seed=2, workers=1, progress=False, policy="steer", steer_model=model,
                mode="nonlinear")
