"""Shared command-line plumbing: user mistakes become one line on stderr and exit code 2."""

from __future__ import annotations

import os
import signal
import sys
import time
from collections.abc import Callable
from pathlib import Path

from mogan_sym.errors import MoganError

EXIT_CODES = ("exit codes: 0 done; 2 bad input (one line on stderr naming the file and key); "
              "130 interrupted (Ctrl-C)")
RESUMES = "interrupted: the chunks written so far are kept; re-run the same command to resume"
_IMPORTED = time.perf_counter()


def process_start() -> float:
    """The ``time.perf_counter()`` reading at which this process started: a user's wait counts the
    interpreter and every import (Linux: from /proc; elsewhere: when this module was imported)."""
    try:
        ticks = int(Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()[19])
        uptime = float(Path("/proc/uptime").read_text().split()[0])
        return time.perf_counter() - (uptime - ticks / os.sysconf("SC_CLK_TCK"))
    except (OSError, ValueError, IndexError):
        return _IMPORTED


def run_main(main: Callable[[], int], interrupted: str = "interrupted: nothing was finished",
             where: Callable[[], str] | None = None) -> None:
    """Run a script's ``main``; a :class:`MoganError`, or an exception raised in a user's plugin
    (:func:`~mogan_sym.planning.plugins.blame`), prints one line and exits 2; Ctrl-C prints
    ``interrupted`` (what the script leaves behind) and exits 130. With ``where`` (the file the
    script works on) Ctrl-C prints ``error: WHERE: interrupted (...)`` and the process leaves at
    once, wherever it is (an import, a search, a verification): it keeps nothing half-done, and
    its worker processes are ended with it."""
    if where is not None:
        signal.signal(signal.SIGINT, _leave_at_once(where, interrupted))
    try:
        code = main()
    except MoganError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print(interrupted, file=sys.stderr)
        sys.exit(130)
    except Exception as e:
        plugins = sys.modules.get("mogan_sym.planning.plugins")
        err = plugins.blame(e) if plugins is not None else None
        if err is None:
            raise
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
    sys.exit(code)


def _leave_at_once(where: Callable[[], str], interrupted: str):
    """A SIGINT handler that prints the interrupt's one line and ends the process and its children
    at once; a raised KeyboardInterrupt would wait for torch's or PyBullet's current call, and
    could be swallowed where it lands in a finaliser. Forked workers raise KeyboardInterrupt as usual.
    The line goes to a copy of stderr taken now: the interrupt may land while a descriptor is muted
    (:func:`mogan_sym.world.client.muted`, around PyBullet's import), and ``os._exit`` skips the unmuting."""
    owner = os.getpid()
    stderr = os.dup(2)

    def handler(signum, frame) -> None:
        if os.getpid() != owner:
            raise KeyboardInterrupt
        sys.stderr.flush()
        os.write(stderr, f"error: {where()}: interrupted ({interrupted})\n".encode())
        sys.stdout.flush()
        multiprocessing = sys.modules.get("multiprocessing")
        for child in multiprocessing.active_children() if multiprocessing is not None else ():
            child.terminate()
        os._exit(130)

    return handler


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
