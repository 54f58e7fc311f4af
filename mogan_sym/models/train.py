"""The one training loop every model shares: episode-wise split, batched PyG loading, Adam with
a step scheduler, early stopping on validation loss, a progress bar."""

from __future__ import annotations

import time
from dataclasses import asdict

import numpy as np
import torch
from torch_geometric.loader import DataLoader
from tqdm import tqdm

from mogan_sym.models.base import EffectModel
from mogan_sym.models.config import TrainConfig
from mogan_sym.models.losses import effect_loss
from mogan_sym.models.registry import make_model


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
def mean_loss(model: EffectModel, graphs: list, regression: str = "l1", batch_size: int = 512) -> dict[str, float]:
    """The mean of each loss part over ``graphs``."""
    model.eval()
    total: dict[str, float] = {}
    n = 0
    for batch in DataLoader(graphs, batch_size=batch_size):
        _, parts = effect_loss(model(batch), batch, regression)
        for key, v in parts.items():
            total[key] = total.get(key, 0.0) + v * batch.num_graphs
        n += batch.num_graphs
    return {key: v / max(n, 1) for key, v in total.items()}


def train_model(train: list, val: list, feat_dim: int, cfg: TrainConfig = TrainConfig(),
                progress: bool = True, **model_config) -> tuple[EffectModel, dict]:
    """A model fitted on ``train`` with early stopping on ``val``; returns it and a training record."""
    torch.manual_seed(cfg.seed)
    model = make_model(cfg.model, feat_dim, **model_config)
    model.set_stats(*_stats(train))
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    sched: torch.optim.lr_scheduler.LRScheduler
    if cfg.schedule == "cosine":
        sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=cfg.max_epochs)
    else:
        sched = torch.optim.lr_scheduler.StepLR(opt, step_size=cfg.step_epochs, gamma=cfg.gamma)
    curve: list[dict] = []
    probe = train[:: max(1, len(train) // max(len(val), 1))]  # a train sample as large as val
    loader = DataLoader(train, batch_size=cfg.batch_size, shuffle=True,
                        generator=torch.Generator().manual_seed(cfg.seed))
    groups = model.stopping_groups()
    best = {g: float("inf") for g in groups}
    best_epoch = {g: 0 for g in groups}
    best_state: dict[str, dict[str, torch.Tensor]] = {g: {} for g in groups}
    start = time.perf_counter()
    epoch_times = []
    bar = tqdm(range(1, cfg.max_epochs + 1), desc=f"train {cfg.model}", disable=not progress)
    for epoch in bar:
        t = time.perf_counter()
        model.train()
        for batch in loader:
            loss, _ = effect_loss(model(batch), batch, cfg.regression)
            opt.zero_grad()
            loss.backward()
            opt.step()
        sched.step()
        epoch_times.append(time.perf_counter() - t)
        parts = mean_loss(model, val, cfg.regression)
        if cfg.curve_every and (epoch % cfg.curve_every == 0 or epoch == 1):
            curve.append({"epoch": epoch, "lr": opt.param_groups[0]["lr"],
                          "train": _e1_by_size(model, probe), "val": _e1_by_size(model, val)})
        for g, keys in groups.items():
            v = sum(parts[k] for k in keys)
            if v < best[g]:
                best[g], best_epoch[g] = v, epoch
                best_state[g] = {k: w.clone() for k, w in model.state_dict().items() if k.startswith(g)}
        bar.set_postfix(val=" ".join(f"{best[g]:.4f}@{best_epoch[g]}" for g in groups))
        stale = all(epoch - e >= cfg.patience for e in best_epoch.values())
        if stale or time.perf_counter() - start > cfg.max_seconds:
            break
    bar.close()
    state = model.state_dict()
    for g in groups:
        state.update(best_state[g])
    model.load_state_dict(state)
    model.eval()
    return model, {"config": asdict(cfg), "epochs": epoch, "best_epoch": {g or "all": e for g, e in best_epoch.items()},
                   "val_loss": {g or "all": v for g, v in best.items()},
                   "seconds": time.perf_counter() - start, "seconds_per_epoch": float(np.mean(epoch_times)),
                   "train_points": len(train), "val_points": len(val), "curve": curve}


def _e1_by_size(model: EffectModel, graphs: list) -> dict[str, float]:
    from mogan_sym.models.metrics import errors_by_size

    return {str(k): v["e1_dm"] for k, v in errors_by_size(model, graphs).items() if v["e1_dm"] is not None}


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
