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
    novel_share: float = 0.0  # each object of a set drawn outside the inventory's sizes with this probability


TIERS = {
    "paper": Tier("paper", (2, 3, 4, 5), 10, True,
                  "the paper's protocol: sizes 2-5, 10 sets per size from the linear set, the six tasks, every "
                  "order enumerated"),
    "large": Tier("large", (6, 7, 8), 10, False,
                  "sizes 6-8, 10 sets per size, the six tasks; the reference is the best of every method's and the "
                  "simulator oracle's plans under the same draws: a best-found reference, not a proven optimum"),
    "novel": Tier("novel", (2, 3, 4), 10, True,
                  "objects outside the inventory's sizes: sizes 2-4, 10 sets per size, the six tasks, every order enumerated "
                  "as in the paper tier; each set draws its objects from the linear set, then replaces each with "
                  "probability 1/2 (at least one per set) by an object of the same kind drawn from the inventory's "
                  "families that no inventory object matches in every size within 5 mm, and that the builder can "
                  "make; the drawn objects reach every task as its spec's define: (the enumeration, the "
                  "planners, which see them from the depth camera, random, optimum and sim build the same objects), "
                  "drawn from the run's seed on a random stream of their own, apart from every collection's family "
                  "draws",
                  novel_share=0.5),
}

BRIDGE_SETS = {"one-draw": 10, "robust": 30}  # the paper's 10 bridges; 30 where methods are to be told apart
