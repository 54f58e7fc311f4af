"""Joint-space motion planning where the straight line collides: OMPL's RRT-Connect over the
arm's six joints, checked against the robot model's believed obstacles, then shortened.

OMPL (the ``ompl`` package, the ``arm`` extra) is imported here only, when a plan is needed.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from mogan_sym.errors import MoganError
from mogan_sym.world import ur10

CHECK_STEP = 0.05  # rad: joint-space resolution of a path's collision check


class JointSpace(Protocol):
    """What the planner asks of the robot model (world.robot_model.RobotModel): the joint limits and
    its collision checks."""

    lower: list[float]
    upper: list[float]

    def collides(self, q: Sequence[float] | np.ndarray) -> bool: ...

    def segment_free(self, q0: Sequence[float] | np.ndarray, q1: Sequence[float] | np.ndarray) -> bool: ...

SEED = 1  # OMPL's planners draw their own random numbers: seeded once per process
_seeded = False


def _prepare(ompl_util) -> None:
    global _seeded
    ompl_util.setLogLevel(ompl_util.LogLevel.LOG_NONE)
    if not _seeded:
        ompl_util.RNG.setSeed(SEED)
        _seeded = True


def rrt_connect(model: JointSpace, q0: np.ndarray, q1: np.ndarray, seconds: float) -> list[np.ndarray] | None:
    """A collision-free joint path from ``q0`` to ``q1`` (waypoints), or None within ``seconds``."""
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError:
        raise MoganError("arm", "a path around an obstacle needs OMPL: pip install -e '.[arm]'") from None

    _prepare(ou)
    n = len(ur10.ARM_JOINTS)
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for j in range(n):
        bounds.setLow(j, model.lower[j])
        bounds.setHigh(j, model.upper[j])
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    setup.setStateValidityChecker(lambda s: not model.collides([s[j] for j in range(n)]))
    # edges are checked as finely as the robot model checks a straight line
    setup.getSpaceInformation().setStateValidityCheckingResolution(CHECK_STEP / space.getMaximumExtent())
    start, goal = space.allocState(), space.allocState()
    for j in range(n):
        start[j], goal[j] = float(q0[j]), float(q1[j])
    setup.setStartAndGoalStates(start, goal)
    setup.setPlanner(og.RRTConnect(setup.getSpaceInformation()))
    if not setup.solve(seconds) or not setup.haveExactSolutionPath():
        return None
    setup.simplifySolution(min(0.2, seconds))
    path = setup.getSolutionPath()
    out = [np.array([path.getState(i)[j] for j in range(n)]) for i in range(path.getStateCount())]
    return out if all(model.segment_free(a, b) for a, b in zip(out, out[1:])) else None
