"""Bootstrap intervals of E1 by tower size, of the paired difference of two models' E1 on the same test
placements (whether a retrained model moved beyond chance), and of the ratio of two test parts' E1.

A size's E1 is the mean over the stable placements' nodes (:func:`mogan_sym.models.metrics.table_from`); the
nodes of one placement are not independent draws, so the resampling unit is the placement (a test graph): each
placement brings its nodes' error sum and count, and a resample's E1 is the ratio of the sums. The interval is
scipy's BCa bootstrap of that statistic. It speaks of these test placements' sampling (the objects of a part
are fixed), and is None below :data:`LEAST` placements.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np
from scipy.stats import DegenerateDataWarning, bootstrap

from mogan_sym.models.metrics import NodeErrors

RESAMPLES = 2000
LEAST = 10  # placements: fewer give no interval


def _placements(err: NodeErrors, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Per stable size-``k`` placement: the sum of its nodes' |E1| error, and its node count."""
    nodes = (err.size == k) & ~err.collapsed
    graphs, at = np.unique(err.graph[nodes], return_inverse=True)
    sums = np.bincount(at, weights=err.e1[nodes], minlength=len(graphs))
    return sums, np.bincount(at, minlength=len(graphs)).astype(float)


def _bca(samples: tuple[np.ndarray, ...], statistic: Callable, paired: bool, level: float,
         seed: int) -> list[float] | None:
    """scipy's BCa interval of ``statistic`` over index samples; a point where every resample agrees (two
    identical models), None where BCa fails otherwise."""
    with warnings.catch_warnings():  # a degenerate distribution is told apart below
        warnings.simplefilter("ignore", (DegenerateDataWarning, RuntimeWarning))
        res = bootstrap(samples, statistic, paired=paired, vectorized=True, confidence_level=level,
                        n_resamples=RESAMPLES, method="BCa", rng=np.random.default_rng(seed))
    dist = res.bootstrap_distribution
    if np.ptp(dist) <= 1e-12 * max(1.0, float(np.abs(dist).max())):
        point = float(np.median(dist))
        return [point, point]
    lo, hi = res.confidence_interval
    return [float(lo), float(hi)] if np.isfinite(lo) and np.isfinite(hi) else None


def _mean_of(sums: np.ndarray, counts: np.ndarray) -> Callable:
    """The E1 of a resample of placement indices (``axis``: scipy's vectorised resamples)."""
    return lambda i, axis=-1: sums[i].sum(axis=axis) / counts[i].sum(axis=axis)


def _difference(a: Callable, b: Callable) -> Callable:
    return lambda i, axis=-1: a(i, axis) - b(i, axis)


def _quotient(a: Callable, b: Callable) -> Callable:
    return lambda i, j, axis=-1: a(i, axis) / b(j, axis)


def e1_intervals(err: NodeErrors, level: float = 0.95, seed: int = 0) -> dict[int, list[float] | None]:
    """{size: [lo, hi]}: the ``level`` interval of E1 (dm) at each tower size, resampling placements
    (None where fewer than :data:`LEAST` placements stood)."""
    out: dict[int, list[float] | None] = {}
    for k in sorted(set(err.graph_size.tolist())):
        sums, counts = _placements(err, int(k))
        out[int(k)] = (None if len(sums) < LEAST else
                       _bca((np.arange(len(sums)),), _mean_of(sums, counts), True, level, seed))
    return out


def e1_difference(new: NodeErrors, old: NodeErrors, level: float = 0.95, seed: int = 0) -> dict[int, dict]:
    """{size: {diff_dm, lo, hi}}: E1 of ``new`` less E1 of ``old`` on the same placements (a paired bootstrap:
    one resample of placements scores both), with its ``level`` interval (lo, hi None below :data:`LEAST`
    placements). Both must score the same test graphs in the same order."""
    if not (np.array_equal(new.graph_size, old.graph_size) and np.array_equal(new.collapsed, old.collapsed)
            and np.array_equal(new.graph, old.graph)):
        raise ValueError("e1_difference: the two models were scored on different test placements")
    out = {}
    for k in sorted(set(new.graph_size.tolist())):
        sums_new, counts = _placements(new, int(k))
        sums_old, _ = _placements(old, int(k))
        if not len(counts):
            continue
        a, b = _mean_of(sums_new, counts), _mean_of(sums_old, counts)
        every = np.arange(len(counts))
        iv = (None if len(counts) < LEAST else
              _bca((every,), _difference(a, b), True, level, seed))
        out[int(k)] = {"diff_dm": float(a(every) - b(every)), "lo": iv and iv[0], "hi": iv and iv[1]}
    return out


def ratio_intervals(errs: NodeErrors, over: NodeErrors, level: float = 0.95, seed: int = 0) -> dict[int, list[float]]:
    """{size: [lo, hi]}: the ``level`` interval of E1 on ``errs`` over E1 on ``over`` (two independent test parts,
    each resampling its own placements) at each size where both have :data:`LEAST` stable placements."""
    out = {}
    for k in sorted(set(errs.graph_size.tolist()) & set(over.graph_size.tolist())):
        (sa, ca), (sb, cb) = _placements(errs, int(k)), _placements(over, int(k))
        if len(sa) < LEAST or len(sb) < LEAST or not sb.sum():
            continue
        a, b = _mean_of(sa, ca), _mean_of(sb, cb)
        iv = _bca((np.arange(len(sa)), np.arange(len(sb))), _quotient(a, b), False, level, seed)
        if iv is not None:
            out[int(k)] = iv
    return out
