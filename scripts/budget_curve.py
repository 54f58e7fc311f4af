#!/usr/bin/env python
"""How a spec's plan changes with its search budget, counted in states (the same on every machine):

    python scripts/budget_curve.py domains/bridge.yaml --budgets 8:1,64:400,64:1300 --seeds 2000-2029 [--json]

For each budget WIDTH:IMPROVE (states per oracle call : states expanded after the first plan) it
prints the plan, its predicted collapse risk (and objective value), the states expanded, children
evaluated, oracle calls and search seconds (the only machine-dependent column), and how many of
the noise seeds the plan verifies under in PyBullet. Choose verification seeds of your own, never
the evaluation's report seeds.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace

from mogan_sym.cli import EXIT_CODES, run_main, size_range


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__.split("\n\n")[0])
    ap.add_argument("spec", help="a goal spec (YAML)")
    ap.add_argument("--budgets", default="8:1,64:400,64:1300", help="WIDTH:IMPROVE_EXPANSIONS, comma-separated")
    ap.add_argument("--seeds", default="2000-2029", type=size_range, help="placement-noise seeds to verify under")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args()
    from mogan_sym.planning.spec import load_spec

    task = load_spec(a.spec)
    from mogan_sym.solve import make_oracle, plan
    from mogan_sym.verify import execute

    oracle = make_oracle(task)
    rows = []
    for item in a.budgets.split(","):
        width, improve = (int(x) for x in item.split(":"))
        t = replace(task, budget=replace(task.budget, width=width, improve_expansions=improve, improve_seconds=None))
        t0 = time.perf_counter()
        r = plan(t, oracle)
        seconds = time.perf_counter() - t0
        verified = [execute(t, r.state, seed).success for seed in a.seeds] if r.state is not None else []
        rows.append({"width": width, "improve_expansions": improve, "status": r.status,
                     "plan": " ".join(f"{p['object']}@{p['slot']}/{p['orientation']}" for p in r.plan),
                     "risk": None if r.state is None else round(r.state.risk, 4),
                     "value": None if r.state is None else t.goal.objective.measure(r.state),
                     "expanded": r.stats.expanded, "generated": r.stats.generated,
                     "oracle_calls": r.stats.oracle_calls, "seconds": round(seconds, 2),
                     "verified": sum(verified), "seeds": len(verified)})
    if a.json:
        print(json.dumps({"spec": a.spec, "seeds": [a.seeds[0], a.seeds[-1]], "rows": rows}))
        return 0
    print(f"{a.spec}: width:improve  risk    expanded  children  calls  search s  verified (seeds "
          f"{a.seeds[0]}-{a.seeds[-1]})  plan")
    for row in rows:
        print(f"  {row['width']:>5}:{row['improve_expansions']:<6} {row['risk']:<7} {row['expanded']:>8}  "
              f"{row['generated']:>8}  {row['oracle_calls']:>5}  {row['seconds']:>8}  "
              f"{row['verified']:>3}/{row['seeds']:<20} {row['plan']}")
    return 0


if __name__ == "__main__":
    run_main(main)
