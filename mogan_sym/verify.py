"""Verification: execute a plan in a fresh PyBullet scene, measure, and judge the goal on the
measured state with the same predicates the planner used on its predictions."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PIL import Image

from mogan_sym.perception.crops import segment_by_mask
from mogan_sym.planning.spec import Task
from mogan_sym.planning.state import State
from mogan_sym.world.scene import Scene

VISIBLE_PIXELS = 20  # an object showing fewer pixels to the top camera counts as hidden


@dataclass
class Step:
    object: str
    action: str
    predicted_top: float
    measured_top: float
    predicted_bottom: float
    measured_bottom: float
    e1_error: float  # m, largest |predicted - measured| E1 component against the objects below
    p_collapse: float
    collapsed: bool

    def to_dict(self) -> dict:
        return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in self.__dict__.items()}


@dataclass
class Verification:
    seed: int
    success: bool
    value: float | None  # the objective's quantity, measured
    violated: list[str]
    steps: list[Step]
    visible: int  # placed objects the top camera sees at the end
    state: State = field(repr=False)

    def to_dict(self) -> dict:
        return {"seed": self.seed, "success": self.success,
                "value": None if self.value is None else round(self.value, 4), "violated": self.violated,
                "visible": self.visible, "height": round(self.state.height, 4),
                "steps": [s.to_dict() for s in self.steps]}


def execute(task: Task, plan: State, seed: int, render: str | Path | None = None) -> Verification:
    """Place ``plan``'s objects in a fresh scene seeded ``seed`` and judge the goal there."""
    kinds = task.info.kinds
    measured = task.root()
    steps: list[Step] = []
    with Scene(task.inventory, list(task.objects), seed=seed) as scene:
        for j, (name, action) in enumerate(zip(plan.names, plan.actions)):
            pl = scene.place(name, action)
            box = pl.after.states[-1].aabb
            measured = measured.child(name, action, box, pl.e1, pl.e2, pl.e2_hit, pl.e3, 0.0, kinds)
            err = float(np.abs(plan.e1[j] - pl.e1).max()) if j else 0.0
            steps.append(Step(name, str(action), float(plan.boxes[j, 5]), float(box[5]), float(plan.boxes[j, 2]),
                              float(box[2]), err, plan.p_steps[j], bool(pl.e3)))
            if pl.e3:
                break
        frame = scene.render()
    segments = segment_by_mask(frame)
    if render is not None:
        _save_view(render, frame.rgb, [segments[n] for n in measured.names if n in segments])
    seen = {n for n, m in segments.items() if m.sum() >= VISIBLE_PIXELS}
    visible = sum(n in seen for n in measured.names)
    goal = task.goal
    complete = measured.size == plan.size  # execution stops at a collapse
    violated = goal.violated(measured) if complete else ["collapse"]
    value = goal.objective.measure(measured) if complete else None
    return Verification(seed, not violated, value, violated, steps, visible, measured)



def _save_view(path: str | Path, rgb: np.ndarray, masks: list[np.ndarray], pad: int = 30, scale: int = 3) -> None:
    """The top camera's image around the built compound, enlarged (the full frame if nothing shows)."""
    img = rgb
    if masks:
        rows, cols = np.nonzero(np.any(masks, axis=0))
        r0, r1 = max(rows.min() - pad, 0), min(rows.max() + pad + 1, rgb.shape[0])
        c0, c1 = max(cols.min() - pad, 0), min(cols.max() + pad + 1, rgb.shape[1])
        img = np.kron(rgb[r0:r1, c0:c1], np.ones((scale, scale, 1), dtype=rgb.dtype))
    Image.fromarray(img).save(path)
