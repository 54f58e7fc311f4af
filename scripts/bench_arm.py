"""Benchmark the arm: reach and IK precision over the layout, the park pose's view, and pick-and-place
cases against the drop (per case success, failure classes, cost), as JSON.

  python scripts/bench_arm.py reach [--base X Y Z]
  python scripts/bench_arm.py place [--seeds 10] [--cases all] [--attach]
  python scripts/bench_arm.py identify [--scenes 100]
  python scripts/bench_arm.py collapse [--sequences 100]
  python scripts/bench_arm.py model [--urdf PATH]
"""

from __future__ import annotations

import argparse
import json

from mogan_sym.cli import EXIT_CODES, run_main


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, epilog=EXIT_CODES,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="what", required=True, help="what to measure")
    r = sub.add_parser("reach", help="IK over the release and pick poses of the layout; the park pose's view")
    r.add_argument("--base", type=float, nargs=3, metavar=("X", "Y", "Z"), help="override the arm's base (m)")
    p = sub.add_parser("place", help="pick-and-place cases, by arm against the drop in identical scenes")
    p.add_argument("--seeds", type=int, default=10, help="seeds per case (default 10)")
    p.add_argument("--first-seed", type=int, default=100, help="the first seed (default 100; not the report seeds)")
    p.add_argument("--cases", default="all", help="comma-separated case names, or all")
    p.add_argument("--attach", action="store_true", help="hold by a fixed constraint once the pads closed")
    p.add_argument("--no-gear", action="store_true", help="fingers on motors of their own, no gear constraint")
    i = sub.add_parser("identify", help="match depth groups to spec objects over random scenes")
    i.add_argument("--scenes", type=int, default=100, help="random scenes (default 100)")
    i.add_argument("--objects", type=int, default=10, help="objects per scene (default 10)")
    i.add_argument("--first-seed", type=int, default=1000, help="the first scene's seed (default 1000)")
    k = sub.add_parser("collapse", help="collapse seen in the depth frame against the simulator's E3 (drop)")
    k.add_argument("--sequences", type=int, default=100, help="random drop sequences of 5 objects (default 100)")
    k.add_argument("--first-seed", type=int, default=2000, help="the first sequence's seed (default 2000)")
    m = sub.add_parser("model", help="our primitive-shape UR10 against another URDF: load and collision-query cost")
    m.add_argument("--urdf", help="another arm's URDF (e.g. a packaged UR10 with mesh collisions)")
    for q in (r, p, i, k, m):
        q.add_argument("--json", help="also write the figures to this file")
    args = ap.parse_args(argv)

    def body() -> int:
        from mogan_sym import arm_bench
        from mogan_sym.inventory import load_inventory

        inv = load_inventory()
        if args.what == "reach":
            out = arm_bench.reach(inv, tuple(args.base) if args.base else None)
        elif args.what == "place":
            cases = None if args.cases == "all" else args.cases.split(",")
            out = arm_bench.place_cases(inv, cases, range(args.first_seed, args.first_seed + args.seeds), args.attach,
                                        not args.no_gear)
        elif args.what == "identify":
            out = arm_bench.identify(inv, args.scenes, args.objects, args.first_seed)
        elif args.what == "collapse":
            out = arm_bench.collapse(inv, args.sequences, args.first_seed)
        else:
            out = arm_bench.compare_model(inv, args.urdf)
        text = json.dumps(out, indent=1)
        print(text)
        if args.json:
            with open(args.json, "w") as f:
                f.write(text + "\n")
        return 0

    return body()


if __name__ == "__main__":
    run_main(main)
