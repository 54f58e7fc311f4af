"""Exploration: random objects placed on a growing compound until it collapses, written as a
resumable, deterministic dataset (format: :mod:`mogan_sym.data.format`).

An episode samples a set of objects from the mode's set, spawns them in the inventory area,
photographs them where they lie (their crops are stored once per episode), then places them in
a random order with random actions of the mode until the compound collapses, the object falls,
or the set is used up -- the paper's exploration cycle.

Policy ``undo`` (any mode) keeps compounds standing: a placement that collapses is kept as a
data point, then undone, and another object is tried, until one stands or none is left; its
episodes take the whole set. Random exploration gives 46 of 5000 linear points at size 8, 5 at
size 10 and none past 11; this policy reached 12 (the test set's ``tall`` part; a ball on top
with no cup or ring left ends it).

Policy ``deep`` (any mode) is ``undo`` that also undoes a placement that stood when nothing left
stands on it, and tries the next object in its place (a depth-first search over orders in the
scene, at most ``DEEP_TRIES`` placements an episode): ``undo`` never passed size 12.

Policy ``steer`` (any mode) is ``undo`` with tries ordered, at about every second step, by a
frozen model's predicted collapse over two placements (:mod:`mogan_sym.collection.steering`).

Policy ``legs`` (nonlinear modes) is that cycle with a curiosity for bridges: every second
episode first puts the two objects of the most similar height at the two outer slots, then goes
on at random. Random exploration rarely builds even legs (30 of 3000 points in ``data/bridge``
put an object across legs within 1 cm of each other), so a model never learns that an object
across even legs stands while one across uneven legs falls.
"""

from __future__ import annotations

import os
from collections.abc import Generator
from concurrent.futures import FIRST_COMPLETED, Future, wait
from dataclasses import dataclass
from pathlib import Path
from typing import cast

import numpy as np
from tqdm import tqdm

from mogan_sym.backends import executor
from mogan_sym.collection.families import Draws, scene_objects
from mogan_sym.collection.retries import DEEP_TRIES, backtracking, first_standing
from mogan_sym.collection.steering import steer_steps, steering_sha256
from mogan_sym.data.format import (
    FORMAT_VERSION,
    EpisodeRecord,
    load_dataset,
    pack_chunk,
    read_manifest,
    spec_row,
    write_chunk,
    write_manifest,
)
from mogan_sym.errors import DatasetError
from mogan_sym.inventory import DEFAULT_INVENTORY, Inventory, load_inventory
from mogan_sym.perception import crop_objects, segment_by_mask
from mogan_sym.world import Placement, Scene

CHUNK_EPISODES = 8
POLICIES = ("random", "legs", "undo", "steer", "deep")
RETRIES = ("undo", "steer", "deep")  # policies that undo a collapse and go on, over the whole set


def _order(inventory: Inventory, mode: str, chosen: list[str], policy: str, episode: int,
           rng: np.random.Generator) -> list[tuple[str, int]]:
    """The episode's (object, action index) sequence."""
    actions = inventory.actions(mode)
    order = [str(n) for n in rng.permutation(chosen)]
    picks = [int(rng.integers(len(actions))) for _ in order]
    if policy == "random" or episode % 2 == 0 or len(chosen) < 3:
        return list(zip(order, picks))
    slots = inventory.slots(mode)
    outer = (min(slots, key=lambda s: s.x).name, max(slots, key=lambda s: s.x).name)
    h = {n: inventory.instance(n).spec.height for n in order}
    pairs = [(abs(h[a] - h[b]), i, j) for i, a in enumerate(order) for j, b in enumerate(order) if i < j]
    _, i, j = min(pairs)
    legs = [order[i], order[j]]
    rest = [n for n in order if n not in legs]
    leg_actions = [next(k for k in rng.permutation(len(actions)) if actions[k].slot.name == outer[side])
                   for side in (0, 1)]
    return list(zip(legs, [int(a) for a in leg_actions])) + list(zip(rest, picks[2:]))


def _undo_steps(scene: Scene, names: list[str], n_actions: int,
                rng: np.random.Generator) -> Generator[tuple[str, int], Placement, None]:
    """Policy ``undo``: (object, action index) tries; ``send(placement)`` reports each outcome.

    At every step the objects left are tried in a fresh random order: a try that collapses is
    kept as a data point, then undone (the scene restored to before it) and the next object is
    tried. The episode ends when the set is used up or no object left stands on the compound.
    """
    left = [str(n) for n in names]
    while left:
        order = [str(n) for n in rng.permutation(left)]
        # each try's action is drawn when it is tried, not before
        stood = yield from first_standing(scene, ((n, int(rng.integers(n_actions))) for n in order))
        if stood is None:
            return
        left.remove(stood[0])


def run_episode(inventory: Inventory, mode: str, seed: int, episode: int, policy: str = "random",
                repeat: int = 0, steer_model: str | Path | None = None, draws: Draws = Draws()) -> EpisodeRecord:
    """Episode ``episode`` of the dataset seeded ``seed`` (a pure function of its arguments).

    ``repeat`` > 0 replays the same objects, spawn places, order and actions under placement
    noise of its own (seeded by (seed, episode, repeat)): the spread between repeats is the
    data's floor, what no model of these features can predict. Policy ``steer`` orders its tries
    with the frozen checkpoint ``steer_model`` (:mod:`mogan_sym.collection.steering`). With
    ``draws`` active, objects chosen are replaced by family members (:mod:`mogan_sym.collection.families`;
    the same ones in every repeat), and the record holds every object's kind and spec.
    """
    rng = np.random.default_rng(np.random.SeedSequence([seed, episode]))
    noise = np.random.default_rng(np.random.SeedSequence([seed, episode, repeat])) if repeat else None
    pool = inventory.instances(inventory.mode(mode).set)
    # policies undo and steer keep compounds standing and take the whole set, so that they can grow tall
    n = len(pool) if policy in RETRIES else int(rng.integers(2, len(pool) + 1))
    chosen = [pool[i].name for i in sorted(rng.choice(len(pool), size=n, replace=False))]
    inventory, chosen = scene_objects(inventory, chosen, draws, seed, episode)
    actions = inventory.actions(mode)
    cam = inventory.camera
    points: dict[str, list] = {k: [] for k in ("pt_k", "pt_new", "pt_action", "pt_release", "pt_e3", "pt_fell",
                                               "pt_new_pos", "pt_new_quat", "pt_new_aabb")}
    rows: dict[str, list] = {k: [] for k in ("cp_obj", "cp_action", "cp_pos", "cp_quat", "cp_aabb",
                                             "cp_aabb_after", "e1", "e2", "e2_hit")}
    with Scene(inventory, chosen, seed=int(rng.integers(2**31)), park=policy not in RETRIES) as scene:
        frame = scene.render()
        segments = segment_by_mask(frame)
        crops = crop_objects(frame, segments, cam.crop_window, cam.crop_size)
        index = {name: i for i, name in enumerate(chosen)}
        objects = {
            "obj_name": np.array(chosen, dtype="<U32"),
            "obj_crop": np.stack([crops[nm].image for nm in chosen]).astype(np.float32),
            "obj_depth": np.array([[crops[nm].depth_min, crops[nm].depth_max] for nm in chosen], dtype=np.float32),
            "obj_home": np.array([scene.state(nm).position for nm in chosen]),
        }
        if draws.active:
            specs = [inventory.instance(nm).spec for nm in chosen]
            objects["obj_kind"] = np.array([s.kind for s in specs], dtype="<U8")
            objects["obj_spec"] = np.stack([spec_row(s) for s in specs])
        placed_actions: dict[str, int] = {}  # by name: policy deep undoes placements that stood
        # all are generators: undo's, steer's and deep's are told each outcome, the fixed order ignores it
        steps: Generator[tuple[str, int], Placement, None]
        if policy == "steer":
            assert steer_model is not None, "policy steer needs steer_model"
            steps = steer_steps(scene, chosen, inventory, mode, frame, segments, steer_model, rng)
        elif policy == "undo":
            steps = _undo_steps(scene, chosen, len(actions), rng)
        elif policy == "deep":
            steps = backtracking(scene, chosen, len(actions), rng, max_tries=DEEP_TRIES)
        else:
            # a generator expression takes whatever is sent to it and ignores it (typeshed says None only)
            steps = cast("Generator[tuple[str, int], Placement, None]",
                         (s for s in _order(inventory, mode, chosen, policy, episode, rng)))
        pl = None
        while True:
            try:
                name, a = next(steps) if pl is None else steps.send(pl)
            except StopIteration:
                break
            pl = scene.place(name, actions[a], rng=noise)
            k = len(pl.before.names)
            if k >= 1:
                new = pl.after.states[-1]
                for key, val in (("pt_k", k), ("pt_new", index[pl.name]), ("pt_action", a),
                                 ("pt_release", pl.release), ("pt_e3", pl.e3), ("pt_fell", pl.fell),
                                 ("pt_new_pos", new.position), ("pt_new_quat", new.orientation),
                                 ("pt_new_aabb", new.aabb)):
                    points[key].append(val)
                for i, nm in enumerate(pl.before.names):
                    b = pl.before.states[i]
                    for key, val in (("cp_obj", index[nm]), ("cp_action", placed_actions[nm]), ("cp_pos", b.position),
                                     ("cp_quat", b.orientation), ("cp_aabb", b.aabb),
                                     ("cp_aabb_after", pl.after.states[i].aabb), ("e1", pl.e1[i]),
                                     ("e2", pl.e2[i]), ("e2_hit", pl.e2_hit[i])):
                        rows[key].append(val)
            if not pl.e3:
                placed_actions[name] = a
            elif policy not in RETRIES:  # undo, steer and deep restore the scene and go on
                break
    dtypes = {"pt_k": np.int64, "pt_new": np.int64, "pt_action": np.int64, "pt_e3": bool, "pt_fell": bool,
              "cp_obj": np.int64, "cp_action": np.int64, "e2_hit": bool}
    shapes = {"pt_release": (0, 3), "pt_new_pos": (0, 3), "pt_new_quat": (0, 4), "pt_new_aabb": (0, 6),
              "cp_pos": (0, 3), "cp_quat": (0, 4), "cp_aabb": (0, 6), "cp_aabb_after": (0, 6), "e1": (0, 2),
              "e2": (0, 4), "e2_hit": (0, 4)}

    def arr(key: str, vals: list) -> np.ndarray:
        dt = dtypes.get(key, np.float64)
        return np.array(vals, dtype=dt) if vals else np.zeros(shapes.get(key, (0,)), dtype=dt)

    return EpisodeRecord(episode, objects, {k: arr(k, v) for k, v in points.items()},
                         {k: arr(k, v) for k, v in rows.items()})


_WORKER_INVENTORY: dict[str, Inventory] = {}


def _chunk_job(inventory_path: str, mode: str, seed: int, chunk: int, chunk_episodes: int,
               policy: str, repeat: int = 0, steer_model: str | None = None,
               draws: Draws = Draws()) -> dict[str, np.ndarray]:
    inv = _WORKER_INVENTORY.get(inventory_path)
    if inv is None:
        inv = _WORKER_INVENTORY[inventory_path] = load_inventory(inventory_path)
    eps = [run_episode(inv, mode, seed, e, policy, repeat, steer_model, draws)
           for e in range(chunk * chunk_episodes, (chunk + 1) * chunk_episodes)]
    return pack_chunk(eps)


@dataclass(frozen=True)
class CollectResult:
    points: int
    sha256: str
    chunks_run: int  # chunks simulated by this call (0 when everything was already on disk)


def _check_config(folder: Path, manifest: dict, config: dict) -> None:
    for key, want in config.items():
        if manifest.get(key) != want:
            raise DatasetError(str(folder / "manifest.json"),
                               f"{key}: this folder was collected with {key}={manifest.get(key)!r}, not {want!r} "
                               f"(use another --out)")


def collect(out: str | Path, points: int, seed: int = 0, mode: str = "linear", workers: int | None = None,
            inventory_path: str | Path = DEFAULT_INVENTORY, chunk_episodes: int = CHUNK_EPISODES,
            progress: bool = True, policy: str = "random", repeat: int = 0,
            steer_model: str | Path | None = None, draws: Draws = Draws()) -> CollectResult:
    """Collect (or finish collecting) ``points`` data points into ``out``; resumable and deterministic.
    Policy ``steer`` needs ``steer_model``, a checkpoint for ``mode`` whose hash the manifest keeps.
    ``draws`` replaces a share of the objects by family members (the manifest keeps it and the
    families' digest)."""
    if points < 1:
        raise DatasetError("--points", "must be at least 1")
    inventory = load_inventory(inventory_path)
    inventory.mode(mode)
    folder = Path(out)
    if policy not in POLICIES:
        raise DatasetError("--policy", f"unknown policy {policy!r} (known: {', '.join(POLICIES)})")
    if policy == "legs" and len(inventory.slots(mode)) < 3:
        raise DatasetError("--policy", f"policy legs needs a mode with outer slots; {mode} has one slot")
    config = {"version": FORMAT_VERSION, "mode": mode, "seed": seed, "inventory_digest": inventory.digest,
              "chunk_episodes": chunk_episodes}
    if policy != "random":  # folders collected before policies existed stay valid
        config["policy"] = policy
    if policy == "steer":
        if steer_model is None:
            raise DatasetError("--steer-model", "policy steer needs a frozen checkpoint to steer by")
        config["steer_sha256"] = steering_sha256(steer_model, inventory, mode)
    elif steer_model is not None:
        raise DatasetError("--steer-model", f"only policy steer uses a model (this is policy {policy})")
    if repeat:
        config["repeat"] = repeat
    if draws.active:  # folders without family objects stay as they were
        kinds = {i.kind for i in inventory.instances(inventory.mode(mode).set)}
        if not kinds & set(inventory.families.kinds()):
            raise DatasetError("--inventory-share", f"{inventory.source} has no family of mode {mode}'s kinds "
                                                    f"({', '.join(sorted(kinds))})")
        config["families"] = {**draws.config(), "digest": inventory.families_digest}
    folder.mkdir(parents=True, exist_ok=True)  # after every check of the arguments
    manifest = read_manifest(folder)
    if manifest is None:
        manifest = {**config, "points": points, "chunks": {}, "inventory": str(inventory_path),
                    **({"steer_model": str(steer_model)} if steer_model is not None else {}),
                    "actions": [str(a) for a in inventory.actions(mode)]}
    else:
        _check_config(folder, manifest, config)
    manifest["points"] = points
    done: dict[str, dict] = manifest["chunks"]

    def prefix_points() -> int:
        total, c = 0, 0
        while str(c) in done:
            total += int(done[str(c)]["points"])
            c += 1
        return total

    workers = workers or os.cpu_count() or 1
    steer_path = None if steer_model is None else str(Path(steer_model).resolve())  # workers may run elsewhere
    bar = tqdm(total=points, desc=f"collect {mode}", unit="pt", disable=not progress)
    bar.update(min(points, prefix_points()))
    runs = 0
    with executor(workers, fork=True) as pool:  # local processes, or Ray (mogan_sym.backends)
        pending: dict[Future, int] = {}
        next_chunk = 0
        while prefix_points() < points or pending:
            mean = (sum(int(v["points"]) for v in done.values()) / len(done)) if done else 30.0
            missing = points - prefix_points()
            while (prefix_points() < points and len(pending) < 2 * workers
                   and len(pending) * max(mean, 1.0) < missing + mean * workers):
                while str(next_chunk) in done:
                    next_chunk += 1
                pending[pool.submit(_chunk_job, str(inventory_path), mode, seed, next_chunk, chunk_episodes,
                                      policy, repeat, steer_path, draws)] = next_chunk
                next_chunk += 1
            if not pending:
                break
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                cid = pending.pop(fut)
                arrays = fut.result()
                name = f"chunk-{cid:05d}.npz"
                sha = write_chunk(folder / name, arrays)
                before = prefix_points()
                done[str(cid)] = {"file": name, "points": int(len(arrays["pt_k"])),
                                  "episodes": int(len(arrays["ep_id"])), "sha256": sha}
                write_manifest(folder, manifest)
                runs += 1
                bar.update(max(0, min(points, prefix_points()) - min(points, before)))
            if prefix_points() >= points:
                for fut in pending:
                    fut.cancel()
                # results of chunks already running are kept: they cost nothing more to store
                for fut in list(pending):
                    if fut.cancelled():
                        pending.pop(fut)
    bar.close()
    write_manifest(folder, manifest)
    ds = load_dataset(folder)
    return CollectResult(len(ds), ds.sha256(), runs)
