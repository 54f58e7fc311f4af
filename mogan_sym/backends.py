"""Where heavy work runs: local processes (the default) or a Ray cluster (the optional extra ``ray``).

Every pool of collection and evaluation comes from :func:`executor`. It hands out an object
with ``submit(fn, *args)`` (a ``concurrent.futures.Future``) and ``map(fn, *iterables,
chunksize=1)`` (results in order), as ``ProcessPoolExecutor`` does. :func:`configure` with
``"ray"`` (``--backend ray [--address HOST:PORT]`` on the scripts) sends the jobs to Ray: to
the cluster at ``address``, or to a local Ray instance started on this machine without one.
A job's result depends only on its arguments (an episode only on (seed, episode)), so a
dataset's hash and an evaluation's table are the same whatever the backend.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from contextlib import contextmanager
from typing import Any

from mogan_sym.errors import MoganError

BACKENDS = ("local", "ray")
_current: dict[str, Any] = {"name": "local", "address": None}


class BackendError(MoganError):
    """A backend that cannot be used (one line: what to install or which address failed)."""


def configure(name: str = "local", address: str | None = None) -> None:
    """Use ``name`` for every pool from now on (``address``: a Ray cluster; None: a local instance)."""
    if name not in BACKENDS:
        raise BackendError("--backend", f"unknown backend {name!r} (known: {', '.join(BACKENDS)})")
    if address is not None and name != "ray":
        raise BackendError("--address", "an address is for --backend ray")
    if name == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise BackendError("--backend", "ray is not installed: pip install -e '.[ray]'") from None
    _current.update(name=name, address=address)


class RayExecutor:
    """``submit`` / ``map`` over Ray tasks (one CPU each)."""

    def __init__(self, workers: int, address: str | None) -> None:
        import ray

        self.ray = ray
        if not ray.is_initialized():
            try:
                if address is None:  # a local instance with as many CPUs as workers asked
                    ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False,
                             configure_logging=False, runtime_env={"env_vars": {"OMP_NUM_THREADS": "1"}})
                else:
                    ray.init(address=address, log_to_driver=False, configure_logging=False)
            except ConnectionError as e:
                raise BackendError("--address", f"cannot reach the Ray cluster at {address}: {e}") from None
        self._tasks: dict[Callable, Any] = {}

    def _task(self, fn: Callable):
        if fn not in self._tasks:
            self._tasks[fn] = self.ray.remote(num_cpus=1)(fn)
        return self._tasks[fn]

    def submit(self, fn: Callable, *args) -> Future:
        return self._task(fn).remote(*args).future()

    def map(self, fn: Callable, *iterables: Iterable, chunksize: int = 1) -> Iterator:
        refs = [self._task(fn).remote(*args) for args in zip(*iterables)]
        for ref in refs:
            yield self.ray.get(ref)


@contextmanager
def executor(workers: int | None = None, fork: bool = False):
    """A pool of the configured backend (``workers`` processes locally; ``fork``: the local pool
    forks, as collection wants)."""
    workers = workers or os.cpu_count() or 1
    if _current["name"] == "ray":
        yield RayExecutor(workers, _current["address"])
        return
    ctx = multiprocessing.get_context("fork") if fork else None
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as ex:
        yield ex
