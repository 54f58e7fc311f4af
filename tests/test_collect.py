"""Collection: deterministic whatever the workers, resumable after SIGKILL, exact point counts."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from mogan_sym.collect import collect, run_episode
from mogan_sym.data import load_dataset
from mogan_sym.data.stats import dataset_stats
from mogan_sym.errors import DatasetError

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
           "from mogan_sym.collect import collect; "
           f"collect({str(out)!r}, {POINTS}, seed=7, workers=1, chunk_episodes=2, progress=False)"]
    proc = subprocess.Popen(cmd, start_new_session=True, stderr=subprocess.DEVNULL)
    deadline = time.time() + 60
    while time.time() < deadline:
        m = out / "manifest.json"
        if m.exists() and len(json.loads(m.read_text())["chunks"]) >= 2:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    have = json.loads((out / "manifest.json").read_text())["chunks"]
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
