"""The arm's benchmarks: reach and IK precision over the layout, the park pose's view, and
pick-and-place cases by arm against the drop in identical scenes."""

from __future__ import annotations

import math
import time
from typing import Sequence

import numpy as np

from mogan_sym.inventory import Inventory, grid_shape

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
