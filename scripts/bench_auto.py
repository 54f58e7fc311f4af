"""The default planner's size threshold: the search and the bilevel planner on tallest towers
(``use_all: false``) of a growing number of objects of the linear set, and the largest task
(all 15) planned by the default beside a long search.

    python scripts/bench_auto.py sizes [--sizes 6,7,8,9,10,12] [--seeds 101,102] [--seconds 20] [--json OUT]
    python scripts/bench_auto.py fifteen [--seconds 60] [--json OUT]
    python scripts/bench_auto.py climb [--sizes 8,10,12,15] [--seeds 101,102,103] [--rounds 3,4,5,6,none] [--json OUT]

``sizes``: per object count and object set (drawn with each seed from the linear set), the search's
``stats.seconds``, status and predicted height with ``--seconds`` of budget, and the bilevel
planner's: the threshold (``Settings.bilevel_above``) is where the search's proofs grow from a fraction of a second
to many (7-10 objects in 0.2-13 s, 12 beyond 20 s), while the bilevel planner stays near a tenth of a second with a
lower predicted value. ``fifteen``: the default planner's plan on all 15 objects (its value
and seconds) beside the search's with ``--seconds`` of budget. ``climb``: how the default planner refines large
tasks (tallest, shortest, most occluded; ``use_all: false``): Fast Downward's one proposal refined by the search for
``Settings.refine_seconds`` (``proposal``), against no proposal and the dive's plan climbed for each of ``--rounds``
rounds (``climb<R>``); each plan executed in PyBullet under the task's first verification draw, and per variant the
tasks where it is better, worse or equal (within 2 mm or the same count) against the shipped
``Settings.climb_rounds``; the oracle forgets what it cached before each variant. Predicted values, under the
shipped model (``climb`` also measures them). A benchmark: it reports, it does not judge (exit 0 unless interrupted
or given bad options).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

from mogan_sym.cli import EXIT_CODES, run_main


def _raw(objects: list[str], seconds: float) -> dict:
    return {"task": "tallest", "objects": objects, "objective": {"maximize": "height"}, "use_all": False,
            "budget": {"seconds": seconds}}


def _row(task, oracle, planner: str) -> dict:
    from mogan_sym.solve import plan

    r = plan(task, oracle, planner)
    return {"planner": planner, "seconds": round(r.stats.seconds, 3), "status": r.status,
            "expanded": r.stats.expanded, "placed": 0 if r.state is None else r.state.size,
            "value": None if r.state is None else round(task.goal.objective.measure(r.state), 4),
            "bilevel": r.planner is not None, "level": (r.planner or {}).get("level")}


def sizes(counts: list[int], seeds: list[int], seconds: float) -> list[dict]:
    """Search and bilevel on a tallest tower of each count, one object set per seed."""
    from mogan_sym.evaluation.bench_bilevel import object_sets
    from mogan_sym.planning.spec import task_from_dict
    from mogan_sym.solve import make_oracle

    rows = []
    for seed in seeds:
        for size, _, objects in object_sets(counts, 1, seed):
            task = task_from_dict(_raw(objects, seconds), f"bench:tallest-{size}")
            oracle = make_oracle(task)
            for planner in ("search", "bilevel"):
                rows.append({"size": size, "seed": seed, **_row(task, oracle, planner)})
                print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    return rows


def fifteen(seconds: float) -> dict:
    """The default planner on all 15 objects of the linear set beside a search of ``seconds``."""
    from mogan_sym.evaluation.bench_bilevel import linear_objects
    from mogan_sym.planning.spec import task_from_dict
    from mogan_sym.solve import make_oracle

    objects = sorted(linear_objects())
    task = task_from_dict(_raw(objects, 60.0), "bench:tallest-15")
    oracle = make_oracle(task)
    default = _row(task, oracle, "auto")
    long = _row(replace(task, budget=replace(task.budget, seconds=seconds)), oracle, "search")
    return {"objects": len(objects), "default": default, "search": {**long, "budget_seconds": seconds}}


def _variants(rounds: list[int | None]) -> list[tuple[str, dict]]:
    return [("proposal", {"proposals": (4, 1, 0)})] + [
        (f"climb{r if r is not None else 'none'}", {"proposals": (4, 0, 0), "climb_rounds": r}) for r in rounds]


def climb(counts: list[int], seeds: list[int], rounds: list[int | None]) -> dict:
    """Every variant of :func:`_variants` on each task, planned and executed; the rows and the summary."""
    from mogan_sym.evaluation.bench_bilevel import TASKS, object_sets, spec
    from mogan_sym.planning.spec import task_from_dict
    from mogan_sym.settings import overridden, settings
    from mogan_sym.solve import make_oracle, plan
    from mogan_sym.verify import execute

    shipped_rounds = settings().climb_rounds
    rounds = list(dict.fromkeys([*rounds, shipped_rounds]))  # the summary compares against the shipped default
    rows = []
    for seed in seeds:
        for size, _, objects in object_sets(counts, 1, seed):
            oracle = None
            for name in TASKS:
                task = task_from_dict(spec(name, objects, False, 60.0), f"bench:{name}-{size}")
                oracle = oracle or make_oracle(task)
                for label, kw in _variants(rounds):
                    oracle.forget()  # nothing cached for another variant: the proposal's refinement runs on the clock
                    with overridden(**kw):
                        r = plan(task, oracle, "auto")
                    v = execute(task, r.state, seed=task.verify_seeds[0]) if r.state is not None else None
                    rows.append({"seed": seed, "size": size, "task": name, "variant": label,
                                 "predicted": None if r.state is None else round(task.goal.objective.measure(r.state), 4),
                                 "measured": None if v is None or v.value is None else round(v.value, 4),
                                 "verified": bool(v is not None and v.success),
                                 "rounds": (r.planner or {}).get("local", {}).get("rounds")})
                    print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    shipped = f"climb{shipped_rounds if shipped_rounds is not None else 'none'}"
    return {"rows": rows, "shipped": shipped, "summary": _against(rows, shipped)}


def _against(rows: list[dict], base: str) -> dict:
    """Per variant, against ``base`` on the same tasks: better / worse / equal (a verified plan beats an unverified
    one; two verified ones compare their measured values), and its verified plans."""
    by_task: dict[tuple, dict] = {}
    for r in rows:
        by_task.setdefault((r["seed"], r["size"], r["task"]), {})[r["variant"]] = r

    def value(r: dict) -> float | None:
        if not r["verified"] or r["measured"] is None:
            return None
        return -r["measured"] if r["task"] == "shortest" else r["measured"]

    out = {}
    for variant in dict.fromkeys(r["variant"] for r in rows):
        better = worse = equal = 0
        pairs = [(d[variant], d[base]) for d in by_task.values() if variant in d and base in d]
        for mine, theirs in pairs:
            a, b = value(mine), value(theirs)
            if a == b or (a is not None and b is not None and abs(a - b) < 2e-3):
                equal += 1
            elif b is None or (a is not None and a > b):
                better += 1
            else:
                worse += 1
        out[variant] = {"better": better, "worse": worse, "equal": equal, "tasks": len(pairs),
                        "verified": sum(m["verified"] for m, _ in pairs)}
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], epilog=EXIT_CODES)
    ap.add_argument("what", choices=("sizes", "fifteen", "climb"), help="sizes: both planners per object count; "
                    "fifteen: the default planner on all 15 objects beside a long search; climb: how the default "
                    "refines large tasks")
    ap.add_argument("--sizes", default=None, help="object counts, comma-separated (at most 15; default 6,7,8,9,10,12; "
                    "climb: 8,10,12,15)")
    ap.add_argument("--seeds", default=None, help="which object sets, one per seed and count (default 101,102; "
                    "climb: 101,102,103)")
    ap.add_argument("--rounds", default="3,4,5,6,none", help="climb: the rounds to compare (none: to the local optimum); the shipped default is always added")
    ap.add_argument("--seconds", type=float, default=None,
                    help="the search's budget (default: 20 for sizes, 60 for fifteen)")
    ap.add_argument("--json", metavar="OUT", help="also write the rows to OUT (JSON)")
    a = ap.parse_args()
    try:
        counts = [int(x) for x in (a.sizes or ("8,10,12,15" if a.what == "climb" else "6,7,8,9,10,12")).split(",")]
        seeds = [int(x) for x in (a.seeds or ("101,102,103" if a.what == "climb" else "101,102")).split(",")]
        rounds = [None if x == "none" else int(x) for x in a.rounds.split(",")]
    except ValueError as e:
        ap.error(f"--sizes, --seeds, --rounds: comma-separated integers ({e})")
    if not all(1 <= c <= 15 for c in counts) or not all(r is None or r >= 0 for r in rounds):
        ap.error("--sizes: 1 to 15 objects; --rounds: at least 0 or none")
    if a.what == "sizes":
        out: dict | list = sizes(counts, seeds, a.seconds or 20.0)
        for r in out:
            print(f"{r['size']:3d} objects (seed {r['seed']}) {r['planner']:8s} {r['seconds']:7.2f} s "
                  f"{r['status']:18s} placed {r['placed']:2d} predicted {r['value']} m")
    elif a.what == "climb":
        out = climb(counts, seeds, rounds)
        print(f"against the shipped default ({out['shipped']}), per variant: better / worse / equal of the tasks, and "
              "its plans verified in PyBullet")
        for v, x in out["summary"].items():
            print(f"  {v:10s} {x['better']:2d} / {x['worse']:2d} / {x['equal']:2d} of {x['tasks']}, verified "
                  f"{x['verified']}/{x['tasks']}")
    else:
        out = fifteen(a.seconds or 60.0)
        d, s = out["default"], out["search"]
        print(f"tallest of {out['objects']} objects, use_all: false: the default planner ({'bilevel' if d['bilevel'] else 'search'})"
              f" {d['value']} m in {d['seconds']:.2f} s ({d['status']}); the search with {s['budget_seconds']:g} s: "
              f"{s['value']} m in {s['seconds']:.2f} s ({s['status']})")
    if a.json:
        Path(a.json).parent.mkdir(parents=True, exist_ok=True)
        Path(a.json).write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    run_main(main)
