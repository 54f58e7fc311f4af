"""Bilevel planning over many objects: tallest, shortest and occluded over 10, 12 and 15 objects
of the linear set, each plan verified in PyBullet.

    python scripts/bench_bilevel.py [--sizes 10,12,15] [--sets 1] [--seed 1] [--json]
    python scripts/bench_bilevel.py --against-sim 300 [--backend ray [--address HOST:PORT]]

Per task: ``stats.seconds`` (discovery, Fast Downward, the model's check and refinement
together), which level solved it, how many objects the plan places (``use_all: true`` first;
``false`` where no order of all of them holds under the model) and the PyBullet verdict.
``--against-sim S`` also runs the simulator oracle's own search on every task with S seconds of
budget (one job per task on the backend: the local pool or a Ray cluster) and says whether the
bilevel plan's measured value is within the objective's tolerance of the best plan it found.
A benchmark: it reports, it does not judge (exit 0 unless interrupted or given bad options).
"""

from __future__ import annotations

import argparse
import json

from mogan_sym.cli import EXIT_CODES, add_backend_args, run_main, use_backend


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], epilog=EXIT_CODES)
    ap.add_argument("--sizes", default="10,12,15", help="object counts, comma-separated (at most 15: the linear set)")
    ap.add_argument("--sets", type=int, default=1, help="random object sets per size")
    ap.add_argument("--seed", type=int, default=1, help="which sets")
    ap.add_argument("--seconds", type=float, default=20.0, help="each task's planning budget")
    ap.add_argument("--against-sim", type=float, default=None, metavar="S",
                    help="judge every plan against the simulator search's best with S seconds of budget")
    ap.add_argument("--workers", type=int, default=1,
                    help="simulator searches at once (each runs its queries on both cores of its machine)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    add_backend_args(ap)
    a = ap.parse_args()
    use_backend(a)
    from mogan_sym.backends import executor
    from mogan_sym.evaluation.bench_bilevel import TASKS, bilevel_row, judged, object_sets, simulator_best, spec
    from mogan_sym.planning.spec import task_from_dict

    rows, jobs = [], []
    for size, k, objects in object_sets([int(x) for x in a.sizes.split(",")], a.sets, a.seed):
        for name in TASKS:
            for use_all in (True, False):
                raw = spec(name, objects, use_all, a.seconds)
                row = bilevel_row(raw, f"bench:{name}-{size}")
                if row is None and use_all:
                    continue  # no order of all of them holds: try use_all false
                rows.append({"task": name, "size": size, "set": k, "use_all": use_all, **(row or {"placed": 0})})
                jobs.append(raw)
                if not a.json:
                    x = rows[-1]
                    print(f"{name:9s} {size:3d} use_all={str(use_all):5s} {x.get('seconds', 0):7.2f} s  "
                          f"{x.get('status', 'no-plan'):18s} level={x.get('level')} proposals={x.get('proposals')} "
                          f"placed={x['placed']:2d} goal met={x.get('goal_met')} promise kept={x.get('promise_kept')} "
                          f"verified={x.get('verified')}", flush=True)
                break
    if a.against_sim is not None:
        with executor(a.workers) as ex:
            futures = [ex.submit(simulator_best, raw, f"bench:{raw['task']}", a.against_sim) for raw in jobs]
            for i, (fut, raw) in enumerate(zip(futures, jobs)):
                rows[i] = judged(rows[i], fut.result(), task_from_dict(raw, f"bench:{raw['task']}"))
                if not a.json:
                    x, s = rows[i], rows[i]["sim"]
                    print(f"{x['task']:9s} {x['size']:3d} use_all={str(x['use_all']):5s} measured {x.get('measured')} "
                          f"simulator best {s['value']} ({s['status']}, {s['seconds']} s, placed {s['placed']}, "
                          f"holds {s['holds']}): meets best {x['meets_best']}", flush=True)
    if a.json:
        print(json.dumps(rows))
    return 0


if __name__ == "__main__":
    run_main(main, "interrupted")
