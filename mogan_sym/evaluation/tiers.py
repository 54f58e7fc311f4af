"""The evaluation's tiers as data: which sets a plan-success run draws, and how its reference is found."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tier:
    name: str
    sizes: tuple[int, ...]
    configs: int  # object sets per size
    exhaustive: bool  # every order enumerated (a proven reference); else a best-found one
    about: str


TIERS = {
    "paper": Tier("paper", (2, 3, 4, 5), 10, True,
                  "the paper's protocol: sizes 2-5, 10 sets per size from the linear set, the six tasks, every "
                  "order enumerated"),
    "large": Tier("large", (6, 7, 8), 10, False,
                  "sizes 6-8, 10 sets per size, the six tasks; the reference is the best of every method's and the "
                  "simulator oracle's plans under the same draws: a best-found reference, not a proven optimum"),
}

BRIDGE_SETS = {"one-draw": 10, "robust": 30}  # the paper's 10 bridges; 30 where methods are to be told apart
