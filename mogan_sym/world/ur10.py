"""The UR10 arm and its parallel gripper as a URDF text made from our own parameters.

The kinematics are Universal Robots' published Denavit-Hartenberg parameters of the UR10; the
links collide as primitive cylinders and boxes (as the objects do), sized like the real arm's
links. Each link frame sits where its joint turns (the DH frame of the link before, turned by
the joint), so a link's geometry runs from its origin along the next joint's DH offset.

The gripper hangs from the tool flange: a coupler, a palm, and two pads on prismatic fingers
that open symmetrically to ``stroke``. The tool centre point (TCP) lies between the pads'
centres; the tool's z axis points out of the flange (down when the arm picks from above) and
the pads close along the tool's y axis.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from mogan_sym.inventory import GripperSpec

# Universal Robots' DH parameters of the UR10 (m, rad)
D = (0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922)
A = (0.0, -0.612, -0.5723, 0.0, 0.0, 0.0)
ALPHA = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)
# link masses (kg) and collision radii (m): the real arm's, rounded
MASS = (7.778, 12.93, 3.87, 1.96, 1.96, 0.202)
RADIUS = (0.075, 0.06, 0.05, 0.045, 0.045, 0.045)
# joint limits (rad): the UR10's +-360 deg, the elbow's +-180 (beyond it the arm meets itself); speeds (rad/s)
LIMIT = (2 * math.pi, 2 * math.pi, math.pi, 2 * math.pi, 2 * math.pi, 2 * math.pi)
SPEED = (2.094, 2.094, 3.142, 3.142, 3.142, 3.142)
TORQUE = (330.0, 330.0, 150.0, 56.0, 56.0, 56.0)  # Nm
JOINTS = 6

PEDESTAL_GAP = 0.02  # m
COUPLER = 0.04  # m from the flange to the palm
PALM_HALF = (0.03, 0.0, 0.02)  # x and z half extents; y spans the open fingers


@dataclass(frozen=True)
class GripperGeometry:
    """Where the gripper's parts sit along the tool axis (m from the flange)."""

    palm_bottom: float
    tcp: float  # the pads' centre
    tip: float  # the pads' lowest point

    @classmethod
    def of(cls, g: GripperSpec) -> GripperGeometry:
        palm_bottom = COUPLER + 2 * PALM_HALF[2]
        return cls(palm_bottom, palm_bottom + g.pad[2], palm_bottom + 2 * g.pad[2])


def _xyz(v: Sequence[float]) -> str:
    return " ".join(f"{x:.6f}" for x in v)


def _link(name: str, mass: float, geoms: list[str], com: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> str:
    inertia = max(mass, 1e-3) * 0.01
    col = "".join(f"<collision>{g}</collision>" for g in geoms)
    vis = "".join(f"<visual>{g}<material name=\"grey\"><color rgba=\"0.6 0.6 0.65 1\"/></material></visual>"
                  for g in geoms)
    return (f"<link name=\"{name}\"><inertial><origin xyz=\"{_xyz(com)}\"/><mass value=\"{mass}\"/>"
            f"<inertia ixx=\"{inertia}\" iyy=\"{inertia}\" izz=\"{inertia}\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/>"
            f"</inertial>{vis}{col}</link>")


def _cylinder(r: float, length: float, xyz: tuple[float, float, float], rpy: tuple[float, float, float]) -> str:
    return (f"<origin xyz=\"{_xyz(xyz)}\" rpy=\"{_xyz(rpy)}\"/><geometry><cylinder radius=\"{r}\" "
            f"length=\"{length}\"/></geometry>")


def _box(half: tuple[float, float, float], xyz: tuple[float, float, float]) -> str:
    size = tuple(2 * h for h in half)
    return f"<origin xyz=\"{_xyz(xyz)}\"/><geometry><box size=\"{_xyz(size)}\"/></geometry>"


def _segment_geoms(i: int) -> list[str]:
    """Link i+1's cylinders: along z by d_i, then along x by a_i (the link's DH offsets)."""
    r, d, a = RADIUS[i], D[i], A[i]
    out = []
    if d:
        out.append(_cylinder(r, abs(d), (0.0, 0.0, d / 2), (0.0, 0.0, 0.0)))
    if a:
        out.append(_cylinder(r, abs(a), (a / 2, 0.0, d), (0.0, math.pi / 2, 0.0)))
    if not out:
        out.append(_cylinder(r, 2 * r, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
    return out


def arm_urdf(gripper: GripperSpec, pedestal: float = 0.0) -> str:
    """The URDF text of the UR10 with the parallel gripper, on a pedestal ``pedestal`` m high
    (its base frame on top of it)."""
    base = [_cylinder(0.09, 0.04, (0.0, 0.0, 0.02), (0.0, 0.0, 0.0))]
    if pedestal > PEDESTAL_GAP:  # it stops short of the floor: the robot's model keeps the floor as an obstacle
        h = pedestal - PEDESTAL_GAP
        base.append(_cylinder(0.09, h, (0.0, 0.0, -h / 2), (0.0, 0.0, 0.0)))
    parts = ["<?xml version=\"1.0\"?><robot name=\"ur10_gripper\">", _link("base", 4.0, base)]
    parent = "base"
    origin = (0.0, 0.0, 0.0)
    rpy = (0.0, 0.0, 0.0)
    for i in range(JOINTS):
        name = f"link{i + 1}"
        parts.append(_link(name, MASS[i], _segment_geoms(i)))
        parts.append(f"<joint name=\"joint{i + 1}\" type=\"revolute\"><parent link=\"{parent}\"/>"
                     f"<child link=\"{name}\"/><origin xyz=\"{_xyz(origin)}\" rpy=\"{_xyz(rpy)}\"/>"
                     f"<axis xyz=\"0 0 1\"/><limit lower=\"{-LIMIT[i]}\" upper=\"{LIMIT[i]}\" "
                     f"effort=\"{TORQUE[i]}\" velocity=\"{SPEED[i]}\"/></joint>")
        parent, origin, rpy = name, (A[i], 0.0, D[i]), (ALPHA[i], 0.0, 0.0)
    geo = GripperGeometry.of(gripper)
    half_span = gripper.stroke / 2 + 2 * gripper.pad[1]
    palm = _link("palm", 0.8, [_cylinder(0.035, COUPLER, (0.0, 0.0, COUPLER / 2), (0.0, 0.0, 0.0)),
                               _box((PALM_HALF[0], half_span, PALM_HALF[2]), (0.0, 0.0, COUPLER + PALM_HALF[2]))])
    parts.append(palm)
    parts.append(f"<joint name=\"flange\" type=\"fixed\"><parent link=\"{parent}\"/><child link=\"palm\"/>"
                 f"<origin xyz=\"{_xyz(origin)}\" rpy=\"{_xyz(rpy)}\"/></joint>")
    parts.append(_link("tcp", 0.001, []))
    parts.append(f"<joint name=\"tcp\" type=\"fixed\"><parent link=\"palm\"/><child link=\"tcp\"/>"
                 f"<origin xyz=\"0 0 {geo.tcp:.6f}\"/></joint>")
    px, py, pz = gripper.pad
    for side, sign in (("left", 1.0), ("right", -1.0)):
        # finger q = 0: the pads' inner faces meet at the tool axis; q = stroke / 2: fully open
        pad = _box((px, py, pz), (0.0, sign * py, geo.tcp))
        parts.append(_link(f"finger_{side}", 0.05, [pad]))
        parts.append(f"<joint name=\"finger_{side}\" type=\"prismatic\"><parent link=\"palm\"/>"
                     f"<child link=\"finger_{side}\"/><origin xyz=\"0 0 0\"/><axis xyz=\"0 {sign:.0f} 0\"/>"
                     f"<limit lower=\"0\" upper=\"{gripper.stroke / 2}\" effort=\"{gripper.force}\" "
                     f"velocity=\"{gripper.speed}\"/></joint>")
    parts.append("</robot>")
    return "".join(parts)


# PyBullet numbers links as their joints, in URDF order: the arm's six, the flange (palm), the TCP, the fingers
ARM_JOINTS = tuple(range(JOINTS))
PALM_LINK = JOINTS
TCP_LINK = JOINTS + 1
FINGERS = (JOINTS + 2, JOINTS + 3)
