"""Losses: MSE plus the paper's sign loss on E1/E2, BCE on the E2 hit mask and on E3."""

from __future__ import annotations

import torch
from torch.nn import functional as F

from mogan_sym.models.base import Prediction


def sign_loss(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Mean magnitude of predictions whose sign disagrees with a non-zero target."""
    s = torch.sign(target)
    return F.relu(-pred * s).mean()


REGRESSION = {"mse": F.mse_loss, "l1": F.l1_loss}


def effect_loss(p: Prediction, batch, regression: str = "l1") -> tuple[torch.Tensor, dict[str, float]]:
    """The summed training loss and its parts (for logging).

    ``regression`` is the E1/E2 term beside the sign loss: the paper's MSE, or L1 (shipped:
    with MSE the few large errors of deep nodes in tall towers dominate and the many small
    compounds are fitted worse; L1 is also the error the tables report).

    E1, E2 and the hit mask are learned on placements that did not collapse only: after a
    collapse the objects lie wherever they tumbled, and a planner cuts such a branch anyway.
    E3 is learned with BCE on every placement.
    """
    stable = (batch.e3 < 0.5)[batch.batch]
    if not bool(stable.any()):
        stable = torch.ones_like(stable)
    e2, hit = p.e2[stable], p.hit[stable]
    t2, th = batch.e2[stable], batch.hit[stable]
    if p.e1_index is None:
        e1, t1 = p.e1[stable], batch.e1[stable]
    else:
        keep = stable[p.e1_index]
        e1, t1 = p.e1[keep], batch.e1[p.e1_index[keep]]
    parts = {
        "e1": REGRESSION[regression](e1, t1) + sign_loss(e1, t1),
        "e2": REGRESSION[regression](e2, t2) + sign_loss(e2, t2),
        "hit": F.binary_cross_entropy_with_logits(hit, th),
        "e3": F.binary_cross_entropy_with_logits(p.e3, batch.e3),
    }
    total = parts["e1"] + parts["e2"] + parts["hit"] + parts["e3"]
    return total, {k: float(v.detach()) for k, v in parts.items()}
