"""Prediction error on the fixed test sets: the layout `evaluate.py prediction --json` prints,
the floor beside it, and the breakdowns (here on the fixture shards standing in for the parts)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from mogan_sym.collection.testset import PARTS

ROOT = Path(__file__).resolve().parent.parent
SHARD = {"linear": ROOT / "tests/fixtures/linear_shard", "nonlinear": ROOT / "tests/fixtures/bridge_shard"}


@pytest.fixture(scope="module")
def test_set(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("test_set")
    for mode, parts in PARTS.items():
        for p in parts:
            (root / mode).mkdir(exist_ok=True)
            (root / mode / p.name).symlink_to(SHARD[mode], target_is_directory=True)
    return root


def test_prediction_json_has_floor_beside_each_size(test_set):
    out = subprocess.run([sys.executable, "scripts/evaluate.py", "prediction", "--json", "--test", str(test_set),
                          "--plot", str(test_set / "p.png")], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout)
    assert {"mogan", "mds", "bridge", "calibration"} <= set(got) and {"mogan", "mogaan", "moffan"} <= set(got["bridge"])
    if (ROOT / "learned/linear/mogan/ensemble").is_dir():  # what ships is the ensemble; its first member beside it
        assert "mogan-single" in got
    cal = got["calibration"]["linear"]["mogan"]
    assert len(cal["e3"]["bins"]) == 10 and sum(b["n"] for b in cal["e3"]["bins"]) == 100
    assert 0.0 <= cal["e3"]["ece"] <= 1.0
    row = got["mogan"]["1"]
    assert {"e1_dm", "e2_dm", "e3", "brier", "n", "floor_dm"} <= set(row)
    # the stand-in repeats are the same points: the floor is 0; the tall part scores no size < 9
    assert row["floor_dm"] == 0.0
    # ... and every placement that stood is one of the floor's: the like-for-like E1 is the size's E1
    assert all(r["e1_floor_set_dm"] == pytest.approx(r["e1_dm"]) for r in got["mogan"].values() if r["e1_dm"])
    assert sum(r["n"] for r in got["mogan"].values()) == 100  # every fixture point, once
    assert 0.0 <= row["brier"] <= row["e3"] <= 1.0


def test_prediction_text_names_worst_pairs_and_depth(test_set):
    from mogan_sym.evaluation import suite as ev

    text = ev.prediction_text(ev.prediction_details(test=test_set))
    assert "floor E1" in text and "worst below|placed pairs" in text and "E1 by depth below the top: 0:" in text
    assert "E1 on the floor's own placements" in text


def test_a_missing_test_set_is_one_line_naming_the_folder(tmp_path):
    out = subprocess.run([sys.executable, "scripts/evaluate.py", "prediction", "--test", str(tmp_path / "none")],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines()[-1].startswith(f"error: {tmp_path / 'none'}/linear/random: no test set")


def test_compare_models_trains_each_variant_on_the_same_split(tmp_path):
    out = tmp_path / "compare.json"
    r = subprocess.run([sys.executable, "scripts/compare_models.py", "--data", str(SHARD["linear"]), "--epochs", "2",
                        "--variants", "rise,paper", "--out", str(out)], cwd=ROOT, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    got = json.loads(out.read_text())
    assert set(got) == {"rise@100", "paper@100"}
    assert got["rise@100"]["parameters"] != got["paper@100"]["parameters"]  # the paper's has no residual layer
    assert got["rise@100"]["val"].keys() == got["paper@100"]["val"].keys()  # one split for both
    bad = subprocess.run([sys.executable, "scripts/compare_models.py", "--data", str(SHARD["linear"]),
                          "--variants", "nope"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "--variants: unknown nope" in bad.stderr


def test_learning_curve_scores_each_training_size_on_the_test_set(test_set, tmp_path):
    out = tmp_path / "curve"
    r = subprocess.run([sys.executable, "scripts/learning_curve.py", "--data", str(SHARD["linear"]), "--points",
                        "50,100", "--epochs", "2", "--test", str(test_set), "--out", str(out)], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    rows = json.loads(Path(f"{out}.json").read_text())
    assert set(rows) == {"50", "100"} and Path(f"{out}.png").stat().st_size > 0
    cards = [json.loads((out / f"mogan_{n}" / "card.json").read_text()) for n in (50, 100)]
    assert [c["data"]["points"] for c in cards] == [50, 100]
    assert cards[0]["architecture"]["e1"] == "geo"  # the shipped configuration


def test_a_cards_test_set_record_is_the_checkpoint_alone(test_set, tmp_path):
    """A checkpoint's card describes that checkpoint: with an ensemble folder beside it, the card
    still records its own errors (the ensemble's are `evaluate.py prediction`'s)."""
    import shutil

    from mogan_sym.evaluation.prediction import TestGraphs, score
    from mogan_sym.learning.fit import record_testset

    src = ROOT / "learned/linear/mogan"
    if not (src / "ensemble").is_dir():
        pytest.skip("no shipped ensemble")
    dst = tmp_path / "mogan"
    shutil.copytree(src, dst)
    rec = record_testset(dst / "model.pt", test_set)
    tg = TestGraphs("linear", test_set)
    alone, together = score(dst / "model.pt", tg, ensemble=False), score(dst / "model.pt", tg)
    assert together["members"] > 1 and alone["table"] != together["table"]
    assert rec["by_size"] == {str(k): v for k, v in alone["table"].items()}
    assert json.loads((dst / "card.json").read_text())["metrics"]["testset"]["by_size"] == rec["by_size"]


def _errors(e1, sizes, collapsed=None):
    import numpy as np

    from mogan_sym.models.metrics import NodeErrors

    sizes = np.asarray(sizes)
    graph = np.repeat(np.arange(len(sizes)), sizes)
    col = np.zeros(len(sizes), bool) if collapsed is None else np.asarray(collapsed)
    zeros = np.zeros(len(sizes))
    return NodeErrors(graph, np.repeat(sizes, sizes), graph * 0, np.asarray(e1, float), np.asarray(e1, float),
                      np.repeat(col, sizes), zeros, col.astype(float), sizes)


def test_e1_intervals_resample_placements_and_the_paired_difference_sees_a_shift():
    import numpy as np

    from mogan_sym.evaluation.bootstrap import e1_difference, e1_intervals
    from mogan_sym.models.metrics import table_from

    rng = np.random.default_rng(3)
    sizes = rng.integers(1, 4, 300)
    e1 = np.repeat(rng.exponential(0.05, 300), sizes) * rng.uniform(0.9, 1.1, int(sizes.sum()))  # per placement
    err = _errors(e1, sizes, rng.random(300) < 0.1)
    table, ci = table_from(err), e1_intervals(err)
    for k, (lo, hi) in ci.items():
        assert lo < table[k]["e1_dm"] < hi and hi - lo < 0.05
    # one placement's nodes move together: the interval is the placements', wider than if the nodes were draws
    k3 = (err.size == 3) & ~err.collapsed
    node_se = err.e1[k3].std() / np.sqrt(k3.sum())
    assert ci[3][1] - ci[3][0] > 1.3 * 2 * 1.96 * node_se
    first = err.collapsed[np.r_[0, np.cumsum(sizes)[:-1]]]  # each placement's collapse flag
    worse = _errors(e1 + rng.uniform(0.0, 0.02, len(e1)), sizes, first)  # 0.01 dm worse on average, noisily
    d = e1_difference(worse, err)
    assert all(0 < r["lo"] < r["diff_dm"] < r["hi"] and abs(r["diff_dm"] - 0.01) < 0.002 for r in d.values())
    noisy = _errors(e1 * rng.uniform(0.5, 1.5, len(e1)), sizes, first)  # no better, no worse
    assert all(r["lo"] < 0 < r["hi"] for r in e1_difference(noisy, err).values())
    assert e1_difference(err, err)[1] == {"diff_dm": 0.0, "lo": 0.0, "hi": 0.0}  # identical: a point
    few = _errors(e1[:sizes[:5].sum()], sizes[:5], first[:5])
    assert set(e1_intervals(few).values()) == {None}  # too few placements for an interval
    with pytest.raises(ValueError, match="different test placements"):
        e1_difference(_errors(e1[:-sizes[-1]], sizes[:-1]), err)


def test_against_flags_a_model_worse_beyond_the_old_interval():
    import numpy as np

    from mogan_sym.evaluation import suite as ev
    from mogan_sym.evaluation.bootstrap import e1_intervals
    from mogan_sym.models.metrics import table_from

    rng = np.random.default_rng(4)
    sizes = np.repeat([1, 2], 200)
    e1 = rng.exponential(0.02, int(sizes.sum()))
    e1_worse = e1.copy()
    e1_worse[:200] *= rng.uniform(1.05, 1.09, 200)  # size 1 (nodes 0-199): a little worse everywhere
    e1_worse[200:] *= 2  # size 2: twice as far off

    def details(e):
        err = _errors(e, sizes)
        table = table_from(err)
        for k, iv in e1_intervals(err).items():
            table[k]["e1_ci_dm"] = iv
        return {"linear": {"mogan": {"table": table, "errors": err}}}

    rows = ev.against(details(e1_worse), details(e1))["linear"]["mogan"]
    assert rows[2]["worse"] and rows[2]["above"] and rows[2]["lo"] > 0
    # the paired test sees the small change the old interval (the test set's own sampling) does not
    assert rows[1]["worse"] and not rows[1]["above"] and not rows[1]["better"]
    text = ev.against_text({"linear": {"mogan": rows}}, Path("old/learned"))
    assert text.splitlines()[-1].endswith("worse at sizes 1, 2, better at none, above before's interval at size 2")
    back = ev.against(details(e1), details(e1_worse))["linear"]["mogan"]
    assert back[1]["better"] and back[2]["better"] and not back[1]["worse"]
    same = ev.against(details(e1), details(e1))["linear"]["mogan"]
    assert all(r["diff_dm"] == 0 and not (r["worse"] or r["better"] or r["above"]) for r in same.values())


def test_prediction_against_another_learned_folder(test_set, tmp_path):
    import shutil

    old = tmp_path / "learned"
    shutil.copytree(ROOT / "learned", old)
    out = subprocess.run([sys.executable, "scripts/evaluate.py", "prediction", "--json", "--test", str(test_set),
                          "--plot", str(tmp_path / "p.png"), "--against", str(old)], cwd=ROOT, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout)["against"]
    assert {"mogan", "mds"} <= set(got["linear"]) and {"mogan", "mogaan", "moffan"} <= set(got["bridge"])
    row = got["linear"]["mogan"]["1"]
    assert row["diff_dm"] == 0 and row["e1_dm"] == row["old_e1_dm"] and not row["worse"]
    assert row["old_e1_ci_dm"][0] <= row["e1_dm"] <= row["old_e1_ci_dm"][1]
    shutil.rmtree(old / "linear" / "mds")  # an earlier version without a model: the others are still compared
    out = subprocess.run([sys.executable, "scripts/evaluate.py", "prediction", "--test", str(test_set),
                          "--plot", str(tmp_path / "p.png"), "--against", str(old)], cwd=ROOT, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.split(f"Against {old}")[1].splitlines()
    assert any(x.startswith("linear mogan: 1: ") for x in lines) and not any(x.startswith("linear mds") for x in lines)
    (old / "autoencoder" / "model.pt").unlink()
    bad = subprocess.run([sys.executable, "scripts/evaluate.py", "prediction", "--test", str(test_set), "--plot",
                          str(tmp_path / "p.png"), "--against", str(old)], cwd=ROOT, capture_output=True, text=True,
                         timeout=600)
    assert bad.returncode == 2 and str(old / "autoencoder" / "model.pt") in bad.stderr.strip().splitlines()[-1]


def test_the_ratio_of_two_parts_errors_has_an_interval_around_it():
    import numpy as np

    from mogan_sym.evaluation.bootstrap import ratio_intervals

    rng = np.random.default_rng(5)
    sizes_a, sizes_b = rng.integers(1, 3, 400), rng.integers(1, 3, 600)
    a = _errors(rng.exponential(0.04, int(sizes_a.sum())), sizes_a)  # twice the error of b
    b = _errors(rng.exponential(0.02, int(sizes_b.sum())), sizes_b)
    ci = ratio_intervals(a, b)
    assert set(ci) == {1, 2} and all(lo < 2 < hi and lo > 1.5 for lo, hi in ci.values())
    few = _errors(np.array([0.1]), np.array([1]))
    assert ratio_intervals(few, b) == {}  # one placement: no interval
