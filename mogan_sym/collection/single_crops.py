"""Single-object crops for the autoencoder: every inventory object, many table positions,
both orientations, photographed by the scene's camera and cropped by the shared pipeline; with
``draws``, a share of each scene's objects drawn from the inventory's families instead
(:mod:`mogan_sym.collection.families`), so that the features see the sizes the families span."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from mogan_sym.collection.families import Draws, scene_objects
from mogan_sym.data.format import SPEC_FIELDS, spec_row
from mogan_sym.inventory import Inventory
from mogan_sym.perception import crop_objects, segment_by_mask
from mogan_sym.world import Scene


def collect_single_crops(inventory: Inventory, scenes: int = 60, seed: int = 0, progress: bool = True,
                         draws: Draws = Draws(), upside_down: float = 1 / 3) -> dict[str, np.ndarray]:
    """Crops of every instance over ``scenes`` seeded scenes; a share ``upside_down`` of them upside-down. Each crop's
    object kind and spec (``SPEC_FIELDS`` order) come with it: its sizes, for :mod:`mogan_sym.learning.descriptors`."""
    names = [i.name for i in inventory.instances()]
    cam = inventory.camera
    rng = np.random.default_rng(seed)
    crops, depth, who, down, kind, spec = [], [], [], [], [], []
    per_scene = 12  # the inventory area's grid holds 16
    for s in tqdm(range(scenes), desc="single crops", disable=not progress):
        chosen = [str(n) for n in rng.choice(names, size=min(per_scene, len(names)), replace=False)]
        inv, chosen = scene_objects(inventory, chosen, draws, seed, s)
        flipped = {n for n in chosen if rng.random() < upside_down}
        with Scene(inv, chosen, seed=int(rng.integers(2**31)), upside_down=flipped) as scene:
            frame = scene.render()
        for name, c in crop_objects(frame, segment_by_mask(frame), cam.crop_window, cam.crop_size).items():
            crops.append(c.image)
            depth.append(c.features)
            who.append(name)
            down.append(name in flipped)
            kind.append(inv.instance(name).kind)
            spec.append(spec_row(inv.instance(name).spec))
    return {"crop": np.stack(crops).astype(np.float32), "depth": np.stack(depth), "name": np.array(who, dtype="<U32"),
            "upside_down": np.array(down), "kind": np.array(kind, dtype="<U8"), "spec": np.stack(spec),
            "spec_fields": np.array(SPEC_FIELDS)}


def save_single_crops(path: str | Path, arrays: dict[str, np.ndarray]) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    named: Mapping[str, Any] = arrays  # numpy's stub: **arrays might name its allow_pickle
    np.savez_compressed(path, **named)
