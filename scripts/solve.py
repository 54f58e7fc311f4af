"""Solve a goal spec with the shipped model (or the simulator), verify the plan in PyBullet.

    python scripts/solve.py domains/bridge.yaml [--oracle learned|sim] [--seed N] [--json]
        [--render out.png] [--graph out.graphml] [--no-verify] [--up] [--against-sim] [--pddl DIR] [--planner search|bilevel]
        [--closed-loop] [--execute drop|arm]

Verification judges three things: the goal is met (no collapse, the constraints hold, a target is
hit within its tolerance), the promise is kept (the measured objective value is the predicted one
within the objective's tolerance: 1 cm for lengths, exact for counts, or the spec's `tolerance`)
and, with --against-sim, the plan is optimal (within tolerance of the simulator's own optimum).

Exit 0: a plan that verified (or was found, with --no-verify); 1: the plan failed verification
(goal not met, promise not kept, not optimal with --against-sim, or rejected by UP's validator);
2: bad input or no plan; 130: interrupted.
"""

from __future__ import annotations

import argparse
import json
import sys

from mogan_sym.cli import process_start, run_main
from mogan_sym.oracles.registry import ORACLES
from mogan_sym.planners import PLANNERS

SPEC = "solve.py"  # what an interrupt names: the spec, once the arguments are read


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 epilog=__doc__.split("\n\n", 2)[2], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("spec", help="a goal spec (YAML), e.g. domains/bridge.yaml")
    ap.add_argument("--plugin", action="append", default=[], metavar="FILE.py|MODULE",
                    help="load user goal types (quantities, constraints) first; repeatable")
    ap.add_argument("--oracle", choices=sorted(ORACLES), default="learned", help="the spec's learned model, or the simulator (ground truth, slow)")
    ap.add_argument("--seed", type=int, default=None, help="the search's seed (default: the spec's)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--render", metavar="PNG", help="write the built compound: the top camera's view at PNG and a "
                                                    "labelled side view beside it (PNG stem + _side)")
    ap.add_argument("--graph", metavar="GRAPHML", help="write the search graph (attribute chosen marks the plan)")
    ap.add_argument("--report", metavar="DIR", help="write DIR/index.html: spec, plan, side view per step, verdicts, "
                                                    "the search's best branches")
    ap.add_argument("--no-verify", action="store_true", help='plan only; do not execute the plan in PyBullet')
    ap.add_argument("--up", action="store_true", help="solve through unified-planning's OneshotPlanner")
    ap.add_argument("--against-sim", action="store_true", help="also solve with the simulator oracle; report the gap")
    ap.add_argument("--pddl", metavar="DIR", help="write DIR/domain.pddl and DIR/problem.pddl: the symbols learned from "
                                                  "the model as a deterministic PDDL task (STRIPS, action costs), without the "
                                                  "operators the full model refuted on this task's proposals")
    ap.add_argument("--planner", choices=sorted(PLANNERS), default="auto",
                    help="search: best-first branch-and-bound over the oracle; bilevel: Fast Downward proposes over "
                         "the learned symbols, the model checks, the search refines (and is the fallback; beyond six "
                         "objects the search dives and the hill climb refines); auto "
                         "(default): the search, or bilevel for tasks of more than Settings.bilevel_above objects")
    ap.add_argument("--closed-loop", action="store_true",
                    help="execute one placement at a time, look with the depth camera, re-plan the rest")
    ap.add_argument("--execute", choices=("drop", "arm"), default="drop",  # mogan_sym.executor.EXECUTIONS (no PyBullet yet)
                    help="drop (default): each object released 15 cm over the compound; arm: a UR10 picks and places "
                         "it from the depth camera (the plan then has no upside-down cups or poles: no regrasp)")
    args = ap.parse_args()
    global SPEC
    SPEC = args.spec

    from mogan_sym.outputs import check_outputs

    check_outputs(render=args.render, graph=args.graph, report_dir=args.report, pddl_dir=args.pddl)
    from mogan_sym.planning.plugins import load_plugin
    from mogan_sym.planning.spec import load_spec  # no torch, PyG or PyBullet: a spec error is fast

    for ref in args.plugin:
        load_plugin(ref, "--plugin", ref)
    task = load_spec(args.spec)
    if args.seed is not None:
        task = task.with_seed(args.seed)
    from mogan_sym.learning.coverage import coverage_warning  # no torch: the warning comes before the model loads

    if args.oracle == "learned" and (warning := coverage_warning(task)):
        print(warning, file=sys.stderr)
    if args.render and args.no_verify:
        print("note: --render shows the compound the verification builds; with --no-verify nothing is built",
              file=sys.stderr)
    print(f"{task.source}: loading the model and the simulator (torch, PyG, PyBullet) ...", file=sys.stderr, flush=True)
    from mogan_sym.solve import solve, text
    report = solve(task, args.oracle, verify=not args.no_verify, render=args.render, graph=args.graph,
                   against_sim=args.against_sim, via_up=args.up, closed_loop=args.closed_loop, report_dir=args.report,
                   planner=args.planner, pddl_dir=args.pddl, started=process_start(), execution=args.execute)
    for path in report.files:
        print(f"wrote {path}", file=sys.stderr)
    if args.json:
        print(json.dumps(report.to_dict()))
    else:
        print(text(report))
    if report.result.state is None and not args.json:
        print(f"error: {task.source}: no plan: {report.result.reason}", file=sys.stderr)
    return report.exit_code()


if __name__ == "__main__":
    run_main(main, "the search or verification was stopped; no plan was reported", where=lambda: SPEC)
