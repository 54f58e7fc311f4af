"""Retries in the scene: the step shared by policies ``undo`` and ``steer`` (place tries in order until
one stands) and policy ``deep``'s depth-first search, which also undoes placements that stood."""

from __future__ import annotations

from collections.abc import Generator, Iterable

import numpy as np

from mogan_sym.world import Placement, Scene


def first_standing(scene: Scene, tries: Iterable[tuple[str, int]]
                   ) -> Generator[tuple[str, int], Placement, tuple[str, int, Placement] | None]:
    """Yield (object, action index) tries, each told its placement by ``send``; a try that collapses
    is undone (the scene restored to before it) and the next is tried. Returns the first try that
    stood with its placement, or None when none did. ``tries`` may be lazy: it is drawn one at a time."""
    saved = scene.save()
    try:
        for name, a in tries:
            pl = yield name, a
            if not pl.e3:
                return name, a, pl
            scene.restore(saved)
        return None
    finally:
        scene.forget(saved)


DEEP_TRIES = 96  # placements per episode of policy ``deep`` (collapses and undone placements count)
DEEP_WIDTH = 4  # objects tried at one level of policy ``deep`` before it backs up a level


def backtracking(scene: Scene, names: Iterable[str], n_actions: int, rng: np.random.Generator,
                 max_tries: int = DEEP_TRIES, width: int = DEEP_WIDTH) -> Generator[tuple[str, int], Placement, None]:
    """Policy ``deep``: a depth-first search over placements in the scene, told each outcome by ``send``.

    At every level the objects left are tried in a fresh random order, each with an action drawn
    when it is tried; a try that collapses is undone and the next one is tried (as ``undo``). When
    no object left stands on the compound, the last placement that stood is undone too and the next
    object is tried in its place: greedy ``undo`` ends there (a ball on top, no cup or ring left),
    this one looks for an order that keeps going. Ends when the whole set stands, when every order
    has been tried, or after ``max_tries`` placements.
    """
    left = [str(n) for n in names]
    placed: list[str] = []
    # per level: the scene before its placement, and its untried objects
    stack = [(scene.save(), [str(n) for n in rng.permutation(left)][:width])]
    tries = 0
    try:
        while tries < max_tries:
            saved, todo = stack[-1]
            if not todo:  # nothing left stands here: undo the placement below, try its next object
                scene.forget(saved)
                stack.pop()
                if not stack:
                    return
                scene.restore(stack[-1][0])
                left.append(placed.pop())
                continue
            name = todo.pop(0)
            tries += 1
            pl = yield name, int(rng.integers(n_actions))
            if pl.e3:
                scene.restore(saved)
                continue
            left.remove(name)
            placed.append(name)
            if not left:
                return
            stack.append((scene.save(), [str(n) for n in rng.permutation(left)][:width]))
    finally:
        for saved, _ in stack:
            scene.forget(saved)
