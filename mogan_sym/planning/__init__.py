"""Planning: states, predicates, quantities, goals, goal specs, and the best-first search.

Knows the oracle protocol (:mod:`mogan_sym.planning.oracle`), never a model or the simulator.
"""

from mogan_sym.planning.goals import CONSTRAINTS, Constraint, Goal, Objective, register_constraint
from mogan_sym.planning.oracle import Oracle, Outcome, Query
from mogan_sym.planning.quantities import QUANTITIES, Quantity, register_quantity
from mogan_sym.planning.search import Budget, SearchProblem, SearchResult, search
from mogan_sym.planning.spec import SpecError, Task, load_spec, task_from_dict
from mogan_sym.planning.state import State

__all__ = ["Budget", "CONSTRAINTS", "Constraint", "Goal", "Objective", "Oracle", "Outcome", "QUANTITIES",
           "Quantity", "Query", "SearchProblem", "SearchResult", "SpecError", "State", "Task", "load_spec", "register_constraint",
           "register_quantity", "search", "task_from_dict"]
