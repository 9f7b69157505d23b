"""A built dataset's splits read back as NumPy arrays (:class:`Samples`).

Kept apart from the builder (:mod:`octopath.data.dataset`), which runs the robot's own loop
(:class:`octopath.LocalPlanner`): training and evaluation read samples without importing the
planner, and the planner's models can import training without a circle.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from octopath.data.inputs import DatasetConfig

__all__ = ["FORMAT", "SPLITS", "VERSION", "Samples", "empty_arrays", "load_split"]

FORMAT = "octopath-dataset"
VERSION = 1
SPLITS = ("train", "val", "test")


def empty_arrays(cfg: DatasetConfig) -> dict[str, np.ndarray]:
    """The arrays of a split with no samples, shaped for ``cfg``."""
    g = cfg.grid
    return {"t": np.zeros(0), "pose": np.zeros((0, 3)),
            "windows": np.zeros((0, cfg.tau_in, g.rows, g.cols), np.float32),
            "route": np.zeros((0, cfg.tau_in + cfg.tau_out, 2), np.float32),
            "labels": np.zeros((0, cfg.tau_out), np.int32),
            "future": np.zeros((0, cfg.tau_out, 2), np.float32),
            "clamped": np.zeros(0, np.int32), "motion": np.zeros((0, 2))}  # fmt: skip


@dataclass
class Samples:
    """A split of a dataset as NumPy arrays (leading axis: samples)."""

    windows: np.ndarray
    route: np.ndarray
    labels: np.ndarray
    future: np.ndarray
    pose: np.ndarray
    t: np.ndarray
    recording: np.ndarray
    config: DatasetConfig
    motion: np.ndarray

    def __len__(self) -> int:
        return len(self.t)


def load_split(dataset: str | os.PathLike[str], split: str) -> Samples:
    """Loads one split (``train``, ``val``, ``test``) of a built dataset."""
    import polars as pl

    from octopath.errors import FormatError

    if split not in SPLITS:
        raise ValueError(f"split must be one of {SPLITS}, got {split!r}")
    dataset = Path(dataset)
    try:
        manifest = json.loads((dataset / "dataset.json").read_text())
    except (OSError, ValueError) as e:
        raise FormatError(f"{dataset}: not a finished dataset ({e})") from None
    if manifest.get("format") != FORMAT or manifest.get("version") != VERSION:
        raise FormatError(f"{dataset}: not an {FORMAT} v{VERSION} dataset")
    try:
        cfg = DatasetConfig.from_dict(manifest["config"])
        names = [n for n, s in manifest["splits"].items() if s == split]
    except (KeyError, TypeError, ValueError, AttributeError) as e:
        raise FormatError(f"{dataset}/dataset.json: bad config or splits ({e})") from None
    frames = [pl.read_parquet(dataset / f"{n}.parquet") for n in sorted(names)]
    g = cfg.grid
    if not frames or sum(len(f) for f in frames) == 0:
        e = empty_arrays(cfg)
        return Samples(e["windows"], e["route"], e["labels"], e["future"], e["pose"], e["t"],
                       np.zeros(0, dtype=object), cfg, e["motion"])  # fmt: skip
    df = pl.concat(frames)
    n = len(df)
    return Samples(
        windows=df["windows"].to_numpy().reshape(n, cfg.tau_in, g.rows, g.cols),
        route=df["route"].to_numpy().reshape(n, cfg.tau_in + cfg.tau_out, 2),
        labels=df["labels"].to_numpy().reshape(n, cfg.tau_out),
        future=df["future"].to_numpy().reshape(n, cfg.tau_out, 2),
        pose=df["pose"].to_numpy().reshape(n, 3),
        t=df["t"].to_numpy(),
        recording=df["recording"].to_numpy(),
        config=cfg,
        motion=df["motion"].to_numpy().reshape(n, 2),
    )
