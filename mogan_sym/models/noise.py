"""The noise of an outcome, beside the ensemble's disagreement: an aleatoric spread of the place a
geo model predicts for each new object.

An ensemble's members disagree where they lack data (epistemic), not where the physics itself
scatters: a ring released over a ball rests on it or slips past it by a millimetre of release
noise, and every member, trained with L1, predicts about the median of the two. A
:class:`PlaceNoise` head per member reads what the member's E1 decoder reads (detached: the
member's weights and predictions are unchanged) and predicts, for each of the place's two
components (top_n - T, T - bottom_n), the scale b of a Laplace distribution of the error (its
standard deviation is sqrt(2) b). It is fitted by the Laplace negative log likelihood on the
training split, on the measured geometry before each placement (the place's own scatter; the
rollout's disagreement is the ensemble's), with the member frozen (:func:`fit_noise`). The
ensemble's E1 spread is then sqrt(members' variance + mean noise variance)
(:class:`~mogan_sym.models.ensemble.Ensemble`), widened by the one factor fitted on validation
as before (``scripts/calibrate.py``).

The heads of an ensemble live in ``<folder>/ensemble/noise.pt`` with a card ``noise.json``
(``scripts/fit_noise.py``); without that file nothing changes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import torch
from torch import nn
from torch.nn import functional as F
from torch_geometric.loader import DataLoader

from mogan_sym.models.base import ThreeNetModel, mlp
from mogan_sym.models.prefix import query_rows

NOISE_FILE = "noise.pt"
MIN_SCALE = 1e-3  # dm: a floor under the predicted Laplace scale (0.1 mm)
SQRT2 = math.sqrt(2.0)


class PlaceNoise(nn.Module):
    """(Q, 2) Laplace scales (dm) of a new object's place from the E1 decoder's input rows."""

    def __init__(self, width: int, hidden: int = 64) -> None:
        super().__init__()
        self.width, self.hidden = width, hidden
        self.net = mlp([width, hidden, hidden, 2])

    def forward(self, decoder_input: torch.Tensor) -> torch.Tensor:
        return F.softplus(self.net(decoder_input.detach())) + MIN_SCALE

    def std(self, decoder_input: torch.Tensor) -> torch.Tensor:
        """(Q, 2) standard deviations (dm)."""
        return SQRT2 * self(decoder_input)


def laplace_nll(scale: torch.Tensor, residual: torch.Tensor, beta: float = 0.0) -> torch.Tensor:
    """Mean negative log likelihood (up to log 2) of ``residual`` under Laplace(0, ``scale``); ``beta``
    weights each term by scale^beta (detached: beta-NLL; 1 gives a mean the gradient of L1)."""
    nll = residual.abs() / scale + scale.log()
    return (nll if beta == 0.0 else scale.detach() ** beta * nll).mean()


@torch.no_grad()
def place_residuals(member: ThreeNetModel, graphs: list, batch_size: int = 512) -> tuple[torch.Tensor, torch.Tensor]:
    """(decoder input rows (P, W), place residuals (P, 2) dm) of a geo ``member`` over the placements
    of ``graphs`` that stood, each on the measured geometry before it (``geo``)."""
    if getattr(member, "e1_mode", None) != "geo":
        raise ValueError("a noise head needs a geo model (e1='geo')")
    member.eval()
    inputs, res = [], []
    for batch in DataLoader(graphs, batch_size=batch_size):
        rows = query_rows(batch)
        x, new = member.normed(batch)
        inp = member.net_e1.decoder_input(torch.cat([x, batch.geo], 1), new, batch, rows)
        place = member.net_e1.decoder(inp)
        target = batch.e1[rows.last] - batch.geo[rows.last]
        stood = batch.e3 < 0.5
        inputs.append(inp[stood])
        res.append((target - place)[stood])
    return torch.cat(inputs), torch.cat(res)


def fit_noise(inputs: torch.Tensor, residuals: torch.Tensor, val: tuple[torch.Tensor, torch.Tensor] | None = None,
              epochs: int = 40, batch_size: int = 1024, lr: float = 3e-3, hidden: int = 64,
              seed: int = 0) -> tuple[PlaceNoise, dict]:
    """A :class:`PlaceNoise` fitted to (``inputs``, ``residuals``) by the Laplace NLL (Adam, cosine
    schedule); ``val``: rows to report the NLL on (and keep the best epoch by). Returns the head
    and {"train_nll", "val_nll", "constant_nll", "best_epoch"} (``constant_nll``: one scale for
    every row, the mean |residual| of the training rows, scored on the validation rows)."""
    g = torch.Generator().manual_seed(seed)
    torch.manual_seed(seed)
    head = PlaceNoise(inputs.shape[1], hidden)
    opt = torch.optim.Adam(head.parameters(), lr=lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, epochs)
    vx, vr = val if val is not None else (inputs, residuals)
    best, best_state, best_epoch = float("inf"), None, 0
    train_nll = float("nan")
    for epoch in range(epochs):
        head.train()
        order = torch.randperm(len(inputs), generator=g)
        total = 0.0
        for start in range(0, len(order), batch_size):
            i = order[start:start + batch_size]
            loss = laplace_nll(head(inputs[i]), residuals[i])
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(i)
        sched.step()
        train_nll = total / len(inputs)
        head.eval()
        with torch.no_grad():
            v = float(laplace_nll(head(vx), vr))
        if v < best:
            best, best_epoch = v, epoch
            best_state = {k: t.clone() for k, t in head.state_dict().items()}
    assert best_state is not None, "no epoch gave a finite validation loss"
    head.load_state_dict(best_state)
    head.eval()
    const = residuals.abs().mean(0).clamp_min(MIN_SCALE)
    return head, {"train_nll": train_nll, "val_nll": best, "best_epoch": best_epoch,
                  "constant_nll": float(laplace_nll(const.expand_as(vr), vr))}


def save_heads(path: str | Path, heads: list[PlaceNoise], members: list[str]) -> None:
    torch.save({"members": members, "heads": [{"width": h.width, "hidden": h.hidden, "state": h.state_dict()}
                                              for h in heads]}, path)


def attach_heads(path: str | Path, members: Sequence[nn.Module], names: list[str]) -> bool:
    """Give each member its head from ``path`` (``member.noise``); False when there is no file.
    The file must name the same members in the same order."""
    path = Path(path)
    if not path.exists():
        return False
    saved = torch.load(path, weights_only=True)
    if saved["members"] != names:
        raise ValueError(f"{path}: fitted for members {saved['members']}, not {names}")
    for m, h in zip(members, saved["heads"]):
        head = PlaceNoise(h["width"], h["hidden"])
        head.load_state_dict(h["state"])
        head.eval()
        m.noise = head
    return True
