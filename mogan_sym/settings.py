"""The planners' defaults in one typed place: what a spec or a caller does not set.

``settings()`` is the value in force; ``overridden(**changes)`` changes it inside a ``with``
block (a test, an experiment), so nothing else has to thread a constant through. A spec's own
keys (``max_plan_risk``, ``objective.slack``, ``budget``) override these for its task.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass, replace
from typing import Any


@dataclass(frozen=True)
class Settings:
    # The plan-risk limit: plans whose risk 1 - prod(1 - p_i) passes it are cut. On the
    # plan-success protocol's seed 0 (240 tasks, with the slack below) 0.3 / 0.4 / 0.5 / 0.7 / 1.0
    # verify 215 / 218 / 217 / 216 / 216: alike within the protocol's noise.
    max_plan_risk: float = 0.5
    # An objective's slack as a share of its tolerance: the safest plan within that much of the
    # best predicted score is chosen. Seed 0: slack 0 verifies 209 of 240 tasks, 0.5 and 1.0 217.
    slack: float = 1.0
    # The search's budget when a spec gives none: a plan's states expanded, seconds of wall time
    # (a user's cap), and states per oracle call (wide batches keep a learned model's forward
    # passes large; the simulator asks for fewer).
    expansions: int = 500_000
    seconds: float = 60.0
    width: int = 64
    # Bilevel planning. Up to ``small`` objects, A* with LM-cut proves the cheapest symbolic plan
    # within seconds; beyond, LAMA's first plan on the smaller problem without the risk counter.
    small: int = 6
    # Proposals at most: up to ``small`` objects; beyond with use_all: false; beyond with use_all:
    # true. Beyond ``small`` none: with use_all: true the pair contexts the symbols come from cannot
    # see a tall column's risk, so no proposal holds; with use_all: false LAMA's first plan is a short
    # column (one object of 15 for a tallest tower) that the search must rebuild in its refinement
    # time; the dive's first plan climbed for ``climb_rounds`` rounds was better on 25 of 72 tasks,
    # worse on 14, and stood in PyBullet on 69 against 54 (docs/symbols.md, "Beyond six objects";
    # python scripts/bench_auto.py climb --seeds 101,102,103,104,105,106 --rounds 4).
    proposals: tuple[int, int, int] = (4, 0, 0)
    # How long A* may take (up to ``small`` objects; larger: LAMA alone), at most half of what is left.
    optimal_seconds: tuple[float, float] = (15.0, 0.0)
    # Refinement of a checked proposal, or of a dive's plan up to ``small`` objects, when the spec
    # asks for none (beyond ``small`` the dive's plan is refined by ``climb_rounds``).
    refine_seconds: float = 1.0
    # Rounds of the plan-space hill climb that refines the dive's plan beyond ``small`` objects, at
    # most (None: until its local optimum). A budget in rounds, not seconds: the same plan on every
    # run. Chosen on seeds 101-106 among 3, 4, 5, 6 and none (bench_auto.py climb): 3 was worse on 22
    # of 72 tasks, better on 1; longer climbs reached riskier plans that fell more often in PyBullet
    # (59-61 of 72 stood, against 69).
    climb_rounds: int | None = 4
    # The share of the budget that proposals may take at most: the rest stays for the search.
    symbolic_share: float = 0.5
    # The default planner (``auto``) plans tasks of more than this many objects bilevel, the
    # others with the search. On tallest towers with use_all: false the search proves its plan
    # optimal at 6 objects in a fraction of a second, at 7 to 10 in 0.2-13 s, and runs out of a 20 s
    # budget at 12; the bilevel planner returns in 0.04-0.13 s, with a lower predicted value on 9 of
    # those 10 sets (``python scripts/bench_auto.py sizes --seeds 101,102`` prints both per size).
    bilevel_above: int = 6


_current = Settings()


def settings() -> Settings:
    """The settings in force."""
    return _current


@contextlib.contextmanager
def overridden(**changes: Any) -> Iterator[Settings]:
    """The settings with ``changes`` in force inside the ``with`` block, restored after it."""
    global _current
    before = _current
    _current = replace(before, **changes)
    try:
        yield _current
    finally:
        _current = before
