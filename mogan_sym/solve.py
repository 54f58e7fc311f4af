"""One function behind ``scripts/solve.py``: spec -> oracle -> search -> verification -> report."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import networkx as nx
from tqdm import tqdm

from mogan_sym.closed_loop import SIM, run_closed_loop
from mogan_sym.executor import DROP, EXECUTIONS
from mogan_sym.oracles.executable import executable_oracle
from mogan_sym.oracles.registry import make_oracle, sim_oracle
from mogan_sym.outputs import check_outputs
from mogan_sym.planners import planner as registered_planner
from mogan_sym.planning.oracle import Oracle
from mogan_sym.planning.search import SearchResult, SearchStats
from mogan_sym.planning.spec import Task
from mogan_sym.planning.state import State
from mogan_sym.reporting.text import number, plural
from mogan_sym.verify import Verification, execute
from mogan_sym.world.pick_place import PLACED


class SearchProgress:
    """A status line on stderr (tqdm) for searches longer than a second, when stderr is a terminal."""

    def __init__(self, what: str = "search") -> None:
        self.bar = tqdm(desc=what, unit=" states", delay=1.0, leave=False, disable=not sys.stderr.isatty())

    def __call__(self, stats: SearchStats, best: float | None) -> None:
        self.bar.update(stats.expanded - self.bar.n)
        self.bar.set_postfix_str(f"{stats.generated} evaluated, " + ("no plan yet" if best is None
                                                                      else f"best score {best:.4g}"), refresh=False)

    def close(self) -> None:
        self.bar.close()


def plan(task: Task, oracle: Oracle, planner: str = "search") -> SearchResult:
    """The plan of ``task`` under ``oracle`` by the planner registered as ``planner``
    (:mod:`mogan_sym.planners`), with a status line on a terminal."""
    how = registered_planner(planner)
    progress = SearchProgress(f"{planner} ({oracle.name})")
    try:
        return how(task, oracle, progress)
    finally:
        progress.close()


@dataclass
class Report:
    task: Task
    oracle: str
    result: SearchResult
    verifications: list[Verification] = field(default_factory=list)
    against_sim: dict | None = None
    seconds: float = 0.0  # wall time of the solve (from_start: of the command, its imports included)
    from_start: bool = False
    loops: list = field(default_factory=list)  # closed-loop runs (one per verification seed), if any
    files: list[Path] = field(default_factory=list)  # pictures and pages written (--render, --report)
    execution: str = DROP  # what executes the plan: "drop" or "arm" (the planner plans what it can execute)

    @property
    def verified(self) -> bool | None:
        return all(v.success for v in self.verifications) if self.verifications else None

    @property
    def optimal(self) -> bool | None:
        """With ``against_sim``: whether the measured value is within tolerance of the simulator's optimum."""
        return None if self.against_sim is None else self.against_sim.get("optimal")

    def exit_code(self) -> int:
        if self.result.state is None:
            return 2
        failed = self.verified is False or self.result.up_valid is False or self.optimal is False
        return 1 if failed else 0

    def to_dict(self) -> dict:
        r, obj = self.result, self.task.goal.objective
        s = r.state
        predicted = None
        if s is not None:
            value = obj.measure(s)  # (None: no objective; a plan's objective is always measurable on it)
            predicted = {"value": None if value is None else round(value, 4),
                         "height": round(s.height, 4), "risk": round(s.risk, 4),
                         "tops": [round(float(t), 4) for t in s.boxes[:, 5]]}
        verified = None
        if self.verifications:
            first = self.verifications[0]
            verified = {"success": bool(self.verified), "execution": first.execution,
                        "goal_met": all(v.goal_met for v in self.verifications),
                        "promise_kept": None if first.promise_kept is None
                        else all(v.promise_kept for v in self.verifications),
                        "measured": {"value": first.to_dict()["value"], "height": round(first.state.height, 4),
                                     "visible": first.visible},
                        "violated": first.violated, "constraints": first.constraints,
                        "steps": [st.to_dict() for st in first.steps],
                        "seeds": [{k: x for k, x in v.to_dict().items() if k != "steps"}
                                  for v in self.verifications]}
        out = {"spec": self.task.source, "task": self.task.name, "objective": obj.describe(),
               "constraints": [c.describe() for c in self.task.goal.constraints], "oracle": self.oracle,
               "status": r.status, "reason": r.reason, "plan": r.plan, "predicted": predicted, "verified": verified,
               "stats": r.stats.to_dict(), "seconds": round(self.seconds, 3)}
        if self.against_sim is not None:
            out["against_sim"] = self.against_sim
        if r.up_valid is not None:
            out["up"] = {"engine": "mogan-bfs", "valid": r.up_valid}
        if r.planner is not None:
            out["planner"] = r.planner
        if self.loops:
            out["closed_loop"] = [{"seed": run.verification.seed, **{k: v for k, v in run.to_dict().items()
                                                                     if k != "verification"}} for run in self.loops]
        return out


def gap(task: Task, measured: float | None, optimum: float | None) -> float | None:
    """How far a measured value falls short of the optimum (>= 0 is worse; target: the miss)."""
    obj = task.goal.objective
    if measured is None or optimum is None or obj.quantity is None:
        return None
    if obj.sense == "maximize":
        return optimum - measured
    if obj.sense == "minimize":
        return measured - optimum
    return abs(measured - obj.aim)


def solve(task: Task, oracle_kind: str = "learned", verify: bool = True, render: str | Path | None = None,
          graph: str | Path | None = None, against_sim: bool = False, via_up: bool = False,
          closed_loop: bool = False, report_dir: str | Path | None = None, planner: str = "auto",
          pddl_dir: str | Path | None = None, started: float | None = None, execution: str = DROP) -> Report:
    """Plan ``task`` with the learned (or ``"sim"``) oracle, verify the plan in PyBullet executed by
    ``execution`` (``"drop"``, or ``"arm"``: the UR10 picks and places from the depth camera, and the
    planner plans without the steps it cannot execute) and write
    what was asked for: ``render`` (top view there, side view beside it), ``graph`` (GraphML, the
    chosen plan marked), ``report_dir`` (an HTML page with its images), ``pddl_dir`` (the learned
    symbols' domain.pddl and problem.pddl); ``planner``: a name of :mod:`mogan_sym.planners`.
    Every output path is checked first (:func:`~mogan_sym.outputs.check_outputs`).
    ``Report.seconds`` counts from ``started`` (a ``time.perf_counter()``: a script's start, its
    imports included), else from the call."""
    t0 = time.perf_counter() if started is None else started
    if execution not in EXECUTIONS:
        raise ValueError(f"unknown execution {execution!r} (known: {', '.join(EXECUTIONS)})")
    check_outputs(render, graph, report_dir, pddl_dir)
    for out in (render, graph):  # where the user asked for files, make room before the work
        if out is not None:
            Path(out).parent.mkdir(parents=True, exist_ok=True)
    oracle = make_oracle(task, oracle_kind)
    try:
        report = _solve_with(task, oracle, oracle_kind, verify, render, graph, against_sim, via_up, closed_loop,
                             report_dir, planner, pddl_dir, execution)
    finally:  # the simulator's worker processes end with the solve, however it ends
        oracle.close()
    report.seconds, report.from_start = time.perf_counter() - t0, started is not None
    first = report.verifications[0] if report.verifications else None
    if render is not None and first is not None:
        from mogan_sym.reporting.pictures import write_render

        assert first.pictures is not None  # a render asks the verification for its pictures
        report.files += write_render(render, first.pictures, first_plan(report), first.state)
    if report_dir is not None:
        from mogan_sym.reporting.html import write_report

        report.files += write_report(report, report_dir)
    return report


def _solve_with(task: Task, oracle: Oracle, oracle_kind: str, verify: bool, render, graph, against_sim: bool,
                via_up: bool, closed_loop: bool, report_dir, planner: str, pddl_dir, execution: str = DROP) -> Report:
    """The plan, its files (PDDL, graph) and its verdicts under ``oracle`` (:func:`solve`)."""
    # the closed loop restricts its own re-plans' oracle: it gets the bare one
    planning = executable_oracle(oracle, task.inventory, task.objects, task.actions, execution)
    if via_up:
        from mogan_sym.up.engine import solve_with_up  # unified-planning loads only when asked

        result = solve_with_up(task, planning)
    else:
        result = plan(task, planning, planner)
    report_files = []
    if pddl_dir is not None:
        from mogan_sym.symbols.bilevel import checked_domain
        from mogan_sym.symbols.domain import write_pddl

        # a bilevel plan that proposed has already checked this task's proposals: its bans, not a second round of
        # Fast Downward; one that proposed nothing (beyond six objects) leaves the check to checked_domain
        banned = set(result.planner["banned"]) if result.planner is not None and result.planner["proposals"] else None
        report_files = write_pddl(checked_domain(task, planning, banned=banned), pddl_dir)
    report = Report(task, oracle.name, result, files=report_files, execution=execution)
    if graph is not None:
        nx.write_graphml(result.graph, str(graph))
        report.files.append(Path(graph))
    # closed loop with the simulator: the ceiling, its re-plans over the executed scene itself
    judge(report, verify, render is not None or report_dir is not None, against_sim,
          (SIM if oracle_kind == SIM else oracle) if closed_loop else None)
    return report


def first_plan(report: Report) -> State:
    """The plan the first verification executed (the closed loop's final plan, else the search's)."""
    plan = report.loops[0].final_plan if report.loops else report.result.state
    assert plan is not None  # a verification executed one
    return plan


def simulator_search(task: Task, execution: str = DROP) -> tuple[SearchResult, list[Verification]]:
    """The simulator oracle's own search on ``task`` (its budget; by arm, without the steps the arm
    cannot execute) and its plan executed by ``execution`` under every verification seed (none
    without a plan): the yardstick of ``--against-sim``."""
    oracle = executable_oracle(sim_oracle(task), task.inventory, task.objects, task.actions, execution)
    try:
        sim = plan(task, oracle)
    finally:
        oracle.close()
    runs = [] if sim.state is None else [execute(task, sim.state, seed, execution=execution)
                                         for seed in task.verify_seeds]
    return sim, runs


def judge(report: Report, verify: bool = True, pictures: bool = False, against_sim: bool = False,
          closed_loop: Oracle | str | None = None) -> Report:
    """Verify ``report``'s plan under every verification seed and, with ``against_sim``, compare
    it with the simulator oracle's own optimum (the verdicts ``goal_met``, ``promise_kept``,
    ``optimal``). With a ``closed_loop`` oracle each seed's execution re-plans with it after every
    placement from what the camera saw (:mod:`mogan_sym.closed_loop`). ``report.execution`` executes
    (drop or arm). Any plan can be judged: ``judge(Report(task, "mine", SearchResult(...)))``."""
    task, result, how = report.task, report.result, report.execution
    if result.state is not None and verify:
        for i, seed in enumerate(task.verify_seeds):
            if closed_loop is not None:
                run = run_closed_loop(task, closed_loop, seed, first=result.state, pictures=pictures and i == 0,
                                      execution=how)
                report.loops.append(run)
                report.verifications.append(run.verification)
            else:
                report.verifications.append(execute(task, result.state, seed, pictures=pictures and i == 0,
                                                    execution=how))
    if against_sim:
        sim, runs = simulator_search(task, how)
        opt = None if sim.state is None else task.goal.objective.measure(sim.state)
        # the simulator's optimum is one noise seed's: an optimum that does not hold under the
        # verification's seeds (a ball balanced on a pole's rod) is no yardstick for optimality
        holds = None if sim.state is None else all(v.goal_met for v in runs)
        measured = report.verifications[0].value if report.verifications else None
        g = gap(task, measured, opt)
        optimal = task.goal.objective.optimal(measured, opt) if holds is not False else None
        if task.goal.objective.quantity is None:  # no objective: any verified plan is as good as any other
            optimal = bool(report.verified) if report.verifications else None
        report.against_sim = {"status": sim.status, "optimum": None if opt is None else round(opt, 4),
                              "optimum_holds": holds, "gap": None if g is None else round(g, 4), "optimal": optimal,
                              "feasible": sim.state is not None, "plan": sim.plan,
                              "seconds": round(sim.stats.seconds, 3)}
    return report


def text(report: Report) -> str:
    """The human-readable report."""
    d = report.to_dict()
    lines = _head(report, d)
    if report.result.state is None:
        st = d["stats"]
        lines.append(f"no plan: {report.result.reason}")
        lines.append(f"  ({st['expanded']} states expanded, {st['generated']} children evaluated, {st['seconds']} s)")
    else:
        lines += _plan_lines(report, d)
        if report.verifications:
            lines += _verification_lines(report)
        if report.against_sim is not None:
            lines += _against_sim_lines(report)
    lines.append(f"total {report.seconds:.2f} s wall" + (" (from the command's start: loading the libraries and the "
                                                          "model included)" if report.from_start else ""))
    return "\n".join(lines)


def _unit(task: Task) -> str:
    return task.goal.objective.quantity.unit if task.goal.objective.quantity else ""


def _head(report: Report, d: dict) -> list[str]:
    t = report.task
    lines = [f"task {t.name} ({t.source}): {d['objective']}; {plural(len(t.objects), 'object')}, "
             f"{plural(len(t.actions), 'action')}; oracle {d['oracle']}"]
    return lines + [f"  constraint: {c}" for c in d["constraints"]]


def _plan_lines(report: Report, d: dict) -> list[str]:
    """The plan, step by step, and what it promises."""
    t, s, st = report.task, report.result.state, d["stats"]
    assert s is not None  # called only with a plan
    lines = [f"plan ({d['status']}; {st['expanded']} states expanded, {st['generated']} children evaluated, "
             f"{st['oracle_calls']} oracle calls, {st['seconds']} s):"]
    if report.result.up_valid is not None:
        lines.append("  via unified-planning: OneshotPlanner(name='mogan-bfs'); PlanValidator (replays the model's "
                     "effects): " + ("VALID" if report.result.up_valid else "INVALID " + report.result.reason))
    for j, step in enumerate(d["plan"]):
        lines.append(f"  {j + 1}. {step['object']:<10} {step['slot']}/{step['orientation']:<5} "
                     f"predicted top {number(s.boxes[j, 5])} m, p(collapse) {number(s.p_steps[j], 2)}")
    p = d["predicted"]
    lines.append(f"predicted: {t.goal.objective.describe()} -> "
                 + (f"{number(p['value'])} {_unit(t)}; " if p["value"] is not None else "")
                 + f"height {number(p['height'])} m, collapse risk {number(p['risk'], 2)}")
    return lines


def _verification_lines(report: Report) -> list[str]:
    """Each verification's verdict and constraints, then the first one's (or the closed loop's) steps."""
    unit, lines = _unit(report.task), []
    for v in report.verifications:
        verdict = "SUCCESS" if v.success else "FAILED (" + "; ".join(v.violated) + ")"
        val = (f"measured {number(v.value)} {unit} (predicted {number(v.predicted)}), "
               if v.value is not None and v.predicted is not None else "")
        kept = {None: "n/a", True: "yes", False: "NO"}[v.promise_kept]
        lines.append(f"verified in PyBullet (executed by {v.execution}, noise seed {v.seed}): {verdict}; goal met: "
                     f"{'yes' if v.goal_met else 'NO'}, promise kept: {kept}; {val}height "
                     f"{number(v.state.height)} m, {v.visible}/{len(v.state.names)} objects visible from the top")
        for c in v.constraints:
            val = "" if c["measured"] is None else (f", measured {c['measured'] + 0.0:g} "
                                                    f"(predicted {c['predicted'] + 0.0:g})")
            lines.append(f"  constraint {c['constraint']}: {'holds' if c['holds'] else 'FAILS'}{val}")
    first = report.verifications[0]
    lines += _arm_summary(first.steps)
    if report.loops:
        run = report.loops[0]
        lines.append(f"  closed loop (seed {run.verification.seed}): {run.replans} re-plans, "
                     f"{run.plan_changes} changed the plan")
        lines.append("  step object     action       top predicted / observed / measured (m)  p(col)  plan changed")
        for j, stp in enumerate(run.steps):
            seen = "hidden" if stp.observed_top is None else number(stp.observed_top)
            lines.append(f"  {j + 1:>4} {stp.object:<10} {stp.action:<12} {number(stp.predicted_top)} / {seen:>6} / "
                         f"{number(stp.measured_top)}                {number(stp.p_collapse, 2)}    "
                         f"{'yes' if stp.plan_changed else 'no'}")
            lines += _arm_failure(first.steps[j] if j < len(first.steps) else None)
        return lines
    lines.append("  step object     top pred/meas (m)  bottom pred/meas   max|E1 err|  p(col)  collapsed")
    for j, stp in enumerate(first.steps):
        lines.append(f"  {j + 1:>4} {stp.object:<10} {number(stp.predicted_top)} / {number(stp.measured_top)}      "
                     f"{number(stp.predicted_bottom)} / {number(stp.measured_bottom)}    {number(stp.e1_error)}        "
                     f"{number(stp.p_collapse, 2)}    {'yes' if stp.collapsed else 'no'}")
        lines += _arm_failure(stp)
    return lines


def _arm_summary(steps) -> list[str]:
    """By arm: how many pick-and-places placed their object, and what they cost."""
    arms = [s.arm for s in steps if s.arm is not None]
    if not arms:
        return []
    placed = sum(a["outcome"] == PLACED for a in arms)
    return [f"  by arm: {placed}/{plural(len(arms), 'pick-and-place')} placed; "
            f"{sum(a['seconds'] for a in arms):.1f} s wall (IK {sum(a['ik_seconds'] for a in arms):.2f} s, "
            f"motion planning {sum(a['path_seconds'] for a in arms):.2f} s)"]


def _arm_failure(step) -> list[str]:
    """A line under a step the arm did not place as commanded: its failure and where it stopped."""
    if step is None or step.arm is None or step.arm["outcome"] == PLACED:
        return []
    a = step.arm
    return [f"       by arm: {a['outcome'].upper()}" + (f" (in {a['phase']})" if a["phase"] else "")]


def _against_sim_lines(report: Report) -> list[str]:
    t, a = report.task, report.against_sim
    assert a is not None  # called only with a comparison
    if t.goal.objective.quantity is None:
        return [f"against the simulator's own search ({a['status']}, {a['seconds']} s): "
                f"{'a plan exists' if a['feasible'] else 'no plan found'} (no objective to compare)"]
    verdict = {None: "optimal: unknown", True: "optimal: yes", False: "optimal: NO"}[a["optimal"]]
    if a["optimum_holds"] is False:
        verdict += " (the simulator's optimum does not hold under the verification seeds)"
    return [f"against the simulator's own search ({a['status']}, {a['seconds']} s): optimum "
            f"{a['optimum']}, gap {a['gap']} (measured value short of the optimum); {verdict} "
            f"(tolerance {t.goal.objective.tolerance:g} {_unit(t)})"]
