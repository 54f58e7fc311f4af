"""Output paths a user asked for, checked before any work: a solve never ends in a traceback
because its report cannot be written."""

from __future__ import annotations

import os
from pathlib import Path

from mogan_sym.errors import MoganError


def side_path(path: str | Path) -> Path:
    """Where ``--render out.png`` puts the side view: ``out_side.png`` beside it."""
    p = Path(path)
    return p.with_name(f"{p.stem}_side{p.suffix or '.png'}")


def _nearest_existing(path: Path) -> Path:
    for p in (path, *path.parents):
        if p.exists():
            return p
    return Path(".")


def check_output(path: str | Path, flag: str, folder: bool = False) -> None:
    """Raise :class:`MoganError` (naming ``path`` and ``flag``) unless ``path`` can be written: a
    file (``folder=False``) is not an existing folder, a folder not an existing file, and the
    nearest existing folder above it is one that may be written to."""
    p = Path(path)
    if folder and p.exists() and not p.is_dir():
        raise MoganError(str(p), f"{flag}: is a file; {flag} names a folder (the files are written into it)")
    if not folder and p.is_dir():
        raise MoganError(str(p), f"{flag}: is a folder; {flag} names a file")
    above = _nearest_existing(p if folder else p.parent)
    if not above.is_dir():
        raise MoganError(str(p), f"{flag}: {above} is a file, not a folder")
    if not os.access(above, os.W_OK | os.X_OK):
        raise MoganError(str(p), f"{flag}: {above} cannot be written to")
    if p.exists() and not os.access(p, os.W_OK):
        raise MoganError(str(p), f"{flag}: cannot be written to")


def check_outputs(render: str | Path | None = None, graph: str | Path | None = None,
                  report_dir: str | Path | None = None, pddl_dir: str | Path | None = None) -> None:
    """Check every output a solve was asked for (``scripts/solve.py``'s ``--render``, ``--graph``,
    ``--report``, ``--pddl``): :func:`check_output` on each, the side view beside ``render`` too."""
    if render is not None:
        check_output(render, "--render")
        check_output(side_path(render), "--render (its side view)")
    if graph is not None:
        check_output(graph, "--graph")
    if report_dir is not None:
        check_output(report_dir, "--report", folder=True)
    if pddl_dir is not None:
        check_output(pddl_dir, "--pddl", folder=True)
