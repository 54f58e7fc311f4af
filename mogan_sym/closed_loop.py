"""Closed-loop execution: place one object in PyBullet, look at the compound with the top camera's
depth frame, put what was seen in place of what was predicted, re-plan the objects left, repeat.

By drop or by arm (:mod:`mogan_sym.executor`). By arm the robot sees only what the camera gives
(``Scene.look`` in a sealed scene) and stops on a collapse it sees in the depth frame
(:func:`~mogan_sym.perception.compound.collapse_seen`) or a step it knows failed (no IK, no path,
the pads closed on nothing), never on the simulator's flag; it releases each object over the
compound as it believes it (observed so far).

The planner side sees only the depth image and the boxes it believes in
(:func:`mogan_sym.perception.compound.observe_tops`): each object is observed right after its
placement; one hidden from the camera then (or cut off at the image edge) keeps its predicted
box. The scene is the world being acted on; it judges the result at the end exactly as
:func:`mogan_sym.verify.execute` does. The promise is the first plan's prediction (what the user
was told); the last re-plan's prediction, with the executed steps as observed, is judged beside it
("as re-planned"), so an oracle that is wrong on every placement cannot keep its promise by
being corrected step by step.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from mogan_sym.executor import ARM, DROP, executor
from mogan_sym.oracles.executable import executable_oracle
from mogan_sym.perception.compound import SITE_WINDOW, collapse_seen, observe_tops, with_observed_tops
from mogan_sym.planning.oracle import Oracle
from mogan_sym.planning.search import SearchProblem, search
from mogan_sym.planning.spec import Task
from mogan_sym.planning.state import State
from mogan_sym.verify import Verification, judge_measured, measured_child, step_of
from mogan_sym.world.scene import Scene


@dataclass
class LoopStep:
    object: str
    action: str
    predicted_top: float  # m, as the plan in force predicted it
    observed_top: float | None  # m, from the depth frame (None: hidden from the camera)
    measured_top: float  # m, the simulator's truth (for the report; the planner never sees it)
    p_collapse: float
    plan_changed: bool  # whether the re-plan after this step changed the remaining steps

    def to_dict(self) -> dict:
        return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in self.__dict__.items()}


@dataclass
class ClosedLoopRun:
    verification: Verification
    steps: list[LoopStep]
    replans: int
    plan_changes: int
    seconds: float
    final_plan: State | None = field(default=None, repr=False)

    def to_dict(self) -> dict:
        return {"verification": {k: v for k, v in self.verification.to_dict().items() if k != "steps"},
                "steps": [s.to_dict() for s in self.steps], "replans": self.replans,
                "plan_changes": self.plan_changes, "seconds": round(self.seconds, 3)}


def observed(belief: State, frame) -> tuple[State, list[float | None]]:
    """``belief`` with the object just placed moved to where the camera sees it (its spread gone);
    the others keep what was seen of them when they were placed (or predicted, if hidden then)."""
    tops = observe_tops(frame, belief.boxes, which=[belief.size - 1])
    boxes = with_observed_tops(belief.boxes, tops)
    sigma = tuple(0.0 if t is not None else s for t, s in zip(tops, belief.sigma or (0.0,) * belief.size))
    seen = tuple(t is not None or s for t, s in zip(tops, belief.seen or (False,) * belief.size))
    return replace(belief, boxes=boxes, top=float(boxes[:, 5].max()), sigma=sigma, seen=seen), tops


def _tail(s: State, k: int) -> list[tuple[str, str]]:
    return [(n, str(a)) for n, a in zip(s.names[k:], s.actions[k:])]


SIM = "sim"  # run_closed_loop's oracle for the ceiling: the simulator itself, at the scene's present state


def run_closed_loop(task: Task, oracle: Oracle | str, seed: int, first: State | None = None,
                    pictures: bool = False, execution: str = DROP) -> ClosedLoopRun:
    """Execute ``task`` closed loop in a scene seeded ``seed`` by ``execution`` (``drop`` or
    ``arm``), re-planning with ``oracle`` after every placement (``first``: the plan to start from,
    else one is searched; ``pictures``: keep the frames, as :func:`~mogan_sym.verify.execute` does).

    ``oracle="sim"`` is the ceiling: every plan is searched by the simulator oracle over the
    executed scene's own present state (:class:`~mogan_sym.oracles.sim.SceneSimOracle`; it knows
    the real compound and the physics, not the noise to come). That scene keeps waiting objects in
    the simulation (``park=False``) so that it can come back to the present after each search.
    """
    from mogan_sym.oracles.sim import SceneSimOracle
    from mogan_sym.reporting.pictures import Pictures, view_box

    t0 = time.perf_counter()
    kinds = task.info.identity
    ceiling = oracle == SIM
    belief = task.root()
    measured = task.root()
    steps, vsteps = [], []
    sides = []
    replans = changes = 0
    ex = executor(execution, task.inventory, task.objects)
    with Scene(task.inventory, list(task.objects), seed=seed, park=not ceiling and ex.park) as scene:
        sim = SceneSimOracle(scene, task.seed) if ceiling else None
        planner = executable_oracle(sim if sim is not None else oracle, task.inventory, task.objects,
                                    task.actions, execution)

        def replan(root: State) -> State | None:
            if sim is not None:
                sim.rebase(root.names, root.actions)
            elif root.size:
                planner.forget()  # the believed boxes changed: nothing cached for them holds
            try:
                return search(SearchProblem.of(task, planner, root=root)).state
            finally:
                if sim is not None:
                    sim.resume()

        if pictures and ex.name == ARM:
            scene.start_film()
        plan = first if first is not None else replan(belief)
        promised = plan  # what the user was promised: judged against, whatever the re-plans make of it
        framing = None if plan is None else view_box(plan)  # the first plan's compound frames every side view
        while plan is not None and belief.size < plan.size:
            j = belief.size
            name, action = plan.names[j], plan.actions[j]
            pl = ex.place(scene, name, action, belief.top if belief.size else 0.0, belief.boxes)
            measured = measured_child(measured, name, action, pl, kinds)
            vsteps.append(step_of(plan, j, measured, pl.arm))
            if pictures:
                assert framing is not None  # (the loop runs on a plan, the first one at first)
                sides.append(scene.render_side(framing))
            # the plan's own prediction of this step, then corrected by what the camera sees
            predicted = belief.child(name, action, plan.boxes[j], plan.e1[j], plan.e2[j], plan.hit[j], False,
                                     plan.p_steps[j], kinds, plan.sigma[j] if plan.sigma else 0.0)
            before = belief.boxes
            if ex.name == ARM:
                with scene.sealed():
                    frame = scene.look()
                stop = seen_failed(task, name, action, pl, frame, before)
            else:
                frame = scene.render()
                stop = pl.e3
            belief, tops = observed(predicted, frame)
            step = LoopStep(name, str(action), float(plan.boxes[j, 5]), tops[-1], float(measured.boxes[j, 5]),
                            plan.p_steps[j], False)
            steps.append(step)
            if stop or not belief.left:
                plan = _rebased(plan, belief) if not stop else plan
                break
            new = replan(belief)
            replans += 1
            if new is None:  # nothing better known: keep to the old plan from what was seen
                plan = _rebased(plan, belief)
                continue
            step.plan_changed = _tail(new, belief.size) != _tail(plan, belief.size)
            changes += step.plan_changed
            plan = new
        ex.done(scene)
        frame = scene.render()
        if sim is not None:
            sim.close()
    final = plan if plan is not None else belief
    v = judge_measured(task, final, measured, vsteps, frame, seed, promised=promised)
    v.pictures = Pictures(frame, sides) if pictures else None
    v.film = None if scene.film is None else scene.film.frames
    v.execution = ex.name
    return ClosedLoopRun(v, steps, replans, changes, time.perf_counter() - t0, final)


def seen_failed(task: Task, name: str, action, placement, frame, before: np.ndarray) -> bool:
    """Whether the robot knows a step by arm failed: a collapse seen in the depth frame after it
    (the compound ``before`` as believed), or a failure of its own it noticed (it found no IK or
    path, or its fingers closed on nothing)."""
    from mogan_sym.world.pick_place import NOTICED

    if placement.arm is not None and placement.arm.outcome in NOTICED:
        return True
    spec = task.inventory.instance(name).spec
    return collapse_seen(frame, before, (action.slot.x, 0.0, max(spec.width, spec.depth) / 2), SITE_WINDOW)


def _rebased(plan: State, belief: State) -> State:
    """``plan`` with its first ``belief.size`` boxes replaced by the believed ones."""
    k = belief.size
    boxes = np.vstack([belief.boxes, plan.boxes[k:]])
    seen = (belief.seen or (False,) * k) + (False,) * (plan.size - k)
    return replace(plan, boxes=boxes, top=float(boxes[:, 5].max()), seen=seen)
