"""Statistics for tables of successes: Wilson intervals, exact McNemar tests on paired tasks, and Fisher's
exact test where two rates come from different tasks.

Every method of an evaluation is run on the same tasks, so two methods are compared task by
task: only the tasks one of them solved and the other did not (the discordant pairs) carry
information, and under "no difference" each of those falls either way with probability 1/2
(the exact McNemar test is that binomial test). A total gets the Wilson score interval, which
keeps its coverage at rates near 100 %, where the normal approximation does not. Rates on different
sets (a tier of novel objects beside the inventory's sets) cannot be paired: Fisher's exact test compares them.
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping
from dataclasses import dataclass
from itertools import combinations
from typing import TypeVar

from scipy.stats import binomtest, fisher_exact

K = TypeVar("K", bound=Hashable)  # a task's key

ALPHA = 0.05  # the significance level the reports state their verdicts at


@dataclass(frozen=True)
class Interval:
    """A success rate with its Wilson interval (``level``, default 95 %)."""

    successes: int
    total: int
    low: float
    high: float
    level: float = 0.95

    @property
    def rate(self) -> float:
        return self.successes / self.total if self.total else 0.0

    def to_dict(self) -> dict:
        return {"successes": self.successes, "total": self.total, "rate": round(self.rate, 4),
                "low": round(self.low, 4), "high": round(self.high, 4), "level": self.level}

    def text(self) -> str:
        """``211/240 = 87.9 % [83.2, 91.5]``."""
        if not self.total:
            return "0/0"
        return (f"{self.successes}/{self.total} = {100 * self.rate:.1f} % "
                f"[{100 * self.low:.1f}, {100 * self.high:.1f}]")


def wilson(successes: int, total: int, level: float = 0.95) -> Interval:
    """The Wilson score interval of ``successes`` out of ``total`` (0/0: the whole of [0, 1])."""
    if total == 0:
        return Interval(0, 0, 0.0, 1.0, level)
    ci = binomtest(successes, total).proportion_ci(level, method="wilson")
    return Interval(successes, total, float(ci.low), float(ci.high), level)


def unpaired_p(successes_a: int, total_a: int, successes_b: int, total_b: int) -> float:
    """Fisher's exact two-sided p-value of two success rates on different tasks (1.0 where one has none)."""
    if not total_a or not total_b:
        return 1.0
    table = [[successes_a, total_a - successes_a], [successes_b, total_b - successes_b]]
    return float(fisher_exact(table).pvalue)


@dataclass(frozen=True)
class Paired:
    """An exact McNemar test of two methods on the same tasks."""

    a: str
    b: str
    tasks: int  # tasks both were run on
    only_a: int  # tasks a solved and b did not
    only_b: int
    p_value: float

    @property
    def significant(self) -> bool:
        return self.p_value < ALPHA

    def to_dict(self) -> dict:
        return {"a": self.a, "b": self.b, "tasks": self.tasks, "only_a": self.only_a, "only_b": self.only_b,
                "p_value": round(self.p_value, 4), "significant": self.significant}

    def text(self) -> str:
        verdict = "significant" if self.significant else "not significant"
        return (f"{self.a} vs {self.b}: {self.only_a} tasks only {self.a} solved, {self.only_b} only {self.b} "
                f"(of {self.tasks}); exact McNemar p = {self.p_value:.3g}, {verdict} at {ALPHA:g}")


def mcnemar(a: str, b: str, outcomes_a: Mapping[K, bool], outcomes_b: Mapping[K, bool]) -> Paired:
    """The exact McNemar test of method ``a`` against ``b`` over the tasks both have an outcome for."""
    shared = outcomes_a.keys() & outcomes_b.keys()
    only_a = sum(1 for t in shared if outcomes_a[t] and not outcomes_b[t])
    only_b = sum(1 for t in shared if outcomes_b[t] and not outcomes_a[t])
    n = only_a + only_b
    p = 1.0 if n == 0 else float(binomtest(only_a, n, 0.5).pvalue)
    return Paired(a, b, len(shared), only_a, only_b, p)


def all_pairs(outcomes: Mapping[str, Mapping[K, bool]]) -> list[Paired]:
    """The exact McNemar test of every pair of methods (in the mapping's order) on their shared tasks."""
    return [mcnemar(a, b, outcomes[a], outcomes[b]) for a, b in combinations(outcomes, 2)]
