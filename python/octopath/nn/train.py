"""Training (paper §4.2): NLL over the τo classes, Adam with learning rate 3e-4, teacher forcing.

Every epoch reports validation NLL and RMSE in metres (greedy decoding, cell centres against the
driven future), keeps the best weights, and stops early when validation NLL stops improving. The
checkpoint (model, optimiser, epoch, history, random states) is written atomically after every
epoch, so a killed run resumes where it was and loses at most one epoch. ``torchrun`` runs it
data-parallel (DistributedDataParallel; gloo on the CPU, NCCL on GPUs); rank 0 writes the files.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.distributed as dist
from torch import nn

from octopath.atomic import write_atomic
from octopath.data.samples import Samples, load_split
from octopath.nn.config import ModelConfig, TrainConfig, can_mirror
from octopath.nn.model import OctoPathNet
from octopath.progress import progress as progress_bar

CHECKPOINT = "checkpoint.pt"


def mirror_some(batch: tuple[torch.Tensor, ...], which: np.ndarray, cols: int
                ) -> tuple[torch.Tensor, ...]:  # fmt: skip
    """``(windows, route, labels, future)`` with the samples where ``which`` is true mirrored
    left-right: windows flip their columns, route and future negate y, and each label moves
    to the mirrored column of its row."""
    w, r, y, f = batch
    m = torch.from_numpy(which)
    flip = torch.tensor([1.0, -1.0])
    w = torch.where(m[:, None, None, None], w.flip(-1), w)
    r = torch.where(m[:, None, None], r * flip, r)
    f = torch.where(m[:, None, None], f * flip, f)
    row, col = torch.div(y, cols, rounding_mode="floor"), y % cols
    y = torch.where(m[:, None], row * cols + (cols - 1 - col), y)
    return w, r, y, f


def prepare(dataset: str | os.PathLike[str], cfg: TrainConfig
            ) -> tuple[Samples, Samples, np.random.Generator]:  # fmt: skip
    """What every trainer does first: threads, seeds, and the train and validation splits
    (refused when either is empty). Returns them with the NumPy generator of the run."""
    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    train_s, val_s = load_split(dataset, "train"), load_split(dataset, "val")
    if len(train_s) == 0 or len(val_s) == 0:
        raise ValueError(f"{dataset}: training needs train and validation samples "
                         f"(have {len(train_s)} and {len(val_s)})")  # fmt: skip
    return train_s, val_s, rng


class BestWeights:
    """Early stopping for the baselines' trainers: the best weights by a validation score
    (lower is better) and whether ``patience`` epochs went by without improvement."""

    def __init__(self, patience: int) -> None:
        self.patience = patience
        self.score = math.inf
        self.state: dict[str, torch.Tensor] | None = None
        self.waited = 0

    def update(self, score: float, model: nn.Module) -> bool:
        """Records an epoch's score (keeping the weights when it is the best); True when
        training should stop."""
        if score < self.score:
            self.score, self.waited = score, 0
            self.state = {k: v.clone() for k, v in model.state_dict().items()}
        else:
            self.waited += 1
        return self.waited >= self.patience


def model_config(samples: Samples, model: ModelConfig | dict[str, Any]) -> ModelConfig:
    """The network of a training run: a :class:`ModelConfig` as it is (its sizes checked
    against the dataset's), or overrides of one whose grid and horizons come from the dataset."""
    cfg = samples.config
    sizes = {"rows": cfg.grid.rows, "cols": cfg.grid.cols, "tau_in": cfg.tau_in,
             "tau_out": cfg.tau_out}  # fmt: skip
    if isinstance(model, ModelConfig):
        return model.fit(**sizes)
    return ModelConfig(**sizes, **model)


def tensors(s: Samples) -> tuple[torch.Tensor, ...]:
    """A split as torch tensors (windows, route, labels, future)."""
    return (torch.from_numpy(np.array(s.windows, np.float32)),
            torch.from_numpy(np.array(s.route, np.float32)),
            torch.from_numpy(np.array(s.labels, np.int64)),
            torch.from_numpy(np.array(s.future, np.float32)))  # fmt: skip


def evaluate(model: OctoPathNet, data: tuple[torch.Tensor, ...], centres: torch.Tensor,
             batch: int = 256) -> tuple[float, float]:  # fmt: skip
    """Mean NLL per step and RMSE (m) of greedy decoding on a split."""
    model.eval()
    nll, sq, n = 0.0, 0.0, 0
    windows, route, labels, future = data
    with torch.no_grad():
        for i in range(0, len(windows), batch):
            w, r, y, f = windows[i : i + batch], route[i : i + batch], labels[i : i + batch], \
                future[i : i + batch]  # fmt: skip
            logp = model(w, r, y)
            nll += float(nn.functional.nll_loss(logp.flatten(0, 1), y.flatten(), reduction="sum"))
            pred = centres[model.greedy(w, r)]
            sq += float(((pred - f) ** 2).sum())
            n += y.numel()
    return nll / max(n, 1), math.sqrt(sq / max(n, 1))


def _save_atomic(obj: Any, path: Path) -> None:
    write_atomic(path, lambda tmp: torch.save(obj, tmp))


def save_learning_curve(history: list[dict[str, float]], path: Path) -> None:
    """Train and validation NLL per epoch, as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    epochs = [h["epoch"] for h in history]
    ax.plot(epochs, [h["train_nll"] for h in history], label="train NLL")
    ax.plot(epochs, [h["val_nll"] for h in history], label="validation NLL")
    ax.set_xlabel("epoch")
    ax.set_ylabel("NLL per step")
    ax.grid(True, alpha=0.3)
    ax.legend()
    write_atomic(path, lambda tmp: fig.savefig(tmp, dpi=110, bbox_inches="tight"))
    plt.close(fig)


def train(dataset: str | os.PathLike[str], out: str | os.PathLike[str],
          cfg: TrainConfig | None = None, progress: bool = True) -> dict[str, Any]:  # fmt: skip
    """Trains (or resumes training) OctoPath on a dataset; returns the summary."""
    cfg = cfg or TrainConfig()
    out = Path(out)
    distributed = int(os.environ.get("WORLD_SIZE", "1")) > 1
    if distributed and not dist.is_initialized():
        dist.init_process_group("nccl" if torch.cuda.is_available() else "gloo")
    rank = dist.get_rank() if distributed else 0
    world = dist.get_world_size() if distributed else 1
    train_s, val_s, rng = prepare(dataset, cfg)
    mcfg = model_config(train_s, cfg.model)
    grid = train_s.config.grid
    if cfg.mirror and not can_mirror(grid):
        raise ValueError(f"mirror needs a grid symmetric about the ego x axis, got {grid}")
    model = OctoPathNet(mcfg, grid.origin_class())
    optim = torch.optim.Adam(model.parameters(), lr=cfg.lr)
    history: list[dict[str, float]] = []
    best = {"val_nll": math.inf, "epoch": 0, "state": None}
    start_epoch = 1
    ckpt_path = out / CHECKPOINT
    # What identifies a run; epochs and patience may change when a run is resumed or extended.
    identity = {k: v for k, v in asdict(cfg).items()
                if k not in ("epochs", "patience", "threads", "model")}  # fmt: skip
    meta = {"model": mcfg.to_dict(), "train": identity, "dataset": train_s.config.to_dict(),
            "start_class": grid.origin_class()}  # fmt: skip
    meta = json.loads(json.dumps(meta))  # plain JSON values, as stored
    if ckpt_path.exists():
        ckpt = torch.load(ckpt_path, weights_only=False)
        if _run_of(ckpt["meta"]) != meta:
            raise ValueError(f"{out} holds a run with other settings; use a new folder")
        model.load_state_dict(ckpt["model"])
        optim.load_state_dict(ckpt["optim"])
        history, best, start_epoch = ckpt["history"], ckpt["best"], ckpt["epoch"] + 1
        torch.set_rng_state(ckpt["torch_rng"])
        rng.bit_generator.state = ckpt["numpy_rng"]
    net: nn.Module = nn.parallel.DistributedDataParallel(model) if distributed else model
    train_t, val_t = tensors(train_s), tensors(val_s)
    centres = torch.from_numpy(grid.centres(np.arange(grid.num_classes)).astype(np.float32))
    if rank == 0:
        out.mkdir(parents=True, exist_ok=True)
    n = len(train_t[0])
    epochs_without = sum(1 for h in history if h["epoch"] > best["epoch"])
    for epoch in range(start_epoch, cfg.epochs + 1):
        if epochs_without >= cfg.patience:
            break
        model.train()
        order = torch.from_numpy(rng.permutation(n))
        order = order[rank::world]  # each rank its share of the same permutation
        total, count, t0 = 0.0, 0, time.perf_counter()
        batches = range(0, len(order), cfg.batch_size)
        bar = progress_bar(len(batches), f"epoch {epoch}", progress and rank == 0, "batch")
        for i in batches:
            idx = order[i : i + cfg.batch_size]
            w, r, y, _ = (t[idx] for t in train_t)
            if cfg.mirror:
                w, r, y, _ = mirror_some((w, r, y, _), rng.random(len(idx)) < 0.5, grid.cols)
            logp = net(w, r, y)
            loss = nn.functional.nll_loss(logp.flatten(0, 1), y.flatten())
            optim.zero_grad()
            loss.backward()
            optim.step()
            total += float(loss.detach()) * y.numel()
            count += y.numel()
            bar.update(1)
        bar.close()
        val_nll, val_rmse = evaluate(model, val_t, centres)
        seconds = time.perf_counter() - t0
        history.append({"epoch": epoch, "train_nll": total / max(count, 1), "val_nll": val_nll,
                        "val_rmse": val_rmse, "seconds": seconds,
                        "samples_per_s": count / mcfg.tau_out / seconds})  # fmt: skip
        if val_nll < best["val_nll"]:
            best = {"val_nll": val_nll, "epoch": epoch,
                    "state": {k: v.clone() for k, v in model.state_dict().items()}}  # fmt: skip
            epochs_without = 0
        else:
            epochs_without += 1
        if rank == 0:
            if progress:
                h = history[-1]
                print(f"epoch {epoch}: train NLL {h['train_nll']:.3f}, val NLL {val_nll:.3f}, "
                      f"val RMSE {val_rmse:.3f} m", flush=True)  # fmt: skip
            _save_atomic({"meta": meta, "model": model.state_dict(), "optim": optim.state_dict(),
                          "history": history, "best": best, "epoch": epoch,
                          "torch_rng": torch.get_rng_state(),
                          "numpy_rng": rng.bit_generator.state}, ckpt_path)  # fmt: skip
    summary = {"history": history, "best_epoch": best["epoch"], "best_val_nll": best["val_nll"]}
    if rank == 0:
        _save_atomic({"meta": meta, "model": best["state"] or model.state_dict()}, out / "model.pt")
        write_atomic(out / "history.json", json.dumps(summary, indent=2) + "\n")
        if history:
            save_learning_curve(history, out / "learning_curve.png")
    if distributed:
        dist.barrier()
    return summary


def _run_of(meta: dict[str, Any]) -> dict[str, Any]:
    """What identifies a checkpoint's run: its metadata without the training section's model
    (older checkpoints kept the model overrides there; ``meta["model"]`` holds the whole
    model either way)."""
    train = {k: v for k, v in meta.get("train", {}).items() if k != "model"}
    return {**meta, "train": train}


def load_model(path: str | os.PathLike[str]) -> tuple[OctoPathNet, dict[str, Any]]:
    """The trained network of ``model.pt`` (or a checkpoint) and its metadata, in eval mode.
    Raises ``FormatError`` naming the file when it is not one ``octopath train`` wrote."""
    from octopath.errors import FormatError

    try:
        ckpt = torch.load(path, weights_only=False)
    except OSError:
        raise
    except Exception as e:  # pickle, zip and torch errors of a file that is no checkpoint
        raise FormatError(f"{path}: not a model written by `octopath train` ({e})") from None
    try:
        meta = ckpt["meta"]
        model = OctoPathNet(ModelConfig(**meta["model"]), meta["start_class"])
        model.load_state_dict(ckpt["model"])
    except (KeyError, TypeError, ValueError, RuntimeError) as e:
        raise FormatError(f"{path}: not a model written by `octopath train` ({e})") from None
    return model.eval(), meta
