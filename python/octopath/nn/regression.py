"""The regression baseline (after Altché and de La Fortelle, 2017), trained on the same data.

OctoPath's encoder with a head that regresses the τo ego positions directly
(:class:`~octopath.nn.model.RegressionNet`), trained with MSE and Adam (learning rate 3e-4),
early stopping on validation RMSE. Where several ways around an obstacle are plausible, a
regression averages them — the paper's argument for classes; the evaluation shows whether it
holds.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict
from pathlib import Path
from typing import Any

import torch

from octopath.nn.model import RegressionNet
from octopath.nn.train import (
    BestWeights,
    TrainConfig,
    _save_atomic,
    can_mirror,
    mirror_some,
    model_config,
    prepare,
    tensors,
)
from octopath.progress import progress as progress_bar


def rmse(model: RegressionNet, data: tuple[torch.Tensor, ...], batch: int = 256) -> float:
    """RMSE (m) of the regressed points on a split."""
    model.eval()
    sq, n = 0.0, 0
    with torch.no_grad():
        for i in range(0, len(data[0]), batch):
            pred = model(data[0][i : i + batch], data[1][i : i + batch])
            sq += float(((pred - data[3][i : i + batch]) ** 2).sum())
            n += pred.shape[0] * pred.shape[1]
    return math.sqrt(sq / max(n, 1))


def train_regression(
    dataset: str | os.PathLike[str],
    out: str | os.PathLike[str],
    cfg: TrainConfig | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Trains the regression baseline; writes ``regression.pt`` and returns the history."""
    cfg = cfg or TrainConfig()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    train_s, val_s, rng = prepare(dataset, cfg)
    mcfg = model_config(train_s, cfg.model)
    grid = train_s.config.grid
    if cfg.mirror and not can_mirror(grid):
        raise ValueError(f"mirror needs a grid symmetric about the ego x axis, got {grid}")
    model = RegressionNet(mcfg)
    optim = torch.optim.Adam(model.parameters(), lr=cfg.lr)
    train_t, val_t = tensors(train_s), tensors(val_s)
    history: list[dict[str, float]] = []
    best = BestWeights(cfg.patience)
    bar = progress_bar(cfg.epochs, "regression", progress, "epoch")
    for epoch in range(1, cfg.epochs + 1):
        model.train()
        order = torch.from_numpy(rng.permutation(len(train_t[0])))
        total = 0.0
        for i in range(0, len(order), cfg.batch_size):
            idx = order[i : i + cfg.batch_size]
            w, r, y, f = (t[idx] for t in train_t)
            if cfg.mirror:
                w, r, y, f = mirror_some((w, r, y, f), rng.random(len(idx)) < 0.5, grid.cols)
            loss = torch.nn.functional.mse_loss(model(w, r), f)
            optim.zero_grad()
            loss.backward()
            optim.step()
            total += float(loss.detach()) * len(idx)
        val = rmse(model, val_t)
        history.append({"epoch": epoch, "train_mse": total / len(order), "val_rmse": val})
        bar.update(1)
        if best.update(val, model):
            break
    bar.close()
    meta = json.loads(json.dumps({"model": mcfg.to_dict(), "train": asdict(cfg),
                                  "dataset": train_s.config.to_dict()}))  # fmt: skip
    _save_atomic({"meta": meta, "model": best.state or model.state_dict()}, out / "regression.pt")
    return {"history": history, "best_val_rmse": best.score}


def load_regression(path: str | os.PathLike[str]) -> RegressionNet:
    """The trained regression baseline, in eval mode."""
    from octopath.nn.model import ModelConfig

    ckpt = torch.load(path, weights_only=False)
    model = RegressionNet(ModelConfig(**ckpt["meta"]["model"]))
    model.load_state_dict(ckpt["model"])
    return model.eval()
