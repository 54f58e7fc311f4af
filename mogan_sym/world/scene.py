"""The simulated table: objects waiting in the inventory area, a top-down depth camera, and
the place action with its measured effects: the kinematic "magic gripper" (the drop, ``place``)
or the UR10 arm (``place_by_arm``), measured by the same code.

A :class:`Scene` is one PyBullet DIRECT client. Identically built scenes give bit-identical
results, so every exploration episode builds its own scene from (inventory, objects, seed).
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Collection, Iterator, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from mogan_sym.actions import Action, Orientation
from mogan_sym.inventory import BallSpec, Instance, Inventory, grid_shape
from mogan_sym.perception.camera import CameraModel, DepthFrame
from mogan_sym.perception.crops import masks_by_label
from mogan_sym.world import effects as fx
from mogan_sym.world.client import pybullet, quiet_client
from mogan_sym.world.pick_place import ArmRecord, PickPlace

if TYPE_CHECKING:
    from mogan_sym.world.arm_scene import ArmDriver
    from mogan_sym.world.film import Film
from mogan_sym.world.shapes import Shape, build_shape, quat_mul

_UP = (0.0, 0.0, 0.0, 1.0)
_DOWN = (1.0, 0.0, 0.0, 0.0)  # half turn about x
_ALL = 0x7FFFFFFF
_RAY = 1.0  # half length of the E2 rays (m)


@dataclass(frozen=True)
class ObjectState:
    """A measured pose: centre-of-mass position, orientation quaternion (x, y, z, w), AABB."""

    position: np.ndarray
    orientation: np.ndarray
    aabb: np.ndarray  # (xmin, ymin, zmin, xmax, ymax, zmax)


@dataclass(frozen=True)
class Snapshot:
    """The compound as measured: placed object names in order with their states and actions."""

    names: tuple[str, ...]
    states: tuple[ObjectState, ...]
    actions: tuple[Action, ...]

    @property
    def top(self) -> float:
        """The compound's height over the table (0 when empty)."""
        return max((float(s.aabb[5]) for s in self.states), default=0.0)


@dataclass(frozen=True)
class Placement:
    """One place action and everything measured about it."""

    name: str
    action: Action
    release: np.ndarray  # (x, y, z) of the centre of mass at release
    before: Snapshot  # the compound (k objects) just before
    after: Snapshot  # the compound with the new object last (k + 1)
    e1: np.ndarray  # (k, 2)
    e2: np.ndarray  # (k, 4)
    e2_hit: np.ndarray  # (k, 4) bool
    e3: bool
    fell: bool  # the new object came to rest on the table beside the compound
    settled: bool  # False when the cap was reached before everything was still
    steps: int
    arm: ArmRecord | None = None  # what the arm did, when the arm placed the object (None: the drop)


@dataclass
class _Body:
    instance: Instance
    shape: Shape
    uid: int  # -1 while parked (removed from the simulation until it is picked)
    group: int
    home: tuple[float, float, float]
    collision: int
    visual: int


@dataclass(frozen=True)
class SideFrame:
    """A colour image from a camera beside the build site, looking along +y at ``centre``
    (``distance`` m away, ``focal`` px), with the simulator's per-pixel object labels."""

    rgb: np.ndarray  # (H, W, 3) uint8
    mask: np.ndarray  # (H, W) body labels
    labels: dict[int, str]
    centre: tuple[float, float, float]
    distance: float
    focal: float

    def pixel(self, x: float, z: float, y: float | None = None) -> tuple[float, float]:
        """(column, row) of the world point (x, y, z); y defaults to the centre's (the compound's plane)."""
        h, w = self.mask.shape
        depth = self.distance + ((self.centre[1] if y is None else y) - self.centre[1])
        return w / 2 + self.focal * (x - self.centre[0]) / depth, h / 2 - self.focal * (z - self.centre[2]) / depth

    def masks(self) -> dict[str, np.ndarray]:
        """Each labelled object's pixels (objects out of view are left out)."""
        return masks_by_label(self.mask, self.labels)


class SealedError(RuntimeError):
    """The execution path read the simulator's state (poses, masks, labels) while the scene was sealed."""


@dataclass(frozen=True)
class SavedScene:
    """A point to come back to with :meth:`Scene.restore` (PyBullet's in-memory state + ours)."""

    bullet_state: int
    placed: tuple[str, ...]
    actions: tuple[Action, ...]


class Scene:
    """A table with ``objects`` (instance names) spawned in the inventory area at seeded places
    (upright, or upside-down for the names in ``upside_down``).

    ``park=True`` takes waiting objects out of the simulation at the first placement (faster);
    ``park=False`` leaves them resting in the inventory area, so the set of bodies never changes
    and :meth:`save` / :meth:`restore` can jump between states (the simulator oracle's search).
    """

    def __init__(self, inventory: Inventory, objects: Sequence[str], seed: int = 0,
                 upside_down: Collection[str] = (), park: bool = True, spawn_yaw_deg: float = 0.0) -> None:
        self.inventory = inventory
        self._park = park
        self._spawn_yaw = spawn_yaw_deg
        self._sealed = False
        self._arm: ArmDriver | None = None
        self.film: Film | None = None  # the report's camera, when one films the scene (start_film)
        self._upside_down = frozenset(upside_down)
        self.rng = np.random.default_rng(seed)
        self.client = quiet_client()
        self._bodies: dict[str, _Body] = {}
        self._placed: list[str] = []
        self._actions: list[Action] = []
        cam = inventory.camera
        self.camera = CameraModel.from_fov(cam.image_size[0], cam.image_size[1], cam.fov_deg,
                                           cam.target, cam.height)
        self._build([inventory.instance(n) for n in objects])

    # ------------------------------------------------------------------ building
    def _build(self, instances: list[Instance]) -> None:
        if len(instances) > 30:
            raise ValueError("a scene holds at most 30 objects (one collision-filter bit each)")
        c, ph = self.client, self.inventory.physics
        c.resetSimulation()
        c.setGravity(0, 0, -ph.gravity)
        c.setPhysicsEngineParameter(fixedTimeStep=ph.timestep, numSolverIterations=ph.solver_iterations,
                                    deterministicOverlappingPairs=1)
        sx, sy = self.inventory.scene.table_size
        area = self.inventory.scene.inventory_area
        cx = (min(area.x[0], -0.2) + max(area.x[1], 0.2)) / 2
        half = (sx / 2, sy / 2, 0.02)
        # the table collides as a plane (plane-convex contacts cost half of box-convex ones here)
        # and looks like a box of table_size to the camera
        col = c.createCollisionShape(pybullet.GEOM_PLANE)
        vis = c.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=(0.85, 0.8, 0.7, 1),
                                  visualFramePosition=(cx, 0, -0.02))
        self.table = c.createMultiBody(0, col, vis, basePosition=(0, 0, 0))
        c.setCollisionFilterGroupMask(self.table, -1, 1, _ALL)
        c.changeDynamics(self.table, -1, lateralFriction=ph.table_lateral_friction)
        homes = self._spawn_places(instances)
        for i, (inst, home) in enumerate(zip(instances, homes)):
            self._bodies[inst.name] = self._create(inst, home, 1 << (i + 1))

    def _create(self, inst: Instance, xy: tuple[float, float], group: int) -> _Body:
        c, ph = self.client, self.inventory.physics
        shape = build_shape(inst.spec, ph.segments)
        kw_col: dict[str, list] = {"shapeTypes": [], "radii": [], "halfExtents": [], "lengths": [],
                                   "collisionFramePositions": [], "collisionFrameOrientations": []}
        vis_frames = []
        for pc in shape.pieces:
            geom = {"box": pybullet.GEOM_BOX, "cylinder": pybullet.GEOM_CYLINDER,
                    "sphere": pybullet.GEOM_SPHERE}[pc.geom]
            kw_col["shapeTypes"].append(geom)
            kw_col["radii"].append(pc.size[0] if pc.geom != "box" else 0.0)
            kw_col["halfExtents"].append(list(pc.size) if pc.geom == "box" else [0.0, 0.0, 0.0])
            kw_col["lengths"].append(pc.size[1] if pc.geom == "cylinder" else 0.0)
            pos = [pc.position[0] - shape.com[0], pc.position[1] - shape.com[1], pc.position[2] - shape.com[2]]
            kw_col["collisionFramePositions"].append(pos)
            kw_col["collisionFrameOrientations"].append(list(pc.orientation))
            vis_frames.append(pos)
        col = c.createCollisionShapeArray(**kw_col)
        vis = c.createVisualShapeArray(
            shapeTypes=kw_col["shapeTypes"], radii=kw_col["radii"], halfExtents=kw_col["halfExtents"],
            lengths=kw_col["lengths"], rgbaColors=[list(inst.spec.colour)] * len(shape.pieces),
            visualFramePositions=vis_frames, visualFrameOrientations=kw_col["collisionFrameOrientations"])
        flipped = inst.name in self._upside_down
        home = (xy[0], xy[1], shape.top_from_com if flipped else shape.com[2])
        body = _Body(inst, shape, -1, group, home, col, vis)
        orientation = _DOWN if flipped else _UP
        if self._spawn_yaw > 0:  # drawn after every spawn place: the places stay those of a scene without
            yaw = np.radians(self.rng.uniform(-self._spawn_yaw, self._spawn_yaw))
            orientation = tuple(quat_mul(np.array([0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)]), np.array(orientation)))
        self._instantiate(body, home, orientation)
        return body

    def _instantiate(self, body: _Body, position: Sequence[float], orientation: Sequence[float]) -> None:
        c, ph, spec = self.client, self.inventory.physics, body.instance.spec
        body.uid = c.createMultiBody(spec.mass, body.collision, body.visual, basePosition=list(position),
                                     baseOrientation=list(orientation))
        c.setCollisionFilterGroupMask(body.uid, -1, body.group, _ALL)
        def pick(own: float | None, default: float) -> float:
            return default if own is None else own

        c.changeDynamics(body.uid, -1, lateralFriction=pick(spec.lateral_friction, ph.lateral_friction),
                         rollingFriction=pick(spec.rolling_friction, ph.rolling_friction),
                         spinningFriction=pick(spec.spinning_friction, ph.spinning_friction), restitution=0.0)

    def _park_waiting(self) -> None:
        """Take the waiting objects out of the simulation: resting bodies cost solver time and
        nothing placed reaches the inventory area before the episode ends. A parked object
        comes back when the gripper picks it."""
        for name in self.waiting:
            body = self._bodies[name]
            if body.uid >= 0:
                self.client.removeBody(body.uid)
                body.uid = -1

    def _spawn_places(self, instances: list[Instance]) -> list[tuple[float, float]]:
        area, cell = self.inventory.scene.inventory_area, self.inventory.scene.spawn_cell
        nx, ny = grid_shape(self.inventory.scene)
        if nx * ny < len(instances):
            raise ValueError(f"the inventory area holds {nx * ny} objects, {len(instances)} asked")
        cells = self.rng.permutation(nx * ny)[: len(instances)]
        out = []
        for inst, k in zip(instances, cells):
            i, j = divmod(int(k), ny)
            cx = area.x[0] + (i + 0.5) * cell
            cy = area.y[0] + (j + 0.5) * cell
            slack = max(0.0, (cell - max(inst.spec.width, inst.spec.depth) * 1.04) / 2 - 0.01)
            jx, jy = self.rng.uniform(-slack, slack, size=2)
            out.append((float(cx + jx), float(cy + jy)))
        return out

    # ------------------------------------------------------------------ observing
    @property
    def placed(self) -> tuple[str, ...]:
        return tuple(self._placed)

    @property
    def waiting(self) -> tuple[str, ...]:
        """Objects still in the inventory area, in spawn order."""
        return tuple(n for n in self._bodies if n not in self._placed)

    def shape(self, name: str) -> Shape:
        return self._bodies[name].shape

    @contextlib.contextmanager
    def sealed(self) -> Iterator[Scene]:
        """While inside, the simulator's state cannot be read: poses, snapshots, contacts, the
        segmentation mask and labels raise :class:`SealedError` (the execution path sees the world
        through :meth:`look` only); the arm's own placements still measure, for the judge."""
        was, self._sealed = self._sealed, True
        try:
            yield self
        finally:
            self._sealed = was

    def _check_seal(self, what: str) -> None:
        if self._sealed:
            raise SealedError(f"the execution path read {what} of a sealed scene")

    def state(self, name: str) -> ObjectState:
        self._check_seal(f"the pose of {name!r}")
        return self._state(name)

    def snapshot(self) -> Snapshot:
        self._check_seal("the compound's poses")
        return self._snapshot()

    def _state(self, name: str) -> ObjectState:
        c, uid = self.client, self._bodies[name].uid
        pos, orn = c.getBasePositionAndOrientation(uid)
        lo, hi = c.getAABB(uid)
        return ObjectState(np.array(pos), np.array(orn), np.array([*lo, *hi]))

    def _snapshot(self) -> Snapshot:
        return Snapshot(tuple(self._placed), tuple(self._state(n) for n in self._placed), tuple(self._actions))

    def render(self) -> DepthFrame:
        """A depth frame (metres along the axis) with the simulator's mask labelled by object name."""
        self._check_seal("the segmentation mask")
        return self._render()

    def look(self) -> DepthFrame:
        """What the robot's top camera gives: a depth frame and the camera model, no mask, no labels
        (the arm moved out of view first)."""
        self.park_arm()
        f = self._render()
        return DepthFrame(depth=f.depth, camera=f.camera)

    def _render(self) -> DepthFrame:
        cam, c = self.inventory.camera, self.client
        tx, ty = cam.target
        view = c.computeViewMatrix((tx, ty, cam.height), (tx, ty, 0.0), (0.0, 1.0, 0.0))
        proj = c.computeProjectionMatrixFOV(cam.fov_deg, cam.image_size[0] / cam.image_size[1], cam.near, cam.far)
        w, h = cam.image_size
        _, _, rgb, zbuf, seg = c.getCameraImage(w, h, view, proj, renderer=pybullet.ER_TINY_RENDERER)
        zbuf = np.reshape(np.asarray(zbuf, dtype=np.float64), (h, w))
        depth = cam.far * cam.near / (cam.far - (cam.far - cam.near) * zbuf)
        labels = {b.uid: n for n, b in self._bodies.items() if b.uid >= 0}
        return DepthFrame(depth=depth, camera=self.camera, mask=np.reshape(np.asarray(seg), (h, w)), labels=labels,
                          rgb=np.reshape(np.asarray(rgb, dtype=np.uint8), (h, w, 4))[..., :3])

    def render_side(self, box: np.ndarray, size: tuple[int, int] = (560, 420), fov_deg: float = 40.0,
                    margin: float = 1.35) -> SideFrame:
        """A side view framing ``box`` (xmin, ymin, zmin, xmax, ymax, zmax; the compound, or what
        it is planned to be) with ``margin`` to spare, from a camera on the -y side at its mid-height."""
        self._check_seal("a side view's mask")
        w, h = size
        lo, hi = np.asarray(box[:3], float), np.asarray(box[3:], float)
        centre = (lo + hi) / 2
        half = (hi - lo) / 2
        t = np.tan(np.radians(fov_deg) / 2)
        # the front face is nearer than the centre by half the depth: frame it, not the centre plane
        dist = max(margin * half[2] / t, margin * half[0] / (t * w / h), 0.25) + half[1]
        eye = (centre[0], centre[1] - dist, centre[2])
        c = self.client
        view = c.computeViewMatrix(eye, tuple(centre), (0.0, 0.0, 1.0))
        proj = c.computeProjectionMatrixFOV(fov_deg, w / h, 0.02, dist + 3.0)
        _, _, rgb, _, seg = c.getCameraImage(w, h, view, proj, renderer=pybullet.ER_TINY_RENDERER,
                                             lightDirection=(-0.4, -1.0, 1.0))
        labels = {b.uid: n for n, b in self._bodies.items() if b.uid >= 0}
        return SideFrame(np.reshape(np.asarray(rgb, dtype=np.uint8), (h, w, 4))[..., :3].copy(),
                         np.reshape(np.asarray(seg), (h, w)), labels,
                         (float(centre[0]), float(centre[1]), float(centre[2])), float(dist),
                         float((h / 2) / t))

    def touching_table(self, name: str) -> bool:
        self._check_seal(f"the contacts of {name!r}")
        return self._touching_table(name)

    def _touching_table(self, name: str) -> bool:
        return len(self.client.getContactPoints(self._bodies[name].uid, self.table)) > 0

    # ------------------------------------------------------------------ acting
    def save(self) -> SavedScene:
        """Remember this moment (needs ``park=False``: PyBullet restores only the same bodies)."""
        if self._park:
            raise RuntimeError("save() needs a Scene built with park=False")
        return SavedScene(self.client.saveState(), tuple(self._placed), tuple(self._actions))

    def restore(self, saved: SavedScene) -> None:
        self.client.restoreState(stateId=saved.bullet_state)
        self._placed = list(saved.placed)
        self._actions = list(saved.actions)

    def forget(self, saved: SavedScene) -> None:
        self.client.removeState(saved.bullet_state)

    def place(self, name: str, action: Action, rng: np.random.Generator | None = None) -> Placement:
        """Release ``name`` 15 cm above the compound's top at the action's slot, settle, measure.

        The placement noise comes from the scene's own generator, or from ``rng`` when given
        (the simulator oracle seeds each query on its own, whatever the search order).
        """
        if name not in self._bodies:
            raise KeyError(f"{name!r} is not in this scene")
        if name in self._placed:
            raise ValueError(f"{name!r} is already placed")
        ph = self.inventory.physics
        body = self._bodies[name]
        before = self._snapshot()
        noise = np.clip((self.rng if rng is None else rng).normal(0.0, ph.placement_noise, size=2),
                        -2 * ph.placement_noise, 2 * ph.placement_noise)
        flipped = action.orientation is Orientation.DOWN
        lift = body.shape.top_from_com if flipped else -body.shape.bottom_from_com
        release = np.array([action.slot.x + noise[0], noise[1], before.top + ph.release_height + lift])
        if self._park:
            self._park_waiting()
        if body.uid >= 0:  # still in the simulation (an unparked scene): the gripper moves it
            self.client.resetBasePositionAndOrientation(body.uid, release.tolist(), _DOWN if flipped else _UP)
            self.client.resetBaseVelocity(body.uid, (0, 0, 0), (0, 0, 0))
        else:
            self._instantiate(body, release.tolist(), _DOWN if flipped else _UP)
        self._placed.append(name)
        self._actions.append(action)
        steps, settled = self._settle([self._bodies[n].uid for n in self._placed],
                                      lambda: any(self._moved_too_far(before, self._snapshot(), release)))
        after = self._snapshot()
        return self._measure(name, action, release, before, after, steps, settled)

    def place_by_arm(self, name: str, action: Action, command: PickPlace, rng: np.random.Generator | None = None
                     ) -> Placement:
        """Pick ``name`` and place it by the arm as ``command`` says, settle, measure as :meth:`place` does.

        The command comes from the robot's side (perception and the plan); the world adds the same
        release noise the drop gets (the same draws of the same generator) to its release point.
        The arm acts with the scene sealed: nothing it does reads the simulator. The judge then
        names what happened (:class:`~mogan_sym.world.pick_place.ArmRecord`, ``Placement.arm``);
        a failure before the release is a failed step (E3 = 1).
        """
        if name not in self._bodies:
            raise KeyError(f"{name!r} is not in this scene")
        if name in self._placed:
            raise ValueError(f"{name!r} is already placed")
        if self._park:
            raise RuntimeError("place_by_arm() needs a Scene built with park=False (the arm picks from the table)")
        ph = self.inventory.physics
        noise = np.clip((self.rng if rng is None else rng).normal(0.0, ph.placement_noise, size=2),
                        -2 * ph.placement_noise, 2 * ph.placement_noise)
        command = command.released_at((command.release[0] + noise[0], command.release[1] + noise[1]))
        before = self._snapshot()
        driver = self.arm_driver()
        record, release, steps = driver.execute(name, command)
        self._placed.append(name)
        self._actions.append(action)
        t0, c0 = time.perf_counter(), time.process_time()
        more, settled = self._settle([self._bodies[n].uid for n in self._placed],
                                     lambda: any(self._moved_too_far(before, self._snapshot(), release)))
        record.seconds += time.perf_counter() - t0  # the pick-and-place ends when everything is still
        record.cpu_seconds += time.process_time() - c0
        after = self._snapshot()
        pl = self._measure(name, action, release, before, after, steps + more, settled)
        record.steps += more
        return replace(pl, e3=pl.e3 or record.outcome in driver.failed_steps, arm=record)

    def arm_driver(self) -> ArmDriver:
        """The arm in this scene (built at its park pose the first time it is asked for)."""
        if self._arm is None:
            from mogan_sym.world.arm_scene import ArmDriver

            self._arm = ArmDriver(self)
        return self._arm

    def start_film(self, every: int = 48, size: tuple[int, int] = (320, 240)) -> Film:
        """Film the scene from the report's camera beside the table, a frame every ``every`` steps
        from now on (:class:`~mogan_sym.world.film.Film`; it changes nothing in the simulation)."""
        from mogan_sym.world.film import Film

        self.film = Film(self.client, every, size)
        self.film.shoot()
        return self.film

    def step(self) -> None:
        """One simulation step (filmed, when a film runs)."""
        self.client.stepSimulation()
        if self.film is not None:
            self.film.tick()

    def park_arm(self) -> int:
        """Move the arm (if there is one) to its park pose out of the camera's view; the steps taken."""
        return 0 if self._arm is None else self._arm.park()

    def _moved_too_far(self, before: Snapshot, after: Snapshot, release: np.ndarray) -> tuple[bool, bool]:
        """(a compound object drifted or tilted past the thresholds, the new object did)."""
        eff = self.inventory.effects

        def gone(name: str, was: np.ndarray, now: ObjectState, up: float) -> bool:
            if np.hypot(now.position[0] - was[0], now.position[1] - was[1]) >= eff.collapse_drift:
                return True
            ball = isinstance(self._bodies[name].instance.spec, BallSpec)  # rolling is not a tilt
            return not ball and fx.tilt_deg(now.orientation, up) >= eff.collapse_tilt_deg

        k = len(before.names)
        compound = any(gone(n, before.states[i].position, after.states[i], before.actions[i].orientation.sign)
                       for i, n in enumerate(before.names))
        new = gone(after.names[k], release, after.states[k], after.actions[k].orientation.sign)
        return compound, new

    def _settle(self, uids: list[int], collapsed: Callable[[], bool]) -> tuple[int, bool]:
        """Step until every body is still (``settled``) or the cap; stop early once ``collapsed()``.

        A drift of 20 cm or a tilt of 60 degrees does not undo itself, so once one is seen the
        outcome (E3 = 1) is known and simulating the tumble to rest would only cost time.
        """
        c, ph = self.client, self.inventory.physics
        cap = int(round(ph.settle_max_seconds / ph.timestep))
        check_every = max(1, int(round(0.05 / ph.timestep)))
        lin2, ang2 = ph.settle_linear_speed ** 2, ph.settle_angular_speed ** 2
        still = 0
        film = self.film
        for step in range(1, cap + 1):
            c.stepSimulation()
            if film is not None:
                film.tick()
            moving = False
            for uid in uids:
                v, w = c.getBaseVelocity(uid)
                if v[0] * v[0] + v[1] * v[1] + v[2] * v[2] > lin2 or w[0] * w[0] + w[1] * w[1] + w[2] * w[2] > ang2:
                    moving = True
                    break
            still = 0 if moving else still + 1
            if still >= ph.settle_steps:
                return step, True
            if step % check_every == 0 and collapsed():
                return step, False
        return cap, False

    def _faces(self, centre: np.ndarray, group: int) -> tuple[np.ndarray, np.ndarray]:
        """Entry points (x+, x-, y+, y-) of the four rays through ``centre`` on one body."""
        x, y, z = centre
        starts = [(x + _RAY, y, z), (x - _RAY, y, z), (x, y + _RAY, z), (x, y - _RAY, z)]
        ends = [(x - _RAY, y, z), (x + _RAY, y, z), (x, y - _RAY, z), (x, y + _RAY, z)]
        res = self.client.rayTestBatch(starts, ends, collisionFilterMask=group)
        faces = np.zeros(4)
        hits = np.zeros(4, dtype=bool)
        for j, r in enumerate(res):
            if r[0] >= 0:
                hits[j] = True
                faces[j] = r[3][0] if j < 2 else r[3][1]
        return faces, hits

    def _measure(self, name: str, action: Action, release: np.ndarray, before: Snapshot, after: Snapshot,
                 steps: int, settled: bool) -> Placement:
        k = len(before.names)
        new_state = after.states[-1]
        aabbs = np.array([s.aabb for s in after.states[:k]]).reshape(k, 6)
        e1 = fx.e1(new_state.aabb, aabbs)
        centre = (new_state.aabb[:3] + new_state.aabb[3:]) / 2
        new_faces, new_hits = self._faces(centre, self._bodies[name].group)
        faces = np.zeros((k, 4))
        hits = np.zeros((k, 4), dtype=bool)
        for i, n in enumerate(before.names):
            faces[i], hits[i] = self._faces(centre, self._bodies[n].group)
        e2, e2_hit = fx.e2_from_faces(new_faces, faces, hits, new_hits)
        collapse, fell = self._moved_too_far(before, after, release)
        supported = any(fx.footprint_contains(s.aabb, release[:2]) for s in before.states)
        if supported and self._touching_table(name):
            inside = any(fx.footprint_contains(s.aabb, new_state.position[:2]) for s in after.states[:k])
            fell = fell or not inside
        return Placement(name, action, release, before, after, e1, e2, e2_hit, bool(collapse or fell), fell,
                         settled, steps)

    def close(self) -> None:
        if self._arm is not None:
            self._arm.close()
        try:
            self.client.disconnect()
        except pybullet.error:
            pass

    def __enter__(self) -> Scene:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
