"""The default planner's size threshold: the search and the bilevel planner on tallest towers
(``use_all: false``) of a growing number of objects of the linear set, and the largest task
(all 15) planned by the default beside a long search.

    python scripts/bench_auto.py sizes [--sizes 6,7,8,9,10,12] [--seeds 101,102] [--seconds 20] [--json OUT]
    python scripts/bench_auto.py fifteen [--seconds 60] [--json OUT]

``sizes``: per object count and object set (drawn with each seed from the linear set), the search's
``stats.seconds``, status and predicted height with ``--seconds`` of budget, and the bilevel
planner's: the threshold (``Settings.bilevel_above``) is the largest count at which the search
still proves its plan optimal within seconds. ``fifteen``: the default planner's plan on all 15 objects (its value
and seconds) beside the search's with ``--seconds`` of budget. Predicted values, under the shipped
model. A benchmark: it reports, it does not judge (exit 0 unless interrupted or given bad options).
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
    from mogan_sym.inventory import load_inventory
    from mogan_sym.planning.spec import task_from_dict
    from mogan_sym.solve import make_oracle

    inv = load_inventory("domains/inventory.yaml")
    objects = sorted(i.name for i in inv.instances() if i.spec.name in inv.data.sets["linear"])
    task = task_from_dict(_raw(objects, 60.0), "bench:tallest-15")
    oracle = make_oracle(task)
    default = _row(task, oracle, "auto")
    long = _row(replace(task, budget=replace(task.budget, seconds=seconds)), oracle, "search")
    return {"objects": len(objects), "default": default, "search": {**long, "budget_seconds": seconds}}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], epilog=EXIT_CODES)
    ap.add_argument("what", choices=("sizes", "fifteen"), help="sizes: both planners per object count; fifteen: the "
                    "default planner on all 15 objects beside a long search")
    ap.add_argument("--sizes", default="6,7,8,9,10,12", help="object counts, comma-separated (at most 15)")
    ap.add_argument("--seeds", default="101,102", help="which object sets, one per seed and count")
    ap.add_argument("--seconds", type=float, default=None,
                    help="the search's budget (default: 20 for sizes, 60 for fifteen)")
    ap.add_argument("--json", metavar="OUT", help="also write the rows to OUT (JSON)")
    a = ap.parse_args()
    if a.what == "sizes":
        out: dict | list = sizes([int(x) for x in a.sizes.split(",")], [int(x) for x in a.seeds.split(",")],
                                 a.seconds or 20.0)
        for r in out:
            print(f"{r['size']:3d} objects (seed {r['seed']}) {r['planner']:8s} {r['seconds']:7.2f} s "
                  f"{r['status']:18s} placed {r['placed']:2d} predicted {r['value']} m")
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
