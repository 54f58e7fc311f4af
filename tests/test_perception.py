"""Depth frames to crops: the mask-free segmentation agrees with the simulator's mask."""

from __future__ import annotations

import numpy as np
import pytest

from mogan_sym.errors import MoganError
from mogan_sym.perception import crop_objects, load_depth, segment_by_depth, segment_by_mask
from mogan_sym.perception.camera import save_depth_png
from mogan_sym.world import Scene

OBJECTS = ["pole", "ball_1", "cube", "ring_12", "ring_8", "cup_10_5", "cup_6_5"]


@pytest.fixture(scope="module")
def frame(inventory):
    with Scene(inventory, OBJECTS, seed=3) as scene:
        return scene.render(), {n: scene.state(n) for n in OBJECTS}


def _match(by_mask, by_depth):
    """For every mask object, the depth group with the highest IoU, and that IoU."""
    out = {}
    for name, m in by_mask.items():
        best = max(by_depth.values(), key=lambda g: (g & m).sum() / (g | m).sum())
        out[name] = (best, (best & m).sum() / (best | m).sum())
    return out


def test_camera_intrinsics_project_object_positions(inventory, frame):
    f, states = frame
    cam = f.camera
    assert cam.fx == pytest.approx(inventory.camera.image_size[1] / 2 / np.tan(np.radians(30)))
    pts = f.points
    for name, m in segment_by_mask(f).items():
        top = pts[m][:, 2].max()
        assert top == pytest.approx(states[name].aabb[5], abs=0.004), name


def test_segmentation_from_depth_alone_matches_the_mask(frame):
    f, _ = frame
    by_mask = segment_by_mask(f)
    by_depth = segment_by_depth(f)
    assert len(by_depth) == len(OBJECTS)
    for name, (_, iou) in _match(by_mask, by_depth).items():
        assert iou > 0.9, (name, iou)


def test_crops_from_depth_alone_equal_the_masked_crops(inventory, frame):
    f, _ = frame
    w, s = inventory.camera.crop_window, inventory.camera.crop_size
    masked = crop_objects(f, segment_by_mask(f), w, s)
    by_depth = segment_by_depth(f)
    for name, (group, _) in _match(segment_by_mask(f), by_depth).items():
        a, b = masked[name], crop_objects(f, {0: group}, w, s)[0]
        assert a.image.shape == (s, s) and a.image.min() >= 0 and a.image.max() <= 1
        assert np.abs(a.image - b.image).mean() < 0.02, name
        assert a.depth_min == pytest.approx(b.depth_min, abs=0.002)
        assert np.hypot(a.centre[0] - b.centre[0], a.centre[1] - b.centre[1]) < 0.006


def test_size_survives_the_crop(inventory, frame):
    f, _ = frame
    crops = crop_objects(f, segment_by_mask(f), inventory.camera.crop_window, inventory.camera.crop_size)
    area = {n: (c.image > 0).sum() for n, c in crops.items()}
    assert area["pole"] > area["cube"] > area["cup_6_5"] > area["ball_1"]
    assert area["ring_12"] > area["ring_8"]
    # a ring's hole shows the table: the crop centre is empty, a cup's is not
    mid = inventory.camera.crop_size // 2
    assert crops["ring_12"].image[mid - 1:mid + 1, mid - 1:mid + 1].max() == 0
    assert crops["cup_10_5"].image[mid - 1:mid + 1, mid - 1:mid + 1].min() > 0


def test_the_same_object_gives_the_same_crop_anywhere(inventory):
    crops = []
    for seed in (1, 2):
        with Scene(inventory, ["cup_7_5", "ball_1", "ring_9"], seed=seed) as scene:
            f = scene.render()
            crops.append(crop_objects(f, segment_by_mask(f), inventory.camera.crop_window)["cup_7_5"])
    assert np.hypot(crops[0].centre[0] - crops[1].centre[0], crops[0].centre[1] - crops[1].centre[1]) > 0.05
    assert np.abs(crops[0].image - crops[1].image).mean() < 0.08


def test_depth_files_npy_and_16bit_png(tmp_path, frame):
    f, _ = frame
    np.save(tmp_path / "d.npy", f.depth)
    save_depth_png(tmp_path / "d.png", f.depth)
    for name in ("d.npy", "d.png"):
        loaded = load_depth(tmp_path / name, f.camera)
        assert np.abs(loaded.depth - f.depth).max() < 0.001
        assert len(segment_by_depth(loaded)) == len(OBJECTS)
    (tmp_path / "d.txt").write_text("1 2 3")
    with pytest.raises(MoganError, match="d.txt"):
        load_depth(tmp_path / "d.txt", f.camera)
    np.save(tmp_path / "small.npy", f.depth[:10])
    with pytest.raises(MoganError, match="small.npy: image is"):
        load_depth(tmp_path / "small.npy", f.camera)
