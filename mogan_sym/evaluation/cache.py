"""A folder of pickled results of deterministic simulation jobs (enumerations), keyed by what they
depend on: computing a kept entry again would give the same result, so a re-run of an evaluation
(a retrained model, another report) costs only its planning."""

from __future__ import annotations

import hashlib
import json
import os
import pickle
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

T = TypeVar("T")
VERSION = 1  # bump when the world's physics or the measured state changes: old entries are then ignored


def cached(folder: Path | None, kind: str, ident: list, compute: Callable[[], T]) -> T:
    """``compute()``, kept in ``folder`` under ``kind`` and ``ident`` (JSON-able: objects, seeds, the
    inventory's digest, ...); None: nothing kept. A half-written or unreadable entry is computed again."""
    if folder is None:
        return compute()
    key = json.dumps([kind, ident, VERSION])
    path = Path(folder) / f"{kind}-{hashlib.sha256(key.encode()).hexdigest()[:24]}.pkl"
    if path.exists():
        try:
            with path.open("rb") as f:
                kept_key, value = pickle.load(f)
            if kept_key == key:
                return value
        except (OSError, EOFError, pickle.UnpicklingError, AttributeError, ImportError, ValueError, TypeError):
            pass
    value = compute()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    with tmp.open("wb") as f:
        pickle.dump((key, value), f)
    os.replace(tmp, path)  # atomic: a killed run leaves no half-written entry
    return value
