"""Losses: MSE plus the paper's sign loss on E1/E2, BCE on the E2 hit mask and on E3."""

from __future__ import annotations

import torch
from torch.nn import functional as F

from mogan_sym.models.base import Prediction


def sign_loss(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Mean magnitude of predictions whose sign disagrees with a non-zero target."""
    s = torch.sign(target)
    return F.relu(-pred * s).mean()


def effect_loss(p: Prediction, batch) -> tuple[torch.Tensor, dict[str, float]]:
    """The summed training loss and its parts (for logging)."""
    parts = {
        "e1": F.mse_loss(p.e1, batch.e1) + sign_loss(p.e1, batch.e1),
        "e2": F.mse_loss(p.e2, batch.e2) + sign_loss(p.e2, batch.e2),
        "hit": F.binary_cross_entropy_with_logits(p.hit, batch.hit),
        "e3": F.binary_cross_entropy_with_logits(p.e3, batch.e3),
    }
    total = sum(parts.values())
    return total, {k: float(v) for k, v in parts.items()}
