"""The arm in a scene: its body, its kinematic twin, and the judge watching what it does to the
objects (the only part of the arm's execution that reads the simulator).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from contextlib import AbstractContextManager
from typing import Protocol

import numpy as np

from mogan_sym.inventory import Inventory
from mogan_sym.world import ur10
from mogan_sym.world.arm import Arm
from mogan_sym.world.client import BulletClient, pybullet
from mogan_sym.world.effects import tilt_deg
from mogan_sym.world.pick_place import (
    DROPPED,
    EMPTY,
    NO_IK,
    NO_PATH,
    SLIPPED,
    TOUCHED,
    WRONG,
    ArmRecord,
    PickPlace,
    pick_and_place,
)


class Host(Protocol):
    """What the arm reads of the scene it works in (world.scene.Scene, which builds its driver)."""

    client: BulletClient
    inventory: Inventory
    _bodies: dict

    @property
    def placed(self) -> tuple[str, ...]: ...

    def sealed(self) -> AbstractContextManager: ...

    def step(self) -> None: ...

ARM_GROUP = 1  # the table's collision group: object rays (E2) never hit the arm
HELD_SHIFT = 0.02  # m: the object moved this far in the hand since the grasp ...
HELD_TURN = 20.0  # ... or turned this far (deg): it slipped
TOUCH_EVERY = 4  # steps between checks for contacts of the arm with the compound
# Bullet resists a twist about a contact normal only by spinning friction (the product of the two bodies'
# coefficients), not by a pad's area: while the pads hold an object, it gets this coefficient (m), about a
# 2 cm patch's worth, and its own back as the pads open (everything after the release is as in a drop)
PAD_TORSION = 0.02


class ArmDriver:
    """The scene's arm, parked out of the camera's view until it is asked to move."""

    # outcomes after which the step did not happen: nothing was released at the slot
    failed_steps = frozenset({NO_IK, NO_PATH, EMPTY, WRONG, SLIPPED, DROPPED})

    def __init__(self, scene: Host) -> None:
        from mogan_sym.world.robot_model import RobotModel

        self.scene = scene
        self.spec = scene.inventory.arm
        self.arm = Arm(scene.client, self.spec, ARM_GROUP, 0x7FFFFFFF, scene.inventory.physics.timestep)
        self.model = RobotModel(self.spec)
        self.parked = True
        self._touch: list[int] = []
        self._touched = False
        self._count = 0

    def _step(self) -> None:
        c = self.scene.client
        self.scene.step()
        self._count += 1
        if self._touch and self._count % TOUCH_EVERY == 0 and not self._touched:
            self._touched = any(c.getContactPoints(self.arm.uid, uid) for uid in self._touch)

    def park(self) -> int:
        """Move to the park pose (the straight joint line, or a planned path where it collides)."""
        if self.parked:
            return 0
        path = self.model.connect(self.arm.joints(), np.array(self.spec.park))
        if path is None:  # the believed boxes block every way: the straight line, as a person would jog it
            path = [self.arm.joints(), np.array(self.spec.park)]
        steps = self.arm.follow(path, self._step)
        self.parked = True
        return steps

    def execute(self, name: str, cmd: PickPlace) -> tuple[ArmRecord, np.ndarray, int]:
        """Pick-and-place ``name`` by ``cmd``: the record, the object's centre when the pads opened,
        the steps taken."""
        scene = self.scene
        self._rest_waiting()
        watch = _Watch(scene, name, self.arm)
        self._touch = [scene._bodies[n].uid for n in scene.placed]
        self._touched = False
        self.parked = False

        tilt: dict[str, float] = {}

        def on_phase(phase: str) -> None:
            # the object's tilt as each phase begins (after the squeeze: "lift"; at the slot: "release")
            if phase in ("lift", "holding motion", "release"):
                tilt[phase] = round(watch.tilt(), 2)
                tilt[phase + " tool"] = round(watch.tool_tilt(), 2)
            if phase == "release":
                watch.release_point = watch.position()
                watch.own_friction()
                self._wake(scene.placed)

        with scene.sealed():
            rec = pick_and_place(self.arm, self.model, self.spec, cmd, self._step, watch, on_phase)
        watch.own_friction()
        self._wake(scene.placed)
        if tilt:
            rec.grasp["tilt_deg"] = tilt
        if self._touched and not rec.failed:
            rec.outcome = TOUCHED
        rec.touched = self._touched
        self._touch = []
        release = watch.release_point if watch.release_point is not None else watch.position()
        if rec.outcome in (NO_IK, NO_PATH):
            release = watch.position()
        return rec, np.asarray(release, float), rec.steps

    def _rest_waiting(self) -> None:
        """Let every object sleep while the arm goes to the pick and carries (resting bodies cost most
        of a step, a compound of rings on a pole five times the rest); one wakes when something touches
        it. The picked one is kept awake from its grasp on, the compound from the release on, so that
        the compound waits for the object as it does for a drop, which comes at once."""
        c = self.scene.client
        for body in self.scene._bodies.values():
            if body.uid >= 0:
                c.changeDynamics(body.uid, -1, activationState=pybullet.ACTIVATION_STATE_ENABLE_SLEEPING)
                c.changeDynamics(body.uid, -1, activationState=pybullet.ACTIVATION_STATE_SLEEP)

    def _wake(self, names: Sequence[str]) -> None:
        c = self.scene.client
        for n in names:
            uid = self.scene._bodies[n].uid
            c.changeDynamics(uid, -1, activationState=pybullet.ACTIVATION_STATE_WAKE_UP)
            c.changeDynamics(uid, -1, activationState=pybullet.ACTIVATION_STATE_DISABLE_SLEEPING)

    def close(self) -> None:
        self.model.close()


class _Watch:
    """The judge's view of the object in the hand: contacts with the pads, its pose in the hand."""

    def __init__(self, scene: Host, name: str, arm: Arm) -> None:
        self.scene, self.name, self.arm = scene, name, arm
        self.release_point: np.ndarray | None = None
        self._grip: tuple | None = None
        self._constraint: int | None = None

    @property
    def uid(self) -> int:
        return self.scene._bodies[self.name].uid

    def position(self) -> np.ndarray:
        return np.array(self.scene.client.getBasePositionAndOrientation(self.uid)[0])

    def _pads_on(self, uid: int) -> bool:
        c = self.scene.client
        return all(c.getContactPoints(self.arm.uid, uid, link, -1) for link in ur10.FINGERS)

    def _in_hand(self) -> tuple:
        """The object's pose in the palm's frame."""
        c = self.scene.client
        palm = c.getLinkState(self.arm.uid, ur10.PALM_LINK, computeForwardKinematics=1)
        pos, orn = c.getBasePositionAndOrientation(self.uid)
        inv = c.invertTransform(palm[4], palm[5])
        return c.multiplyTransforms(inv[0], inv[1], pos, orn)

    def grasped(self) -> str | None:
        if not self._pads_on(self.uid) and self._swap_for_identical() is None:
            c = self.scene.client
            held = [b for b in self.scene._bodies.values() if b.uid >= 0 and c.getContactPoints(self.arm.uid, b.uid)]
            return WRONG if held else EMPTY
        c = self.scene.client
        c.changeDynamics(self.uid, -1, activationState=pybullet.ACTIVATION_STATE_WAKE_UP)
        c.changeDynamics(self.uid, -1, activationState=pybullet.ACTIVATION_STATE_DISABLE_SLEEPING)
        c.changeDynamics(self.uid, -1, spinningFriction=PAD_TORSION)
        self._grip = self._in_hand()
        return None

    def own_friction(self) -> None:
        """The object's own spinning friction back (it had the pads' while held)."""
        spec, ph = self.scene._bodies[self.name].instance.spec, self.scene.inventory.physics
        own = ph.spinning_friction if spec.spinning_friction is None else spec.spinning_friction
        self.scene.client.changeDynamics(self.uid, -1, spinningFriction=own)

    def _swap_for_identical(self) -> str | None:
        """If the pads hold an identical instance instead, it takes the name (the two cannot be told apart)."""
        bodies = self.scene._bodies
        spec = bodies[self.name].instance.spec
        for other, body in bodies.items():
            if other != self.name and other not in self.scene.placed and body.instance.spec == spec \
                    and body.uid >= 0 and self._pads_on(body.uid):
                a, b = bodies[self.name], body
                a.uid, b.uid = b.uid, a.uid
                a.group, b.group = b.group, a.group
                a.home, b.home = b.home, a.home
                return other
        return None

    def held(self) -> bool:
        if self._grip is None:
            return False
        if self._constraint is None and not self._pads_on(self.uid):
            return False
        now = self._in_hand()
        shift = float(np.linalg.norm(np.subtract(now[0], self._grip[0])))
        c = self.scene.client
        dq = c.getDifferenceQuaternion(self._grip[1], now[1])
        turn = math.degrees(2 * math.acos(min(1.0, abs(dq[3]))))
        return shift <= HELD_SHIFT and turn <= HELD_TURN

    def lost(self) -> bool:
        c = self.scene.client
        return self._constraint is None and not any(c.getContactPoints(self.arm.uid, self.uid, f, -1)
                                                    for f in ur10.FINGERS)

    def attach(self) -> None:
        c = self.scene.client
        pos, orn = self._in_hand()
        self._constraint = c.createConstraint(self.arm.uid, ur10.PALM_LINK, self.uid, -1, pybullet.JOINT_FIXED,
                                              (0, 0, 0), pos, (0, 0, 0), orn)
        c.changeConstraint(self._constraint, maxForce=500)

    def detach(self) -> None:
        if self._constraint is not None:
            self.scene.client.removeConstraint(self._constraint)
            self._constraint = None

    def release_offset(self, xy: Sequence[float]) -> float:
        p = self.position()
        return float(math.hypot(p[0] - xy[0], p[1] - xy[1]))

    def tool_tilt(self) -> float:
        """How far the tool axis leans from straight down (deg)."""
        orn = self.scene.client.getLinkState(self.arm.uid, ur10.TCP_LINK, computeForwardKinematics=1)[5]
        return tilt_deg(np.array(orn), -1.0)

    def tilt(self) -> float:
        _, orn = self.scene.client.getBasePositionAndOrientation(self.uid)
        return tilt_deg(np.array(orn), 1.0)
