"""The arm's benchmarks: reach and IK precision over the layout, the park pose's view, and
pick-and-place cases by arm against the drop in identical scenes."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np

from mogan_sym.inventory import Inventory, grid_shape
from mogan_sym.perception.compound import SITE_WINDOW

RELEASE_TCP = tuple(round(0.05 + 0.05 * k, 2) for k in range(18))  # m: TCP heights over the slots, 5-90 cm
PICK_TCP = (0.033, 0.08, 0.135)  # m: TCP heights at a pick (a ring's, a cube's, the pole's grasp)
PICK_YAWS = (0.0, 45.0, 90.0, 135.0)


def reach(inv: Inventory, base: tuple[float, float, float] | None = None) -> dict:
    """IK over the three slots' release poses and the 16 spawn cells' pick poses (tool down, every
    yaw), the refined and the null-space-only error, the seconds per solve, the park pose's view."""
    from mogan_sym.world.robot_model import RobotModel

    arm = inv.arm if base is None else inv.arm.model_copy(update={"base": base})
    model = RobotModel(arm)
    out: dict = {"base": list(arm.base), "base_yaw_deg": arm.base_yaw_deg}
    try:
        slots = sorted({s.x for s in inv.slots("nonlinear")} | {s.x for s in inv.slots("linear")})
        area, cell = inv.scene.inventory_area, inv.scene.spawn_cell
        nx, ny = grid_shape(inv.scene)
        cells = [(area.x[0] + (i + 0.5) * cell, area.y[0] + (j + 0.5) * cell) for i in range(nx) for j in range(ny)]
        releases = [((x, 0.0, z), 0.0) for x in slots for z in RELEASE_TCP]
        picks = [((x, y, z), math.radians(yaw)) for x, y in cells for z in PICK_TCP for yaw in PICK_YAWS]
        for name, poses in (("release", releases), ("pick", picks)):
            errs, raw, missed, secs = [], [], [], []
            for pos, yaw in poses:
                t0 = time.perf_counter()
                q = model.ik(pos, yaw)
                secs.append(time.perf_counter() - t0)
                if q is None:
                    missed.append([round(v, 3) for v in pos] + [round(math.degrees(yaw))])
                else:
                    errs.append(model.error(pos, yaw)[0])
                    model.ik(pos, yaw, refine=False)
                    raw.append(model.error(pos, yaw)[0])
            out[name] = {"poses": len(poses), "reached": len(poses) - len(missed), "missed": missed,
                         "max_error_mm": round(1000 * max(errs, default=0.0), 4),
                         "null_space_only_median_error_mm": round(1000 * float(np.median(raw)), 3) if raw else None,
                         "median_ms": round(1000 * float(np.median(secs)), 2)}
        reached = {z for (pos, _), in zip(releases) for z in [pos[2]]}
        top = [z for z in RELEASE_TCP if all(model.ik((x, 0.0, z), 0.0) is not None for x in slots)]
        out["release"]["highest_tcp_all_slots"] = max(top, default=None)
        del reached
        out["park_in_view_m"] = round(model.in_view(inv.camera, arm.park), 4)
    finally:
        model.close()
    return out


# ------------------------------------------------------------------ pick-and-place cases
# name: (mode, compound built by the drop [(object, slot)], the object placed, its slot, orientation)
CASES: dict[str, tuple[str, tuple[tuple[str, str], ...], str, str, str]] = {
    "cube on table": ("linear", (), "cube", "center", "up"),
    "pole on table": ("linear", (), "pole", "center", "up"),
    "ring on table": ("linear", (), "ring_8", "center", "up"),
    "cup on table": ("linear", (), "cup_7_5", "center", "up"),
    "ball on table": ("linear", (), "ball_1", "center", "up"),
    "ball into cup": ("linear", (("cup_10_5", "center"),), "ball_1", "center", "up"),
    "ring over pole": ("linear", (("pole", "center"),), "ring_12", "center", "up"),
    "small ring over pole": ("linear", (("pole", "center"),), "ring_8", "center", "up"),
    "cup on cup": ("linear", (("cup_6_5", "center"),), "cup_10_5", "center", "up"),
    "cup into cup": ("linear", (("cup_10_5", "center"),), "cup_6_5", "center", "up"),
    "cube on cup": ("linear", (("cup_10_5", "center"),), "cube", "center", "up"),
    "ball into tower": ("linear", (("cube", "center"), ("cup_10_5", "center")), "ball_1", "center", "up"),
    "ring onto pole and rings": ("linear", (("pole", "center"), ("ring_12", "center"), ("ring_10_5", "center"),
                                            ("ring_9_7", "center")), "ring_9", "center", "up"),
    "ring onto tower": ("linear", (("cube", "center"), ("cup_10_5", "center"), ("cup_6_5", "center")),
                        "ring_12", "center", "up"),
    "bridge": ("nonlinear", (("cube_6_1", "left"), ("cube_6_2", "right")), "cube", "center", "up"),
    "cube down on cube": ("nonlinear", (("cube_8_1", "center"),), "cube_6_1", "center", "down"),
}
FILLERS = ("ball_2", "ring_9", "cup_7_5", "ring_10_5")  # waiting neighbours, where a case leaves them out
SPAWN_YAW = 180.0  # deg: objects wait at any yaw
TOP_TOLERANCE = 0.01  # m: success: the placed object's top within this of the drop's ...
TILT_LIMIT = 10.0  # deg: ... tilted less than this ...
MOVED_LIMIT = 0.01  # m: ... and no compound object moved more than this


def _objects(case: tuple) -> list[str]:
    _, setup, test, _, _ = case
    used = [o for o, _ in setup] + [test]
    return used + [f for f in FILLERS if f not in used][:3]


def _action(inv: Inventory, mode: str, slot: str, orient: str):
    from mogan_sym.actions import Action, Orientation

    slots = {s.name: s for s in inv.slots(mode)}
    return Action(slots[slot], Orientation(orient))


def _run_case(inv: Inventory, case: tuple, seed: int, attach: bool) -> dict:
    """One case at one seed: the drop and the arm in identical scenes; the arm's outcome against the drop's."""
    from mogan_sym.executor import ArmExecutor
    from mogan_sym.world.effects import tilt_deg
    from mogan_sym.world.scene import Scene

    mode, setup, test, slot, orient = case
    objects = _objects(case)
    action = _action(inv, mode, slot, orient)
    with Scene(inv, objects, seed=seed, park=False, spawn_yaw_deg=SPAWN_YAW) as drop_scene:
        for o, s in setup:
            drop_scene.place(o, _action(inv, mode, s, "up"))
        c0 = time.process_time()
        ref = drop_scene.place(test, action)
        drop_cpu = time.process_time() - c0
    with Scene(inv, objects, seed=seed, park=False, spawn_yaw_deg=SPAWN_YAW) as scene:
        for o, s in setup:
            scene.place(o, _action(inv, mode, s, "up"))
        ex = ArmExecutor(inv, objects, attach=attach)
        scene.arm_driver()  # built once per scene, not per placement
        t0, c0 = time.perf_counter(), time.process_time()
        with scene.sealed():
            ex.observe(scene.look(), [test])
            top, boxes = ex.compound()
        t1, c1 = time.perf_counter(), time.process_time()
        pl = ex.step(scene, test, action, top, boxes)
        seconds, cpu = time.perf_counter() - t1, time.process_time() - c1
        look, look_cpu = t1 - t0, c1 - c0
    assert pl.arm is not None  # an arm step's placement carries its record
    new = pl.after.states[-1]
    moved = max((float(np.linalg.norm(a.position - b.position)) for a, b in zip(pl.before.states, pl.after.states)),
                default=0.0)
    tilt = tilt_deg(new.orientation, 1.0 if action.orientation.value == "up" or orient == "up" else -1.0)
    if action.orientation.value == "down":  # executed upright (the kind is flip-symmetric)
        tilt = min(tilt, tilt_deg(new.orientation, 1.0))
    dz = float(new.aabb[5] - ref.after.states[-1].aabb[5])
    ok = (not pl.arm.failed or pl.arm.outcome == "object off the slot") and abs(dz) <= TOP_TOLERANCE \
        and tilt < TILT_LIMIT and moved < MOVED_LIMIT
    return {"seed": seed, "success": bool(ok), "outcome": pl.arm.outcome, "phase": pl.arm.phase,
            "top_vs_drop": round(dz, 4), "tilt_deg": round(tilt, 2), "compound_moved": round(moved, 4),
            "e3": pl.e3, "drop_e3": ref.e3, "seconds": round(seconds, 3), "cpu_seconds": round(cpu, 3),
            "look_seconds": round(look, 3), "look_cpu_seconds": round(look_cpu, 3), "steps": pl.steps,
            "drop_cpu_seconds": round(drop_cpu, 3), "drop_steps": ref.steps, "arm": pl.arm.to_dict()}


def place_cases(inv: Inventory, cases: Sequence[str] | None, seeds: Sequence[int], attach: bool = False,
                gear: bool = True) -> dict:
    """Every case at every seed; per case its success rate, failure classes, and cost medians
    (``gear=False``: the fingers on motors of their own, without the gear constraint)."""
    if not gear:
        from dataclasses import replace as _replace

        arm = inv.arm.model_copy(update={"gripper": inv.arm.gripper.model_copy(update={"gear": False})})
        inv = _replace(inv, data=inv.data.model_copy(update={"arm": arm}))
    names = list(CASES) if cases is None else list(cases)
    unknown = [c for c in names if c not in CASES]
    if unknown:
        from mogan_sym.errors import MoganError

        raise MoganError("--cases", f"unknown case {unknown[0]!r} (known: {', '.join(CASES)})")
    out: dict = {"grasp": "constraint attach" if attach else "friction", "gear": gear, "seeds": list(seeds),
                 "cases": {}}
    all_runs = []
    for name in names:
        runs = [_run_case(inv, CASES[name], s, attach) for s in seeds]
        all_runs += runs
        fails: dict[str, int] = {}
        for r in runs:
            if not r["success"]:
                key = r["outcome"] if r["outcome"] != "placed" else "outcome differs from the drop"
                fails[key] = fails.get(key, 0) + 1
        out["cases"][name] = {"success": sum(r["success"] for r in runs), "total": len(runs), "failures": fails,
                              **_medians(runs), "runs": runs}
    out["success"] = sum(r["success"] for r in all_runs)
    out["total"] = len(all_runs)
    out.update(_medians(all_runs))
    return out


def _medians(runs: list[dict]) -> dict:
    """Cost medians: one pick-and-place (wall and CPU seconds, steps), the look before it, the drop."""
    def med(key: str) -> float:
        return round(float(np.median([r[key] for r in runs])), 3)

    return {"median_seconds": med("seconds"), "median_cpu_seconds": med("cpu_seconds"),
            "median_steps": int(med("steps")), "median_look_cpu_seconds": med("look_cpu_seconds"),
            "drop_median_cpu_seconds": med("drop_cpu_seconds"), "drop_median_steps": int(med("drop_steps"))}


# ------------------------------------------------------------------ identification from depth
def identify(inv: Inventory, scenes: int, objects: int, first_seed: int, latent_scale: float | None = None) -> dict:
    """Random scenes of ``objects`` waiting objects (any yaw): the share of objects whose depth group
    the executor matched to an object of the same spec (identical instances cannot be told apart),
    with the footprint centre's error against the simulator's pose."""
    from mogan_sym.executor import ArmExecutor
    from mogan_sym.world.scene import Scene

    pool = [i.name for i in inv.instances()]
    rng = np.random.default_rng(first_seed)
    right = total = short = 0  # short: objects left without a group (two touching objects make one)
    wrong: dict[str, int] = {}
    centre_err: list[float] = []
    t0 = time.process_time()
    for k in range(scenes):
        names = [str(n) for n in rng.choice(pool, size=objects, replace=False)]
        ex = ArmExecutor(inv, names) if latent_scale is None else ArmExecutor(inv, names, latent_scale=latent_scale)
        with Scene(inv, names, seed=first_seed + k, park=False, spawn_yaw_deg=SPAWN_YAW) as scene:
            with scene.sealed():
                seen = ex.observe(scene.look())
            truth = {n: scene.state(n).position for n in names}
        for name, f in seen.items():
            nearest = min(names, key=lambda n: float(np.hypot(*(truth[n][:2] - np.asarray(f.centre)))))
            total += 1
            if inv.instance(nearest).spec.name == inv.instance(name).spec.name:
                right += 1
                centre_err.append(float(np.hypot(*(truth[nearest][:2] - np.asarray(f.centre)))))
            else:
                key = f"{inv.instance(name).spec.name} taken for {inv.instance(nearest).spec.name}"
                wrong[key] = wrong.get(key, 0) + 1
        total += objects - len(seen)
        short += objects - len(seen)
    return {"scenes": scenes, "objects": objects, "first_seed": first_seed, "matched": right, "total": total,
            "unseen": short,
            "accuracy": round(right / max(total, 1), 4), "confusions": wrong,
            "centre_error_mm": {"median": round(1000 * float(np.median(centre_err)), 2),
                                "max": round(1000 * float(np.max(centre_err)), 2)},
            "cpu_seconds_per_scene": round((time.process_time() - t0) / scenes, 3)}


# ------------------------------------------------------------------ collapse from depth
def collapse(inv: Inventory, sequences: int, first_seed: int, length: int = 5) -> dict:
    """Random drop sequences of the linear set: after every placement, the collapse seen in the depth
    frame (the compound's boxes before it as belief) against the simulator's E3."""
    from mogan_sym.actions import Action
    from mogan_sym.perception.compound import collapse_seen
    from mogan_sym.world.scene import Scene

    rng = np.random.default_rng(first_seed)
    pool = [i.name for i in inv.instances("linear")]
    slot = inv.slots("linear")[0]
    counts = {"true_positive": 0, "false_positive": 0, "true_negative": 0, "false_negative": 0}
    misses: list[str] = []
    for k in range(sequences):
        names = [str(n) for n in rng.choice(pool, size=length, replace=False)]
        with Scene(inv, names, seed=first_seed + k) as scene:
            for name in names:
                before = np.array([s.aabb for s in scene.snapshot().states]).reshape(-1, 6)
                pl = scene.place(name, Action(slot))
                spec = inv.instance(name).spec
                seen = collapse_seen(scene.render(), before, (slot.x, 0.0, max(spec.width, spec.depth) / 2),
                                     SITE_WINDOW)
                key = ("true_" if seen == pl.e3 else "false_") + ("positive" if seen else "negative")
                counts[key] += 1
                if seen != pl.e3:
                    misses.append(f"{'+'.join(scene.placed)} (e3 {pl.e3})")
                if pl.e3:
                    break
    n = sum(counts.values())
    return {"sequences": sequences, "first_seed": first_seed, "placements": n, **counts,
            "agreement": round((counts["true_positive"] + counts["true_negative"]) / max(n, 1), 4),
            "disagreements": misses[:20]}


# ------------------------------------------------------------------ which arm model
def compare_model(inv: Inventory, urdf: str | None, queries: int = 2000) -> dict:
    """The arm as we build it (primitive shapes from the UR10's DH parameters) against another URDF
    (e.g. a packaged UR10 with mesh collisions): load seconds, and the cost of the collision query the
    motion planner makes most (every link's closest points to a box near the arm), per query."""
    from mogan_sym.world.client import pybullet, quiet_client
    from mogan_sym.world.robot_model import urdf_path

    out = {}
    for name, path in (("ours", urdf_path(inv.arm)), ("other", urdf)):
        if path is None:
            continue
        c = quiet_client()
        t0 = time.process_time()
        uid = c.loadURDF(path, (0.0, 0.0, 0.0), useFixedBase=True)
        load = time.process_time() - t0
        box = c.createMultiBody(0, c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=(0.05, 0.05, 0.2)),
                                basePosition=(0.5, 0.3, 0.2))
        rng = np.random.default_rng(0)
        revolute = [j for j in range(c.getNumJoints(uid)) if c.getJointInfo(uid, j)[2] == pybullet.JOINT_REVOLUTE][:6]
        t0 = time.process_time()
        for _ in range(queries):
            for j in revolute:
                c.resetJointState(uid, j, float(rng.uniform(-math.pi, math.pi)))
            c.getClosestPoints(uid, box, 0.005)
        out[name] = {"urdf": path, "links": c.getNumJoints(uid), "load_cpu_seconds": round(load, 4),
                     "query_cpu_ms": round(1000 * (time.process_time() - t0) / queries, 4)}
        c.disconnect()
    return out
