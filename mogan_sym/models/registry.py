"""Model names -> classes: ``--model mogan|mds|mogaan|moffan`` picks one."""

from __future__ import annotations

from mogan_sym.models.base import EffectModel
from mogan_sym.models.config import MODEL_NAMES
from mogan_sym.models.mds import Mds
from mogan_sym.models.moffan import Moffan
from mogan_sym.models.mogaan import Mogaan
from mogan_sym.models.mogan import Mogan

MODELS: dict[str, type[EffectModel]] = {m.name: m for m in (Mogan, Mds, Mogaan, Moffan)}
assert tuple(MODELS) == MODEL_NAMES, "models/config.py's MODEL_NAMES must list the registry's models"


def make_model(name: str, feat_dim: int, **config) -> EffectModel:
    if name not in MODELS:
        raise KeyError(f"unknown model {name!r} (known: {', '.join(MODELS)})")
    return MODELS[name](feat_dim, **config)
