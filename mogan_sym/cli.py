"""Shared command-line plumbing: user mistakes become one line on stderr and exit code 2."""

from __future__ import annotations

import sys
from typing import Callable

from mogan_sym.errors import MoganError


EXIT_CODES = ("exit codes: 0 done; 2 bad input (one line on stderr naming the file and key); "
              "130 interrupted (Ctrl-C)")
RESUMES = "interrupted: the chunks written so far are kept; re-run the same command to resume"


def run_main(main: Callable[[], int], interrupted: str = "interrupted: nothing was finished") -> None:
    """Run a script's ``main``; a :class:`MoganError` prints one line and exits 2, Ctrl-C prints
    ``interrupted`` (what the script leaves behind) and exits 130."""
    try:
        code = main()
    except MoganError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print(interrupted, file=sys.stderr)
        sys.exit(130)
    sys.exit(code)


def size_range(text: str) -> list[int]:
    """``"2-5"`` -> [2, 3, 4, 5]; ``"4"`` -> [4] (argparse type for --sizes)."""
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))
