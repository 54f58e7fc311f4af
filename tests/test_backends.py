"""The Ray backend against a local Ray instance: the same dataset hash as local processes, a
killed Ray collection resumes, and the plan evaluation's table equals the local one (marker
``ray``, ~50 s: ``python -m pytest -m ray``, which .ci/run runs after the default suite)."""

from __future__ import annotations

import sys

import pytest

from mogan_sym import backends
from mogan_sym.collection.exploration import collect
from mogan_sym.errors import MoganError
from tests.collect_helpers import chunk_files, kill_after_chunks

ray = pytest.importorskip("ray")  # the optional extra: pip install -e '.[ray]' (CI installs it)

POINTS = 40


@pytest.fixture(scope="module")
def local_ref(tmp_path_factory):
    return collect(tmp_path_factory.mktemp("local") / "ds", POINTS, seed=9, workers=2, chunk_episodes=2,
                   progress=False)


@pytest.fixture
def on_ray():
    backends.configure("ray")
    yield
    backends.configure("local")
    ray.shutdown()


@pytest.mark.ray
def test_ray_collection_gives_the_local_hash(local_ref, tmp_path, on_ray):
    r = collect(tmp_path / "ray", POINTS, seed=9, workers=2, chunk_episodes=2, progress=False)
    assert ray.is_initialized()  # the chunks really went through Ray
    assert (r.points, r.sha256) == (local_ref.points, local_ref.sha256)


@pytest.mark.ray
def test_a_killed_ray_collection_resumes_to_the_same_hash(local_ref, tmp_path):
    out = tmp_path / "killed"
    cmd = [sys.executable, "-c", "from mogan_sym import backends; backends.configure('ray'); "
           "from mogan_sym.collection.exploration import collect; "
           f"collect({str(out)!r}, {POINTS}, seed=9, workers=2, chunk_episodes=2, progress=False)"]
    have = kill_after_chunks(cmd, out, timeout=120.0)
    assert len(have) >= 2 and sum(c["points"] for c in have.values()) < POINTS  # killed mid-way
    files = chunk_files(out, have)
    backends.configure("ray")
    try:
        r = collect(out, POINTS, seed=9, workers=2, chunk_episodes=2, progress=False)
    finally:
        backends.configure("local")
        ray.shutdown()
    assert (r.points, r.sha256) == (local_ref.points, local_ref.sha256)
    assert chunk_files(out, have) == files  # the finished chunks kept, not computed again


@pytest.mark.ray
def test_plan_evaluation_on_ray_equals_local():
    from mogan_sym.evaluation.plan_runs import PlanRun, run_plans

    local = run_plans(PlanRun(("mds", "random"), (2,), 1, seed=5, workers=2))
    backends.configure("ray")
    try:
        on_ray = run_plans(PlanRun(("mds", "random"), (2,), 1, seed=5, workers=2))
    finally:
        backends.configure("local")
        ray.shutdown()
    strip = lambda r: {m: {t: {s: {k: v for k, v in c.items() if k != "seconds"} for s, c in cells.items()}
                           for t, cells in per.items()} for m, per in r["results"].items()}
    assert strip(on_ray) == strip(local) and on_ray["sets"] == local["sets"]


def test_bad_backend_options_are_one_line_errors():
    with pytest.raises(MoganError, match="--backend: unknown backend 'spark'"):
        backends.configure("spark")
    with pytest.raises(MoganError, match="--address: an address is for --backend ray"):
        backends.configure("local", "10.0.0.1:6379")
