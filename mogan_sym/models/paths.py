"""Where the shipped models live (importable without torch)."""

from __future__ import annotations

from pathlib import Path

LEARNED = Path(__file__).resolve().parents[2] / "learned"
AE_PATH = LEARNED / "autoencoder" / "model.pt"
