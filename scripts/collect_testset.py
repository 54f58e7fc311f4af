#!/usr/bin/env python
"""Collect the fixed held-out test sets (both modes, every part): python scripts/collect_testset.py

Seeds no training set uses; random exploration, a tall slice from policies undo and deep, repeats of
the same ordered objects under other placement noise (the data's floor), and random exploration with
objects drawn from the inventory's families, none of the inventory's sizes (``novel``). Resumes when re-run.
Ends with one line per part: ``<mode>/<part> <N> points sha256 <hex>``.
"""

from __future__ import annotations

import argparse

from mogan_sym.cli import EXIT_CODES, RESUMES, run_main


def main() -> int:
    ap = argparse.ArgumentParser(epilog=EXIT_CODES, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="data/test", help="test set folder (default data/test)")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    ap.add_argument("--quiet", action="store_true", help="no progress bars")
    ap.add_argument("--parts", default=None, help="only these parts, comma-separated (e.g. novel; default: all)")
    a = ap.parse_args()
    from mogan_sym.collection.testset import PARTS, collect_testset

    only = None if a.parts is None else tuple(p for p in a.parts.split(",") if p)
    known = {p.name for parts in PARTS.values() for p in parts}
    if only is not None and (not only or set(only) - known):
        ap.error(f"--parts: unknown part(s) {', '.join(sorted(set(only) - known)) or '(none)'} "
                 f"(known: {', '.join(sorted(known))})")
    for mode, parts in collect_testset(a.out, a.workers, progress=not a.quiet, only=only).items():
        for part, (n, sha) in parts.items():
            print(f"{mode}/{part} {n} points sha256 {sha}")
    return 0


if __name__ == "__main__":
    run_main(main, RESUMES)
