"""Fast Downward through unified-planning, reading its plans without building a PDDL grammar each time.

UP's ``PDDLPlanner`` parses every plan a planner writes with a new ``PDDLReader``, whose constructor
builds a pyparsing grammar for whole PDDL files that plan parsing never uses (a plan is read line by
line with regular expressions). The engines here are up-fast-downward's own, with the plan read by
one reader per UP environment. Measured (ad hoc, one process, the same 12-object problem): the first
reader of a process costs ~0.3 s either way; after it, a Fast Downward call took ~0.45 s through
either engine -- what the kept reader saves later is within the calls' noise (~0.02-0.03 s).
Everything else -- the PDDL they are given, the command, the search -- is unchanged.
"""

from __future__ import annotations

from typing import Callable

import unified_planning as up
from unified_planning.io import PDDLReader
from unified_planning.shortcuts import get_environment
from up_fast_downward import FastDownwardOptimalPDDLPlanner, FastDownwardPDDLPlanner

# up-fast-downward's engine name -> the name this module registers for it
ENGINE_NAMES = {"fast-downward": "mogan-fast-downward", "fast-downward-opt": "mogan-fast-downward-opt"}

_READERS: dict[int, PDDLReader] = {}


def plan_reader(env: "up.environment.Environment") -> PDDLReader:
    """One ``PDDLReader`` per UP environment (built on first use)."""
    reader = _READERS.get(id(env))
    if reader is None:
        reader = _READERS[id(env)] = PDDLReader(env)
    return reader


class _KeptReader:
    def _plan_from_str(self, problem: "up.model.Problem", plan_str: str,
                       get_item_named: Callable[[str], "up.io.pddl_writer.WithName"]) -> "up.plans.Plan":
        return plan_reader(problem.environment).parse_plan_string(problem, plan_str, get_item_named)


class FastDownward(_KeptReader, FastDownwardPDDLPlanner):
    """up-fast-downward's ``fast-downward`` (LAMA's first plan), plans read by a kept reader."""


class FastDownwardOptimal(_KeptReader, FastDownwardOptimalPDDLPlanner):
    """up-fast-downward's ``fast-downward-opt`` (A* with LM-cut), plans read by a kept reader."""


_CLASSES = {"mogan-fast-downward": "FastDownward", "mogan-fast-downward-opt": "FastDownwardOptimal"}


def engine_name(name: str) -> str:
    """The registered name of up-fast-downward's engine ``name`` (registered with the current UP
    environment's factory on first use)."""
    factory = get_environment().factory
    ours = ENGINE_NAMES[name]
    if ours not in factory.engines:
        factory.add_engine(ours, __name__, _CLASSES[ours])
    return ours
