"""Shared command-line plumbing: user mistakes become one line on stderr and exit code 2."""

from __future__ import annotations

import sys
from typing import Callable

from mogan_sym.errors import MoganError


def run_main(main: Callable[[], int]) -> None:
    """Run a script's ``main``; a :class:`MoganError` prints one line and exits 2, Ctrl-C exits 130."""
    try:
        code = main()
    except MoganError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print("interrupted: what was written so far is kept; re-run the same command to resume", file=sys.stderr)
        sys.exit(130)
    sys.exit(code)


def size_range(text: str) -> list[int]:
    """``"2-5"`` -> [2, 3, 4, 5]; ``"4"`` -> [4] (argparse type for --sizes)."""
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))
