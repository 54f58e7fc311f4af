"""The autoencoder latent of depth crops, for code that may not load models itself (the executor's
object identification)."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from mogan_sym.models.paths import AE_PATH


@lru_cache(maxsize=4)
def _autoencoder(path: str):
    from mogan_sym.models.checkpoint import load_autoencoder

    return load_autoencoder(path)


def latents(crops: np.ndarray, ae_path: str | Path = AE_PATH) -> np.ndarray:
    """(N, latent) codes of (N, size, size) normalised crops under the shipped autoencoder."""
    import torch

    ae = _autoencoder(str(ae_path))
    with torch.no_grad():
        return ae.encode(torch.as_tensor(np.asarray(crops, dtype=np.float32))).numpy()
