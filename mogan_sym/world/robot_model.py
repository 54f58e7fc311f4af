"""What the robot knows of itself and its surroundings: its own kinematic model in a PyBullet
client of its own, obstacles as the boxes perception gives, inverse kinematics, collision checks
and motion planning.

Nothing here reads the simulated world the arm acts in: the obstacles are the boxes handed in
(the objects on the table as the depth camera found them, the compound as planned or observed),
and the arm's model is the same URDF text the acting arm is built from.

Inverse kinematics: PyBullet's damped least squares with null space (joint limits, a rest pose)
stops 1.5-2 mm short of the target; three null-space rounds, then plain rounds from where they
ended, reach micrometres.
"""

from __future__ import annotations

import math
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from hashlib import sha256
from pathlib import Path

import numpy as np

from mogan_sym.inventory import ArmSpec
from mogan_sym.world import ur10
from mogan_sym.world.client import pybullet, quiet_client
from mogan_sym.world.planner import CHECK_STEP, rrt_connect

IK_TOLERANCE = 2e-4  # m: a solve counts when the TCP lies this close to its target ...
IK_ANGLE = 0.01  # rad: ... and the tool's orientation this close
COLLISION_MARGIN = 0.005  # m: configurations nearer than this to an obstacle are in collision
Joints = Sequence[float] | np.ndarray  # the six arm joint angles (rad)
REST = (0.0, -1.6, 1.6, -1.5708, -1.5708, 0.0)  # elbow up, tool down: the null space's rest pose


def urdf_path(arm: ArmSpec) -> str:
    """A file holding the arm's URDF text (PyBullet loads URDFs from files only), made once."""
    text = ur10.arm_urdf(arm.gripper, pedestal=arm.base[2])
    path = Path(tempfile.gettempdir()) / f"mogan_ur10_{sha256(text.encode()).hexdigest()[:16]}.urdf"
    if not path.exists():
        tmp = path.with_suffix(f".{id(text)}.tmp")
        tmp.write_text(text)
        tmp.replace(path)
    return str(path)


def base_pose(arm: ArmSpec) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    yaw = math.radians(arm.base_yaw_deg)
    return arm.base, (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def tool_down(yaw: float) -> tuple[float, float, float, float]:
    """The tool pointing straight down, its pads closing along the world direction ``yaw``
    (the tool's y axis; the gripper is the same turned by a half turn)."""
    # a half turn about x (tool z down, tool y along -y), then a turn of yaw + 90 deg about the world's z
    h = (yaw + math.pi / 2) / 2
    return (math.cos(h), math.sin(h), 0.0, 0.0)


@dataclass(frozen=True)
class Box:
    """An obstacle the robot believes in: an axis-aligned box (xmin, ymin, zmin, xmax, ymax, zmax)."""

    bounds: tuple[float, float, float, float, float, float]

    @classmethod
    def of(cls, b: Sequence[float] | np.ndarray) -> Box:
        x0, y0, z0, x1, y1, z1 = (float(v) for v in b)
        return cls((x0, y0, z0, x1, y1, z1))


@dataclass
class Held:
    """The object in the hand, as a box in the tool frame: its half extents and its centre's
    offset below the TCP along the tool axis."""

    half: tuple[float, float, float]
    below: float


@dataclass
class PlanStats:
    ik_seconds: float = 0.0
    path_seconds: float = 0.0
    ik_solves: int = 0
    planned: int = 0  # joint moves that needed the motion planner
    notes: list[str] = field(default_factory=list)


class RobotModel:
    """The arm's kinematic twin with the believed obstacles, in its own DIRECT client."""

    def __init__(self, arm: ArmSpec) -> None:
        self.spec = arm
        self.client = quiet_client()
        pos, orn = base_pose(arm)
        self.uid = self.client.loadURDF(urdf_path(arm), pos, orn, useFixedBase=True)
        self.lower = [-v for v in ur10.LIMIT]
        self.upper = list(ur10.LIMIT)
        self._obstacles: list[int] = []
        self._held: int | None = None
        self._held_spec: Held | None = None
        self.stats = PlanStats()
        self.set(arm.park)

    # ---------------------------------------------------------------- kinematics
    def set(self, q: Joints) -> None:
        for j, v in zip(ur10.ARM_JOINTS, q):
            self.client.resetJointState(self.uid, j, float(v))

    def tcp(self, q: Joints | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The TCP's world position and orientation quaternion (at ``q``, else as set)."""
        if q is not None:
            self.set(q)
        s = self.client.getLinkState(self.uid, ur10.TCP_LINK, computeForwardKinematics=1)
        return np.array(s[4]), np.array(s[5])

    def ik(self, position: Sequence[float], yaw: float, seed: Joints | None = None,
           refine: bool = True) -> np.ndarray | None:
        """Joint angles putting the TCP at ``position`` pointing down at ``yaw``, or None.

        From ``seed`` (a nearby configuration: the solution stays on its branch) or the rest pose;
        the answer respects the joint limits.
        """
        t0 = time.perf_counter()
        c, target, orn = self.client, [float(v) for v in position], tool_down(yaw)
        n = len(ur10.ARM_JOINTS) + len(ur10.FINGERS)
        lower, upper = self.lower + [0.0, 0.0], self.upper + [self.spec.gripper.stroke / 2] * 2
        ranges = [u - lo for lo, u in zip(lower, upper)]
        rest = list(REST if seed is None else seed) + [0.0, 0.0]
        self.set(rest[:6])
        q = None
        # from a nearby seed plain rounds keep to its branch; from the rest pose the null space keeps to the limits
        rounds = 3 if seed is None else 0
        for i in range(rounds + 9 if refine else 3):
            null = i < rounds
            kw = dict(lowerLimits=lower, upperLimits=upper, jointRanges=ranges, restPoses=rest) if null else {}
            sol = c.calculateInverseKinematics(self.uid, ur10.TCP_LINK, target, orn, maxNumIterations=100,
                                               residualThreshold=1e-6, **kw)
            q = self._wrap(np.array(sol[:6]), np.asarray(rest[:6]))
            self.set(q)
            if not null and self._reached(target, orn):
                break
        self.stats.ik_seconds += time.perf_counter() - t0
        self.stats.ik_solves += 1
        assert q is not None and len(sol) == n
        if refine and not self._reached(target, orn) or np.any(q < np.array(self.lower)) or np.any(q > np.array(self.upper)):
            return None
        return q

    def _wrap(self, q: np.ndarray, near: np.ndarray) -> np.ndarray:
        """``q`` with each joint turned by whole turns to lie nearest ``near`` within the limits."""
        out = q.copy()
        for j in range(len(q)):
            k = np.round((near[j] - q[j]) / (2 * math.pi))
            v = q[j] + 2 * math.pi * k
            for cand in (v, v - 2 * math.pi, v + 2 * math.pi):
                if self.lower[j] <= cand <= self.upper[j]:
                    v = cand
                    break
            out[j] = v
        return out

    def error(self, position: Sequence[float], yaw: float) -> tuple[float, float]:
        """How far the TCP as set lies from ``position`` (m) and from pointing down at ``yaw`` (rad)."""
        pos, now = self.tcp()
        dq = self.client.getDifferenceQuaternion(now.tolist(), list(tool_down(yaw)))
        return float(np.linalg.norm(pos - np.asarray(position))), 2 * math.acos(min(1.0, abs(dq[3])))

    def in_view(self, camera, q: Sequence[float] | None = None) -> float:
        """How far (m) the arm at ``q`` reaches into the top camera's view cone (<= 0: out of view)."""
        if q is not None:
            self.set(q)
        c = self.client
        half = math.tan(math.radians(camera.fov_deg) / 2)
        worst = -math.inf
        for link in range(-1, c.getNumJoints(self.uid)):
            lo, hi = c.getAABB(self.uid, link)
            for x in (lo[0], hi[0]):
                for y in (lo[1], hi[1]):
                    for z in (lo[2], hi[2]):
                        w = (camera.height - z) * half
                        worst = max(worst, min(w - abs(x - camera.target[0]), w - abs(y - camera.target[1])))
        return worst

    def _reached(self, target: Sequence[float], orn: Sequence[float]) -> bool:
        pos, now = self.tcp()
        dq = self.client.getDifferenceQuaternion(now.tolist(), list(orn))
        return bool(np.linalg.norm(pos - np.asarray(target)) <= IK_TOLERANCE
                    and 2 * math.acos(min(1.0, abs(dq[3]))) <= IK_ANGLE)

    # ---------------------------------------------------------------- what is in the way
    def believe(self, boxes: Sequence[Box]) -> None:
        """Replace the obstacles with ``boxes`` (the table is always there)."""
        c = self.client
        for uid in self._obstacles:
            c.removeBody(uid)
        self._obstacles = []
        # the table's top lies a margin low: the pads may come down to the table as close as the grasp asks
        table = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=(2.0, 2.0, 0.01))
        self._obstacles.append(c.createMultiBody(0, table, basePosition=(0.0, 0.0, -0.01 - COLLISION_MARGIN)))
        for b in boxes:
            lo, hi = np.array(b.bounds[:3]), np.array(b.bounds[3:])
            half = np.maximum((hi - lo) / 2, 1e-3)
            shape = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half.tolist())
            self._obstacles.append(c.createMultiBody(0, shape, basePosition=((lo + hi) / 2).tolist()))

    def hold(self, held: Held | None) -> None:
        """The object in the hand (a box moving with the tool), or nothing."""
        c = self.client
        if self._held is not None:
            c.removeBody(self._held)
            self._held = None
        self._held_spec = held
        if held is not None:
            shape = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=list(held.half))
            self._held = c.createMultiBody(0, shape, basePosition=(0.0, 0.0, -5.0))

    def collides(self, q: Joints, ignore_table: bool = False, margin: float = COLLISION_MARGIN) -> bool:
        """Whether the arm (and what it holds) at ``q`` comes within ``margin`` of an obstacle."""
        c = self.client
        self.set(q)
        obstacles = self._obstacles[1:] if ignore_table else self._obstacles
        if self._held is not None and self._held_spec is not None:
            pos, orn = self.tcp()
            axis = np.array(c.getMatrixFromQuaternion(orn.tolist())).reshape(3, 3)[:, 2]
            centre = pos + axis * self._held_spec.below
            c.resetBasePositionAndOrientation(self._held, centre.tolist(), orn.tolist())
            for uid in self._obstacles[1:]:
                if c.getClosestPoints(self._held, uid, margin):
                    return True
        for uid in obstacles:
            if c.getClosestPoints(self.uid, uid, margin):
                return True
        return False

    def segment_free(self, q0: Joints, q1: Joints, ignore_table: bool = False) -> bool:
        """Whether the straight joint-space line from ``q0`` to ``q1`` stays clear."""
        q0, q1 = np.asarray(q0, float), np.asarray(q1, float)
        n = max(1, int(math.ceil(np.abs(q1 - q0).max() / CHECK_STEP)))
        return not any(self.collides(q0 + (q1 - q0) * (k / n), ignore_table) for k in range(n + 1))

    def connect(self, q0: Joints, q1: Joints, seconds: float = 1.0) -> list[np.ndarray] | None:
        """A collision-free joint path from ``q0`` to ``q1``: the straight line where it is free,
        else OMPL's RRT-Connect (shortened); None when neither finds one."""
        t0 = time.perf_counter()
        try:
            if self.segment_free(q0, q1):
                return [np.asarray(q0, float), np.asarray(q1, float)]
            if self.collides(q0) or self.collides(q1):
                return None
            self.stats.planned += 1
            return rrt_connect(self, np.asarray(q0, float), np.asarray(q1, float), seconds)
        finally:
            self.stats.path_seconds += time.perf_counter() - t0

    def close(self) -> None:
        try:
            self.client.disconnect()
        except pybullet.error:
            pass
