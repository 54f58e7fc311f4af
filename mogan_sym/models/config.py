"""Training settings, importable without torch (so that a script's ``--help`` is instant)."""

from __future__ import annotations

from dataclasses import dataclass

MODEL_NAMES = ("mogan", "mds", "mogaan", "moffan")  # the registry's names (models/registry.py checks)


@dataclass(frozen=True)
class TrainConfig:
    model: str = "mogan"
    edges: str = "chain:prev"
    batch_size: int = 32
    lr: float = 3e-3  # the paper's 1e-4 was for batch size 1; tuned here for batches of 32
    weight_decay: float = 0.0
    regression: str = "l1"  # E1/E2 loss beside the sign loss: "l1" (shipped) or the paper's "mse"
    schedule: str = "step"  # "step": x gamma every step_epochs; "cosine": to 0 over max_epochs
    gamma: float = 0.95
    step_epochs: int = 2
    max_epochs: int = 400
    patience: int = 30
    max_seconds: float = 160.0
    seed: int = 42  # initialisation and batch order
    split_seed: int = 42  # the episode split: fixed, so that ensemble members share validation and test data
    curve_every: int = 0  # record train/validation E1 by size every this many epochs (0: never)
