"""The arm acting in a scene: the UR10 with its gripper as a PyBullet body driven by joint motors.

The arm follows joint paths (time-parametrised with a trapezoidal speed profile at the
spec's joint speed and acceleration) with position-controlled motors limited to the UR10's
joint torques; the left finger is driven with a force-limited motor and the right one follows
it through a gear constraint (PyBullet ignores a URDF's ``mimic``), so the pads stay
symmetric about the tool axis whichever touches first. All the arm reads of the world is its
own joints: it has no other sensor.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from mogan_sym.inventory import ArmSpec
from mogan_sym.world import ur10
from mogan_sym.world.client import BulletClient, pybullet
from mogan_sym.world.robot_model import base_pose, urdf_path

Step = Callable[[], None]  # advances the world by one time step (the scene's, with its watchers)

POSITION_GAIN = 0.3
VELOCITY_GAIN = 1.0
HOLD_TOLERANCE = 0.002  # rad: a path ends when every joint is this close to its end ...
HOLD_STEPS = 60  # ... or after this many steps of holding there
GRIP_STALL = 2e-4  # m per step: the fingers have stopped closing


class Arm:
    """The arm in ``client`` (collision group ``group``), parked at the spec's park pose."""

    def __init__(self, client: BulletClient, spec: ArmSpec, group: int, mask: int, timestep: float) -> None:
        self.client, self.spec, self.dt = client, spec, timestep
        pos, orn = base_pose(spec)
        self.uid = client.loadURDF(urdf_path(spec), pos, orn, useFixedBase=True)
        for link in range(-1, client.getNumJoints(self.uid)):
            client.setCollisionFilterGroupMask(self.uid, link, group, mask)
        for j, q in zip(ur10.ARM_JOINTS, spec.park):
            client.resetJointState(self.uid, j, q)
        g = spec.gripper
        for f in ur10.FINGERS:
            client.resetJointState(self.uid, f, g.stroke / 2)
            client.changeDynamics(self.uid, f, lateralFriction=g.pad_friction, spinningFriction=1.0,
                                  jointLowerLimit=0.0, jointUpperLimit=g.stroke / 2)
        left, right = ur10.FINGERS
        if g.gear:
            gear = client.createConstraint(self.uid, left, self.uid, right, pybullet.JOINT_GEAR, (0, 1, 0),
                                           (0, 0, 0), (0, 0, 0))
            client.changeConstraint(gear, gearRatio=-1, erp=0.2, maxForce=10 * g.force)
            client.setJointMotorControl2(self.uid, right, pybullet.VELOCITY_CONTROL, targetVelocity=0, force=0)
        self.target = np.array(spec.park, dtype=float)
        self._finger_target = g.stroke / 2
        self._drive(self.target, np.zeros(6))
        self._drive_fingers(self._finger_target, g.force)

    # ---------------------------------------------------------------- proprioception
    def joints(self) -> np.ndarray:
        return np.array([s[0] for s in self.client.getJointStates(self.uid, ur10.ARM_JOINTS)])

    def opening(self) -> float:
        """The gap between the pads (m)."""
        return 2 * self.client.getJointState(self.uid, ur10.FINGERS[0])[0]

    # ---------------------------------------------------------------- motors
    def _drive(self, q: np.ndarray, v: np.ndarray) -> None:
        n = len(ur10.ARM_JOINTS)
        self.client.setJointMotorControlArray(self.uid, ur10.ARM_JOINTS, pybullet.POSITION_CONTROL,
                                              targetPositions=q.tolist(), targetVelocities=v.tolist(),
                                              forces=list(ur10.TORQUE), positionGains=[POSITION_GAIN] * n,
                                              velocityGains=[VELOCITY_GAIN] * n)

    def _drive_fingers(self, half: float, force: float) -> None:
        g = self.spec.gripper
        for f in ur10.FINGERS if not g.gear else ur10.FINGERS[:1]:  # with the gear the right finger follows
            self.client.setJointMotorControl2(self.uid, f, pybullet.POSITION_CONTROL, targetPosition=half, force=force,
                                              maxVelocity=g.speed)

    # ---------------------------------------------------------------- primitives
    def follow(self, path: Sequence[np.ndarray], step: Step, accel: float | None = None) -> int:
        """Move along the joint waypoints ``path`` (starting where the arm is) at the spec's joint
        speed and ``accel`` (default: the spec's); the steps taken."""
        qs = [np.asarray(q, float) for q in path]
        seg = [float(np.abs(b - a).max()) for a, b in zip(qs, qs[1:])]
        length = sum(seg)
        steps = 0
        if length > 1e-9:
            v, a = self.spec.joint_speed, self.spec.joint_accel if accel is None else accel
            t_acc = min(v / a, math.sqrt(length / a))
            v_top = a * t_acc
            t_total = 2 * t_acc + max(0.0, length - a * t_acc ** 2) / v_top
            n = int(math.ceil(t_total / self.dt))
            cum = np.concatenate([[0.0], np.cumsum(seg)])
            for k in range(1, n + 1):
                t = min(k * self.dt, t_total)
                s, sd = _trapezoid(t, t_total, t_acc, v_top, a)
                i = min(int(np.searchsorted(cum, s, side="right")) - 1, len(seg) - 1)
                u = 0.0 if seg[i] == 0 else (s - cum[i]) / seg[i]
                q = qs[i] + (qs[i + 1] - qs[i]) * min(1.0, u)
                dq = (qs[i + 1] - qs[i]) / seg[i] * sd if seg[i] else np.zeros(6)
                self._drive(q, dq)
                step()
                steps += 1
        self.target = qs[-1]
        self._drive(self.target, np.zeros(6))
        for _ in range(HOLD_STEPS):
            if np.abs(self.joints() - self.target).max() <= HOLD_TOLERANCE:
                break
            step()
            steps += 1
        return steps

    def open_to(self, gap: float, step: Step) -> int:
        """Open (or close, with nothing between the pads) to ``gap``; the steps taken."""
        g = self.spec.gripper
        half = min(max(gap / 2, 0.0), g.stroke / 2)
        self._drive_fingers(half, g.force)
        steps = 0
        for _ in range(int(math.ceil(g.stroke / g.speed / self.dt)) + 5):
            if abs(self.opening() / 2 - half) <= 5e-4:
                break
            step()
            steps += 1
        return steps

    def squeeze(self, step: Step) -> int:
        """Close with the grip force until the pads stop (on the object, or on each other)."""
        g = self.spec.gripper
        self._drive_fingers(0.0, g.force)
        last, steps, still = self.opening(), 0, 0
        for _ in range(int(math.ceil(g.stroke / g.speed / self.dt)) + 30):
            step()
            steps += 1
            now = self.opening()
            still = still + 1 if abs(now - last) < GRIP_STALL else 0
            last = now
            if still >= 8:
                break
        return steps


def _trapezoid(t: float, total: float, t_acc: float, v_top: float, a: float) -> tuple[float, float]:
    """Distance and speed along the path at time ``t`` of a trapezoidal profile."""
    if t < t_acc:
        return 0.5 * a * t * t, a * t
    cruise = total - 2 * t_acc
    if t < t_acc + cruise:
        return 0.5 * a * t_acc ** 2 + v_top * (t - t_acc), v_top
    r = max(0.0, total - t)
    full = a * t_acc ** 2 + v_top * cruise
    return full - 0.5 * a * r * r, a * r
