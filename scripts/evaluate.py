#!/usr/bin/env python
"""Evaluate the shipped models, judged in simulation.

    python scripts/evaluate.py prediction [--test data/test] [--json] [--plot results/prediction.png]
    python scripts/evaluate.py plans [--models mogan,mds] [--sizes 2-5] [--configs 10] [--seed S] [--json]
        [--closed-loop]
    python scripts/evaluate.py bridge [--json] [--closed-loop] [--bridge-models mogan,mogaan,moffan]
    python scripts/evaluate.py all [--quick]          # -> results/REPORT.md

``prediction``: error per tower size on the fixed test sets (paper Table IV; collect them once
with scripts/collect_testset.py) beside the data's floor, then the worst (object below, object
placed) kind pairs and the error by depth below the top. ``plans``: plan success per task and
size (paper Table III) with a random-plan row. ``bridge``: the ablation (paper Table V).
``--closed-loop`` executes each learned model's plan one placement at a time, observing the
compound with the depth camera and re-planning the rest (same tables, cell by cell comparable).
A model name ``NAME-single`` is the first member of NAME's ensemble alone; ``sim`` plans with the
simulator oracle (seeded by the protocol, not by the verification seeds; closed loop:
re-planning over the executed scene itself); ``optimum`` is no planner but the enumeration's own
best robust order, executed like every plan: what the protocol lets an open-loop plan reach.
Cells split failures into ``goal_not_met`` and ``short_of_optimum``; ``plans`` also writes every
plan's outcome to <out>/plan_tasks.json (model, task, size, set, success, goal met, value, optimum).
``all`` runs everything into results/REPORT.md; ``--quick`` (fixed seed, 54 tasks at sizes
2-4, 3 bridges) exits 1 if MOGAN's plan success is below the gate (evaluation.QUICK) or not
ahead of random orders.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from mogan_sym.cli import EXIT_CODES, add_backend_args, run_main, size_range, use_backend
from mogan_sym.planners import PLANNERS


def loop_line(r: dict, a: argparse.Namespace) -> None:
    """With --closed-loop, how often it re-planned (on stderr with --json: the table's layout stays the open loop's)."""
    if a.closed_loop:
        e = r["execution"]
        print(f"closed loop: {e['runs']} runs, {e['replans']} re-plans, {e['plan_changes']} changed the plan",
              file=sys.stderr if a.json else sys.stdout)


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["prediction", "plans", "bridge", "all"], help='prediction error, plan success, the bridge ablation, or all of them with REPORT.md')
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--plot", default=None, help="where to write the plot (default results/<what>.png)")
    ap.add_argument("--models", default="mogan,mds", help='comma-separated models to plan with (plans; sim: the simulator oracle; optimum: the '
                         "enumerated best order itself)")
    ap.add_argument("--sizes", type=size_range, default=[2, 3, 4, 5], help='compound sizes, e.g. 2-5')
    ap.add_argument("--configs", type=int, default=10, help="object sets per size")
    ap.add_argument("--seed", type=int, default=0, help="the protocol's seed (object sets, spawn places, noise)")
    ap.add_argument("--no-random", action="store_true", help="leave out the random-plan row")
    ap.add_argument("--quick", action="store_true", help="CI's small run; exit 1 below its threshold or not ahead of random orders")
    ap.add_argument("--out", default="results", help='folder for JSON, REPORT.md and plots')
    ap.add_argument("--test", default="data/test", help="the fixed test sets (scripts/collect_testset.py)")
    ap.add_argument("--closed-loop", action="store_true",
                    help="plans/bridge: execute each learned model's plan closed loop (observe, re-plan after "
                         "every placement); same layout as open loop")
    ap.add_argument("--planner", choices=sorted(PLANNERS), default="search",
                    help="plans: the planner (bilevel: Fast Downward over the learned symbols, checked and refined)")
    ap.add_argument("--bridge-models", default="mogan,mogaan,moffan",
                    help="bridge: the models compared (sim: the simulator oracle's own plans, 300 s a search)")
    ap.add_argument("--improve-expansions", type=int, default=None,
                    help="bridge: how many more states each search expands once it has a plan (default 13000; "
                         "the protocol's budget does not depend on the machine)")
    ap.add_argument("--budget", type=float, default=None,
                    help="bridge: instead, seconds each search goes on improving a plan once it has one (the "
                         "protocol until 2026-12-15: 10)")
    ap.add_argument("--constraint-doubt", action="store_true",
                    help="bridge: the specs' constraint_doubt (a plan's risk counts the chance that its legs "
                         "come out uneven under the model's spread)")
    ap.add_argument("--max-plan-risk", type=float, default=None,
                    help="plans: the planner's plan-risk limit in every task (default: the spec default)")
    ap.add_argument("--confidence", type=float, default=None,
                    help="plans: every objective's confidence, 0.5 <= C < 1 (the planner optimises the value's "
                         "C one-sided bound under the model's spread; default: the spec default, the mean)")
    add_backend_args(ap)
    a = ap.parse_args()
    if a.confidence is not None and not 0.5 <= a.confidence < 1:
        ap.error(f"--confidence: {a.confidence:g} is not in [0.5, 1)")
    use_backend(a)
    from mogan_sym.evaluation import suite as ev
    from mogan_sym.evaluation.plan_report import bridge_text, plan_text, plot_plans, robust_text
    from mogan_sym.evaluation.plan_runs import run_bridges, run_plans
    from mogan_sym.evaluation.prediction_report import plot_tables

    out = Path(a.out)
    if a.what == "prediction":
        details = ev.prediction_details(test=a.test)
        result = ev.prediction(details=details)
        if a.json:
            tables = ev.keyed(result)
            print(json.dumps({**tables["linear"], "bridge": tables["bridge"],
                              "calibration": ev.calibration_json(details)}))
        else:
            print(ev.prediction_text(details))
        plot_tables(a.plot or out / "prediction.png", result)
        return 0
    if a.what == "plans":
        models = [m for m in a.models.split(",") if m] + ([] if a.no_random else ["random"])
        r = run_plans(models, a.sizes, a.configs, a.seed, closed_loop=a.closed_loop, max_plan_risk=a.max_plan_risk,
                      planner=a.planner, confidence=a.confidence)
        plot_plans(a.plot or out / "plans.png", r["results"])
        out.mkdir(parents=True, exist_ok=True)  # every plan's outcome, for comparing models task by task
        (out / "plan_tasks.json").write_text(json.dumps(r["plans"]))
        loop_line(r, a)
        if a.json:
            print(json.dumps(r["results"]))
        else:
            loop = " (closed loop)" if a.closed_loop else ""
            print(plan_text(r["results"], f"Plan success (paper Table III layout), judged in PyBullet{loop}"))
            print(robust_text(r["results"]))
        return 0
    if a.what == "bridge":
        r = run_bridges([m for m in a.bridge_models.split(",") if m], 10, a.seed, closed_loop=a.closed_loop,
                        budget_seconds=a.budget, improve_expansions=a.improve_expansions,
                        constraint_doubt=a.constraint_doubt)
        loop_line(r, a)
        if a.json:
            print(json.dumps({m: {k: v for k, v in c.items() if k != "seconds"} for m, c in r["results"].items()}))
        else:
            print(bridge_text(r["results"]) + (" (closed loop)" if a.closed_loop else ""))
        return 0
    numbers = ev.report(out, quick=a.quick, seed=a.seed, configs=a.configs)
    rate, chance = numbers["mogan_success"], numbers["random_success"]
    print(f"wrote {out / 'REPORT.md'}: MOGAN plan success {rate:.1%}, random orders {chance:.1%} "
          f"({numbers['seconds']} s)")
    if a.quick and rate < ev.QUICK["threshold"]:
        print(f"error: MOGAN plan success {rate:.1%} is below {ev.QUICK['threshold']:.0%}", flush=True)
        return 1
    if a.quick and rate <= chance:
        print(f"error: MOGAN plan success {rate:.1%} is not ahead of random orders ({chance:.1%})", flush=True)
        return 1
    return 0


if __name__ == "__main__":
    run_main(main)
