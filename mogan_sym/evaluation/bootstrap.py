"""Bootstrap intervals of E1 by tower size, and of the paired difference of two models' E1 on the same test
placements -- whether a retrained model's figures moved beyond their interval.

A size's E1 is the mean over the stable placements' nodes (:func:`mogan_sym.models.metrics.table_from`); the
nodes of one placement are not independent draws, so the resampling unit is the placement (a test graph): each
placement brings its nodes' error sum and count, and a resample's E1 is the ratio of the sums. The interval is
scipy's BCa bootstrap of that ratio.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.stats import DegenerateDataWarning, bootstrap

from mogan_sym.models.metrics import NodeErrors

RESAMPLES = 2000


def _placements(err: NodeErrors, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Per stable size-``k`` placement: the sum of its nodes' |E1| error, and its node count."""
    nodes = (err.size == k) & ~err.collapsed
    graphs, at = np.unique(err.graph[nodes], return_inverse=True)
    sums = np.bincount(at, weights=err.e1[nodes], minlength=len(graphs))
    return sums, np.bincount(at, minlength=len(graphs)).astype(float)


def _ratio(*samples: np.ndarray, axis: int = -1) -> np.ndarray:
    sums, counts = samples[0], samples[-1]
    out = sums.sum(axis=axis) / counts.sum(axis=axis)
    if len(samples) == 3:  # (new sums, old sums, counts): the difference new - old
        out = out - samples[1].sum(axis=axis) / counts.sum(axis=axis)
    return out


def _interval(samples: tuple[np.ndarray, ...], level: float, seed: int) -> list[float] | None:
    if len(samples[0]) < 2:
        return None
    with warnings.catch_warnings():  # a degenerate sample (two identical models) is handled below
        warnings.simplefilter("ignore", (DegenerateDataWarning, RuntimeWarning))
        res = bootstrap(samples, _ratio, paired=True, vectorized=True, confidence_level=level,
                        n_resamples=RESAMPLES, method="BCa", rng=np.random.default_rng(seed))
    lo, hi = res.confidence_interval
    if not (np.isfinite(lo) and np.isfinite(hi)):  # BCa degenerates where every resample agrees
        lo = hi = float(_ratio(*samples))
    return [float(lo), float(hi)]


def e1_intervals(err: NodeErrors, level: float = 0.95, seed: int = 0) -> dict[int, list[float] | None]:
    """{size: [lo, hi]}: the ``level`` interval of E1 (dm) at each tower size, resampling placements
    (None where fewer than two placements stood)."""
    return {int(k): _interval(_placements(err, int(k)), level, seed) for k in sorted(set(err.graph_size.tolist()))}


def e1_difference(new: NodeErrors, old: NodeErrors, level: float = 0.95, seed: int = 0) -> dict[int, dict]:
    """{size: {diff_dm, lo, hi}}: E1 of ``new`` less E1 of ``old`` on the same placements (a paired bootstrap),
    with its ``level`` interval. Both must score the same test graphs in the same order."""
    if not (np.array_equal(new.graph_size, old.graph_size) and np.array_equal(new.collapsed, old.collapsed)
            and np.array_equal(new.graph, old.graph)):
        raise ValueError("e1_difference: the two models were scored on different test placements")
    out = {}
    for k in sorted(set(new.graph_size.tolist())):
        sums_new, counts = _placements(new, int(k))
        sums_old, _ = _placements(old, int(k))
        if not len(counts):
            continue
        diff = float(_ratio(sums_new, sums_old, counts))
        iv = _interval((sums_new, sums_old, counts), level, seed) or [diff, diff]
        out[int(k)] = {"diff_dm": diff, "lo": iv[0], "hi": iv[1]}
    return out


def _of_parts(*samples: np.ndarray, axis: int = -1) -> np.ndarray:
    """E1 of the first part over E1 of the second, each part a (sums, counts) pair of rows."""
    a, b = samples
    return (a[0].sum(axis=axis) / a[1].sum(axis=axis)) / (b[0].sum(axis=axis) / b[1].sum(axis=axis))


def ratio_intervals(errs: NodeErrors, over: NodeErrors, level: float = 0.95, seed: int = 0) -> dict[int, list[float]]:
    """{size: [lo, hi]}: the ``level`` interval of E1 on ``errs`` over E1 on ``over`` (two independent test parts,
    each resampling its own placements) at each size both have stable placements in."""
    out = {}
    for k in sorted(set(errs.graph_size.tolist()) & set(over.graph_size.tolist())):
        a, b = (np.vstack(_placements(e, int(k))) for e in (errs, over))
        if a.shape[1] < 2 or b.shape[1] < 2 or not b[0].sum():
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", (DegenerateDataWarning, RuntimeWarning))
            res = bootstrap((a, b), _of_parts, axis=-1, vectorized=True, confidence_level=level,
                            n_resamples=RESAMPLES, method="BCa", rng=np.random.default_rng(seed))
        lo, hi = res.confidence_interval
        if np.isfinite(lo) and np.isfinite(hi):
            out[int(k)] = [float(lo), float(hi)]
    return out
