"""Our best-first search as the unified-planning engine ``mogan-bfs``.

``OneshotPlanner(name="mogan-bfs").solve(problem)`` solves a problem made by
:func:`mogan_sym.up.problem.build_problem` (it reads the spec and oracle attached to it) and
returns a ``SequentialPlan``; :func:`solve_with_up` goes this way, checks the plan with UP's
``PlanValidator`` and hands back the same kind of result as the native search.
"""

from __future__ import annotations

from dataclasses import replace

from unified_planning.engines import Engine, PlanGenerationResult, PlanGenerationResultStatus, ValidationResultStatus
from unified_planning.engines.mixins import OneshotPlannerMixin
from unified_planning.model import ProblemKind
from unified_planning.plans import ActionInstance, SequentialPlan
from unified_planning.shortcuts import OneshotPlanner, PlanValidator, get_environment

from mogan_sym.actions import Orientation
from mogan_sym.planning.oracle import Oracle
from mogan_sym.planning.search import SearchProblem, SearchResult, search
from mogan_sym.planning.spec import Task
from mogan_sym.up.problem import ATTACHED, _Replayer, build_problem

NAME = "mogan-bfs"
_STATUS = {"optimal": PlanGenerationResultStatus.SOLVED_OPTIMALLY,
           "best-within-budget": PlanGenerationResultStatus.SOLVED_SATISFICING,
           "no-plan": PlanGenerationResultStatus.UNSOLVABLE_INCOMPLETELY}


class MoganBFS(Engine, OneshotPlannerMixin):
    """Batched best-first branch-and-bound over the oracle attached to the problem."""

    def __init__(self, **options) -> None:
        Engine.__init__(self)
        OneshotPlannerMixin.__init__(self)
        self.last_result: SearchResult | None = None

    @property
    def name(self) -> str:
        return NAME

    @staticmethod
    def supported_kind() -> ProblemKind:
        kind = ProblemKind()
        for feature, value in (("PROBLEM_CLASS", "ACTION_BASED"), ("PROBLEM_TYPE", "GENERAL_NUMERIC_PLANNING"),
                               ("NUMBERS", "BOUNDED_TYPES"), ("CONDITIONS_KIND", "NEGATIVE_CONDITIONS"),
                               ("EFFECTS_KIND", "INCREASE_EFFECTS"), ("EFFECTS_KIND", "FLUENTS_IN_NUMERIC_ASSIGNMENTS"),
                               ("TYPING", "FLAT_TYPING"), ("FLUENTS_TYPE", "REAL_FLUENTS"),
                               ("FLUENTS_TYPE", "INT_FLUENTS"), ("QUALITY_METRICS", "FINAL_VALUE"),
                               ("CONDITIONS_KIND", "EQUALITIES"),
                               ("SIMULATED_ENTITIES", "SIMULATED_EFFECTS")):
            getattr(kind, f"set_{feature.lower()}")(value)
        return kind

    @staticmethod
    def supports(problem_kind: ProblemKind) -> bool:
        return problem_kind <= MoganBFS.supported_kind()

    @staticmethod
    def satisfies(optimality_guarantee) -> bool:
        return True  # optimal under the oracle, or it says it is not

    def _solve(self, problem, heuristic=None, timeout=None, output_stream=None) -> PlanGenerationResult:
        if problem.name not in ATTACHED:
            return PlanGenerationResult(PlanGenerationResultStatus.UNSUPPORTED_PROBLEM, None, self.name,
                                        log_messages=[])
        task, oracle = ATTACHED[problem.name]
        if timeout is not None:
            task = replace(task, budget=replace(task.budget, seconds=float(timeout)))
        result = search(SearchProblem.of(task, oracle))
        self.last_result = result
        plan = None
        if result.state is not None:
            steps = []
            for name, act in zip(result.state.names, result.state.actions):
                ua = problem.action(f"place_{act.orientation.value}")
                steps.append(ActionInstance(ua, (problem.object(name), problem.object(act.slot.name))))
            plan = SequentialPlan(steps)
        status = _STATUS[result.status]
        if result.status == "no-plan" and "budget" in result.reason:
            status = PlanGenerationResultStatus.TIMEOUT
        metrics = {k: str(v) for k, v in result.stats.to_dict().items()}
        return PlanGenerationResult(status, plan, self.name, metrics=metrics)


def register() -> None:
    env = get_environment()
    if NAME not in env.factory.engines:
        env.factory.add_engine(NAME, __name__, "MoganBFS")
    env.credits_stream = None  # no banner on stdout


def solve_with_up(task: Task, oracle: Oracle) -> SearchResult:
    """Solve through ``OneshotPlanner(name="mogan-bfs")``, validate with UP, return our result type.

    The returned state is rebuilt from the ``SequentialPlan`` alone (replayed through the
    oracle), so what the verification executes is exactly what UP returned.
    """
    register()
    problem = build_problem(task, oracle)
    with OneshotPlanner(name=NAME) as planner:
        res = planner.solve(problem)
        native = planner.last_result
    if res.plan is None:
        return native
    replay = _Replayer(task, oracle)
    steps = []
    for ai in res.plan.actions:
        o, s = (p.object().name for p in ai.actual_parameters)
        flip = Orientation(ai.action.name.removeprefix("place_"))
        act = next(a for a in task.actions if a.slot.name == s and a.orientation is flip)
        steps.append((o, act))
    state = replay.state(tuple(steps))
    with PlanValidator(problem_kind=problem.kind, plan_kind=res.plan.kind) as validator:
        check = validator.validate(problem, res.plan)
    reason = native.reason
    if check.status is not ValidationResultStatus.VALID:
        reason = f"unified-planning's validator rejected the plan ({check.reason})"
    return SearchResult(native.status, state, native.score, reason, native.stats, native.graph,
                        up_valid=check.status is ValidationResultStatus.VALID)
