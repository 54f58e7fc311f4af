"""The one training loop every model shares: episode-wise split, batched PyG loading, Adam with
a step scheduler, early stopping on validation loss, a progress bar."""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch_geometric.loader import DataLoader
from tqdm import tqdm

from mogan_sym.models.base import EffectModel
from mogan_sym.models.losses import effect_loss
from mogan_sym.models.registry import make_model


@dataclass(frozen=True)
class TrainConfig:
    model: str = "mogan"
    edges: str = "chain:prev"
    batch_size: int = 32
    lr: float = 3e-3  # the paper's 1e-4 was for batch size 1; tuned here for batches of 32
    gamma: float = 0.95
    step_epochs: int = 2
    max_epochs: int = 400
    patience: int = 30
    max_seconds: float = 160.0
    seed: int = 42


def split_by_episode(graphs: list, seed: int = 42, val: float = 0.1, test: float = 0.1) -> tuple[list, list, list]:
    """Train / validation / test lists; all points of an episode fall in one part."""
    episodes = sorted({int(g.episode) for g in graphs})
    order = np.random.default_rng(seed).permutation(len(episodes))
    n_test, n_val = int(round(len(episodes) * test)), int(round(len(episodes) * val))
    part = {}
    for rank, idx in enumerate(order):
        part[episodes[idx]] = 2 if rank < n_test else 1 if rank < n_test + n_val else 0
    out: tuple[list, list, list] = ([], [], [])
    for g in graphs:
        out[part[int(g.episode)]].append(g)
    return out


def _stats(graphs: list) -> tuple[torch.Tensor, torch.Tensor]:
    x = torch.cat([torch.cat([g.x, g.new]) for g in graphs])
    return x.mean(0), x.std(0)


@torch.no_grad()
def mean_loss(model: EffectModel, graphs: list, batch_size: int = 512) -> float:
    model.eval()
    total, n = 0.0, 0
    for batch in DataLoader(graphs, batch_size=batch_size):
        loss, _ = effect_loss(model(batch), batch)
        total += float(loss) * batch.num_graphs
        n += batch.num_graphs
    return total / max(n, 1)


def train_model(train: list, val: list, feat_dim: int, cfg: TrainConfig = TrainConfig(),
                progress: bool = True, **model_config) -> tuple[EffectModel, dict]:
    """A model fitted on ``train`` with early stopping on ``val``; returns it and a training record."""
    torch.manual_seed(cfg.seed)
    model = make_model(cfg.model, feat_dim, **model_config)
    model.set_stats(*_stats(train))
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr)
    sched = torch.optim.lr_scheduler.StepLR(opt, step_size=cfg.step_epochs, gamma=cfg.gamma)
    loader = DataLoader(train, batch_size=cfg.batch_size, shuffle=True,
                        generator=torch.Generator().manual_seed(cfg.seed))
    best, best_epoch, best_state = float("inf"), 0, None
    start = time.perf_counter()
    epoch_times = []
    bar = tqdm(range(1, cfg.max_epochs + 1), desc=f"train {cfg.model}", disable=not progress)
    for epoch in bar:
        t = time.perf_counter()
        model.train()
        for batch in loader:
            loss, _ = effect_loss(model(batch), batch)
            opt.zero_grad()
            loss.backward()
            opt.step()
        sched.step()
        epoch_times.append(time.perf_counter() - t)
        v = mean_loss(model, val)
        if v < best:
            best, best_epoch = v, epoch
            best_state = {k: t.clone() for k, t in model.state_dict().items()}
        bar.set_postfix(val=f"{v:.4f}", best=f"{best:.4f}@{best_epoch}")
        if epoch - best_epoch >= cfg.patience or time.perf_counter() - start > cfg.max_seconds:
            break
    bar.close()
    model.load_state_dict(best_state)
    model.eval()
    return model, {"config": asdict(cfg), "epochs": epoch, "best_epoch": best_epoch, "val_loss": best,
                   "seconds": time.perf_counter() - start, "seconds_per_epoch": float(np.mean(epoch_times)),
                   "train_points": len(train), "val_points": len(val)}


def batch1_seconds_per_epoch(model: EffectModel, train: list, steps: int = 400, lr: float = 1e-4) -> float:
    """Seconds one epoch takes at batch size 1 (the paper's setting), timed on ``steps`` steps of a copy."""
    import copy

    m = copy.deepcopy(model)
    m.train()
    opt = torch.optim.Adam(m.parameters(), lr=lr)
    loader = DataLoader(train[:steps], batch_size=1, shuffle=False)
    t = time.perf_counter()
    for batch in loader:
        loss, _ = effect_loss(m(batch), batch)
        opt.zero_grad()
        loss.backward()
        opt.step()
    return (time.perf_counter() - t) / min(steps, len(train)) * len(train)
