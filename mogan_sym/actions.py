"""The place action's vocabulary, shared by world, dataset, goal specs and planner.

A :class:`Slot` is a named x position (metres, relative to the build site); an
:class:`Orientation` is upright or upside-down (a 180 degree turn about the x axis).
An :class:`Action` is one (slot, orientation) pair; ``Action.index`` is its stable position
in a mode's action list, which is what the dataset stores.
"""

from __future__ import annotations

import enum
from dataclasses import Field, dataclass, fields
from typing import Any, ClassVar


class Orientation(str, enum.Enum):  # noqa: UP042 (str() of a member is its name; specs and cards store .value)
    """How the object is held when released: as it stands on the table, or turned over."""

    UP = "up"
    DOWN = "down"

    @property
    def sign(self) -> float:
        """+1 for upright, -1 for upside-down: the object's own z axis points this way."""
        return 1.0 if self is Orientation.UP else -1.0


class _CachedHash:
    """A frozen dataclass whose hash (of its fields, as the generated one) is computed once: search
    keys hash actions very often. Each class sets ``__hash__ = _CachedHash.__hash__`` (a frozen
    dataclass would generate its own). The cache is not pickled: string hashes differ between processes."""

    __dataclass_fields__: ClassVar[dict[str, Field[Any]]]  # each subclass is a dataclass

    def __hash__(self) -> int:
        h = self.__dict__.get("_hash")
        if h is None:
            h = hash(tuple(getattr(self, f.name) for f in fields(self)))
            object.__setattr__(self, "_hash", h)
        return h

    def __getstate__(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k != "_hash"}


@dataclass(frozen=True, order=True)
class Slot(_CachedHash):
    """A release position on the x axis of the build site, in metres."""

    name: str
    x: float

    __hash__ = _CachedHash.__hash__


@dataclass(frozen=True, order=True)
class Action(_CachedHash):
    """Place the picked object at ``slot`` in ``orientation``."""

    slot: Slot
    orientation: Orientation = Orientation.UP

    __hash__ = _CachedHash.__hash__

    def __str__(self) -> str:  # cached: search keys spell actions (an Enum's .value is slow)
        text = self.__dict__.get("_str")
        if text is None:
            text = f"{self.slot.name}/{self.orientation.value}"
            object.__setattr__(self, "_str", text)
        return text


def action_grid(slots: tuple[Slot, ...], orientations: tuple[Orientation, ...]) -> tuple[Action, ...]:
    """Every (slot, orientation) pair, slot-major; the order defines ``Action`` indices."""
    return tuple(Action(s, o) for s in slots for o in orientations)
