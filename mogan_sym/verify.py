"""Verification: execute a plan in a fresh PyBullet scene (by drop or by arm, one executor
interface: :mod:`mogan_sym.executor`), measure, and judge the goal on the measured state with the
same predicates the planner used on its predictions."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from mogan_sym.actions import Action
from mogan_sym.executor import DROP, Drop, Executor, executor
from mogan_sym.perception.crops import segment_by_mask
from mogan_sym.planning.spec import Task
from mogan_sym.planning.state import State
from mogan_sym.world.scene import Placement, Scene

if TYPE_CHECKING:
    from mogan_sym.reporting.pictures import Pictures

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
    arm: dict | None = None  # the arm's record of this step (ArmRecord.to_dict), when the arm executed it

    def to_dict(self) -> dict:
        return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in self.__dict__.items()
                if k != "arm" or v is not None}


@dataclass
class Verification:
    """One execution of a plan. ``goal_met``: no collapse, the constraints hold and a target
    (if any) is met; ``promise_kept``: the measured objective value is the predicted one within
    the objective's tolerance (None with no objective); ``success``: both."""

    seed: int
    goal_met: bool
    promise_kept: bool | None
    value: float | None  # the objective's quantity, measured
    predicted: float | None  # ... and as the plan predicted it
    violated: list[str]  # what failed, the broken promise included
    steps: list[Step]
    visible: int  # placed objects the top camera sees at the end
    state: State = field(repr=False)
    constraints: list[dict] = field(default_factory=list)  # per constraint: holds, measured and predicted value
    pictures: Pictures | None = field(default=None, repr=False)  # when asked for
    film: list | None = field(default=None, repr=False)  # by arm with pictures: RGB frames of the arm at work
    # closed loop: the promise is the first plan's prediction; the last re-plan's (its steps as observed) beside it
    replanned: float | None = None
    replanned_kept: bool | None = None
    execution: str = DROP  # what executed the plan: "drop" or "arm"

    @property
    def success(self) -> bool:
        return self.goal_met and self.promise_kept is not False

    def to_dict(self) -> dict:
        r = lambda v: None if v is None else round(v, 4)  # noqa: E731
        return {"seed": self.seed, "success": self.success, "goal_met": self.goal_met,
                "promise_kept": self.promise_kept, "value": r(self.value), "predicted": r(self.predicted),
                "violated": self.violated, "visible": self.visible, "height": round(self.state.height, 4),
                "constraints": self.constraints, "steps": [s.to_dict() for s in self.steps],
                "execution": self.execution,
                **({"as_replanned": {"predicted": r(self.replanned), "promise_kept": self.replanned_kept}}
                   if self.replanned_kept is not None else {})}


def execute(task: Task, plan: State, seed: int, pictures: bool = False, execution: str = DROP,
            attach: bool | None = None) -> Verification:
    """Place ``plan``'s objects in a fresh scene seeded ``seed`` by ``execution`` (``drop`` or
    ``arm``; ``attach``: the arm's grasp option) and judge the goal there (with ``pictures``, keep
    the top frame and a side view after every placement, and by arm a film of it at work)."""
    from mogan_sym.reporting.pictures import Pictures, view_box

    ex = executor(execution, task.inventory, task.objects, attach)
    measured = task.root()
    steps: list[Step] = []
    sides = []
    with Scene(task.inventory, list(task.objects), seed=seed, park=ex.park) as scene:
        if pictures and ex.name != DROP:
            scene.start_film()
        for j, measured, pl in placed(scene, task, plan.names, plan.actions, ex, predicted_boxes(plan)):
            steps.append(step_of(plan, j, measured, pl.arm))
            if pictures:
                sides.append(scene.render_side(view_box(plan)))
        ex.done(scene)
        frame = scene.render()
    v = judge_measured(task, plan, measured, steps, frame, seed)
    v.pictures = Pictures(frame, sides) if pictures else None
    v.film = None if scene.film is None else scene.film.frames
    v.execution = ex.name
    return v


def predicted_boxes(plan: State) -> np.ndarray | None:
    """The plan's predicted boxes, or None for a plan that carries no prediction (an order alone,
    :func:`mogan_sym.evaluation.plan_protocol.plan_state`: every box zero)."""
    return plan.boxes if plan.size and np.any(plan.boxes[:, 5]) else None


def placed(scene: Scene, task: Task, names: Sequence[str], actions: Sequence[Action],
           ex: Executor | None = None, boxes: np.ndarray | None = None) -> Iterator[tuple[int, State, Placement]]:
    """Place ``names`` with ``actions`` in ``scene`` one by one by ``ex`` (default: the drop),
    yielding (step, the measured state after it, the placement); the execution stops after a
    placement that collapsed. ``boxes``: the plan's predicted boxes, which an arm releases over
    (None: it looks at the compound before each step).

    This is the one execution path of verification and of the robust protocol's enumeration
    (:mod:`mogan_sym.evaluation.draws`): a fresh scene of the same objects and seed gives the
    same measurements bit for bit, so an order's draws are the same wherever it is executed."""
    ex = Drop() if ex is None else ex
    kinds = task.info.identity
    measured = task.root()
    for j, (name, action) in enumerate(zip(names, actions)):
        top = None if boxes is None else (float(boxes[:j, 5].max()) if j else 0.0)
        pl = ex.place(scene, name, action, top, () if boxes is None else boxes[:j])
        measured = measured_child(measured, name, action, pl, kinds)
        yield j, measured, pl
        if pl.e3:
            return


@dataclass(frozen=True)
class Executed:
    """A plan executed in a fresh scene: the measured state, and each executed step's arm record
    (None: dropped)."""

    state: State
    arm: tuple[dict | None, ...] = ()


def executed(task: Task, names: Sequence[str], actions: Sequence[Action], seed: int, execution: str = DROP,
             boxes: np.ndarray | None = None, attach: bool | None = None) -> Executed:
    """``names`` with ``actions`` executed by ``execution`` in a fresh scene seeded ``seed`` (an arm
    releases over ``boxes``, the plan's predicted boxes, or over what it sees where None)."""
    ex = executor(execution, task.inventory, task.objects, attach)
    state = task.root()
    records: list[dict | None] = []
    with Scene(task.inventory, list(task.objects), seed=seed, park=ex.park) as scene:
        for _, state, pl in placed(scene, task, names, actions, ex, boxes):  # noqa: B007  (the last one is kept)
            records.append(None if pl.arm is None else pl.arm.to_dict())
    return Executed(state, tuple(records))


def measure(task: Task, names: Sequence[str], actions: Sequence[Action], seed: int, execution: str = DROP,
            boxes: np.ndarray | None = None) -> State:
    """The measured state after executing ``names`` with ``actions`` in a fresh scene seeded
    ``seed`` (what :func:`execute` judges, without its pictures and top-camera frame)."""
    return executed(task, names, actions, seed, execution, boxes).state


def measured_child(measured: State, name: str, action, placement, kinds) -> State:
    """The measured state after a placement in the scene (the boxes and effects PyBullet reports)."""
    pl = placement
    return measured.child(name, action, pl.after.states[-1].aabb, pl.e1, pl.e2, pl.e2_hit, pl.e3, 0.0, kinds)


def step_of(plan: State, j: int, measured: State, arm=None) -> Step:
    """Step ``j`` of ``plan`` beside what was measured (``measured`` holds steps up to j; ``arm``:
    the step's :class:`~mogan_sym.world.pick_place.ArmRecord`, when the arm executed it)."""
    err = float(np.abs(plan.e1[j] - measured.e1[j]).max()) if j else 0.0
    return Step(plan.names[j], str(plan.actions[j]), float(plan.boxes[j, 5]), float(measured.boxes[j, 5]),
                float(plan.boxes[j, 2]), float(measured.boxes[j, 2]), err, plan.p_steps[j], measured.collapsed,
                None if arm is None else arm.to_dict())


def judge_measured(task: Task, plan: State, measured: State, steps: list[Step], frame, seed: int,
                   promised: State | None = None) -> Verification:
    """The verdicts on a built compound: the goal on the measured state, the promise against the
    plan's prediction, the top camera's view of it (``frame``, after the last placement).

    ``promised`` (closed loop): the plan first promised, before any re-plan; the promise is then
    judged against it, and against ``plan`` (the last re-plan, its executed steps as observed) beside it."""
    segments = segment_by_mask(frame)
    seen = {n for n, m in segments.items() if m.sum() >= VISIBLE_PIXELS}
    visible = sum(n in seen for n in measured.names)
    goal, obj = task.goal, task.goal.objective
    complete = measured.size == plan.size and not measured.collapsed  # execution stops at a collapse
    violated = goal.violated(measured) if complete else ["collapse"]
    value = obj.measure(measured) if complete else None
    replanned = obj.measure(plan)
    predicted = replanned if promised is None else obj.measure(promised)
    kept = obj.promise_kept(predicted, value)
    met = not violated
    if kept is False and complete:
        assert obj.quantity is not None  # only an objective's quantity makes a promise
        violated = violated + [f"promise: {obj.quantity.label()} measured {value:.3f}, predicted {predicted:.3f} "
                               f"(tolerance {obj.tolerance:g} {obj.quantity.unit})"]
    checks = []
    for c in goal.constraints:
        m, p = (c.measure(measured) if complete else None), c.measure(plan)
        checks.append({"constraint": c.describe(), "holds": bool(complete and c.holds(measured)),
                       "measured": None if m is None else round(m, 4), "predicted": None if p is None else round(p, 4)})
    v = Verification(seed, met, kept, value, predicted, violated, steps, visible, measured, checks)
    if promised is not None:
        v.replanned, v.replanned_kept = replanned, obj.promise_kept(replanned, value)
    return v
