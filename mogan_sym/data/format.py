"""The exploration dataset format -- the one place it is written down.

A dataset is a folder::

    manifest.json        configuration + one entry per finished chunk (written atomically)
    chunk-00000.npz      the episodes of chunk 0 (written atomically: .tmp, fsync, rename)
    chunk-00001.npz      ...

Episodes are numbered 0, 1, 2, ...; chunk ``c`` always holds episodes ``c*E .. c*E+E-1``
(``E = manifest["chunk_episodes"]``), and episode ``e`` is generated from the seed sequence
``(seed, e)`` alone, so the dataset does not depend on the number of workers. The dataset is
the points of all episodes in order, cut after ``manifest["points"]`` points (the last
episode used may be cut short). Chunks collected beyond that stay on disk for a later, larger
request and are not part of the dataset.

Each chunk ``.npz`` holds flat arrays (``O`` objects, ``P`` points, ``C`` compound rows):

=================  =========  ===========================================================
key                shape      meaning
=================  =========  ===========================================================
ep_id              (E,)       episode id
ep_obj             (E+1,)     offsets into the object arrays for each episode
ep_pt              (E+1,)     offsets into the point arrays for each episode
obj_name           (O,)       instance name (``ball_3``)
obj_crop           (O,S,S)    float32 crop taken where the object lay before it was picked
obj_depth          (O,2)      (depth_min, depth_max) of the object's own pixels, metres
obj_home           (O,3)      where it waited (centre of mass), metres
obj_kind           (O,)       its kind (``cup``)                                 } only in folders drawn
obj_spec           (O,17)     its spec, in ``SPEC_FIELDS`` order (NaN: not set)  } from the families
pt_k               (P,)       compound size before the placement (k >= 1)
pt_new             (P,)       the placed object, an index into the episode's objects
pt_action          (P,)       index into the mode's action list (``Inventory.actions(mode)``)
pt_release         (P,3)      centre-of-mass release position
pt_e3              (P,)       collapse (bool)
pt_fell            (P,)       the new object fell beside the compound (bool)
pt_new_pos         (P,3)      the new object's measured pose after settling: position,
pt_new_quat        (P,4)      quaternion (x, y, z, w),
pt_new_aabb        (P,6)      and AABB (xmin, ymin, zmin, xmax, ymax, zmax)
pt_row             (P+1,)     offsets into the compound rows, k rows per point
cp_obj             (C,)       compound object (episode object index), in placement order
cp_action          (C,)       the action it was placed with
cp_pos / cp_quat   (C,3/4)    its pose just before the placement
cp_aabb            (C,6)      its AABB just before the placement
cp_aabb_after      (C,6)      its AABB after the placement
e1                 (C,2)      E1 against this object (see ``mogan_sym.world.effects``)
e2                 (C,4)      E2 against this object
e2_hit             (C,4)      whether each E2 ray hit both objects (bool)
=================  =========  ===========================================================

Placements onto the empty table (k = 0) have no effects to learn and are not points.
The content hash (:meth:`Dataset.sha256`) covers, for every episode used, its objects
(names, crops, depth ranges, and kinds and specs where recorded) and its points, in order --
never file names or chunk bounds.

A folder whose episodes draw objects from the inventory's families (``manifest["families"]``)
records every object's kind and spec (``obj_kind``, ``obj_spec``): a drawn object (``cup_f0``,
named per episode) is rebuilt from its spec alone (:meth:`Dataset.specs`), never from the inventory.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mogan_sym.errors import DatasetError

FORMAT_VERSION = 1
MANIFEST = "manifest.json"

OBJ_KEYS = ("obj_name", "obj_crop", "obj_depth", "obj_home")
SPEC_KEYS = ("obj_kind", "obj_spec")  # folders drawn from the families only
SPEC_FIELDS = ("height", "width", "depth", "mass", "rod_diameter", "base_height", "hole_diameter", "wall", "base",
               "taper", "lateral_friction", "rolling_friction", "spinning_friction", "colour_r", "colour_g",
               "colour_b", "colour_a")
PT_KEYS = ("pt_k", "pt_new", "pt_action", "pt_release", "pt_e3", "pt_fell", "pt_new_pos", "pt_new_quat",
           "pt_new_aabb")
ROW_KEYS = ("cp_obj", "cp_action", "cp_pos", "cp_quat", "cp_aabb", "cp_aabb_after", "e1", "e2", "e2_hit")


@dataclass
class EpisodeRecord:
    """One episode as the collector produces it, before it is packed into a chunk."""

    episode: int
    objects: dict[str, np.ndarray]  # OBJ_KEYS -> arrays of this episode's objects
    points: dict[str, np.ndarray]  # PT_KEYS -> arrays, one row per point
    rows: dict[str, np.ndarray]  # ROW_KEYS -> arrays, k rows per point, points in order


@dataclass(frozen=True)
class DataPoint:
    """One placement, unpacked: everything the learning code needs about it."""

    episode: int
    k: int
    names: tuple[str, ...]  # compound objects in placement order
    new: str
    crops: np.ndarray  # (k, S, S) crops of the compound objects
    depth: np.ndarray  # (k, 2)
    new_crop: np.ndarray  # (S, S)
    new_depth: np.ndarray  # (2,)
    action: int
    actions: np.ndarray  # (k,) actions the compound objects were placed with
    pos: np.ndarray  # (k, 3) poses and boxes before the placement
    quat: np.ndarray
    aabb: np.ndarray
    aabb_after: np.ndarray
    new_aabb: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    e2_hit: np.ndarray
    e3: bool
    kinds: tuple[str, ...] = ()  # the compound objects' kinds, where the folder records them
    new_kind: str = ""


def pack_chunk(episodes: list[EpisodeRecord]) -> dict[str, np.ndarray]:
    """The arrays of one chunk file from its episodes (in episode order)."""
    out: dict[str, np.ndarray] = {"ep_id": np.array([e.episode for e in episodes], dtype=np.int64)}
    n_obj = [len(e.objects["obj_name"]) for e in episodes]
    n_pt = [len(e.points["pt_k"]) for e in episodes]
    out["ep_obj"] = np.concatenate([[0], np.cumsum(n_obj)]).astype(np.int64)
    out["ep_pt"] = np.concatenate([[0], np.cumsum(n_pt)]).astype(np.int64)
    obj_keys = OBJ_KEYS + tuple(k for k in SPEC_KEYS if episodes and k in episodes[0].objects)
    for keys, part in ((obj_keys, "objects"), (PT_KEYS, "points"), (ROW_KEYS, "rows")):
        for key in keys:
            out[key] = np.concatenate([getattr(e, part)[key] for e in episodes], axis=0)
    ks = out["pt_k"]
    out["pt_row"] = np.concatenate([[0], np.cumsum(ks)]).astype(np.int64)
    return out


def _fsync_write(path: Path, write) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        write(f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    dir_fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def write_chunk(path: Path, arrays: dict[str, np.ndarray]) -> str:
    """Write a chunk atomically; returns the sha256 of the file's bytes."""
    named: Mapping[str, Any] = arrays  # numpy's stub: **arrays might name its allow_pickle
    _fsync_write(path, lambda f: np.savez_compressed(f, **named))
    return hashlib.sha256(path.read_bytes()).hexdigest()


def write_manifest(folder: Path, manifest: dict) -> None:
    """Write ``manifest.json`` atomically (the old one stays valid until the rename)."""
    data = json.dumps(manifest, indent=1, sort_keys=True).encode()
    _fsync_write(folder / MANIFEST, lambda f: f.write(data))


def read_manifest(folder: Path) -> dict | None:
    """The folder's manifest, or None where there is none yet."""
    path = folder / MANIFEST
    if not path.exists():
        return None
    try:
        m = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise DatasetError(str(path), f"unreadable manifest ({e})") from None
    if not isinstance(m, dict) or m.get("version") != FORMAT_VERSION:
        raise DatasetError(str(path), f"not a mogan_sym dataset manifest (version {FORMAT_VERSION})")
    return m


class Dataset:
    """A collected dataset: the first ``manifest['points']`` points of its episodes."""

    def __init__(self, folder: Path, manifest: dict, chunks: list[dict[str, np.ndarray]],
                 points: int | None = None) -> None:
        self.folder = folder
        self.manifest = manifest
        self._chunks = chunks
        self._index: list[tuple[int, int, int]] = []  # (chunk, episode-in-chunk, point-in-chunk)
        want = int(manifest["points"]) if points is None else points
        for c, ch in enumerate(chunks):
            for e in range(len(ch["ep_id"])):
                for p in range(int(ch["ep_pt"][e]), int(ch["ep_pt"][e + 1])):
                    if len(self._index) < want:
                        self._index.append((c, e, p))
        if len(self._index) < want:
            raise DatasetError(str(folder / MANIFEST), f"points: holds {len(self._index)} of the "
                                                       f"{want} points; re-run collect to finish it")

    @property
    def mode(self) -> str:
        return str(self.manifest["mode"])

    def __len__(self) -> int:
        return len(self._index)

    def __getitem__(self, i: int) -> DataPoint:
        c, e, p = self._index[i]
        ch = self._chunks[c]
        o0 = int(ch["ep_obj"][e])
        r0, r1 = int(ch["pt_row"][p]), int(ch["pt_row"][p + 1])
        objs = ch["cp_obj"][r0:r1] + o0
        new = int(ch["pt_new"][p]) + o0
        kinds, new_kind = ((tuple(str(k) for k in ch["obj_kind"][objs]), str(ch["obj_kind"][new]))
                           if "obj_kind" in ch else ((), ""))  # (DataPoint's defaults: a folder without kinds)
        return DataPoint(
            episode=int(ch["ep_id"][e]), k=int(ch["pt_k"][p]),
            names=tuple(str(n) for n in ch["obj_name"][objs]), new=str(ch["obj_name"][new]),
            crops=ch["obj_crop"][objs], depth=ch["obj_depth"][objs],
            new_crop=ch["obj_crop"][new], new_depth=ch["obj_depth"][new],
            action=int(ch["pt_action"][p]), actions=ch["cp_action"][r0:r1],
            pos=ch["cp_pos"][r0:r1], quat=ch["cp_quat"][r0:r1], aabb=ch["cp_aabb"][r0:r1],
            aabb_after=ch["cp_aabb_after"][r0:r1], new_aabb=ch["pt_new_aabb"][p],
            e1=ch["e1"][r0:r1], e2=ch["e2"][r0:r1], e2_hit=ch["e2_hit"][r0:r1], e3=bool(ch["pt_e3"][p]),
            kinds=kinds, new_kind=new_kind,
        )

    def object_arrays(self) -> dict[str, np.ndarray]:
        """The object arrays (``obj_*``) of every episode the dataset uses, one row per object."""
        used = dict.fromkeys((c, e) for c, e, _ in self._index)
        keys = [k for k in OBJ_KEYS + SPEC_KEYS if self._chunks and k in self._chunks[0]]
        parts: dict[str, list[np.ndarray]] = {k: [] for k in keys}
        for c, e in used:
            ch = self._chunks[c]
            o0, o1 = int(ch["ep_obj"][e]), int(ch["ep_obj"][e + 1])
            for k in keys:
                parts[k].append(ch[k][o0:o1])
        return {k: np.concatenate(v) for k, v in parts.items()}

    def specs(self, i: int) -> dict[str, dict]:
        """{name: spec dict} of the objects of point ``i``'s episode, as recorded (empty for a folder
        that does not record them: its objects are the inventory's)."""
        c, e, _ = self._index[i]
        ch = self._chunks[c]
        if "obj_spec" not in ch:
            return {}
        o0, o1 = int(ch["ep_obj"][e]), int(ch["ep_obj"][e + 1])
        return {str(ch["obj_name"][o]): spec_from_row(str(ch["obj_name"][o]), str(ch["obj_kind"][o]), ch["obj_spec"][o])
                for o in range(o0, o1)}

    def __iter__(self) -> Iterator[DataPoint]:
        return (self[i] for i in range(len(self)))

    def sha256(self) -> str:
        """Content hash of the dataset (independent of file names and chunk boundaries)."""
        h = hashlib.sha256()
        last: tuple[int, int] | None = None
        for c, e, p in self._index:
            ch = self._chunks[c]
            if (c, e) != last:
                last = (c, e)
                o0, o1 = int(ch["ep_obj"][e]), int(ch["ep_obj"][e + 1])
                h.update(b"episode")
                h.update(np.int64(ch["ep_id"][e]).tobytes())
                h.update("\0".join(str(n) for n in ch["obj_name"][o0:o1]).encode())
                for key in ("obj_crop", "obj_depth", "obj_home"):
                    h.update(np.ascontiguousarray(ch[key][o0:o1]).tobytes())
                if "obj_kind" in ch:
                    h.update("\0".join(str(n) for n in ch["obj_kind"][o0:o1]).encode())
                    h.update(np.ascontiguousarray(ch["obj_spec"][o0:o1]).tobytes())
            h.update(b"point")
            for key in PT_KEYS:
                h.update(np.ascontiguousarray(ch[key][p]).tobytes())
            r0, r1 = int(ch["pt_row"][p]), int(ch["pt_row"][p + 1])
            for key in ROW_KEYS:
                h.update(np.ascontiguousarray(ch[key][r0:r1]).tobytes())
        return h.hexdigest()


def spec_row(spec) -> np.ndarray:
    """An object spec as one ``obj_spec`` row (``SPEC_FIELDS`` order, NaN where the kind has no such field)."""
    d = spec.model_dump()
    colour = dict(zip(("colour_r", "colour_g", "colour_b", "colour_a"), d["colour"]))
    return np.array([np.nan if (v := colour.get(k, d.get(k))) is None else float(v) for k in SPEC_FIELDS])


def spec_from_row(name: str, kind: str, row: np.ndarray) -> dict:
    """The spec dict of an ``obj_spec`` row (the inventory's object format: a goal spec's ``define:``)."""
    vals = {k: float(v) for k, v in zip(SPEC_FIELDS, row) if not np.isnan(v)}
    colour = [vals.pop(k) for k in ("colour_r", "colour_g", "colour_b", "colour_a")]
    return {"name": name, "kind": kind, **vals, "colour": colour}


def load_chunk(path: Path, sha256: str | None = None) -> dict[str, np.ndarray]:
    """A chunk's arrays; a missing, truncated or altered file is a DatasetError naming it."""
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise DatasetError(str(path), f"cannot read chunk ({e.strerror})") from None
    if sha256 is not None and hashlib.sha256(raw).hexdigest() != sha256:
        raise DatasetError(str(path), "chunk content does not match its manifest hash (corrupt or altered)")
    try:
        import io

        with np.load(io.BytesIO(raw), allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except (ValueError, OSError, EOFError) as e:
        raise DatasetError(str(path), f"corrupt chunk ({e})") from None


def load_dataset(folder: str | Path, points: int | None = None) -> Dataset:
    """The dataset collected in ``folder`` (as far as its manifest's ``points``), or only its
    first ``points`` points (the same points, and hash, as a collection of that size with the
    same seed: episode *e* depends only on (seed, *e*))."""
    folder = Path(folder)
    manifest = read_manifest(folder)
    if manifest is None:
        raise DatasetError(str(folder), f"no {MANIFEST}: not a dataset folder (run scripts/collect.py)")
    if points is not None and not 0 < points <= int(manifest["points"]):
        raise DatasetError(str(folder / MANIFEST), f"points: asked for the first {points} of {manifest['points']}")
    chunks = []
    need = int(manifest["points"]) if points is None else points
    have = 0
    for cid in range(len(manifest["chunks"])):
        entry = manifest["chunks"].get(str(cid))
        if entry is None or have >= need:
            break
        chunks.append(load_chunk(folder / entry["file"], entry["sha256"]))
        have += int(entry["points"])
    return Dataset(folder, manifest, chunks, need)


def dataset_inventory(ds: Dataset):
    """The inventory a dataset was collected with: its recorded file, else the shipped one,
    provided the content digest matches what the manifest recorded."""
    from mogan_sym.inventory import DEFAULT_INVENTORY, load_inventory

    recorded = Path(str(ds.manifest.get("inventory", "")))
    for path in (recorded, DEFAULT_INVENTORY):
        if path.is_file():
            inv = load_inventory(path)
            if inv.digest == ds.manifest["inventory_digest"]:
                return inv
    raise DatasetError(str(ds.folder / MANIFEST), f"inventory: no inventory file with the recorded content "
                                                  f"(looked at {recorded} and {DEFAULT_INVENTORY})")
