from __future__ import annotations

import os

import pytest

from mogan_sym.actions import Action, Orientation
from mogan_sym.inventory import Inventory, load_inventory
from mogan_sym.world import Scene


def pytest_configure(config: pytest.Config) -> None:
    """Under pytest-xdist (``-n 2``) each worker keeps torch to one thread: two workers with torch's
    default two threads each oversubscribe two cores (no test compares figures across thread counts
    but test_collect's steering test, which sets its own)."""
    if os.environ.get("PYTEST_XDIST_WORKER"):
        import torch

        torch.set_num_threads(1)


@pytest.fixture(scope="session")
def inventory() -> Inventory:
    return load_inventory()


@pytest.fixture
def build(inventory):
    """Place objects in order (name, slot name, orientation) in a fresh scene; returns placements."""
    scenes = []

    def _build(*steps, seed: int = 1, mode: str = "nonlinear"):
        names = [s if isinstance(s, str) else s[0] for s in steps]
        slots = {sl.name: sl for sl in inventory.slots(mode)}
        scene = Scene(inventory, names, seed=seed)
        scenes.append(scene)
        out = []
        for s in steps:
            name, slot, orient = (s, "center", "up") if isinstance(s, str) else (*s, "up")[:3]
            out.append(scene.place(name, Action(slots[slot], Orientation(orient))))
        return out

    yield _build
    for s in scenes:
        s.close()
