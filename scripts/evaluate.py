#!/usr/bin/env python
"""Evaluate the shipped models, judged in simulation.

    python scripts/evaluate.py prediction [--test data/test] [--json] [--plot results/prediction.png]
        [--against LEARNED]
    python scripts/evaluate.py plans [--protocol robust|one-draw] [--tier paper|large|novel] [--models mogan,mds]
        [--seed S[,S...]] [--draws 8] [--closed-loop] [--json]
    python scripts/evaluate.py bridge [--protocol robust|one-draw] [--sets N] [--bridge-models mogan,mogaan,moffan]
        [--closed-loop] [--json]
    python scripts/evaluate.py realworld [--protocol robust|one-draw] [--configs 5] [--seed S] [--json]
    python scripts/evaluate.py all [--quick]          # -> docs/results.md with its plots

``--execute arm`` (plans, bridge; realworld always): the plans are executed by the UR10 arm from the
depth camera instead of the drop (the robust protocol's enumeration stays the drop's); the planners
plan without the placements the arm cannot execute, and every arm step's outcome is counted.

``prediction``: error per tower size on the fixed test sets (paper Table IV; collect them once
with scripts/collect_testset.py) beside the data's floor, then the worst (object below, object
placed) kind pairs and the error by depth below the top. ``plans``: plan success per task and
size (paper Table III) with a random-plan row. ``bridge``: the ablation (paper Table V).
``realworld``: the paper's real-world protocol in simulation (shortest and tallest, 5 sets of each
size 2-4, planned by MOGAN from the depth image, executed by the arm; the paper's UR10: 28/30),
with the same plans dropped beside (a paired test) and the one-draw figure.

Two protocols judge the same tasks and plans. ``robust`` (the default): every order of a set
executed under the same ``--draws`` fresh-scene noise draws as the plans; a plan succeeds when it
meets the goal in at least half of them with its median within tolerance of the best such median
(tasks no order meets in half the draws have no reference and are counted apart). ``one-draw``:
the paper-continuity protocol, a plan executed under one noise seed against the best three-draw
median. Every total carries its Wilson 95 % interval; every pair of models gets an exact McNemar
test on the same tasks; ``--seed 11,12`` pools seeds (tasks paired within each seed).

Tiers (``--tier``): ``paper`` (sizes 2-5, 10 sets), ``large`` (sizes 6-8, 10 sets, a best-found
reference), ``novel`` (sizes 2-4, 10 sets, each object replaced with probability 1/2, at least one a set,
by one of its kind's family outside the inventory's sizes, defined in every task's spec; evaluation.tiers).
``--closed-loop`` executes each learned model's plan one placement at a time,
observing the compound with the depth camera and re-planning the rest. A model name
``NAME-single`` is the first member of NAME's ensemble alone; ``sim`` plans with the simulator
oracle (seeded by the protocol, never by the verification's draws; closed loop: re-planning over
the executed scene itself); ``optimum`` is no planner but the one-draw enumeration's best robust
order, executed like every plan. ``plans`` also writes every plan's outcome to <out>/plan_tasks.json.
``all`` runs everything into docs/results.md; ``--quick`` (a fixed seed, 54 tasks at sizes 2-4 under
the robust protocol with 4 draws, one bridge per model) exits 1 if MOGAN's plan success is below the gate
(evaluation.suite.QUICK) or not ahead of random orders.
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


def arm_line(r: dict, a: argparse.Namespace) -> None:
    """With --execute arm, every arm step's outcome (placed, or its failure class; on stderr with --json)."""
    arm = r["execution"].get("arm")
    if arm is not None:
        print(f"executed by arm: {sum(arm.values())} pick-and-places: " + ", ".join(f"{k} {v}" for k, v in arm.items()),
              file=sys.stderr if a.json else sys.stdout)


def seed_list(text: str) -> list[int]:
    """``"11,12"`` -> [11, 12] (argparse type for --seed)."""
    return [int(t) for t in text.split(",") if t.strip()]


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["prediction", "plans", "bridge", "realworld", "all"],
                    help="prediction error, plan success, the bridge ablation, the real-world protocol by arm, or "
                         "all of them into docs/results.md")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--plot", default=None, help="where to write the plot (default <out>/<what>.png)")
    ap.add_argument("--protocol", choices=("robust", "one-draw"), default="robust",
                    help="plans/bridge: judged on --draws fresh noise draws against the best majority median "
                         "(robust), or on one draw against the best three-draw median (one-draw, the paper's)")
    ap.add_argument("--draws", type=int, default=8, help="robust protocol: noise draws per plan (default 8)")
    ap.add_argument("--tier", choices=("paper", "large", "novel"), default="paper",
                    help="plans: sizes 2-5 enumerated (paper), sizes 6-8 with a best-found reference (large), or "
                         "sizes 2-4 enumerated with objects drawn outside the inventory's sizes mixed in (novel)")
    ap.add_argument("--models", default="mogan,mds", help='comma-separated models to plan with (plans; sim: the simulator oracle; optimum: the '
                         "enumerated best order itself)")
    ap.add_argument("--sizes", type=size_range, default=None, help="compound sizes, e.g. 2-5 (default: the tier's)")
    ap.add_argument("--configs", type=int, default=None, help="object sets per size (default: the tier's, 10)")
    ap.add_argument("--seed", type=seed_list, default=None, help="the protocol's seed (object sets, spawn places, "
                    "search noise); a list 11,12 runs each and pools them (default 0; all: 11,12, the report seeds)")
    ap.add_argument("--no-random", action="store_true", help="leave out the random-plan row")
    ap.add_argument("--quick", action="store_true", help="CI's small run; exit 1 below its threshold or not ahead of random orders")
    ap.add_argument("--against", default=None, metavar="LEARNED",
                    help="prediction: score the models of another learned/ folder (e.g. an earlier version's) on the "
                         "same test set, and set each size's E1 against theirs: its 95 %% interval and the paired "
                         "difference")
    ap.add_argument("--out", default="results", help='folder for JSON, plots and plan_tasks.json (all: docs/)')
    ap.add_argument("--cache", default="data/cache/draws",
                    help="robust protocol: a folder keeping each set's executions under each draw (they do not "
                         "depend on the model); 'none' keeps nothing")
    ap.add_argument("--test", default="data/test", help="the fixed test sets (scripts/collect_testset.py)")
    ap.add_argument("--closed-loop", action="store_true",
                    help="plans/bridge: execute each learned model's plan closed loop (observe, re-plan after "
                         "every placement); same layout as open loop")
    ap.add_argument("--execute", choices=("drop", "arm"), default="drop",
                    help="plans/bridge: execute the plans by drop (the default) or by the UR10 arm from the depth "
                         "camera (realworld: always by arm)")
    ap.add_argument("--planner", choices=sorted(PLANNERS), default="search",
                    help="plans: the planner (bilevel: Fast Downward over the learned symbols, checked and refined)")
    ap.add_argument("--sets", type=int, default=None,
                    help="bridge: how many bridge tasks (default 30 under the robust protocol, 10 under one-draw)")
    ap.add_argument("--bridge-models", default="mogan,mogaan,moffan",
                    help="bridge: the models compared (random: random orders and actions; sim: the simulator "
                         "oracle's own plans, 300 s a search)")
    ap.add_argument("--improve-expansions", type=int, default=None,
                    help="bridge: how many more states each search expands once it has a plan (default 13000; "
                         "the protocol's budget does not depend on the machine)")
    ap.add_argument("--budget", type=float, default=None,
                    help="bridge: instead, seconds each search goes on improving a plan once it has one")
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
    if a.draws < 1:
        ap.error(f"--draws: {a.draws} must be at least 1")
    use_backend(a)
    if a.what != "all":
        a.seed = a.seed or [0]
    from mogan_sym.evaluation import suite as ev
    from mogan_sym.evaluation.bridge_runs import BridgeRun, run_bridges
    from mogan_sym.evaluation.plan_report import (
        bridge_text,
        by_drawn,
        drawn_text,
        paired_text,
        plan_text,
        plot_plans,
        robust_text,
    )
    from mogan_sym.evaluation.plan_runs import PlanRun, json_results, pooled, run_plans
    from mogan_sym.evaluation.prediction_report import plot_tables
    from mogan_sym.evaluation.tiers import BRIDGE_SETS, TIERS

    out = Path(a.out)
    cache = None if a.cache == "none" else Path(a.cache)
    if a.what == "prediction":
        if a.against is not None:  # before minutes of scoring: the folder must hold an autoencoder
            from mogan_sym.models.checkpoint import load_autoencoder

            load_autoencoder(Path(a.against) / "autoencoder" / "model.pt")
        details = ev.prediction_details(test=a.test)
        result = ev.prediction(details=details)
        was = None if a.against is None else ev.against(details, ev.prediction_details(Path(a.against), a.test,
                                                                                      missing_ok=True))
        if a.json:
            from mogan_sym.learning.novel import novel_tables  # the test set's novel part; null where not collected

            tables = ev.keyed(result)
            extra = {} if was is None else {"against": ev.keyed(was)}
            print(json.dumps({**tables["linear"], "bridge": tables["bridge"],
                              "calibration": ev.calibration_json(details), "novel": novel_tables(test=a.test),
                              **extra}))
        else:
            print(ev.prediction_text(details))
            if was is not None:
                print("\n" + ev.against_text(was, Path(a.against)))
        plot_tables(a.plot or out / "prediction.png", result)
        return 0
    if a.what == "plans":
        tier = TIERS[a.tier]
        models = tuple(m for m in a.models.split(",") if m) + (() if a.no_random else ("random",))
        runs = [run_plans(PlanRun(models, tuple(a.sizes or tier.sizes), a.configs or tier.configs, seed,
                                  protocol=a.protocol, draws=a.draws, exhaustive=tier.exhaustive,
                                  closed_loop=a.closed_loop, planner=a.planner, max_plan_risk=a.max_plan_risk,
                                  confidence=a.confidence, cache=cache, execution=a.execute,
                                  novel_share=tier.novel_share))
                for seed in a.seed]
        r = runs[0] if len(runs) == 1 else pooled(runs)
        plot_plans(a.plot or out / "plans.png", r["results"])
        out.mkdir(parents=True, exist_ok=True)  # every plan's outcome, for comparing models task by task
        (out / "plan_tasks.json").write_text(json.dumps(r["plans"]))
        loop_line(r, a)
        arm_line(r, a)
        if a.json:
            print(json.dumps(json_results(r)))
        else:
            loop = (" (closed loop)" if a.closed_loop else "") + (" by arm" if a.execute == "arm" else "")
            seeds = ",".join(map(str, a.seed))
            what = (f"robust protocol, {r['draws']} draws" if a.protocol == "robust" else "one-draw protocol")
            print(plan_text(r["results"], f"Plan success (paper Table III layout), {what}, tier {tier.name}, "
                                          f"seed {seeds}, judged in PyBullet{loop}", paper=not tier.novel_share))
            print(paired_text(r["stats"]))
            if a.protocol == "one-draw":
                print(robust_text(r["results"]))
            if drawn := by_drawn(r["plans"]):
                print(drawn_text(drawn))
        return 0
    if a.what == "bridge":
        sets = a.sets or BRIDGE_SETS[a.protocol]
        runs = [run_bridges(BridgeRun(tuple(m for m in a.bridge_models.split(",") if m), sets, seed,
                                      protocol=a.protocol, draws=a.draws, closed_loop=a.closed_loop,
                                      budget_seconds=a.budget, improve_expansions=a.improve_expansions,
                                      constraint_doubt=a.constraint_doubt, execution=a.execute))
                for seed in a.seed]
        r = runs[0] if len(runs) == 1 else pooled_bridges(runs)
        loop_line(r, a)
        arm_line(r, a)
        if a.json:
            print(json.dumps(json_results(r)))
        else:
            print(bridge_text(r["results"], r["stats"]) + (" (closed loop)" if a.closed_loop else ""))
            print(paired_text(r["stats"]))
        return 0
    if a.what == "realworld":
        from mogan_sym.evaluation.realworld import RealWorldRun, realworld_text, run_realworld
        from mogan_sym.evaluation.realworld import json_results as realworld_json

        runs = [run_realworld(RealWorldRun("mogan", tuple(a.sizes or (2, 3, 4)), a.configs or 5, seed,
                                           protocol=a.protocol, draws=a.draws, cache=cache)) for seed in a.seed]
        out.mkdir(parents=True, exist_ok=True)  # every task's outcome, by arm and dropped, with its arm steps
        (out / "realworld_tasks.json").write_text(json.dumps([p for r in runs for p in r["plans"]]))
        for r in runs:
            print(json.dumps(realworld_json(r)) if a.json else realworld_text(r))
        return 0
    seeds = tuple(a.seed or (11, 12))
    numbers = ev.report(Path("docs") if a.out == "results" and not a.quick else out, quick=a.quick, seeds=seeds,
                        cache=cache, draws=a.draws)
    rate, chance = numbers["mogan_success"], numbers["random_success"]
    print(f"wrote {numbers['path']}: MOGAN plan success {rate:.1%}, random orders {chance:.1%} "
          f"({numbers['seconds']} s)")
    if a.quick and rate < ev.QUICK["threshold"]:
        print(f"error: MOGAN plan success {rate:.1%} is below {ev.QUICK['threshold']:.0%}", flush=True)
        return 1
    if a.quick and rate <= chance:
        print(f"error: MOGAN plan success {rate:.1%} is not ahead of random orders ({chance:.1%})", flush=True)
        return 1
    return 0


def pooled_bridges(runs: list[dict]) -> dict:
    """Several seeds' bridge runs as one (cells summed, plans joined, statistics anew)."""
    from mogan_sym.evaluation.executions import merged_execution
    from mogan_sym.evaluation.plan_runs import statistics

    results: dict = {}
    for r in runs:
        for m, c in r["results"].items():
            into = results.setdefault(m, {})
            for k, v in c.items():
                into[k] = into.get(k, 0) + v
    plans = [p for r in runs for p in r["plans"]]
    return {**runs[0], "seed": [r["seed"] for r in runs], "results": results, "plans": plans,
            "stats": statistics(plans, list(results)),
            "execution": merged_execution([r["execution"] for r in runs])}


if __name__ == "__main__":
    run_main(main)
