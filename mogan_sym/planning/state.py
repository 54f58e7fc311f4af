"""Search states: immutable, hashable compounds with the geometry the oracle predicted.

A :class:`State` holds the placed objects in order (with their actions), the objects left, the
box of each placed object (metres, build-site frame), the pairwise effects of each placement
against the objects below it, and whether a collapse was predicted. The verification builds
the same class from *measured* placements, so planner and verification judge one structure.

Two states are the same search state when they have the same sequence of object *kinds*
(inventory spec names: ``ball_1`` and ``ball_2`` are both ``ball``) with the same actions and
the same kinds left: identical objects in swapped order are merged.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from mogan_sym.actions import Action

_EMPTY2 = np.zeros((0, 2))
_EMPTY4 = np.zeros((0, 4))


@dataclass(frozen=True, eq=False)
class State:
    names: tuple[str, ...]
    actions: tuple[Action, ...]
    boxes: np.ndarray  # (k, 6): xmin, ymin, zmin, xmax, ymax, zmax
    e1: tuple[np.ndarray, ...]  # e1[j]: (j, 2) effects of placing j on each object below (metres)
    e2: tuple[np.ndarray, ...]  # e2[j]: (j, 4)
    hit: tuple[np.ndarray, ...]  # hit[j]: (j, 4) bool, whether each E2 ray met the object
    left: tuple[str, ...]  # sorted
    collapsed: bool = False
    p_steps: tuple[float, ...] = ()  # predicted collapse probability of each placement
    key: tuple = field(default=(), compare=False)
    top: float = 0.0  # the highest top (kept, as the search asks for it often)
    sigma: tuple[float, ...] = ()  # m: standard deviation of each box's height (an ensemble's spread, accumulated)
    seen: tuple[bool, ...] = ()  # each box observed by the camera (closed loop), not predicted; () none

    @staticmethod
    def empty(objects: tuple[str, ...] | list[str], kinds: Mapping[str, str]) -> State:
        left = tuple(sorted(objects))
        return State((), (), np.zeros((0, 6)), (), (), (), left, False, (), ((), _kinds_key(left, kinds)))

    def child_key(self, name: str, action: Action, kinds: Mapping[str, str]) -> tuple:
        """The merge key of the state after placing ``name`` with ``action``."""
        rest = list(self.key[1])  # the sorted kinds left, less one of this kind (still sorted)
        rest.remove(kinds[name])
        # each step one string "kind<TAB>slot/orientation": the search hashes keys very often, and a tuple of
        # strings hashes in C (strings keep their hash), where (kind, Action) pairs called Action.__hash__
        return self.key[0] + (f"{kinds[name]}\t{action}",), tuple(rest)

    def successors(self, actions, kinds: Mapping[str, str]):
        """(name, action, child key) for one object of every distinct kind left and every action."""
        tried: set[str] = set()
        for name in self.left:
            if kinds[name] in tried:
                continue
            tried.add(kinds[name])
            for a in actions:
                yield name, a, self.child_key(name, a, kinds)

    def then(self, name: str, action: Action, outcome, kinds: Mapping[str, str]) -> State:
        """The state after placing ``name`` with ``action`` as an oracle's ``Outcome`` says."""
        o = outcome
        return self.child(name, action, o.box, o.e1, o.e2, o.hit, o.collapsed, o.p_collapse, kinds, o.spread)

    def child(self, name: str, action: Action, box: np.ndarray, e1: np.ndarray, e2: np.ndarray, hit: np.ndarray,
              collapsed: bool, p_collapse: float, kinds: Mapping[str, str], spread: float = 0.0) -> State:
        """The state after placing ``name`` with ``action`` and the given outcome; ``spread`` (m)
        is the new box's own height uncertainty, added (in variance) to the largest of the boxes
        in its column, which it was placed relative to."""
        left = tuple(n for n in self.left if n != name)
        box = np.asarray(box, dtype=float).reshape(6)
        below = 0.0
        if self.sigma and max(self.sigma) > 0.0:  # the planner's hot path: no per-box loop
            column = (self.boxes[:, 0] < box[3]) & (box[0] < self.boxes[:, 3])
            below = max((sg for sg, c in zip(self.sigma, column.tolist()) if c), default=0.0)
        sigma = float(np.hypot(spread, below))
        return State(self.names + (name,), self.actions + (action,), np.concatenate([self.boxes, box[None]]),
                     self.e1 + (np.asarray(e1, dtype=float).reshape(-1, 2),),
                     self.e2 + (np.asarray(e2, dtype=float).reshape(-1, 4),),
                     self.hit + (np.asarray(hit, dtype=bool).reshape(-1, 4),),
                     left, self.collapsed or collapsed, self.p_steps + (float(p_collapse),),
                     self.child_key(name, action, kinds), max(self.top, float(box[5])) if self.names else float(box[5]),
                     self.sigma + (sigma,), self.seen + (False,) if self.seen else ())

    def __hash__(self) -> int:
        return hash(self.key)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, State) and self.key == other.key

    @cached_property  # the search asks for it several times per state (the state is immutable)
    def risk(self) -> float:
        """1 - prod(1 - p): the predicted chance that some placement collapses."""
        return 1.0 - math.prod(1.0 - p for p in self.p_steps)

    @property
    def size(self) -> int:
        return len(self.names)

    @property
    def height(self) -> float:
        """The compound's height: the highest top (a ring slid down a pole does not add)."""
        return self.top

    def index(self, name: str) -> int:
        return self.names.index(name)

    def slot_top(self, slot: str) -> float:
        """The highest top among the objects placed at ``slot`` (0 when none)."""
        tops = [self.boxes[j, 5] for j, a in enumerate(self.actions) if a.slot.name == slot]
        return float(max(tops, default=0.0))

    def plan(self) -> list[dict[str, str]]:
        return [{"object": n, "slot": a.slot.name, "orientation": a.orientation.value}
                for n, a in zip(self.names, self.actions)]


def _kinds_key(left: tuple[str, ...], kinds: Mapping[str, str]) -> tuple[str, ...]:
    return tuple(sorted(kinds[n] for n in left))


EMPTY_E1, EMPTY_E2 = _EMPTY2, _EMPTY4
