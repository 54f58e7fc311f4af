"""The same plans executed by drop and by arm: how many of the drop's successes the arm keeps, why
each arm failure failed, and whether the arm's releases move the model's effects (its E1 drift).

The paper protocol's sets and tasks (:mod:`~mogan_sym.evaluation.plan_protocol`) are planned once by
each model (by arm: without the steps the arm cannot execute). Each distinct plan is then executed

* by drop under noise seed A (the one-draw protocol's verification seed) and under seed B (the drop's
  own noise: the same plan, another draw),
* by arm under seed A: the same release noise as the drop's (``Scene.place_by_arm`` draws it from the
  same generator), the release over the plan's predicted top, everything seen through the depth camera.

Judged as the one-draw protocol judges (against the best three-draw median of the set). The ratio is
the arm's successes over the drop's on the same plans under the same draw; each task the drop
solved and the arm did not is classified by the arm's record of the step that failed (no IK, no
path, grasp slipped, dropped in transit, arm touched the compound, object off the slot, ...) or, where
every step was placed, by what the judge saw (a collapse after the release, short of the optimum).

Drift: over the placements that stood in every execution, the model's E1 error (|predicted -
measured|, dm, the paper's unit) on the arm's placements beside the drop's, and the arm's placements
against the drop's (A) beside the drop's own noise (B against A); outcomes (goal met or not) that
change from drop A to arm A beside those that change from drop A to drop B.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mogan_sym.evaluation.executions import Job, Runs, arm_outcomes, run_jobs
from mogan_sym.evaluation.plan_protocol import VERIFY_SEEDS, sample_sets
from mogan_sym.evaluation.plan_runs import ONE_DRAW, Planned, PlanRun, count_one_draw, plan_all, statistics
from mogan_sym.evaluation.stats import mcnemar, wilson
from mogan_sym.executor import ARM
from mogan_sym.planning.state import State
from mogan_sym.world.pick_place import PLACED

SEED_A, SEED_B = VERIFY_SEEDS[0], VERIFY_SEEDS[1]
DM = 10.0  # metres -> decimetres (E1 in the paper's unit)
FLIP = 0.01  # m: an object top this far from the drop's (the protocol's tolerance) is another outcome


@dataclass(frozen=True)
class ArmVsDrop:
    """What to compare: ``models`` planning the paper protocol's ``configs`` sets of each of ``sizes``
    at ``seed`` (the report seeds 11 and 12 are for the report only)."""

    models: tuple[str, ...] = ("mogan",)
    sizes: tuple[int, ...] = (2, 3, 4, 5)
    configs: int = 10
    seed: int = 0
    budget_seconds: float = 30.0
    workers: int = 2
    cache: Path | None = None


def _distinct(planned: list[Planned]) -> tuple[list[Planned], dict[int, int]]:
    """The distinct plans (one per set and steps) and, per planned index, its distinct one's."""
    first: dict[tuple, int] = {}
    of: dict[int, int] = {}
    out: list[Planned] = []
    for i, p in enumerate(planned):
        if p.steps is None:
            continue
        key = (p.obj_set.size, p.obj_set.index, p.steps)
        if key not in first:
            first[key] = len(out)
            out.append(p)
        of[i] = first[key]
    return out, of


def _execute(distinct: list[Planned], run: ArmVsDrop) -> tuple[list[Runs], list[Runs], float]:
    """Each distinct plan dropped under seeds A and B and executed by arm under A (with the wall seconds
    the arm's jobs took on ``run.workers`` processes)."""
    drops = [Job(p.spec, p.found_steps(), (SEED_A, SEED_B)) for p in distinct]
    arms = [Job(p.spec, p.found_steps(), (SEED_A,), None, run.budget_seconds, ARM, p.boxes) for p in distinct]
    bar = tqdm(total=len(drops), desc="drop, seeds A and B", unit="plan")
    dropped = run_jobs(drops, run.workers, bar)
    bar.close()
    bar = tqdm(total=len(arms), desc="arm, seed A", unit="plan")
    t0 = time.perf_counter()
    armed = run_jobs(arms, run.workers, bar)
    bar.close()
    return dropped, armed, time.perf_counter() - t0


def run_arm_vs_drop(run: ArmVsDrop) -> dict:
    """The comparison of ``run`` (see the module): results per execution (one-draw cells), the
    ratio, the classified arm failures, the drift, the cost."""
    t0 = time.perf_counter()
    bar = tqdm(total=len(run.sizes) * run.configs, desc="enumerate sets in simulation", unit="set")
    sets = sample_sets(run.sizes, run.configs, run.seed, run.workers, bar, run.cache)
    bar.close()
    prun = PlanRun(run.models, run.sizes, run.configs, run.seed, protocol=ONE_DRAW, budget_seconds=run.budget_seconds,
                   workers=run.workers, execution=ARM)
    planned = plan_all(sets, prun)
    t_plan = time.perf_counter() - t0
    distinct, of = _distinct(planned)
    dropped, armed, arm_wall = _execute(distinct, run)
    # rows: each model by drop (seed A) and by arm (seed A)
    rows = [f"{m}-drop" for m in run.models] + [f"{m}-arm" for m in run.models]
    items: list[Planned] = []
    states: dict[int, tuple] = {}
    arm_of: dict[int, Runs] = {}
    for how in ("drop", "arm"):
        for i, p in enumerate(planned):
            k = len(items)
            items.append(replace(p, model=f"{p.model}-{how}"))
            if i in of:
                r = dropped[of[i]] if how == "drop" else armed[of[i]]
                states[k] = r.states[:1]
                if how == "arm":
                    arm_of[k] = r
    results, plans = count_one_draw(items, states, replace(prun, models=tuple(rows)), None, arm_of)
    n = len(planned)
    out = {"seed": run.seed, "seeds": {"A": SEED_A, "B": SEED_B}, "plans_planned": n, "plans_distinct": len(distinct),
           "results": {m: {t: {str(k): v for k, v in sorted(c.items())} for t, c in per.items()}
                       for m, per in results.items()},
           "stats": statistics(plans, rows)}
    out["ratio"] = {m: _ratio(plans, m) for m in run.models}
    out["failures"] = {m: _failures(plans, m, planned, armed, of) for m in run.models}
    out["arm"] = arm_outcomes(armed)
    out["drift"] = drift(distinct, dropped, armed)
    out["cost"] = cost(armed, arm_wall, run.workers)
    out["seconds"] = {"sets_and_plan": round(t_plan, 1), "execute": round(time.perf_counter() - t0 - t_plan, 1)}
    out["plans"] = plans
    return out


def _ratio(plans: list[dict], m: str) -> dict:
    """The arm's successes over the drop's on the same plans and draw, with the paired test."""
    drop = {_key(p): bool(p["success"]) for p in plans if p["model"] == f"{m}-drop"}
    arm = {_key(p): bool(p["success"]) for p in plans if p["model"] == f"{m}-arm"}
    d, a = sum(drop.values()), sum(arm.values())
    return {"drop": d, "arm": a, "tasks": len(drop), "ratio": round(a / d, 4) if d else None,
            "drop_interval": wilson(d, len(drop)).to_dict(), "arm_interval": wilson(a, len(arm)).to_dict(),
            "mcnemar": mcnemar(f"{m}-arm", f"{m}-drop", arm, drop).to_dict()}


def _key(p: dict) -> tuple:
    return p["size"], p["set"], p["task"]


def _failures(plans: list[dict], m: str, planned, armed, of) -> dict:
    """Every task the drop solved and the arm did not, and every one the arm solved and the drop did
    not, each named by the arm's failing step or by what the judge saw."""
    rows = {(_key(p), p["model"]): p for p in plans}
    lost: dict[str, int] = {}
    gained = 0
    examples: list[dict] = []
    for p in plans:
        if p["model"] != f"{m}-drop":
            continue
        arm = rows[(_key(p), f"{m}-arm")]
        if p["success"] and not arm["success"]:
            why = _why(arm)
            lost[why] = lost.get(why, 0) + 1
            if len(examples) < 20:
                examples.append({"size": p["size"], "set": p["set"], "task": p["task"], "plan": p["plan"],
                                 "why": why, "arm_steps": (arm.get("arm") or [[]])[0],
                                 "value_arm": arm["value"], "value_drop": p["value"], "optimum": p["optimum"]})
        elif arm["success"] and not p["success"]:
            gained += 1
    return {"lost": lost, "lost_total": sum(lost.values()), "gained": gained, "examples": examples}


def _why(row: dict) -> str:
    """Why a plan executed by arm failed: the first arm step that did not place its object, else the judge's."""
    for outcome in (row.get("arm") or [[]])[0]:
        if outcome not in (None, PLACED):
            return outcome
    if not row["goal_met"]:
        return "collapse after a placed release"
    return "short of the optimum"


def _e1_errors(plan: State, measured: State) -> list[float]:
    """|predicted - measured| E1 (dm), every component of every step after the first."""
    return [float(v) for j in range(1, measured.size) for v in np.abs(plan.e1[j] - measured.e1[j]).ravel() * DM]


def drift(distinct: list[Planned], dropped: list[Runs], armed: list[Runs]) -> dict:
    """The model's E1 on arm placements against drop placements of the same plans (see the module)."""
    model_arm, model_drop, model_drop_b, arm_vs_drop, b_vs_a = [], [], [], [], []
    top_arm, top_b = [], []
    changed_arm = changed_b = compared = flips_arm = flips_b = 0
    for p, d, a in zip(distinct, dropped, armed):
        if p.predicted is None:  # a fixed order: nothing predicted
            continue
        da, db, aa = d.states[0], d.states[1], a.states[0]
        complete = [s.size == p.predicted.size and not s.collapsed for s in (da, db, aa)]
        compared += 1
        changed_arm += complete[2] != complete[0]
        changed_b += complete[1] != complete[0]
        if not all(complete):
            continue
        flips_arm += bool(np.abs(aa.boxes[:, 5] - da.boxes[:, 5]).max() > FLIP)
        flips_b += bool(np.abs(db.boxes[:, 5] - da.boxes[:, 5]).max() > FLIP)
        model_drop += _e1_errors(p.predicted, da)
        model_drop_b += _e1_errors(p.predicted, db)
        model_arm += _e1_errors(p.predicted, aa)
        arm_vs_drop += _e1_errors(da, aa)
        b_vs_a += _e1_errors(da, db)
        top_arm += list(np.abs(aa.boxes[:, 5] - da.boxes[:, 5]) * 100)
        top_b += list(np.abs(db.boxes[:, 5] - da.boxes[:, 5]) * 100)

    def stat(v: list[float]) -> dict:
        a = np.asarray(v)
        return {"n": int(a.size), "mean": round(float(a.mean()), 4) if a.size else None,
                "median": round(float(np.median(a)), 4) if a.size else None,
                "p90": round(float(np.quantile(a, 0.9)), 4) if a.size else None,
                "over_0.1dm": round(float((a > 0.1).mean()), 4) if a.size else None}

    return {"model_e1_dm": {"drop_A": stat(model_drop), "drop_B": stat(model_drop_b), "arm_A": stat(model_arm)},
            "e1_dm": {"arm_A_vs_drop_A": stat(arm_vs_drop), "drop_B_vs_drop_A": stat(b_vs_a)},
            "top_cm": {"arm_A_vs_drop_A": stat(top_arm), "drop_B_vs_drop_A": stat(top_b)},
            "outcome_changed": {"plans": compared, "arm_A_vs_drop_A": changed_arm, "drop_B_vs_drop_A": changed_b},
            "top_moved_over_1cm": {"arm_A_vs_drop_A": flips_arm, "drop_B_vs_drop_A": flips_b}}


def cost(armed: list[Runs], wall: float, workers: int) -> dict:
    """One pick-and-place's seconds (the arm's own clock: median, 90th percentile) and the arm jobs' wall time."""
    recs = [rec for r in armed for seed in r.arm for rec in seed if rec is not None]
    wall_s, cpu_s = np.asarray([r["seconds"] for r in recs]), np.asarray([r["cpu_seconds"] for r in recs])

    def q(a: np.ndarray, p: float) -> float | None:
        return round(float(np.quantile(a, p)), 3) if a.size else None

    return {"pick_and_places": len(recs), "median_seconds": q(wall_s, 0.5), "p90_seconds": q(wall_s, 0.9),
            "median_cpu_seconds": q(cpu_s, 0.5), "p90_cpu_seconds": q(cpu_s, 0.9),
            "arm_jobs_wall_seconds": round(wall, 1), "workers": workers}


def text(r: dict) -> str:
    """The comparison as printed."""
    lines = [f"The same plans by drop and by arm (seed {r['seed']}; noise seed A = {r['seeds']['A']} for both, "
             f"B = {r['seeds']['B']} for the drop's own noise; one-draw protocol; {r['plans_planned']} tasks, "
             f"{r['plans_distinct']} distinct plans)"]
    for m, q in r["ratio"].items():
        kept = "-" if q["ratio"] is None else f"{100 * q['ratio']:.1f} %"
        lines.append(f"{m}: drop {q['drop']}/{q['tasks']}, arm {q['arm']}/{q['tasks']}: the arm keeps "
                     f"{kept} of the drop's successes; "
                     f"{q['mcnemar']['only_b']} tasks only the drop solved, {q['mcnemar']['only_a']} only the arm "
                     f"(exact McNemar p = {q['mcnemar']['p_value']:.3g})")
        f = r["failures"][m]
        if f["lost"]:
            lines.append("  the drop's successes the arm lost: " + ", ".join(f"{k} {v}" for k, v in f["lost"].items()))
    lines.append("arm steps: " + ", ".join(f"{k} {v}" for k, v in r["arm"].items()))
    d = r["drift"]
    me, e1, top, ch = d["model_e1_dm"], d["e1_dm"], d["top_cm"], d["outcome_changed"]
    lines.append(f"model E1 error (dm, mean / median / p90 over {me['arm_A']['n']} components of placements that "
                 f"stood in all three): drop A {_s(me['drop_A'])}, drop B {_s(me['drop_B'])}, arm A {_s(me['arm_A'])}")
    lines.append(f"measured E1, arm A against drop A: {_s(e1['arm_A_vs_drop_A'])} dm; the drop's own noise, B "
                 f"against A: {_s(e1['drop_B_vs_drop_A'])} dm")
    lines.append(f"object tops, arm A against drop A: {_s(top['arm_A_vs_drop_A'])} cm; drop B against A: "
                 f"{_s(top['drop_B_vs_drop_A'])} cm")
    fl = d["top_moved_over_1cm"]
    lines.append(f"plans whose outcome (built without a collapse) changed: arm A vs drop A {ch['arm_A_vs_drop_A']}, "
                 f"drop B vs drop A {ch['drop_B_vs_drop_A']} (of {ch['plans']}); of those built in all three, an "
                 f"object top moved over 1 cm: arm A vs drop A {fl['arm_A_vs_drop_A']}, drop B vs drop A "
                 f"{fl['drop_B_vs_drop_A']}")
    c = r["cost"]
    lines.append(f"cost: {c['pick_and_places']} pick-and-places, median {c['median_seconds']} s wall, "
                 f"{c['median_cpu_seconds']} s CPU (p90 {c['p90_seconds']} / {c['p90_cpu_seconds']} s) each; the arm's jobs {c['arm_jobs_wall_seconds']} s wall on "
                 f"{c['workers']} workers; total {r['seconds']['sets_and_plan'] + r['seconds']['execute']:.0f} s")
    return "\n".join(lines)


def _s(st: dict) -> str:
    return "-" if st["n"] == 0 else f"{st['mean']:.4f} / {st['median']:.4f} / {st['p90']:.4f}"
