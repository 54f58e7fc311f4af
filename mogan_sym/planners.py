"""The planners by name (``solve.py --planner NAME``): each gives the plan of a task under an
oracle. A new planner is one function registered here; ``auto``, the default, picks one by the
task's size."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from mogan_sym.planning.oracle import Oracle
from mogan_sym.planning.search import Progress, SearchProblem, SearchResult, search
from mogan_sym.settings import settings

if TYPE_CHECKING:
    from mogan_sym.planning.spec import Task

Planner = Callable[["Task", Oracle, "Progress | None"], SearchResult]
PLANNERS: dict[str, Planner] = {}


def register_planner(name: str) -> Callable[[Planner], Planner]:
    """Register a planner under ``name`` (``solve.py --planner name``)."""
    def add(planner: Planner) -> Planner:
        PLANNERS[name] = planner
        return planner
    return add


def planner(name: str) -> Planner:
    """The planner registered as ``name``."""
    if name not in PLANNERS:
        raise ValueError(f"unknown planner {name!r} (known: {', '.join(PLANNERS)})")
    return PLANNERS[name]


@register_planner("search")
def plan_search(task: Task, oracle: Oracle, progress: Progress | None = None) -> SearchResult:
    """Best-first branch-and-bound over the oracle (:mod:`mogan_sym.planning.search`)."""
    return search(SearchProblem.of(task, oracle), progress)


@register_planner("bilevel")
def plan_symbolic(task: Task, oracle: Oracle, progress: Progress | None = None) -> SearchResult:
    """Fast Downward's proposals over the learned symbols, checked by the oracle and refined by
    the search; beyond ``Settings.small`` objects no proposal, the search's dive refined by the
    hill climb (:mod:`mogan_sym.symbols.bilevel`)."""
    from mogan_sym.symbols.bilevel import plan_bilevel  # unified-planning loads only when asked

    return plan_bilevel(task, oracle)


@register_planner("auto")
def plan_auto(task: Task, oracle: Oracle, progress: Progress | None = None) -> SearchResult:
    """The search up to ``Settings.bilevel_above`` objects, the bilevel planner beyond."""
    return PLANNERS[auto_choice(task)](task, oracle, progress)


def auto_choice(task: Task) -> str:
    """The planner ``auto`` runs for ``task``."""
    return "bilevel" if len(task.objects) > settings().bilevel_above else "search"
