"""The place action's vocabulary, shared by world, dataset, goal specs and planner.

A :class:`Slot` is a named x position (metres, relative to the build site); an
:class:`Orientation` is upright or upside-down (a 180 degree turn about the x axis).
An :class:`Action` is one (slot, orientation) pair; ``Action.index`` is its stable position
in a mode's action list, which is what the dataset stores.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass


class Orientation(str, enum.Enum):
    """How the object is held when released: as it stands on the table, or turned over."""

    UP = "up"
    DOWN = "down"

    @property
    def sign(self) -> float:
        """+1 for upright, -1 for upside-down: the object's own z axis points this way."""
        return 1.0 if self is Orientation.UP else -1.0


@dataclass(frozen=True, order=True)
class Slot:
    """A release position on the x axis of the build site, in metres."""

    name: str
    x: float


@dataclass(frozen=True, order=True)
class Action:
    """Place the picked object at ``slot`` in ``orientation``."""

    slot: Slot
    orientation: Orientation = Orientation.UP

    def __str__(self) -> str:
        return f"{self.slot.name}/{self.orientation.value}"


def action_grid(slots: tuple[Slot, ...], orientations: tuple[Orientation, ...]) -> tuple[Action, ...]:
    """Every (slot, orientation) pair, slot-major; the order defines ``Action`` indices."""
    return tuple(Action(s, o) for s in slots for o in orientations)
