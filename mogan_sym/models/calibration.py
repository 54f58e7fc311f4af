"""Calibration of a model's uncertainty: reliability of the collapse probability (E3) in equal-
width bins with the expected calibration error, coverage of E1 intervals (mean +- z spread), and
the two maps fitted on validation data only (Platt scaling of E3, a widening factor of the E1 spread)."""

from __future__ import annotations

from statistics import NormalDist

import numpy as np
from scipy.optimize import minimize

LEVELS = (0.683, 0.9, 0.95)  # two-sided normal interval levels whose coverage is reported


def reliability(p: np.ndarray, y: np.ndarray, bins: int = 10) -> dict:
    """{"ece", "brier", "n", "bins": [{lo, hi, n, p_mean, rate}]} of probabilities ``p`` against 0/1 ``y``."""
    p, y = np.asarray(p, float), np.asarray(y, float)
    idx = np.minimum((p * bins).astype(int), bins - 1)
    rows, ece = [], 0.0
    for b in range(bins):
        m = idx == b
        n = int(m.sum())
        p_mean = float(p[m].mean()) if n else None
        rate = float(y[m].mean()) if n else None
        row = {"lo": b / bins, "hi": (b + 1) / bins, "n": n, "p_mean": p_mean, "rate": rate}
        if p_mean is not None and rate is not None:  # (n > 0)
            ece += n / len(p) * abs(p_mean - rate)
        rows.append(row)
    return {"ece": float(ece), "brier": float(((p - y) ** 2).mean()), "n": int(len(p)), "bins": rows}


def z_of(level: float) -> float:
    """The half width, in standard deviations, of a two-sided normal interval of ``level``."""
    return NormalDist().inv_cdf(0.5 + level / 2)


def coverage(ratio: np.ndarray, levels: tuple[float, ...] = LEVELS) -> dict[str, float]:
    """{level: the share of |error| / spread within z(level)} over every E1 component."""
    r = np.asarray(ratio, float).ravel()
    return {f"{lv:g}": float((r <= z_of(lv)).mean()) for lv in levels}


def fit_platt(p: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """(a, b) minimising the log loss of sigmoid(a logit(p) + b) against ``y``."""
    p = np.clip(np.asarray(p, float), 1e-6, 1 - 1e-6)
    t, y = np.log(p / (1 - p)), np.asarray(y, float)

    def nll(ab: np.ndarray) -> float:
        z = ab[0] * t + ab[1]
        return float(np.mean(np.logaddexp(0.0, z) - y * z))

    a, b = minimize(nll, np.array([1.0, 0.0]), method="Nelder-Mead", options={"xatol": 1e-4, "fatol": 1e-7}).x
    return float(a), float(b)


def apply_platt(p: np.ndarray, ab: tuple[float, float]) -> np.ndarray:
    p = np.clip(np.asarray(p, float), 1e-6, 1 - 1e-6)
    z = ab[0] * np.log(p / (1 - p)) + ab[1]
    return 1 / (1 + np.exp(-z))


def fit_e1_scale(ratio: np.ndarray, level: float = 0.9) -> float:
    """The factor that makes mean +- z(level) x factor x spread cover ``level`` of the components."""
    return float(np.quantile(np.asarray(ratio, float).ravel(), level) / z_of(level))
