"""The retry step shared by policies ``undo`` and ``steer``: place tries in order until one stands."""

from __future__ import annotations

from typing import Generator, Iterable

from mogan_sym.world import Scene


def first_standing(scene: Scene, tries: Iterable[tuple[str, int]]
                   ) -> Generator[tuple[str, int], object, tuple[str, int, object] | None]:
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
