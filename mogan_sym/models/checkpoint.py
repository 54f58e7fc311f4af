"""Saving and loading models with their JSON cards; every failure is one line naming the file.

A checkpoint ``<folder>/model.pt`` is a ``torch.save`` of plain data (loaded with ``weights_only=True``):
its format tag, the model's registry name and constructor config, the edge rule, the mode's
action list, the autoencoder hash its features came from, and the weights. The card
``<folder>/card.json`` beside it (one checkpoint per folder) holds what a reader wants to know (data, metrics, parameter count,
the command that made it).
"""

from __future__ import annotations

import json
from pathlib import Path

import torch

from mogan_sym.errors import MoganError
from mogan_sym.models.autoencoder import AutoEncoder, state_sha256
from mogan_sym.models.base import EffectModel
from mogan_sym.models.registry import MODELS, make_model

FORMAT = "mogan_sym/effect-model/1"
AE_FORMAT = "mogan_sym/autoencoder/1"


class ModelError(MoganError):
    """A checkpoint that is missing, corrupt, for another architecture, or for another encoder."""


def _atomic_save(obj: dict, path: Path) -> None:
    tmp = path.with_name(path.name + ".tmp")
    torch.save(obj, tmp)
    tmp.replace(path)


def card_path(checkpoint: str | Path) -> Path:
    """Where the card of a checkpoint lives: ``card.json`` in its folder."""
    return Path(checkpoint).parent / "card.json"


def read_card(checkpoint: str | Path) -> dict:
    """The card of a checkpoint; a missing or unreadable one is a :class:`ModelError` naming it."""
    path = card_path(checkpoint)
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise ModelError(str(path), f"no card beside {checkpoint} (is that a trained checkpoint?)") from None
    except (OSError, ValueError) as e:
        raise ModelError(str(path), f"unreadable card ({type(e).__name__})") from None


def write_card(path: Path, card: dict) -> None:
    card_path(path).write_text(json.dumps(card, indent=1, sort_keys=True) + "\n")


def save_autoencoder(path: str | Path, ae: AutoEncoder, card: dict) -> str:
    """Save the autoencoder and its card; returns its weight hash."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    sha = state_sha256(ae)
    _atomic_save({"format": AE_FORMAT, "config": ae.config(), "sha256": sha, "state_dict": ae.state_dict()}, path)
    write_card(path, {**card, "sha256": sha, "parameters": sum(p.numel() for p in ae.parameters())})
    return sha


def _read(path: Path, fmt: str) -> dict:
    where = str(path)
    if not path.exists():
        raise ModelError(where, "no such checkpoint")
    try:
        obj = torch.load(path, map_location="cpu", weights_only=True)
    # torch.load on arbitrary bytes fails in many ways (KeyError, AssertionError, UnpicklingError,
    # RuntimeError...); every one of them, for this call alone, means the file is not a checkpoint
    except Exception as e:  # noqa: BLE001
        raise ModelError(where, f"corrupt or truncated checkpoint ({type(e).__name__})") from None
    if not isinstance(obj, dict) or obj.get("format") != fmt:
        raise ModelError(where, f"not a {fmt} checkpoint")
    return obj


def load_autoencoder(path: str | Path) -> AutoEncoder:
    path = Path(path)
    obj = _read(path, AE_FORMAT)
    try:
        ae = AutoEncoder(**obj["config"])
        ae.load_state_dict(obj["state_dict"])
    except (KeyError, TypeError, RuntimeError) as e:
        raise ModelError(str(path), f"weights do not fit the autoencoder ({str(e).splitlines()[0]})") from None
    if state_sha256(ae) != obj.get("sha256"):
        raise ModelError(str(path), "weights do not match their recorded hash")
    ae.eval()
    return ae


def save_model(path: str | Path, model: EffectModel, *, edges: str, actions: list[str], ae_sha256: str,
               card: dict) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    _atomic_save({"format": FORMAT, "name": model.name, "config": model.config, "edges": edges,
                  "actions": actions, "ae_sha256": ae_sha256, "state_dict": model.state_dict()}, path)
    write_card(path, {**card, "model": model.name, "edges": edges, "ae_sha256": ae_sha256,
                      "parameters": model.parameter_count()})


# MOGAN options this code does not build, at the value that builds nothing (every shipped checkpoint's)
RETIRED = {"position": False, "readout": "pool", "stack_prior": None, "geo_train": "measured", "e1_nll": None}


def _current_options(where: str, cfg: dict) -> dict:
    """A checkpoint's constructor config without the retired options; one that uses one is refused."""
    for key, off in RETIRED.items():
        if key in cfg and cfg.pop(key) != off:
            raise ModelError(where, f"trained with the MOGAN option {key}, which this code does not build")
    return cfg


def load_model(path: str | Path, ae_sha256: str | None = None) -> tuple[EffectModel, dict]:
    """The model and its metadata (edges, actions, ae_sha256); refused if built on another encoder."""
    path = Path(path)
    where = str(path)
    obj = _read(path, FORMAT)
    name = obj.get("name")
    if name not in MODELS:
        raise ModelError(where, f"unknown model {name!r}")
    try:
        cfg = _current_options(where, dict(obj["config"]))
        model = make_model(name, cfg.pop("feat_dim"), **cfg)
        model.load_state_dict(obj["state_dict"])
    except (KeyError, TypeError, RuntimeError) as e:
        raise ModelError(where, f"weights do not fit a {name} of this shape ({str(e).splitlines()[0][:120]})") from None
    if ae_sha256 is not None and obj.get("ae_sha256") != ae_sha256:
        raise ModelError(where, "trained on features of another autoencoder "
                                f"({str(obj.get('ae_sha256'))[:12]}, not {ae_sha256[:12]}); retrain it")
    model.eval()
    return model, {k: obj[k] for k in ("edges", "actions", "ae_sha256")}
