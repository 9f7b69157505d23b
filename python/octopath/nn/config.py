"""The networks' settings without PyTorch: :class:`ModelConfig` (sizes of OctoPath and the
regression baseline) and :class:`TrainConfig` (optimisation). Kept apart from the networks so
that an experiment's config is typed and checked where torch is not installed (a robot that only
serves ONNX, the aarch64 smoke test, the command line's defaults)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from octopath.checks import assign, boolean, integer, real

DATASET_SIZES = ("rows", "cols", "tau_in", "tau_out")
"""The :class:`ModelConfig` fields that come from the dataset (its grid and horizons)."""


@dataclass(frozen=True)
class ModelConfig:
    """Sizes of the network (defaults: 256 units, the paper's optimum)."""

    rows: int = 64
    cols: int = 64
    tau_in: int = 5
    tau_out: int = 10
    hidden: int = 256
    layers: int = 1
    cell: str = "lstm"
    window_embed: int = 64
    class_embed: int = 16
    route_scale: float = 8.0
    """Route points are divided by this (m) before entering the network."""
    position_head: bool = True
    """Add a located term to the output logits (see
    :meth:`octopath.nn.model.OctoPathNet.logits`)."""
    dropout: float = 0.0
    """Dropout on the window embedding and the context while training (identity when
    serving and in the exported graphs)."""

    def __post_init__(self) -> None:
        if self.cell not in ("lstm", "gru"):
            raise ValueError(f"ModelConfig.cell must be 'lstm' or 'gru', got {self.cell!r}")
        sizes = ("rows", "cols", "tau_in", "tau_out", "hidden", "layers", "window_embed",
                 "class_embed")  # fmt: skip
        assign(self, **{k: integer(getattr(self, k), f"ModelConfig.{k}", 1) for k in sizes})
        assign(
            self,
            route_scale=real(self.route_scale, "ModelConfig.route_scale", above=0.0),
            position_head=boolean(self.position_head, "ModelConfig.position_head"),
            dropout=real(self.dropout, "ModelConfig.dropout", minimum=0.0, below=1.0),
        )

    @property
    def num_classes(self) -> int:
        """Number of output classes (grid cells)."""
        return self.rows * self.cols

    def to_dict(self) -> dict:
        """Plain values, for checkpoints and metadata."""
        return asdict(self)

    def fit(self, rows: int, cols: int, tau_in: int, tau_out: int) -> ModelConfig:
        """This config checked against a dataset's sizes; raises ``ValueError`` naming the
        first that differs."""
        for key, value in zip(DATASET_SIZES, (rows, cols, tau_in, tau_out)):
            if getattr(self, key) != value:
                raise ValueError(f"ModelConfig.{key} is {getattr(self, key)}, the dataset's is "
                                 f"{value}")  # fmt: skip
        return self


@dataclass(frozen=True)
class TrainConfig:
    """Optimisation settings."""

    epochs: int = 30
    batch_size: int = 64
    lr: float = 3e-4
    patience: int = 5
    seed: int = 0
    threads: int | None = None
    model: ModelConfig | dict[str, Any] = field(default_factory=dict)
    """The network: a :class:`ModelConfig` (its sizes must match the dataset's), or
    overrides of its fields (hidden, layers, cell, ...; the sizes then come from the dataset).
    The heat-map CNN of Neural RRT* takes its own options here (``width``, ``clearance``)."""
    mirror: bool = False
    """Train on the left-right mirror image of a random half of every batch (a mirrored
    drive is as valid as the drive); needs a grid symmetric about the ego x axis."""

    def __post_init__(self) -> None:
        model = self.model
        if not isinstance(model, ModelConfig) and not (
            isinstance(model, dict) and all(isinstance(k, str) for k in model)
        ):
            raise ValueError(f"TrainConfig.model must be a ModelConfig or a dict of overrides, "
                             f"got {model!r}")  # fmt: skip
        threads = self.threads
        assign(
            self,
            epochs=integer(self.epochs, "TrainConfig.epochs", 1),
            batch_size=integer(self.batch_size, "TrainConfig.batch_size", 1),
            lr=real(self.lr, "TrainConfig.lr", above=0.0),
            patience=integer(self.patience, "TrainConfig.patience", 1),
            seed=integer(self.seed, "TrainConfig.seed", 0),
            threads=None if threads is None else integer(threads, "TrainConfig.threads", 1),
            mirror=boolean(self.mirror, "TrainConfig.mirror"),
        )


def can_mirror(grid: Any) -> bool:
    """Whether the grid is symmetric about the ego x axis (``y_min = −cols·cell/2``)."""
    return abs(grid.y_min + 0.5 * grid.cols * grid.cell) < 1e-9
