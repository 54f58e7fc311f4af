"""Shared command-line plumbing: user mistakes become one line on stderr and exit code 2."""

from __future__ import annotations

import sys
from collections.abc import Callable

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


def add_backend_args(ap) -> None:
    """``--backend local|ray`` and ``--address`` (where the pools of collection and evaluation run)."""
    from mogan_sym.backends import BACKENDS  # standard library only: --help stays fast

    ap.add_argument("--backend", choices=BACKENDS, default="local",
                    help="local processes (default) or Ray (pip install -e '.[ray]'; a local Ray instance "
                         "without --address); the same seed gives the same data and tables on either")
    ap.add_argument("--address", default=None, metavar="HOST:PORT", help="the Ray cluster to use (--backend ray)")


def use_backend(args) -> None:
    """Configure :mod:`mogan_sym.backends` from the parsed ``--backend`` / ``--address``."""
    from mogan_sym.backends import configure

    configure(args.backend, args.address)
