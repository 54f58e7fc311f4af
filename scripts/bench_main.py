"""What the main job costs: ``python scripts/solve.py SPEC`` beside the import floor, and where its time goes.

    python scripts/bench_main.py [--spec domains/bridge.yaml] [--runs 3] [--json OUT.json]

Measured in one run, each in a fresh process: the import floor (``python -c "import torch,
torch_geometric, pybullet"``, the least any job that loads the model and the simulator pays), the
main job's wall time, and the main job's phases timed in one process: the imports, reading the
spec, making the oracle (the table's photograph, the model loaded, the objects encoded), the
search (with its states expanded and the cost of one), the verification in PyBullet. The main job
apart from its search budget is its wall time less the search's seconds. Medians over ``--runs``.
A benchmark: it reports, it does not judge (exit 0 unless interrupted or given bad options).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

from mogan_sym.cli import EXIT_CODES, run_main
from mogan_sym.errors import MoganError

FLOOR = "import torch, torch_geometric, pybullet"
PHASES = r"""
import json, sys, time
t0 = time.perf_counter()
from mogan_sym.planning.spec import load_spec
t1 = time.perf_counter()
from mogan_sym.solve import make_oracle, plan
from mogan_sym.verify import execute
t2 = time.perf_counter()
task = load_spec(sys.argv[1])
t3 = time.perf_counter()
oracle = make_oracle(task)
t4 = time.perf_counter()
r = plan(task, oracle)
t5 = time.perf_counter()
for seed in task.verify_seeds:
    execute(task, r.state, seed)
t6 = time.perf_counter()
oracle.close()
print(json.dumps({"import_spec_language": t1 - t0, "import_rest": t2 - t1, "spec": t3 - t2, "oracle": t4 - t3,
                  "search": t5 - t4, "verify": t6 - t5, "expanded": r.stats.expanded,
                  "generated": r.stats.generated, "search_seconds": r.stats.seconds,
                  "oracle_seconds": r.stats.oracle_seconds, "plan": r.plan}))
"""


def _wall(cmd: list[str]) -> tuple[float, str]:
    """Wall seconds and stdout of ``cmd``; exit 1 (a plan that did not verify) still reports a plan."""
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode not in (0, 1):
        raise MoganError(" ".join(cmd[1:]), f"exit {r.returncode}: {r.stderr.strip().splitlines()[-1:]}")
    return time.perf_counter() - t0, r.stdout


def measure(spec: str, runs: int) -> dict:
    """The floor, the main job and its phases, ``runs`` times each (medians, and every run)."""
    floor, main, phases = [], [], []
    for _ in range(runs):
        floor.append(_wall([sys.executable, "-c", FLOOR])[0])
        t, out = _wall([sys.executable, "scripts/solve.py", spec, "--json"])
        d = json.loads(out)
        main.append({"wall": t, "search_seconds": d["stats"]["seconds"], "expanded": d["stats"]["expanded"],
                     "plan": [f"{s['object']}@{s['slot']}/{s['orientation']}" for s in d["plan"]]})
        t, out = _wall([sys.executable, "-c", PHASES, spec])
        phases.append({**json.loads(out), "wall": t})

    def med(rows: list[dict], key: str) -> float:
        return round(statistics.median(r[key] for r in rows), 3)

    keys = ("import_spec_language", "import_rest", "spec", "oracle", "search", "verify", "wall")
    out = {"spec": spec, "runs": runs, "floor": round(statistics.median(floor), 3),
           "main": {"wall": med(main, "wall"), "search_seconds": med(main, "search_seconds"),
                    "expanded": med(main, "expanded")},
           "phases": {k: med(phases, k) for k in keys},
           "ms_per_state": round(1000 * statistics.median(p["search_seconds"] / max(1, p["expanded"]) for p in phases), 3),
           "every_run": {"floor": floor, "main": main, "phases": phases}}
    out["main"]["apart_from_search"] = round(out["main"]["wall"] - out["main"]["search_seconds"], 3)
    out["main"]["over_floor"] = round(out["main"]["wall"] / out["floor"], 2)
    out["main"]["apart_from_search_over_floor"] = round(out["main"]["apart_from_search"] / out["floor"], 2)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], epilog=EXIT_CODES)
    ap.add_argument("--spec", default="domains/bridge.yaml", help="the main job's goal spec")
    ap.add_argument("--runs", type=int, default=3, help="runs of each (medians)")
    ap.add_argument("--json", metavar="OUT", help="also write the figures to OUT (JSON)")
    a = ap.parse_args()
    r = measure(a.spec, a.runs)
    m, p = r["main"], r["phases"]
    print(f"import floor ({FLOOR}): {r['floor']:.2f} s")
    print(f"python scripts/solve.py {a.spec}: {m['wall']:.2f} s wall ({m['over_floor']:.2f}x the floor), "
          f"its search {m['search_seconds']:.2f} s ({m['expanded']:.0f} states); apart from the search "
          f"{m['apart_from_search']:.2f} s ({m['apart_from_search_over_floor']:.2f}x the floor)")
    print("phases in one process: " + ", ".join(f"{k} {p[k]:.2f} s" for k in p))
    print(f"search: {r['ms_per_state']:.2f} ms per state expanded")
    if a.json:
        Path(a.json).parent.mkdir(parents=True, exist_ok=True)
        Path(a.json).write_text(json.dumps(r, indent=1) + "\n")
        print(f"wrote {a.json}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    run_main(main)
