"""Executing a plan's steps: one executor interface for the drop and for the arm.

An :class:`Executor` places one plan step in a :class:`~mogan_sym.world.scene.Scene` and returns the
judge's measurement of it (a :class:`~mogan_sym.world.scene.Placement`); verification, the robust
protocol and the closed loop call it the same way whichever executes (:func:`executor`):

* ``drop`` (:class:`Drop`, the default): the kinematic "magic gripper" releases the object 15 cm over
  the compound (``Scene.place``); waiting objects leave the simulation at the first placement.
* ``arm`` (:class:`ArmExecutor`): the UR10 picks and places, seeing the world only through the top
  camera's depth frame.

:class:`ArmExecutor` looks at the table (``Scene.look``: depth and camera, no mask), finds the objects
by depth (``segment_by_depth``), tells which group is which named object (their footprints and
depth crops against a catalogue of the objects' own views, an assignment), and turns a plan step
(object, action, predicted top of the compound) into the arm's command: the grasp from the
group's footprint and the object kind's grasp in the inventory, the release
``physics.release_height`` over the predicted top at the slot (a plan that predicts nothing: over
the top the camera sees, looked at before each step), turned back to yaw 0 modulo the kind's
symmetry, everything else it saw as obstacles. The scene is sealed while it does so;
:meth:`ArmExecutor.step` hands the command to ``Scene.place_by_arm``, which the judge's
measurement answers (a :class:`~mogan_sym.world.scene.Placement` with its arm record).

Upside-down placements: the arm does not regrasp; a down action of a kind that looks the same
upside-down (cubes, balls, rings) is executed upright, the others cannot be executed
(:func:`can_execute`; :func:`mogan_sym.oracles.executable.executable_oracle` makes a planner plan without them).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from mogan_sym.actions import Action
from mogan_sym.errors import MoganError
from mogan_sym.inventory import GraspSpec, Inventory
from mogan_sym.perception.camera import DepthFrame
from mogan_sym.perception.crops import crop_one, segment_by_depth
from mogan_sym.world.pick_place import PickPlace
from mogan_sym.world.robot_model import Box
from mogan_sym.world.scene import Placement, Scene

if TYPE_CHECKING:  # identify loads scipy.optimize: only when the arm looks
    from mogan_sym.perception.identify import Footprint

Boxes = np.ndarray | Sequence[np.ndarray] | Sequence[Sequence[float]]  # boxes (k, 6): xmin, ymin, zmin, xmax, ymax, zmax

PALM_GAP = 0.005  # m: the palm stays this far over the object's top at the grasp
SITE = 0.15  # m: groups whose centre lies this near the build site (x-y) belong to the compound
CANDIDATE_YAWS = 12  # pad lines tried for a round object (over half a turn)


class CannotExecute(MoganError):
    """A plan step the arm cannot execute (an upside-down placement that needs a regrasp)."""


def can_execute(inventory: Inventory, kind: str, action: Action) -> bool:
    """Whether the arm executes ``action`` on an object of ``kind`` (a capability the planner respects)."""
    arm = inventory.arm
    if action.orientation in arm.orientations:
        return True
    g = arm.grasps.get(kind)
    return g is not None and g.flip_symmetric


def symmetry(inventory: Inventory, g: GraspSpec) -> int:
    """How many ways a grasp's pad line may turn about the object (0: any way, it is round)."""
    if g.polygon:
        return inventory.physics.segments
    return 0 if g.symmetry_deg == 0 else int(round(360.0 / g.symmetry_deg))


@dataclass(frozen=True)
class Reference:
    """What the catalogue knows an object looks like from above: its descriptor and crop latent."""

    descriptor: np.ndarray
    latent: np.ndarray


_CATALOGUES: dict[tuple[str, tuple[str, ...]], dict[str, Reference]] = {}


def _catalogue(inventory: Inventory, specs: tuple[str, ...]) -> dict[str, Reference]:
    key = (inventory.digest, specs)  # the objects' views do not depend on the arm
    if key not in _CATALOGUES:
        _CATALOGUES[key] = catalogue(inventory, specs)
    return _CATALOGUES[key]


def catalogue(inventory: Inventory, specs: Sequence[str]) -> dict[str, Reference]:
    """Each spec's reference view: one instance of every spec rendered upright in a catalogue scene
    of its own (the robot's models of its objects, made once; not the scene being executed)."""
    from mogan_sym.models.crop_features import latents
    from mogan_sym.perception.identify import descriptor, measure

    names = [next(i.name for i in inventory.instances() if i.spec.name == s) for s in specs]
    cam = inventory.camera
    with Scene(inventory, names, seed=0) as scene:
        frame = scene.render()
        assert frame.mask is not None  # the simulator's render carries its mask
        masks = {n: frame.mask == uid for uid, n in frame.labels.items()}
    crops = [crop_one(frame, masks[n], cam.crop_window, cam.crop_size) for n in names]
    z = latents(np.stack([c.image for c in crops]))
    return {s: Reference(descriptor(measure(frame, masks[n])), z[k]) for k, (s, n) in enumerate(zip(specs, names))}


class ArmExecutor:
    """Executes placements of ``objects`` (instance names) by arm, from depth frames only."""

    def __init__(self, inventory: Inventory, objects: Sequence[str], latent_scale: float = 2.0,
                 attach: bool | None = None) -> None:
        self.inventory = inventory
        self.objects = tuple(objects)
        self.latent_scale = latent_scale
        self.attach = inventory.arm.attach if attach is None else attach
        self.specs = {n: inventory.instance(n).spec for n in self.objects}
        self.refs = _catalogue(inventory, tuple(sorted({s.name for s in self.specs.values()})))
        self.seen: dict[str, Footprint] = {}
        self.masks: dict[str, np.ndarray] = {}  # the pixels of each object seen, by name (the last look)
        self.others: list[Footprint] = []  # groups seen that no waiting object was matched to
        self.placed: list[str] = []  # what the executor has placed (the robot remembers what it did)

    # ---------------------------------------------------------------- seeing
    def observe(self, frame: DepthFrame, names: Sequence[str] | None = None) -> dict[str, Footprint]:
        """Find ``names`` (default: all objects not yet placed) among the frame's depth groups away
        from the build site; the footprint of each, by name (with fewer groups than names, the names
        matched worst are left out: two objects touching make one group)."""
        from mogan_sym.models.crop_features import latents
        from mogan_sym.perception.identify import assign, descriptor, measure

        names = [n for n in (names if names is not None else self.objects)]
        masks = list(segment_by_depth(frame).values())
        groups = [measure(frame, m) for m in masks]
        away = [k for k, g in enumerate(groups) if math.hypot(g.centre[0], g.centre[1]) > SITE]
        waiting = [groups[k] for k in away]
        self.others = [g for k, g in enumerate(groups) if k not in away]
        cam = self.inventory.camera
        crops = [crop_one(frame, masks[k], cam.crop_window, cam.crop_size).image for k in away]
        z = latents(np.stack(crops)) if crops else np.zeros((0, 4))
        refs = [self.refs[self.specs[n].name] for n in names]
        pick = assign(np.stack([descriptor(g) for g in waiting]), np.stack([r.descriptor for r in refs]),
                      z, np.stack([r.latent for r in refs]), self.latent_scale)
        self.seen = {n: waiting[k] for n, k in zip(names, pick) if k >= 0}
        self.masks = {n: masks[away[k]] for n, k in zip(names, pick) if k >= 0}
        used = set(pick)
        self.others += [g for k, g in enumerate(waiting) if k not in used]
        return self.seen

    # ---------------------------------------------------------------- commanding
    def command(self, name: str, action: Action, predicted_top: float, compound: Boxes = ()) -> PickPlace:
        """The arm's command placing ``name`` by ``action`` on a compound whose top is predicted at
        ``predicted_top`` (m; its objects' boxes in ``compound``, as planned or observed)."""
        g = self._grasp_of(name, action)
        if name not in self.seen:
            raise MoganError("perception", f"{name} is not among the objects the camera tells apart")
        f = self.seen[name]
        pz = self._grasp_height(f, g)
        yaw, opening, turn = self._pad_line(name, f, g, pz)
        half = max(f.box[3] - f.box[0], f.box[4] - f.box[1]) / 2
        release = (action.slot.x, 0.0, predicted_top + self.inventory.physics.release_height + pz)
        obstacles = tuple(Box.of(o.box) for o in self._waiting_others(name)) + tuple(Box.of(b) for b in compound)
        return PickPlace((f.centre[0], f.centre[1], pz), _wrap(yaw), opening, f.top, (half, half, f.top / 2),
                         release, _wrap(yaw + turn), Box.of(f.box), obstacles, self.attach)

    def _grasp_of(self, name: str, action: Action) -> GraspSpec:
        kind, arm = self.specs[name].kind, self.inventory.arm
        if not can_execute(self.inventory, kind, action):
            raise CannotExecute("arm", f"{name}: the arm cannot place a {kind} {action.orientation.value} "
                                       f"(no regrasp; arm.orientations)")
        if kind not in arm.grasps:
            raise MoganError(self.inventory.source, f"arm.grasps: no grasp for kind {kind!r}")
        return arm.grasps[kind]

    def _grasp_height(self, f: Footprint, g: GraspSpec) -> float:
        """The TCP's height at the grasp: ``g.at`` of the object's height, the palm over its top and the
        pads' bottom over the table (the pads hang below the palm)."""
        gripper = self.inventory.arm.gripper
        pad = gripper.pad[2]
        return max(g.at * f.top, f.top + PALM_GAP - pad, pad + gripper.pad_clearance)

    def _pad_line(self, name: str, f: Footprint, g: GraspSpec, pz: float) -> tuple[float, float, float]:
        """(the pads' line, their opening, the turn of the tool that brings the object back to yaw 0):
        among the lines the object's symmetry allows, the one whose open pads keep farthest from the
        other objects."""
        gripper = self.inventory.arm.gripper
        n = symmetry(self.inventory, g)
        psi = f.yaw(n) if n else 0.0
        lines = ([psi + 2 * math.pi * k / n for k in range(n)] if n
                 else [math.pi * k / CANDIDATE_YAWS for k in range(CANDIDATE_YAWS)])
        # the object's width over the pads' height, and room each side
        openings = {y: min(gripper.stroke, f.width(pz - gripper.pad[2], y) + 2 * g.margin) for y in lines}
        others = self._waiting_others(name)
        yaw = max(lines, key=lambda y: self._clearance(np.asarray(f.centre), y, openings[y], others))
        return yaw, openings[yaw], (0.0 if not n else _nearest_turn(-psi, 2 * math.pi / n))

    def _waiting_others(self, name: str) -> list[Footprint]:
        return [g for n, g in self.seen.items() if n != name] + [g for g in self.others
                                                                 if math.hypot(*g.centre) > SITE]

    def _clearance(self, xy: np.ndarray, yaw: float, opening: float, others: list[Footprint]) -> float:
        """The least x-y distance from the open pads (on the line ``yaw`` through ``xy``) to another
        object's pixels."""
        if not others:
            return math.inf
        reach = opening / 2 + 2 * self.inventory.arm.gripper.pad[1]
        d = np.array([math.cos(yaw), math.sin(yaw)])
        pts = np.concatenate([o.points[:, :2] for o in others])
        return float(min(np.hypot(*(pts - (xy + s * reach * d)).T).min() for s in (1.0, -1.0)))

    # ---------------------------------------------------------------- acting
    name = "arm"
    park = False  # the arm picks from the table: waiting objects stay in the simulation

    def step(self, scene: Scene, name: str, action: Action, predicted_top: float | None,
             compound: Boxes = ()) -> Placement:
        """Place ``name`` by arm in ``scene``: look (if nothing is seen yet, or the plan predicts
        no top: ``predicted_top`` None, then over the top the camera sees), command, execute; the
        judge's measurement of it. The scene is sealed while the executor sees and decides."""
        with scene.sealed():
            if name not in self.seen or predicted_top is None:
                self.observe(scene.look(), [n for n in self.objects if n not in self.placed])
            if predicted_top is None:
                predicted_top, compound = self.compound()
            cmd = self.command(name, action, predicted_top, compound)
        placement = scene.place_by_arm(name, action, cmd)
        self.seen.pop(name, None)
        self.placed.append(name)
        return placement

    place = step

    def done(self, scene: Scene) -> None:
        """After the last placement: the arm parks out of the camera's view."""
        scene.park_arm()

    def compound(self) -> tuple[float, list[np.ndarray]]:
        """The compound as the last look saw it: its top (0 when empty) and its groups' boxes."""
        site = [g for g in self.others if math.hypot(*g.centre) <= SITE]
        return max((g.top for g in site), default=0.0), [g.box for g in site]


def depth_segments(inventory: Inventory, objects: Sequence[str], frame: DepthFrame) -> dict[str, np.ndarray]:
    """Each of ``objects`` waiting on the table found in ``frame`` by depth alone (the executor's
    groups and assignment; no mask): its pixels, by name (an object left unseen is left out)."""
    ex = ArmExecutor(inventory, objects)
    ex.observe(DepthFrame(depth=frame.depth, camera=frame.camera))
    return ex.masks


def _nearest_turn(turn: float, period: float) -> float:
    """``turn`` plus the whole number of ``period`` that brings it nearest zero."""
    return turn - period * round(turn / period)


def _wrap(yaw: float) -> float:
    return (yaw + math.pi) % (2 * math.pi) - math.pi


# ---------------------------------------------------------------------------------------- the seam
DROP, ARM = "drop", "arm"
EXECUTIONS = (DROP, ARM)


class Executor(Protocol):
    """Places plan steps in a scene: ``place`` one step (the compound's predicted top and boxes, or
    None: the executor finds them itself), ``done`` after the last one; ``park``: whether its scene
    may take waiting objects out of the simulation."""

    name: str
    park: bool

    def place(self, scene: Scene, name: str, action: Action, predicted_top: float | None,
              compound: Boxes = ()) -> Placement: ...

    def done(self, scene: Scene) -> None: ...


class Drop:
    """The drop: ``Scene.place`` releases the object 15 cm over the compound's top."""

    name = DROP
    park = True

    def place(self, scene: Scene, name: str, action: Action, predicted_top: float | None = None,
              compound: Boxes = ()) -> Placement:
        return scene.place(name, action)

    def done(self, scene: Scene) -> None:
        pass


def executor(execution: str, inventory: Inventory, objects: Sequence[str], attach: bool | None = None) -> Executor:
    """The executor named ``execution`` (``drop`` or ``arm``) for a scene of ``objects``."""
    if execution == DROP:
        return Drop()
    if execution == ARM:
        return ArmExecutor(inventory, objects, attach=attach)
    raise ValueError(f"unknown execution {execution!r} (known: {', '.join(EXECUTIONS)})")


def inexecutable(inventory: Inventory, objects: Sequence[str], actions: Sequence[Action],
                 execution: str) -> list[tuple[str, Action]]:
    """The (object, action) pairs of a task that ``execution`` cannot execute (the arm: upside-down
    placements of kinds that do not look the same turned over)."""
    if execution != ARM:
        return []
    return [(n, a) for n in objects for a in actions
            if not can_execute(inventory, inventory.instance(n).spec.kind, a)]
