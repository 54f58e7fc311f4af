"""One pick-and-place as a sequence of named primitives: move free to above the object, approach
straight down, grasp, lift straight up, move holding to the release, descend, release, retreat.

The command (:class:`PickPlace`) holds everything the robot was told or believes: where to grasp
(from the depth footprint), where to release (the slot, ``physics.release_height`` over the
predicted top) and the boxes in the way (the objects on the table as perceived, the compound as
planned or observed). Each joint move takes the straight joint line where the robot model finds it
free and asks the motion planner where not; what fails before anything moves is named (no IK, no
path). What then happens to the object is the judge's to say (:class:`Watch`, in the scene).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from mogan_sym.inventory import ArmSpec
from mogan_sym.world.arm import Arm, Step
from mogan_sym.world.robot_model import Box, Held, PlanStats, RobotModel

# failure classes, in the order a pick-and-place meets them
NO_IK = "no IK"
NO_PATH = "no path"
EMPTY = "grasp missed"  # the pads closed on nothing (the robot feels it: its fingers met)
WRONG = "grasped another object"
SLIPPED = "grasp slipped"
DROPPED = "dropped in transit"
TOUCHED = "arm touched the compound"
OFF_SLOT = "object off the slot"
PLACED = "placed"
FAILURES = (NO_IK, NO_PATH, EMPTY, WRONG, SLIPPED, DROPPED, TOUCHED, OFF_SLOT)
# the failures the robot notices by itself (it planned the move, or felt its fingers meet); the rest only
# the judge names, and a closed loop must see their consequences in the depth frame
NOTICED = frozenset({NO_IK, NO_PATH, EMPTY})

VERTICAL_STEP = 0.03  # m between IK waypoints of a straight vertical move
LEVEL_STEP = 0.04  # m between IK waypoints of a level move holding an object ...
LEVEL_TURN = math.radians(10)  # ... and at most this much turn of the tool's yaw
LEVEL_JUMP = 0.5  # rad: a joint turning more than this between waypoints left its IK branch


@dataclass(frozen=True)
class PickPlace:
    """What the arm is told for one placement (metres, radians; the TCP between the pads).

    ``pick``: the TCP at the grasp; ``pick_yaw``: the direction the pads close along;
    ``opening``: the pads' gap on the way down; ``top``: the object's top as perceived;
    ``held_half``: half extents of the object's box (what the robot carries);
    ``release``: the TCP when the pads open; ``release_yaw``; ``obstacles``: every other box the
    robot believes in (the pick object's own box is ``target``); ``attach``: hold by a fixed
    constraint once the pads closed."""

    pick: tuple[float, float, float]
    pick_yaw: float
    opening: float
    top: float
    held_half: tuple[float, float, float]
    release: tuple[float, float, float]
    release_yaw: float
    target: Box
    obstacles: tuple[Box, ...] = ()
    attach: bool = False

    def released_at(self, xy: Sequence[float]) -> PickPlace:
        """The same command releasing at table point ``xy`` (the world's release noise added)."""
        return PickPlace(self.pick, self.pick_yaw, self.opening, self.top, self.held_half,
                         (float(xy[0]), float(xy[1]), self.release[2]), self.release_yaw, self.target,
                         self.obstacles, self.attach)


@dataclass
class ArmRecord:
    """What one pick-and-place by arm did: its outcome (``placed`` or the first failure class),
    the seconds spent on inverse kinematics, on paths, and in all (wall and this process's CPU), the
    simulation steps, the joint moves that needed the motion planner, and where it stopped (``phase``)."""

    outcome: str = PLACED
    phase: str = ""
    grasp: dict = field(default_factory=dict)
    ik_seconds: float = 0.0
    path_seconds: float = 0.0
    seconds: float = 0.0
    cpu_seconds: float = 0.0
    steps: int = 0
    planned: int = 0
    touched: bool = False
    attach: bool = False

    @property
    def failed(self) -> bool:
        return self.outcome != PLACED

    def to_dict(self) -> dict:
        return {"outcome": self.outcome, "phase": self.phase, "grasp": self.grasp,
                "ik_seconds": round(self.ik_seconds, 4), "path_seconds": round(self.path_seconds, 4),
                "seconds": round(self.seconds, 4), "cpu_seconds": round(self.cpu_seconds, 4), "steps": self.steps, "planned": self.planned,
                "attach": self.attach}


class Watch(Protocol):
    """The judge's eyes on a pick-and-place (the scene's, which may read the simulator)."""

    def grasped(self) -> str | None: ...  # right after the squeeze: None if the pads hold the object, else why not
    def held(self) -> bool: ...  # whether the object still moves with the hand as grasped
    def lost(self) -> bool: ...  # whether the pads no longer touch it
    def attach(self) -> None: ...  # fix the object to the palm (the constraint option)
    def detach(self) -> None: ...
    def release_offset(self, xy: Sequence[float]) -> float: ...  # m, object centre to the commanded release


class Fail(Exception):
    def __init__(self, outcome: str, phase: str) -> None:
        super().__init__(outcome)
        self.outcome, self.phase = outcome, phase


def _vertical(model: RobotModel, q: np.ndarray, start: Sequence[float], z: float, yaw: float) -> list[np.ndarray]:
    """IK waypoints moving the TCP straight up or down from ``start`` (reached at ``q``) to ``z``."""
    n = max(1, int(np.ceil(abs(z - start[2]) / VERTICAL_STEP)))
    path = [q]
    for k in range(1, n + 1):
        p = (start[0], start[1], start[2] + (z - start[2]) * k / n)
        nxt = model.ik(p, yaw, seed=path[-1])
        if nxt is None or np.abs(nxt - path[-1]).max() > LEVEL_JUMP:  # none, or off the branch (a wrist spin)
            raise Fail(NO_IK, "vertical")
        path.append(nxt)
    return path


def _level(model: RobotModel, q: np.ndarray, start: Sequence[float], end: Sequence[float], yaw0: float,
           yaw1: float) -> list[np.ndarray] | None:
    """IK waypoints moving the TCP along the straight line ``start`` -> ``end`` with the tool kept
    pointing down (its yaw turning from ``yaw0`` to ``yaw1``), or None where a waypoint has no IK or
    the way collides: an object held between two pads slips when the tool leans, as a joint-space
    line leans it."""
    turn = (yaw1 - yaw0 + math.pi) % (2 * math.pi) - math.pi
    dist = float(np.linalg.norm(np.subtract(end, start)))
    n = max(1, int(np.ceil(max(dist / LEVEL_STEP, abs(turn) / LEVEL_TURN))))
    path = [q]
    for k in range(1, n + 1):
        u = k / n
        p = tuple(float(a + (b - a) * u) for a, b in zip(start, end))
        nxt = model.ik(p, yaw0 + turn * u, seed=path[-1])
        if nxt is None or np.abs(nxt - path[-1]).max() > LEVEL_JUMP or not model.segment_free(path[-1], nxt):
            return None
        path.append(nxt)
    return path


def _solve(model: RobotModel, p: Sequence[float], yaw: float, seed: np.ndarray | None, phase: str) -> np.ndarray:
    q = model.ik(p, yaw, seed=seed)
    if q is None:
        raise Fail(NO_IK, phase)
    return q


def _connect(model: RobotModel, q0: np.ndarray, q1: np.ndarray, phase: str) -> list[np.ndarray]:
    path = model.connect(q0, q1)
    if path is None:
        raise Fail(NO_PATH, phase)
    return path


def pick_and_place(arm: Arm, model: RobotModel, spec: ArmSpec, cmd: PickPlace, step: Step, watch: Watch,
                   on_phase: Callable[[str], None] = lambda phase: None) -> ArmRecord:
    """Execute ``cmd`` with ``arm``, planning on ``model``; the record of what happened."""
    t0, c0 = time.perf_counter(), time.process_time()
    rec = ArmRecord(attach=cmd.attach, grasp={"pick": [round(v, 4) for v in cmd.pick],
                                              "yaw_deg": round(float(np.degrees(cmd.pick_yaw)), 1),
                                              "opening": round(cmd.opening, 4)})
    model.stats = PlanStats()
    steps = 0

    def phase(name: str) -> None:
        rec.phase = name
        on_phase(name)

    try:
        px, py, pz = cmd.pick
        grasp_height = pz  # the TCP over the object's bottom (it stands on the table)
        pad = spec.gripper.pad[2]
        above_pick = (px, py, max(cmd.top, pz) + pad + spec.approach)  # the pads' bottom clears the top
        highest = max((b.bounds[5] for b in cmd.obstacles), default=0.0)
        travel = max(highest + spec.clearance + max(grasp_height, pad), cmd.release[2], above_pick[2])
        # plan what can be planned before moving: every pose's IK
        phase("plan")
        model.believe((cmd.target, *cmd.obstacles))
        model.hold(None)
        q_now = arm.joints()
        q_above = _solve(model, above_pick, cmd.pick_yaw, None, "above the object")
        phase("free motion")
        free = _connect(model, q_now, q_above, "free motion")
        steps += arm.open_to(cmd.opening, step) if arm.opening() < cmd.opening - 0.002 else 0
        steps += arm.follow(free, step)
        phase("approach")
        model.believe(cmd.obstacles)  # the pads go down around the object's own box
        down = _vertical(model, q_above, above_pick, pz, cmd.pick_yaw)
        steps += arm.follow(down, step)
        phase("grasp")
        steps += arm.squeeze(step)
        if arm.opening() < 0.003:
            raise Fail(EMPTY, "grasp")
        missed = watch.grasped()
        if missed is not None:
            raise Fail(missed, "grasp")
        if cmd.attach:
            watch.attach()
        phase("lift")
        half = cmd.held_half
        model.hold(Held(half, below=half[2] - grasp_height))
        up = _vertical(model, down[-1], cmd.pick, travel, cmd.pick_yaw)
        steps += arm.follow(up, step, spec.carry_accel)
        if not watch.held():
            raise Fail(SLIPPED, "lift")
        phase("holding motion")
        rx, ry, rz = cmd.release
        model.believe(cmd.obstacles)  # the target's old place is empty now
        carry = _level(model, up[-1], (px, py, travel), (rx, ry, travel), cmd.pick_yaw, cmd.release_yaw)
        if carry is None:  # no level way: a planned one (the tool may lean on it)
            q_over = _solve(model, (rx, ry, travel), cmd.release_yaw, up[-1], "over the release")
            carry = _connect(model, up[-1], q_over, "holding motion")
        q_over = carry[-1]
        steps += arm.follow(carry, step, spec.carry_accel)
        phase("descend")
        if travel > rz + 1e-4:
            steps += arm.follow(_vertical(model, q_over, (rx, ry, travel), rz, cmd.release_yaw), step, spec.carry_accel)
        if not watch.held():  # fallen from the pads, or moved in them
            raise Fail(DROPPED if watch.lost() else SLIPPED, "descend")
        offset = watch.release_offset((rx, ry))
        rec.grasp["release_offset"] = round(offset, 4)
        phase("release")
        if cmd.attach:
            watch.detach()
        steps += arm.open_to(cmd.opening, step)
        phase("retreat")
        model.hold(None)
        q_rel = arm.target
        steps += arm.follow(_vertical(model, q_rel, (rx, ry, rz), rz + spec.retreat, cmd.release_yaw), step)
        if offset > OFF_SLOT_TOLERANCE:
            rec.outcome = OFF_SLOT
    except Fail as f:
        rec.outcome, rec.phase = f.outcome, f.phase
        if cmd.attach:
            watch.detach()
    rec.steps = steps
    rec.ik_seconds, rec.path_seconds = model.stats.ik_seconds, model.stats.path_seconds
    rec.planned = model.stats.planned
    rec.seconds = time.perf_counter() - t0
    rec.cpu_seconds = time.process_time() - c0
    return rec


OFF_SLOT_TOLERANCE = 0.01  # m: the object's centre at the release, from where the command released it
