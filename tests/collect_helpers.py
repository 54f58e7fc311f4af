"""Killing a collection mid-way, for the resume tests (local processes and Ray)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path


def kill_after_chunks(cmd: list[str], out: Path, chunks: int = 2, timeout: float = 60.0) -> dict:
    """Run ``cmd`` (a collection into ``out``) in its own session, SIGKILL the whole group once the
    manifest lists ``chunks`` chunks (or after ``timeout`` s), and return the manifest's chunks."""
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + timeout
    while time.time() < deadline:
        m = out / "manifest.json"
        if m.exists() and len(json.loads(m.read_text())["chunks"]) >= chunks:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    return json.loads((out / "manifest.json").read_text())["chunks"]


def chunk_files(out: Path, chunks: dict) -> dict[str, tuple[int, int]]:
    """(inode, modification time) of each finished chunk's file: a resumed collection must leave them as
    written (recomputing a finished chunk writes a new file)."""
    out = Path(out)
    return {c["file"]: ((out / c["file"]).stat().st_ino, (out / c["file"]).stat().st_mtime_ns) for c in chunks.values()}
