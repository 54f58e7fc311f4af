"""Single-object crops for the autoencoder cover every object in both orientations."""

from __future__ import annotations

import pytest

from mogan_sym.collection.single_crops import collect_single_crops
from mogan_sym.perception import crop_objects, segment_by_mask
from mogan_sym.world import Scene


def test_crops_cover_objects_and_orientations(inventory):
    out = collect_single_crops(inventory, scenes=4, seed=0, progress=False)
    assert out["crop"].shape[1:] == (32, 32) and len(out["crop"]) == 4 * 12
    assert out["upside_down"].any() and (~out["upside_down"]).any()
    assert set(out["name"]) <= {i.name for i in inventory.instances()}


def test_an_upside_down_cup_looks_different(inventory):
    crops = {}
    for flipped in (False, True):
        with Scene(inventory, ["cup_10_5"], seed=0, upside_down={"cup_10_5"} if flipped else ()) as scene:
            frame = scene.render()
            crops[flipped] = crop_objects(frame, segment_by_mask(frame), inventory.camera.crop_window)["cup_10_5"]
    mid = inventory.camera.crop_size // 2
    assert crops[True].image[mid, mid] > 0.95  # the base, turned up, is the nearest surface
    assert crops[False].image[mid, mid] < 0.2  # the cavity floor is the farthest
    assert crops[False].depth_min == pytest.approx(crops[True].depth_min, abs=0.002)
