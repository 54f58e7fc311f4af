"""PyBullet imported once, quietly, and its DIRECT clients."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator


@contextlib.contextmanager
def muted(fd: int) -> Iterator[None]:
    """Silence a file descriptor (PyBullet's C side prints banners with printf, past sys.std*)."""
    (sys.stdout if fd == 1 else sys.stderr).flush()
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), fd)
            yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)


with muted(2):  # "pybullet build time: ..." on every import
    import pybullet
    from pybullet_utils.bullet_client import BulletClient


def quiet_client() -> BulletClient:
    """A DIRECT client; PyBullet's C side prints 'argv[0]=' on connect, which would garble
    a script's output, so stdout is muted while it connects."""
    with muted(1):
        return BulletClient(connection_mode=pybullet.DIRECT)


__all__ = ["BulletClient", "muted", "pybullet", "quiet_client"]
