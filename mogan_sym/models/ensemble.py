"""Deep ensembles: members of one architecture trained from different seeds on the same episode
split; their mean is the prediction and their spread the uncertainty.

A shipped model ``<folder>/model.pt`` is member 0; further members live in
``<folder>/ensemble/<name>/model.pt`` (each with its own card), and ``<folder>/ensemble/card.json``
holds what was fitted on validation data for the ensemble as a whole: a Platt scaling of the
mean collapse probability (``p = sigmoid(a logit(mean p) + b)``) and the factor by which the
members' E1 standard deviation is widened so that its intervals cover as often as they say
(see ``scripts/calibrate.py``).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from pathlib import Path
from typing import cast

import torch
from torch import nn

from mogan_sym.models.base import EffectModel, Prediction
from mogan_sym.models.checkpoint import ModelError, load_model
from mogan_sym.models.fused import FusedEnsemble, fusable
from mogan_sym.models.mogan import Mogan
from mogan_sym.models.noise import NOISE_FILE, attach_heads
from mogan_sym.models.prefix import query_rows

ENSEMBLE_DIR = "ensemble"


class Ensemble(nn.Module):
    """The mean of ``members`` (E1, E2, hit logits, collapse probability) with the members' E1
    spread (``Prediction.e1_std``, dm, widened by ``e1_scale``) and a calibrated collapse logit."""

    def __init__(self, members: Sequence[EffectModel], platt: tuple[float, float] = (1.0, 0.0), e1_scale: float = 1.0) -> None:
        super().__init__()
        self.members = nn.ModuleList(members)
        self.name = members[0].name
        self.e1_mode = getattr(members[0], "e1_mode", "node")
        self.shares_compounds = members[0].shares_compounds
        self.platt = platt
        self.e1_scale = e1_scale
        self._fusable = fusable(members)
        self._weights = list(self.state_dict(keep_vars=True).values())  # loading and training change them in place
        self._fused: tuple[tuple[int, ...], FusedEnsemble] | None = None  # (the weights' versions, the stack)

    def fused(self) -> FusedEnsemble | None:
        """The members as one stacked network (:mod:`mogan_sym.models.fused`) where that computes what
        they do, at inference only (no gradients, eval mode); rebuilt when any weight changed."""
        if not self._fusable or self.training or torch.is_grad_enabled() or any(
                getattr(m, "noise", None) is not None for m in self.members):  # heads attached after it was built
            return None
        version = tuple(t._version for t in self._weights)
        if self._fused is None or self._fused[0] != version:
            self._fused = (version, FusedEnsemble(self._mogans()))
        return self._fused[1]

    def compound_offsets(self, batch, known: torch.Tensor | None = None) -> torch.Tensor:
        """(N, K, 2): each member's compound offsets (rise and geo models; see ``Mogan.compound_offsets``)."""
        fused = self.fused()
        if fused is not None:
            return fused.compound_offsets(batch, known)
        return torch.stack([m.compound_offsets(batch, known) for m in self._mogans()], dim=1)

    def _mogans(self) -> list[Mogan]:
        """The members where they are MOGANs: those that fuse, and those with compound offsets (rise and geo)."""
        return cast("list[Mogan]", list(self.members))

    def raw(self, batch, offsets: torch.Tensor | None = None) -> list[Prediction]:
        kw = {"rows": query_rows(batch)} if self.shares_compounds else {}  # computed once for all members
        if offsets is not None and offsets.dim() == 3:  # each member's own (compound_offsets)
            return [m(batch, offsets=offsets[:, i], **kw) for i, m in enumerate(self.members)]
        if self.e1_mode == "geo" and offsets is not None:  # one compound for all (N, 2)
            return [m(batch, offsets=offsets, **kw) for m in self.members]
        return [m(batch, **kw) for m in self.members]

    def forward(self, batch, offsets: torch.Tensor | None = None) -> Prediction:
        fused = self.fused()
        if fused is not None:  # the members stacked into one network (no noise heads there)
            if offsets is None:
                offsets = fused.compound_offsets(batch)
            elif offsets.dim() == 2:  # one compound for all members
                offsets = offsets[:, None].expand(-1, len(self.members), -1)
            raw = fused(batch, offsets, query_rows(batch))
            e1, e2, hit, e3, noise = raw["e1"], raw["e2"], raw["hit"], raw["e3"], None
            place = raw["place"].permute(1, 0, 2) if "place" in raw else None
        else:
            preds = self.raw(batch, offsets)
            e1, e2, hit, e3 = (torch.stack([getattr(p, f) for p in preds]) for f in ("e1", "e2", "hit", "e3"))
            noise = _stacked([p.e1_noise for p in preds])
            place = _stacked([p.place for p in preds], dim=1)
        p3 = torch.sigmoid(e3).mean(0).clamp(1e-6, 1 - 1e-6)
        a, b = self.platt
        return Prediction(e1.mean(0), e2.mean(0), hit.mean(0), a * torch.logit(p3) + b,
                          e1_std=self._spread(e1, noise) * self.e1_scale, place=place)

    @staticmethod
    def _spread(e1: torch.Tensor, noise: torch.Tensor | None) -> torch.Tensor:
        """The members' E1 standard deviation (``e1`` (K, M, 2)); with noise heads (models/noise.py, their
        standard deviations ``noise`` (K, M, 2)) that of their mixture: sqrt(variance of the members' means + the
        mean of their noise variances)."""
        if noise is None:
            return e1.std(0, unbiased=False)
        return (e1.var(0, unbiased=False) + noise.pow(2).mean(0)).sqrt()

    @property
    def has_noise(self) -> bool:
        return getattr(self.members[0], "noise", None) is not None

    def parameter_count(self) -> int:
        return sum(p.numel() for p in self.parameters())


def _stacked(ts: list[torch.Tensor | None], dim: int = 0) -> torch.Tensor | None:
    """The members' tensors stacked, or None where the first has none (members are alike: all or none have one)."""
    return None if ts[0] is None else torch.stack([t for t in ts if t is not None], dim=dim)


def noise_path(model_path: str | Path) -> Path:
    """Where the noise heads of ``model_path``'s ensemble live (``ensemble/noise.pt``)."""
    return Path(model_path).parent / ENSEMBLE_DIR / NOISE_FILE


def noise_sha256(path: str | Path) -> str | None:
    """The hash of an ensemble's noise heads file (None: there is none)."""
    path = Path(path)
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.exists() else None


def member_paths(model_path: str | Path) -> list[Path]:
    """The checkpoint itself, then the members in its ``ensemble/`` folder (sorted by name)."""
    model_path = Path(model_path)
    return [model_path] + sorted((model_path.parent / ENSEMBLE_DIR).glob("*/model.pt"))


def ensemble_card(model_path: str | Path) -> dict:
    p = Path(model_path).parent / ENSEMBLE_DIR / "card.json"
    return json.loads(p.read_text()) if p.exists() else {}


def load_effect_model(model_path: str | Path, ae_sha256: str | None = None,
                      ensemble: bool = True, strict_calibration: bool = True) -> tuple[nn.Module, dict]:
    """The checkpoint's model, or (``ensemble`` and members beside it) the ensemble of them with
    the calibration in its card; members must share the edge rule and actions."""
    paths = member_paths(model_path) if ensemble else [Path(model_path)]
    loaded = [load_model(p, ae_sha256) for p in paths]
    model, meta = loaded[0]
    if len(loaded) == 1:
        return model, meta
    for p, (m, mt) in zip(paths[1:], loaded[1:]):
        if (mt["edges"], mt["actions"], m.name) != (meta["edges"], meta["actions"], model.name):
            raise ModelError(str(p), f"an ensemble member must be a {model.name} with the edges and actions of "
                                     f"{paths[0]}")
    members = [m for m, _ in loaded]
    names = [str(p.relative_to(Path(model_path).parent)) for p in paths]
    noise = noise_path(model_path)
    try:
        attach_heads(noise, members, names)
    except ValueError as e:
        raise ModelError(str(model_path), str(e)) from None
    cal = ensemble_card(model_path).get("calibration", {})
    if strict_calibration and cal.get("noise_sha256") != noise_sha256(noise):
        raise ModelError(str(noise.parent / "card.json"), "its calibration was fitted with other noise heads than "
                                                          f"{noise} holds: run scripts/calibrate.py --model {model_path}")
    ens = Ensemble(members, tuple(cal.get("platt", (1.0, 0.0))), float(cal.get("e1_scale", 1.0)))
    ens.eval()
    return ens, {**meta, "members": [str(p) for p in paths]}
