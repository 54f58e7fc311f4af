"""The single-object autoencoder: a 32x32 normalised depth crop <-> a latent of 4 (the paper's
encoder of linear layers 256, 256, 64; decoder mirrored)."""

from __future__ import annotations

import hashlib
import time

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from mogan_sym.models.crop_geometry import NAMES as GEOMETRY


class AutoEncoder(nn.Module):
    """Linear encoder 1024-256-256-64-4 and its mirror, LeakyReLU between layers.

    With ``geometry_window`` (the crops' metric side) the objects' features carry the sizes measured from the
    crop as well (``models/crop_geometry.py``): the window is kept as a buffer, so it is saved with the weights
    and changes their hash -- a model trained on those features will not load beside the plain autoencoder.
    """

    def __init__(self, size: int = 32, latent: int = 4, geometry_window: float | None = None) -> None:
        super().__init__()
        self.size, self.latent = size, latent
        self.geometry_window = geometry_window
        if geometry_window is not None:
            self.register_buffer("geometry", torch.tensor([float(geometry_window)]))
        d = size * size
        act = nn.LeakyReLU
        self.encoder = nn.Sequential(nn.Flatten(), nn.Linear(d, 256), act(), nn.Linear(256, 256), act(),
                                     nn.Linear(256, 64), act(), nn.Linear(64, latent))
        self.decoder = nn.Sequential(nn.Linear(latent, 64), act(), nn.Linear(64, 256), act(),
                                     nn.Linear(256, 256), act(), nn.Linear(256, d), nn.Sigmoid())

    def encode(self, crops: torch.Tensor) -> torch.Tensor:
        return self.encoder(crops)

    def forward(self, crops: torch.Tensor) -> torch.Tensor:
        return self.decoder(self.encoder(crops)).view(-1, self.size, self.size)

    @property
    def code_dim(self) -> int:
        """The width of an object's code before its depth range: the latent, and the crop's sizes if measured."""
        return self.latent + (len(GEOMETRY) if self.geometry_window is not None else 0)

    def config(self) -> dict:
        return {"size": self.size, "latent": self.latent,
                **({"geometry_window": self.geometry_window} if self.geometry_window is not None else {})}


def state_sha256(model: nn.Module) -> str:
    """A hash of a model's weights: models trained on its features record it."""
    h = hashlib.sha256()
    for k, v in sorted(model.state_dict().items()):
        h.update(k.encode())
        h.update(v.detach().cpu().numpy().tobytes())
    return h.hexdigest()


def train_autoencoder(crops: np.ndarray, seed: int = 42, epochs: int = 150, batch: int = 128, lr: float = 2e-3,
                      progress: bool = True, geometry_window: float | None = None) -> tuple[AutoEncoder, dict]:
    """An autoencoder fitted to ``crops`` (N, 32, 32) and its held-out reconstruction error."""
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(crops))
    n_val = max(1, len(crops) // 10)
    val, train = torch.from_numpy(crops[order[:n_val]]), torch.from_numpy(crops[order[n_val:]])
    model = AutoEncoder(crops.shape[1], geometry_window=geometry_window)
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    sched = torch.optim.lr_scheduler.StepLR(opt, step_size=5, gamma=0.95)
    gen = torch.Generator().manual_seed(seed)
    start = time.perf_counter()
    best, best_state = float("inf"), None
    for _ in tqdm(range(epochs), desc="autoencoder", disable=not progress):
        model.train()
        for idx in torch.randperm(len(train), generator=gen).split(batch):
            x = train[idx]
            loss = nn.functional.mse_loss(model(x), x)
            opt.zero_grad()
            loss.backward()
            opt.step()
        sched.step()
        model.eval()
        with torch.no_grad():
            v = nn.functional.mse_loss(model(val), val).item()
        if v < best:
            best, best_state = v, {k: t.clone() for k, t in model.state_dict().items()}
    assert best_state is not None, "no epoch gave a finite validation loss"
    model.load_state_dict(best_state)
    model.eval()
    return model, {"val_mse": best, "train_crops": int(len(train)), "val_crops": int(n_val),
                   "seconds": time.perf_counter() - start}
