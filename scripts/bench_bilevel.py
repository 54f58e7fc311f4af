"""Bilevel planning over many objects: tallest, shortest and occluded over 10, 12 and 15 objects
of the linear set, each plan verified in PyBullet.

    python scripts/bench_bilevel.py [--sizes 10,12,15] [--sets 1] [--seed 1] [--json]

Per task: ``stats.seconds`` (discovery, Fast Downward, the model's check and refinement
together), which level solved it, how many objects the plan places (``use_all: true`` first;
``false`` where no order of all of them holds under the model) and the PyBullet verdict.
A benchmark: it reports, it does not judge (exit 0 unless interrupted or given bad options).
"""

from __future__ import annotations

import argparse
import json
import random

from mogan_sym.cli import EXIT_CODES, run_main

TASKS = {"tallest": {"maximize": "height"}, "shortest": {"minimize": "height"}, "occluded": {"maximize": "occluded"}}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], epilog=EXIT_CODES)
    ap.add_argument("--sizes", default="10,12,15", help="object counts, comma-separated (at most 15: the linear set)")
    ap.add_argument("--sets", type=int, default=1, help="random object sets per size")
    ap.add_argument("--seed", type=int, default=1, help="which sets")
    ap.add_argument("--seconds", type=float, default=20.0, help="each task's planning budget")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args()
    from mogan_sym.inventory import load_inventory
    from mogan_sym.planning.spec import task_from_dict
    from mogan_sym.solve import make_oracle
    from mogan_sym.symbols.bilevel import plan_bilevel
    from mogan_sym.verify import execute

    inv = load_inventory("domains/inventory.yaml")
    pool = [i.name for i in inv.instances() if i.spec.name in inv.data.sets["linear"]]
    rng = random.Random(a.seed)
    rows = []
    for size in (int(x) for x in a.sizes.split(",")):
        for k in range(a.sets):
            objects = sorted(rng.sample(pool, size))
            for name, objective in TASKS.items():
                for use_all in (True, False):
                    spec = {"task": name, "objects": objects, "objective": objective, "use_all": use_all,
                            "budget": {"seconds": a.seconds}}
                    task = task_from_dict(spec, f"bench:{name}-{size}")
                    r = plan_bilevel(task, make_oracle(task))
                    if r.state is None and use_all:
                        continue  # no order of all of them holds: try use_all false
                    v = execute(task, r.state, seed=task.verify_seeds[0]) if r.state is not None else None
                    rows.append({"task": name, "size": size, "set": k, "use_all": use_all,
                                 "seconds": round(r.stats.seconds, 3), "status": r.status,
                                 "level": (r.planner or {}).get("level"), "proposals": (r.planner or {}).get("proposals"),
                                 "placed": 0 if r.state is None else r.state.size,
                                 "verified": None if v is None else bool(v.success),
                                 "goal_met": None if v is None else bool(v.goal_met)})
                    if not a.json:
                        x = rows[-1]
                        print(f"{name:9s} {size:3d} use_all={str(use_all):5s} {x['seconds']:7.2f} s  {x['status']:18s} "
                              f"level={x['level']:8s} proposals={x['proposals']} placed={x['placed']:2d} "
                              f"goal met={x['goal_met']} verified={x['verified']}", flush=True)
                    break
    if a.json:
        print(json.dumps(rows))
    return 0


if __name__ == "__main__":
    run_main(main, "interrupted")
