"""The object inventory: ``domains/inventory.yaml`` read, validated and expanded into instances.

The file holds the paper's Table I (linear set) and the bridge set, the physical constants the
world uses (time step, friction, settle thresholds, the thinnest part that does not tunnel), the
camera, the scene areas, the x-slots and the collection modes. Everything is in metres,
kilograms and seconds. A user adds an object in YAML alone; an object the builder cannot make
(a ring whose hole does not pass the pole's rod, a wall so thin it tunnels, a cup too narrow for
a ball) is an :class:`~mogan_sym.errors.InventoryError` naming the file and the key.
"""

from __future__ import annotations

import hashlib
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, TypeAdapter, ValidationError, model_validator

from mogan_sym.actions import Action, Orientation, Slot, action_grid
from mogan_sym.errors import InventoryError
from mogan_sym.yaml_io import first_error, keys_at, read_yaml, unknown_key

DEFAULT_INVENTORY = Path(__file__).resolve().parent.parent / "domains" / "inventory.yaml"

Positive = Annotated[float, Field(gt=0)]
Channel = Annotated[float, Field(ge=0, le=1)]
Opacity = Annotated[float, Field(ge=0.5, le=1)]  # the top camera must see every object (and its mask)
Colour = tuple[Channel, Channel, Channel, Opacity]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Physics(_Strict):
    timestep: Positive = 1.0 / 240.0
    solver_iterations: Annotated[int, Field(ge=1)] = 20
    gravity: Positive = 9.81
    release_height: Positive = 0.15
    placement_noise: Annotated[float, Field(ge=0)] = 0.003
    settle_linear_speed: Positive = 0.005
    settle_angular_speed: Positive = 0.05
    settle_steps: Annotated[int, Field(ge=1)] = 5
    settle_max_seconds: Positive = 2.0
    min_wall: Positive = 0.006
    min_base: Positive = 0.010
    clearance: Annotated[float, Field(ge=0)] = 0.004
    segments: Annotated[int, Field(ge=6, le=15)] = 12
    lateral_friction: Annotated[float, Field(ge=0)] = 0.6
    rolling_friction: Annotated[float, Field(ge=0)] = 0.0
    spinning_friction: Annotated[float, Field(ge=0)] = 0.0
    table_lateral_friction: Annotated[float, Field(ge=0)] = 0.6


class Effects(_Strict):
    collapse_drift: Positive = 0.20
    collapse_tilt_deg: Positive = 60.0


class Camera(_Strict):
    height: Positive = 1.0
    target: tuple[float, float] = (0.3, 0.0)
    fov_deg: Annotated[float, Field(gt=0, lt=180)] = 60.0
    image_size: tuple[Annotated[int, Field(ge=16)], Annotated[int, Field(ge=16)]] = (480, 480)
    near: Positive = 0.05
    far: Positive = 2.0
    crop_window: Positive = 0.18
    crop_size: Annotated[int, Field(ge=8)] = 32


class Area(_Strict):
    x: tuple[float, float]
    y: tuple[float, float]


class Scene(_Strict):
    table_size: tuple[Positive, Positive] = (1.5, 1.0)
    inventory_area: Area
    spawn_cell: Positive = 0.17


class SlotSpec(_Strict):
    name: str
    x: float


class Mode(_Strict):
    set: str
    slots: str
    orientations: tuple[Orientation, ...] = (Orientation.UP,)


# ---------------------------------------------------------------- the arm (execution by a robot)
class GraspSpec(_Strict):
    """How the arm picks one object kind: the pads close across the object's footprint at ``at``
    of its height (measured up from its bottom, pads kept ``pad_clearance`` above the table),
    opened ``margin`` wider each side than the width perception measures there. The pad line
    may turn by ``symmetry_deg`` (0: any yaw, the object is round) and by the object's polygon
    (``polygon``: the wall segments' 360 / segments); the release turns the object back to yaw 0
    modulo the same symmetry. ``flip_symmetric``: the object looks the same upside-down, so a down placement is executed upright."""

    at: Annotated[float, Field(gt=0, le=1)] = 0.5
    margin: Annotated[float, Field(ge=0.005)] = 0.02
    symmetry_deg: Annotated[float, Field(ge=0, le=360)] = 0.0
    polygon: bool = False
    flip_symmetric: bool = False


class GripperSpec(_Strict):
    """A parallel gripper: two pads (half extents x, y = thickness, z) on prismatic fingers
    coupled by a gear constraint, each travelling ``stroke`` / 2; the squeeze is force-limited.
    ``gear: false`` drives each finger by its own motor instead (what a URDF's ``mimic`` gives in
    PyBullet, which ignores it: the benchmark's comparison)."""

    stroke: Annotated[float, Field(ge=0.15)] = 0.17
    force: Positive = 10.0
    speed: Positive = 0.25  # m/s of each finger
    pad: tuple[Positive, Positive, Positive] = (0.012, 0.006, 0.04)
    pad_friction: Positive = 1.0
    pad_clearance: Annotated[float, Field(ge=0)] = 0.003
    gear: bool = True


class ArmSpec(_Strict):
    """The arm that executes placements (``execute: arm``): a UR10 (its published kinematics,
    world/ur10.py) standing at ``base`` (x, y, z; turned ``base_yaw_deg``), parked at ``park``
    (joint angles, rad) out of the top camera's view, moving its joints at up to ``joint_speed``
    (rad/s) and ``joint_accel`` (rad/s^2; ``carry_accel`` while it holds an object, which swings
    between two pads), with ``gripper`` and a ``grasps`` entry per kind.

    Each pick-and-place: approach to ``approach`` m over the object's top, descend, grasp, lift
    to ``clearance`` m over everything in the way, transfer, descend to the release (the bottom
    ``physics.release_height`` over the predicted top), open, retreat ``retreat`` m up.
    ``attach``: hold the object by a fixed constraint once the pads closed (an option; the
    default is the friction grasp). ``orientations``: the placements the arm executes."""

    base: tuple[float, float, float] = (0.30, -0.68, 0.15)
    base_yaw_deg: float = -90.0
    park: tuple[float, float, float, float, float, float] = (0.0, -1.88, 1.68, -2.42, -1.5708, -1.7)
    joint_speed: Positive = 2.0
    joint_accel: Positive = 8.0
    carry_accel: Positive = 4.0
    gripper: GripperSpec = GripperSpec()
    approach: Positive = 0.06
    clearance: Positive = 0.05
    retreat: Positive = 0.06
    attach: bool = False
    orientations: tuple[Orientation, ...] = (Orientation.UP,)
    grasps: dict[str, GraspSpec] = {}


class _ObjectBase(_Strict):
    name: Annotated[str, Field(pattern=r"^[A-Za-z][A-Za-z0-9_]*$")]
    height: Positive
    width: Positive
    depth: Positive
    count: Annotated[int, Field(ge=1)] = 1
    colour: Colour = (0.6, 0.6, 0.6, 1.0)
    mass: Positive
    lateral_friction: Annotated[float, Field(ge=0)] | None = None
    rolling_friction: Annotated[float, Field(ge=0)] | None = None
    spinning_friction: Annotated[float, Field(ge=0)] | None = None


class PoleSpec(_ObjectBase):
    """A square base plate with a round rod standing in its centre."""

    kind: Literal["pole"]
    rod_diameter: Positive
    base_height: Positive


class RingSpec(_ObjectBase):
    """An annulus (built from box segments) that passes over a pole's rod."""

    kind: Literal["ring"]
    hole_diameter: Positive


class CupSpec(_ObjectBase):
    """A tapered cup: a round base and box wall segments leaning out by ``taper`` (radius/height)."""

    kind: Literal["cup"]
    wall: Positive
    base: Positive
    taper: Annotated[float, Field(ge=0, le=0.3)] = 0.0


class BallSpec(_ObjectBase):
    kind: Literal["ball"]


class CubeSpec(_ObjectBase):
    """A box (a cube when height = width = depth)."""

    kind: Literal["cube"]


ObjectSpec = Annotated[
    PoleSpec | RingSpec | CupSpec | BallSpec | CubeSpec, Field(discriminator="kind")
]


# ---------------------------------------------------------------- object families (the models' of what they saw)
def _span(v: object) -> object:
    """A family parameter: one number (every member has it) or [low, high]."""
    return (v, v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v


Value = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Span = Annotated[tuple[Value, Value], BeforeValidator(_span)]


class _FamilyBase(_Strict):
    """Ranges of the builder's parameters for one kind; a number is a parameter every member shares."""

    colour: Colour = (0.6, 0.6, 0.6, 1.0)
    mass: Span
    lateral_friction: Span | None = None
    rolling_friction: Span | None = None
    spinning_friction: Span | None = None

    @model_validator(mode="after")
    def _ordered(self) -> _FamilyBase:
        for key, span in self.spans().items():
            if span[0] > span[1]:
                raise ValueError(f"{key}: [{span[0]:g}, {span[1]:g}] must go from low to high")
        return self

    def spans(self) -> dict[str, tuple[float, float]]:
        """{parameter: (low, high)} of every parameter the family sets, in field order."""
        return {k: v for k, v in self if k != "colour" and v is not None}


class PoleFamily(_FamilyBase):
    height: Span
    width: Span
    rod_diameter: Span
    base_height: Span


class RingFamily(_FamilyBase):
    height: Span
    width: Span
    hole_diameter: Span


class CupFamily(_FamilyBase):
    height: Span
    width: Span
    wall: Span
    base: Span
    taper: Span


class BallFamily(_FamilyBase):
    width: Span  # height = depth = width


class CubeFamily(_FamilyBase):
    """Blocks with a square footprint (depth = width) of any height."""

    height: Span
    width: Span


Family = PoleFamily | RingFamily | CupFamily | BallFamily | CubeFamily


class Families(_Strict):
    """Procedural objects per kind (``families:`` in the inventory); the named objects of a kind are members."""

    pole: PoleFamily | None = None
    ring: RingFamily | None = None
    cup: CupFamily | None = None
    ball: BallFamily | None = None
    cube: CubeFamily | None = None

    def of(self, kind: str) -> Family | None:
        return getattr(self, kind, None)

    def kinds(self) -> tuple[str, ...]:
        return tuple(k for k, v in self if v is not None)
# ----------------------------------------------------------------------------------------------------------------


class InventoryFile(_Strict):
    physics: Physics = Physics()
    effects: Effects = Effects()
    camera: Camera = Camera()
    arm: ArmSpec = ArmSpec()
    scene: Scene
    slots: dict[str, tuple[SlotSpec, ...]]
    modes: dict[str, Mode]
    objects: tuple[ObjectSpec, ...]
    sets: dict[str, tuple[str, ...]]
    families: Families = Families()

    @model_validator(mode="after")
    def _references(self) -> InventoryFile:
        names = [o.name for o in self.objects]
        seen: set[str] = set()
        for i, name in enumerate(names):
            if name in seen:
                raise ValueError(f"objects[{i}].name: duplicate object name {name!r}")
            seen.add(name)
        for set_name, members in self.sets.items():
            for j, member in enumerate(members):
                if member not in seen:
                    raise ValueError(f"sets.{set_name}[{j}]: unknown object {member!r}")
        for kind in self.arm.grasps:
            if kind not in _KINDS:
                raise ValueError(f"arm.grasps.{kind}: unknown kind (known: {', '.join(_KINDS)})")
        for mode_name, mode in self.modes.items():
            if mode.set not in self.sets:
                raise ValueError(f"modes.{mode_name}.set: unknown set {mode.set!r}")
            if mode.slots not in self.slots:
                raise ValueError(f"modes.{mode_name}.slots: unknown slot list {mode.slots!r}")
        return self


@dataclass(frozen=True)
class Instance:
    """One physical object: ``ball_3`` is the third instance of the ``ball`` spec."""

    name: str
    spec: PoleSpec | RingSpec | CupSpec | BallSpec | CubeSpec

    @property
    def kind(self) -> str:
        return self.spec.kind


@dataclass(frozen=True)
class Inventory:
    """The validated inventory with its instances; ``source`` names the file it came from."""

    data: InventoryFile
    source: str
    digest: str

    @property
    def physics(self) -> Physics:
        return self.data.physics

    @property
    def effects(self) -> Effects:
        return self.data.effects

    @property
    def camera(self) -> Camera:
        return self.data.camera

    @property
    def scene(self) -> Scene:
        return self.data.scene

    @property
    def arm(self) -> ArmSpec:
        return self.data.arm

    @property
    def families(self) -> Families:
        return self.data.families

    @property
    def families_digest(self) -> str:
        """A hash of the families and of everything a drawn object is checked against (the digest's part)."""
        return hashlib.sha256((self.digest + self.data.families.model_dump_json()).encode()).hexdigest()

    def spec(self, name: str) -> PoleSpec | RingSpec | CupSpec | BallSpec | CubeSpec:
        for o in self.data.objects:
            if o.name == name:
                return o
        raise InventoryError(self.source, f"objects: no object named {name!r}")

    @property
    def capacity(self) -> int:
        """How many objects the inventory area holds (one per spawn cell)."""
        nx, ny = grid_shape(self.data.scene)
        return nx * ny

    def instances(self, set_name: str | None = None) -> tuple[Instance, ...]:
        """Every instance of a named set (or of all objects), in file order."""
        if set_name is None:
            specs = self.data.objects
        else:
            if set_name not in self.data.sets:
                raise InventoryError(self.source, f"sets: no set named {set_name!r}")
            specs = tuple(self.spec(n) for n in self.data.sets[set_name])
        out: list[Instance] = []
        for s in specs:
            if s.count == 1:
                out.append(Instance(s.name, s))
            else:
                out.extend(Instance(f"{s.name}_{i}", s) for i in range(1, s.count + 1))
        return tuple(out)

    def instance(self, name: str) -> Instance:
        """The instance called ``name`` (``ball_2``, ``pole``)."""
        for inst in self.instances():
            if inst.name == name:
                return inst
        raise InventoryError(self.source, f"objects: no object instance named {name!r}")

    def mode(self, name: str) -> Mode:
        if name not in self.data.modes:
            known = ", ".join(sorted(self.data.modes))
            raise InventoryError(self.source, f"modes: no mode named {name!r} (known: {known})")
        return self.data.modes[name]

    def slots(self, mode: str) -> tuple[Slot, ...]:
        return tuple(Slot(s.name, s.x) for s in self.data.slots[self.mode(mode).slots])

    def actions(self, mode: str) -> tuple[Action, ...]:
        """The mode's action list; an action's position in it is its dataset index."""
        return action_grid(self.slots(mode), self.mode(mode).orientations)


def _check_buildable(inv: InventoryFile) -> None:
    """Refuse dimensions the builder would turn into a silently wrong or tunnelling shape."""
    ph = inv.physics
    rods = [o.rod_diameter for o in inv.objects if isinstance(o, PoleSpec)]
    balls = [o.width for o in inv.objects if isinstance(o, BallSpec)]
    for i, o in enumerate(inv.objects):
        at = f"objects[{i}] ({o.name})"
        if isinstance(o, BallSpec) and not (o.height == o.width == o.depth):
            raise ValueError(f"{at}.height: a ball needs height = width = depth")
        if isinstance(o, (PoleSpec, RingSpec, CupSpec)) and not math.isclose(o.width, o.depth):
            raise ValueError(f"{at}.depth: a {o.kind} is round; width and depth must be equal")
        if isinstance(o, PoleSpec):
            if o.base_height < ph.min_base:
                raise ValueError(f"{at}.base_height: {o.base_height} m is thinner than physics.min_base "
                                 f"({ph.min_base} m); falling objects tunnel through it")
            if o.base_height >= o.height:
                raise ValueError(f"{at}.base_height: the base must be lower than the pole")
            if not (ph.min_wall <= o.rod_diameter < o.width):
                raise ValueError(f"{at}.rod_diameter: must lie in [physics.min_wall, width)")
        if isinstance(o, RingSpec):
            wall = (o.width - o.hole_diameter) / 2
            if wall < ph.min_wall:
                raise ValueError(f"{at}.hole_diameter: leaves a {wall:.4f} m wall, thinner than "
                                 f"physics.min_wall ({ph.min_wall} m)")
            # the hole is a polygon: its narrowest span is the apothem of the segments' inner faces
            for rod in rods:
                if o.hole_diameter < rod + 2 * ph.clearance:
                    raise ValueError(f"{at}.hole_diameter: {o.hole_diameter} m does not pass over a "
                                     f"{rod} m pole rod with {ph.clearance} m clearance each side")
            if o.height < ph.min_base:
                raise ValueError(f"{at}.height: a ring thinner than physics.min_base tunnels")
        if isinstance(o, CupSpec):
            if o.wall < ph.min_wall:
                raise ValueError(f"{at}.wall: {o.wall} m is thinner than physics.min_wall ({ph.min_wall} m)")
            if o.base < ph.min_base:
                raise ValueError(f"{at}.base: {o.base} m is thinner than physics.min_base "
                                 f"({ph.min_base} m); nested cups fall through it")
            if o.base >= o.height:
                raise ValueError(f"{at}.base: the base must be lower than the cup")
            bottom_outer = o.width - 2 * o.taper * o.height
            if bottom_outer - 2 * o.wall <= 0:
                raise ValueError(f"{at}.taper: the cup closes before it reaches its base")
            inner_top = o.width - 2 * o.wall
            for b in balls:
                if inner_top < b + 2 * ph.clearance:
                    raise ValueError(f"{at}.width: the opening ({inner_top:.4f} m) cannot take a "
                                     f"{b} m ball with {ph.clearance} m clearance each side")


MIN_PIXELS = 20  # an object's footprint must cover this many pixels of the top camera (the verification's "seen")
SPAWN_MARGIN = 0.01  # m: an object keeps this far from its spawn cell's edge
MIN_OBJECT_HEIGHT = 0.008  # m: twice the height perception needs to tell a pixel from the table (perception/crops.py)


def grid_shape(scene: Scene) -> tuple[int, int]:
    """The inventory area's spawn grid (cells along x, along y): one waiting object per cell."""
    area, cell = scene.inventory_area, scene.spawn_cell
    return (max(0, int((area.x[1] - area.x[0]) / cell + 1e-9)), max(0, int((area.y[1] - area.y[0]) / cell + 1e-9)))


def _view(inv: InventoryFile) -> tuple[float, float]:
    """Half extents (x, y) of what the top camera sees on the table (m)."""
    cam = inv.camera
    half_y = cam.height * math.tan(math.radians(cam.fov_deg) / 2)
    return half_y * cam.image_size[0] / cam.image_size[1], half_y


def _check_scene(inv: InventoryFile) -> None:
    """Refuse a scene the world could build but not hold or see: an inventory area off the table or
    out of the camera's view, objects that do not fit a spawn cell or the crop, or too small to see."""
    sc, cam = inv.scene, inv.camera
    if cam.far <= cam.height:
        raise ValueError(f"camera.far: {cam.far:g} m does not reach the table, {cam.height:g} m below the camera "
                         f"(camera.height)")
    for axis in ("x", "y"):
        lo, hi = getattr(sc.inventory_area, axis)
        if not lo < hi:
            raise ValueError(f"scene.inventory_area.{axis}: [{lo:g}, {hi:g}] must go from low to high")
    nx, ny = grid_shape(sc)
    if nx * ny == 0:
        raise ValueError(f"scene.inventory_area: smaller than one spawn cell ({sc.spawn_cell:g} m; scene.spawn_cell)")
    area = sc.inventory_area
    cx = (min(area.x[0], -0.2) + max(area.x[1], 0.2)) / 2  # where the scene centres the table
    sx, sy = sc.table_size
    if area.x[0] < cx - sx / 2 or area.x[1] > cx + sx / 2 or area.y[0] < -sy / 2 or area.y[1] > sy / 2:
        raise ValueError(f"scene.inventory_area: reaches off the {sx:g} x {sy:g} m table (scene.table_size) "
                         f"with the build site at x = 0")
    hx, hy = _view(inv)
    tx, ty = cam.target
    used_x = (area.x[0] + SPAWN_MARGIN, area.x[0] + nx * sc.spawn_cell - SPAWN_MARGIN)
    used_y = (area.y[0] + SPAWN_MARGIN, area.y[0] + ny * sc.spawn_cell - SPAWN_MARGIN)
    if used_x[0] < tx - hx or used_x[1] > tx + hx or used_y[0] < ty - hy or used_y[1] > ty + hy:
        raise ValueError(f"scene.inventory_area: waiting objects would lie outside the top camera's view "
                         f"(x {tx - hx:.3f} to {tx + hx:.3f}, y {ty - hy:.3f} to {ty + hy:.3f} m on the table; "
                         f"camera.target, camera.height, camera.fov_deg)")
    for name, slots in inv.slots.items():
        for j, sl in enumerate(slots):
            if not tx - hx + 0.1 <= sl.x <= tx + hx - 0.1:
                raise ValueError(f"slots.{name}[{j}].x: {sl.x:g} m is not inside the top camera's view with room "
                                 f"for an object (x {tx - hx + 0.1:.3f} to {tx + hx - 0.1:.3f} m)")
    mpp = 2 * cam.height * math.tan(math.radians(cam.fov_deg) / 2) / cam.image_size[1]
    for i, o in enumerate(inv.objects):
        at = f"objects[{i}] ({o.name})"
        wide = max(o.width, o.depth)
        if wide > sc.spawn_cell - 2 * SPAWN_MARGIN:
            key = "width" if o.width >= o.depth else "depth"
            raise ValueError(f"{at}.{key}: {wide:g} m does not fit a spawn cell of the inventory area "
                             f"({sc.spawn_cell:g} m with {SPAWN_MARGIN:g} m each side; scene.spawn_cell)")
        if wide > cam.crop_window:
            raise ValueError(f"{at}.width: {wide:g} m is wider than the perception crop ({cam.crop_window:g} m; "
                             f"camera.crop_window)")
        px = o.width * o.depth / mpp**2
        if px < MIN_PIXELS:
            raise ValueError(f"{at}.width: a {o.width:g} x {o.depth:g} m footprint covers {px:.1f} pixels of the "
                             f"top camera ({mpp * 1000:.1f} mm per pixel); it needs at least {MIN_PIXELS} to be seen")
        if o.height < MIN_OBJECT_HEIGHT:
            raise ValueError(f"{at}.height: {o.height:g} m is too low for depth to tell it from the table "
                             f"(at least {MIN_OBJECT_HEIGHT:g} m)")
        if o.height > cam.height - cam.near - 0.2:
            raise ValueError(f"{at}.height: {o.height:g} m reaches into the top camera's near range "
                             f"(camera.height {cam.height:g} m, camera.near {cam.near:g} m)")


_KINDS = ("pole", "ring", "cup", "ball", "cube")


def _one_line(err: ValidationError, raw: dict, model: Any) -> str:
    """The first validation error of ``model`` (an unknown key before any other) as
    ``objects[2] (cube).colour_name: unknown key 'colour_name' (did you mean 'colour'?)``."""
    first = first_error(err)
    parts: list[str] = []
    loc = list(first["loc"])
    unknown = first["type"] == "extra_forbidden"
    for i, p in enumerate(loc):
        if isinstance(p, int):
            parts.append(f"[{p}]")
            if i >= 1 and loc[i - 1] == "objects":
                try:
                    name = str(raw['objects'][p]['name'])
                    parts.append(f" ({name if name.isprintable() else repr(name)})")  # one line, always
                except (KeyError, IndexError, TypeError):
                    pass
        elif i >= 2 and loc[i - 2] == "objects" and p in _KINDS:
            continue  # the discriminated union puts the kind tag into the location
        else:
            parts.append(("." if parts else "") + str(p))
    where = "".join(parts)
    msg = first["msg"]
    if unknown:
        msg = unknown_key(loc[-1], keys_at(model, tuple(loc[:-1])))
    elif first["type"] == "union_tag_invalid":
        msg = f"unknown kind {first.get('ctx', {}).get('tag')!r} (known: {', '.join(_KINDS)})"
        where += ".kind"
    elif first["type"] == "union_tag_not_found":
        msg = "missing key 'kind'"
    out = f"{where}: {msg}" if where else msg
    return out.replace("\n", "\\n").replace("\r", "\\r")  # one line, whatever the file holds


def load_inventory(path: str | Path = DEFAULT_INVENTORY) -> Inventory:
    """The validated inventory from ``path``; any problem is one :class:`InventoryError` line."""
    path = Path(path)
    where = str(path)
    raw = read_yaml(path, InventoryError)
    if not isinstance(raw, dict):
        raise InventoryError(where, "the inventory must be a mapping")
    try:
        data = InventoryFile.model_validate(raw)
    except ValidationError as e:
        first = e.errors()[0]
        if first["type"] == "value_error" and not first["loc"]:
            raise InventoryError(where, str(first["ctx"]["error"])) from None
        raise InventoryError(where, _one_line(e, raw, InventoryFile)) from None
    try:
        _check_buildable(data)
        _check_scene(data)
        _check_families(data)
    except ValueError as e:
        raise InventoryError(where, str(e)) from None
    return Inventory(data, where, _digest(data))


def _digest(data: InventoryFile) -> str:
    """The content hash datasets record: the arm is left out (it changes no drop, so no data point), and so are
    the families (an inventory-only episode does not depend on them; a dataset drawn from them records
    :attr:`Inventory.families_digest` as well)."""
    return hashlib.sha256(data.model_dump_json(exclude={"arm", "families"}).encode()).hexdigest()


_OBJECT: TypeAdapter[ObjectSpec] = TypeAdapter(ObjectSpec)


def extend_inventory(inv: Inventory, objects: list, where: str, key: str = "define") -> Inventory:
    """``inv`` with more object specs (a goal spec's inline objects), validated like the file's own."""
    known = {o.name for o in inv.data.objects}
    specs = []
    for i, raw in enumerate(objects):
        label = f"{key}[{i}]" + (f" ({raw['name']})" if isinstance(raw, dict) and "name" in raw else "")
        try:
            spec = _OBJECT.validate_python(raw)
        except ValidationError as e:
            text = _one_line(e, {"objects": [raw]}, ObjectSpec)
            field, _, msg = text.partition(": ")
            parts = [p for p in field.split(".") if p and p not in _KINDS]
            raise InventoryError(where, f"{'.'.join([label, *parts])}: {msg}" if msg else f"{label}: {text}") from None
        if spec.name in known:
            raise InventoryError(where, f"{label}.name: {spec.name!r} is already an inventory object")
        known.add(spec.name)
        specs.append(spec)
    data = inv.data.model_copy(update={"objects": inv.data.objects + tuple(specs)})
    try:
        _check_buildable(data)
        _check_scene(data)
    except ValueError as e:
        first = len(inv.data.objects)
        text = re.sub(r"objects\[(\d+)\]", lambda m: f"{key}[{int(m.group(1)) - first}]", str(e))
        raise InventoryError(where, text) from None
    return Inventory(data, where, _digest(data))


# ---------------------------------------------------------------- object families: members, draws, novelty
SIZE_PARAMS = ("height", "width", "depth", "hole_diameter", "rod_diameter")  # what "an object's size" compares
NOVEL_MARGIN = 0.005  # m: an object differs from the inventory's sizes when some size is this far from every member's
DRAWN_DECIMALS = 4
MAX_DRAWS = 1000  # rejected draws before a family is called one the builder cannot make


def family_spans(spec: PoleSpec | RingSpec | CupSpec | BallSpec | CubeSpec | dict) -> dict[str, float]:
    """The family parameters of an object spec (or spec dict), those its kind's family ranges, and its depth
    (which every family ties to the width: square footprints)."""
    d = spec if isinstance(spec, dict) else spec.model_dump()
    families: dict[str, type[_FamilyBase]] = {"pole": PoleFamily, "ring": RingFamily, "cup": CupFamily,
                                              "ball": BallFamily, "cube": CubeFamily}
    fam = families[d["kind"]]
    out = {}
    for key in (*fam.model_fields, "depth"):
        if key == "colour":
            continue
        v = d.get(key)
        if v is None and key in ("lateral_friction", "rolling_friction", "spinning_friction"):
            continue
        assert v is not None, f"{key}: every object spec has its kind's sizes"
        out[key] = float(v)
    return out


def outside_family(spec: PoleSpec | RingSpec | CupSpec | BallSpec | CubeSpec | dict,
                   ranges: Mapping[str, tuple[float, float] | list[float]]) -> list[tuple[str, float, tuple[float, float]]]:
    """(parameter, value, (low, high)) for every family parameter of ``spec`` outside ``ranges``
    (a friction the family does not set counts as the physics default, and is outside a set one)."""
    out = []
    have = family_spans(spec)
    for key, span in ranges.items():
        lo, hi = float(span[0]), float(span[1])
        v = have.get(key)
        tol = 1e-9 * max(1.0, abs(hi))
        if v is None or not lo - tol <= v <= hi + tol:
            out.append((key, float("nan") if v is None else v, (lo, hi)))
    for key, v in have.items():
        if key not in ranges and key != "depth":  # a friction the family leaves at the physics default
            out.append((key, v, (float("nan"), float("nan"))))
    d = spec if isinstance(spec, dict) else spec.model_dump()
    if not math.isclose(float(d["depth"]), float(d["width"]), abs_tol=1e-9):  # every family's footprint is square
        out.append(("depth", float(d["depth"]), (float(d["width"]), float(d["width"]))))
    return out


def _rod_and_ball_limits(inv: InventoryFile) -> tuple[float, float]:
    """The widest pole rod and ball any object of the inventory or its families may have."""
    fam = inv.families
    rods = [o.rod_diameter for o in inv.objects if isinstance(o, PoleSpec)]
    balls = [o.width for o in inv.objects if isinstance(o, BallSpec)]
    if fam.pole is not None:
        rods.append(fam.pole.rod_diameter[1])
    if fam.ball is not None:
        balls.append(fam.ball.width[1])
    return max(rods, default=0.0), max(balls, default=0.0)


def _check_member(inv: InventoryFile, spec: PoleSpec | RingSpec | CupSpec | BallSpec | CubeSpec) -> None:
    """Refuse a drawn object the builder cannot make beside the inventory's objects *and every other family
    member* (a ring's hole must pass the widest rod a family pole may have, a cup take the widest family ball)."""
    data = inv.model_copy(update={"objects": inv.objects + (spec,)})
    _check_buildable(data)
    _check_scene(data)
    rod, ball = _rod_and_ball_limits(inv)
    c = inv.physics.clearance
    if isinstance(spec, RingSpec) and spec.hole_diameter < rod + 2 * c:
        raise ValueError(f"hole_diameter: does not pass a family pole's {rod} m rod")
    if isinstance(spec, CupSpec) and spec.width - 2 * spec.wall < ball + 2 * c:
        raise ValueError(f"width: the opening cannot take a family ball of {ball} m")


def _member_dict(kind: str, fam: Family, values: dict[str, float], name: str) -> dict:
    d: dict = {"name": name, "kind": kind, "colour": list(fam.colour), "count": 1, **values}
    if kind == "ball":
        d["height"] = d["depth"] = d["width"]
    else:  # round kinds, and the blocks' square footprint
        d["depth"] = d["width"]
    return d


def draw_member(inv: Inventory | InventoryFile, kind: str, rng: np.random.Generator, name: str,
                novel: bool = False) -> PoleSpec | RingSpec | CupSpec | BallSpec | CubeSpec:
    """One object of ``kind``'s family, every ranged parameter uniform in its range (draws the builder
    cannot make are drawn again); with ``novel``, none of the inventory's sizes (:func:`is_inventory_size`).
    A pure function of ``rng``'s state."""
    data = inv.data if isinstance(inv, Inventory) else inv
    fam = data.families.of(kind)
    if fam is None:
        raise ValueError(f"families.{kind}: the inventory has no {kind} family")
    spans = fam.spans()
    for _ in range(MAX_DRAWS):
        # to 0.1 mm (and 0.1 g): a drawn spec reads as a user would write it, and is checked as written
        values = {k: (lo if lo == hi else round(float(rng.uniform(lo, hi)), DRAWN_DECIMALS)) for k, (lo, hi) in spans.items()}
        spec = _OBJECT.validate_python(_member_dict(kind, fam, values, name))
        try:
            _check_member(data, spec)
        except ValueError:
            continue
        if novel and is_inventory_size(spec, data):
            continue
        return spec
    raise ValueError(f"families.{kind}: no buildable {'novel ' if novel else ''}member in {MAX_DRAWS} draws")


def is_inventory_size(spec: PoleSpec | RingSpec | CupSpec | BallSpec | CubeSpec, inv: Inventory | InventoryFile,
                      margin: float = NOVEL_MARGIN) -> bool:
    """Whether an object of the inventory has ``spec``'s kind and, within ``margin``, every one of its sizes."""
    data = inv.data if isinstance(inv, Inventory) else inv
    mine = spec.model_dump()
    for o in data.objects:
        if o.kind != spec.kind or o.name == spec.name:
            continue
        theirs = o.model_dump()
        if all(abs(mine[k] - theirs[k]) <= margin for k in SIZE_PARAMS if k in mine):
            return True
    return False


def drawn_name(kind: str, j: int) -> str:
    """The instance name of the ``j``-th object drawn from ``kind``'s family in one scene."""
    return f"{kind}_f{j}"


_DRAWN = re.compile(r"^(pole|ring|cup|ball|cube)_f\d+$")


def _check_families(inv: InventoryFile) -> None:
    """Refuse families the named objects do not belong to, or whose members could not stand beside each other."""
    fam = inv.families
    for i, o in enumerate(inv.objects):
        if _DRAWN.match(o.name):
            raise ValueError(f"objects[{i}] ({o.name}).name: names like {o.name!r} are kept for objects drawn "
                             f"from the families")
    for kind in fam.kinds():
        f = fam.of(kind)
        assert f is not None
        for o in inv.objects:
            if o.kind == kind:
                bad = outside_family(o, f.spans())
                if bad:
                    key, v, (lo, hi) = bad[0]
                    raise ValueError(f"families.{kind}.{key}: [{lo:g}, {hi:g}] leaves out {o.name} ({v:g}); the "
                                     f"inventory's objects are members of their kind's family")
    rods = [o.hole_diameter for o in inv.objects if isinstance(o, RingSpec)]
    cups = [o.width - 2 * o.wall for o in inv.objects if isinstance(o, CupSpec)]
    c = inv.physics.clearance
    if fam.pole is not None and rods and fam.pole.rod_diameter[1] + 2 * c > min(rods):
        raise ValueError(f"families.pole.rod_diameter: up to {fam.pole.rod_diameter[1]:g} m does not pass the "
                         f"narrowest ring hole ({min(rods):g} m) with {c:g} m clearance each side")
    if fam.ball is not None and cups and fam.ball.width[1] + 2 * c > min(cups):
        raise ValueError(f"families.ball.width: up to {fam.ball.width[1]:g} m does not fit the narrowest cup "
                         f"opening ({min(cups):g} m) with {c:g} m clearance each side")
    rng = np.random.default_rng(0)
    for kind in fam.kinds():  # a family of which the builder can make nothing is a mistake in the file
        draw_member(inv, kind, rng, drawn_name(kind, 0))
