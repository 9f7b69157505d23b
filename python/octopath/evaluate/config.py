"""The configuration of an experiment (paper §5): what to simulate, how to build the data, how
to train every learned method and how to evaluate them. It lives in one JSON file —
``octopath/configs/demo.json`` is the demo's, ``full.json`` the documented larger run — that a
user copies and scales up; :func:`load_config` refuses unknown keys so typos do not pass.

Settings mirror the paper's three (simulation streets, indoor, outdoor). Each lists route
shapes and episode counts for training, for held-out *test* scenarios (the same kind of map,
new seeds: other routes and obstacle placements) and for a held-out *map* never seen in
training (the indoor hallway, as the paper did; the highway for streets). One network is
trained on the training scenarios of every setting together and evaluated per setting.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, field, fields
from importlib import resources
from pathlib import Path
from typing import Any

GROUPS = ("train", "test", "heldout")
DEFAULT_CLOSED_LOOP = ("OctoPath", "OctoPath masked", "Hybrid A*", "Regression", "Neural RRT*",
                       "Follow route", "DWA", "MPPI")  # fmt: skip


@dataclass(frozen=True)
class Setting:
    """One of the paper's settings: a simulator family and its scenarios."""

    name: str
    family: str
    train: dict[str, int]
    """Route shape → number of training episodes (with two or more, the last validates)."""
    test: dict[str, int]
    """Route shape → number of held-out test episodes (new seeds)."""
    heldout: dict[str, int] = field(default_factory=dict)
    """Route shape → episodes of a map kept out of training."""

    def __post_init__(self) -> None:
        if self.family not in ("streets", "indoor", "outdoor"):
            raise ValueError(f"setting {self.name!r}: unknown family {self.family!r}")
        for group in GROUPS:
            for shape, n in getattr(self, group).items():
                if not isinstance(n, int) or n < 0:
                    raise ValueError(f"setting {self.name!r}: {group}[{shape!r}] must be >= 0")
        if sum(self.train.values()) < 1 or sum(self.test.values()) + sum(self.heldout.values()) < 1:
            raise ValueError(f"setting {self.name!r} needs training and test episodes")


@dataclass(frozen=True)
class AblationConfig:
    """The ablation of §5.4: each variant is trained for ``epochs`` from the same data."""

    epochs: int = 8
    models: list[dict[str, Any]] = field(default_factory=list)
    """Model overrides (``layers``, ``hidden``, ``cell``) per variant; ``{}`` is the default."""
    resolutions: list[float] = field(default_factory=list)
    """Further octree resolutions (m); each rebuilds the dataset from the same drives."""


@dataclass(frozen=True)
class ClosedLoopConfig:
    """The closed-loop stage (:mod:`octopath.evaluate.closed_loop`)."""

    episodes: int = 1
    """Held-out drives per setting driven by every method (test scenarios first); 0 skips
    the stage."""
    duration: float = 0.0
    """Length of each drive (s); 0 takes the experiment's ``duration``."""
    methods: list[str] = field(default_factory=lambda: list(DEFAULT_CLOSED_LOOP))
    controller: dict[str, Any] = field(default_factory=dict)
    """:class:`~octopath.control.TrackingController` keywords."""
    control_rate: float = 20.0
    """Control commands per second (Hz)."""

    def __post_init__(self) -> None:
        from octopath.evaluate.methods import CLOSED_LOOP

        if not isinstance(self.episodes, int) or self.episodes < 0:
            raise ValueError(f"closed_loop.episodes must be a whole number >= 0, got "
                             f"{self.episodes!r}")  # fmt: skip
        if not (self.duration >= 0 and self.control_rate > 0):
            raise ValueError("closed_loop.duration must be >= 0 and control_rate > 0")
        unknown = [m for m in self.methods if m not in CLOSED_LOOP]
        if unknown:
            raise ValueError(f"closed_loop.methods: unknown {unknown} (known: {list(CLOSED_LOOP)})")
        from octopath.control import TrackingController

        try:
            TrackingController(**self.controller)
        except (TypeError, ValueError) as e:
            raise ValueError(f"closed_loop.controller: {e}") from None


@dataclass(frozen=True)
class ExperimentConfig:
    """Everything an experiment needs; the exact file is copied into its report."""

    settings: list[Setting]
    seed: int = 0
    duration: float = 30.0
    """Episode length (s)."""
    azimuth_step: float = 0.2
    """LiDAR azimuth step (deg); 0.4 halves the points per scan."""
    dataset: dict[str, Any] = field(default_factory=dict)
    """:class:`~octopath.data.dataset.DatasetConfig` overrides (``resolution``, ...)."""
    octopath: dict[str, Any] = field(default_factory=dict)
    """:class:`~octopath.nn.train.TrainConfig` overrides for OctoPath (``model`` inside)."""
    regression: dict[str, Any] = field(default_factory=dict)
    heatmap: dict[str, Any] = field(default_factory=dict)
    """Training of the Neural RRT* heat-map CNN."""
    ablation: AblationConfig = field(default_factory=AblationConfig)
    beam_width: int = 5
    hybrid_astar: dict[str, Any] = field(default_factory=dict)
    """:class:`~octopath.HybridAStar` keywords for the baseline."""
    rrt: dict[str, Any] = field(default_factory=dict)
    """Neural RRT* keywords (``max_iterations``, ``time_budget``)."""
    max_test_samples: int = 0
    """Per setting and group, evenly spaced; 0 keeps every sample."""
    plot_samples: int = 3
    workers: int | None = None
    recordings: dict[str, list[str]] = field(default_factory=dict)
    """Extra test groups of recorded drives (e.g. imported ROS 2 bags): name → folders."""
    perturb: dict[str, Any] = field(default_factory=dict)
    """Perturbations of the expert's training drives (:class:`~octopath.Simulator` keywords
    ``perturb_rate``, ``perturb_duration``, ``perturb_yaw_rate``): recoveries in the data."""
    closed_loop: ClosedLoopConfig = field(default_factory=ClosedLoopConfig)
    """Closed-loop driving of held-out episodes by every method."""

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON values."""
        return json.loads(json.dumps(asdict(self)))


def _build(cls: type, d: dict[str, Any], where: str) -> Any:
    names = {f.name for f in fields(cls)}
    unknown = sorted(set(d) - names)
    if unknown:
        raise ValueError(f"{where}: unknown keys {unknown} (known: {sorted(names)})")
    return cls(**d)


def config_from_dict(d: dict[str, Any]) -> ExperimentConfig:
    """An :class:`ExperimentConfig` from plain values (as in the JSON files)."""
    d = dict(d)
    if "settings" not in d:
        raise ValueError("an experiment config needs `settings`")
    d["settings"] = [_build(Setting, s, "settings[]") for s in d["settings"]]
    names = [s.name for s in d["settings"]]
    if len(set(names)) != len(names):
        raise ValueError(f"setting names must be distinct, got {names}")
    if "ablation" in d:
        d["ablation"] = _build(AblationConfig, d["ablation"], "ablation")
    bad = sorted(set(d.get("perturb", {})) - {"perturb_rate", "perturb_duration",
                                              "perturb_yaw_rate"})  # fmt: skip
    if bad:
        raise ValueError(f"perturb: unknown keys {bad} (known: perturb_rate, perturb_duration, "
                         "perturb_yaw_rate)")  # fmt: skip
    if "closed_loop" in d:
        d["closed_loop"] = _build(ClosedLoopConfig, d["closed_loop"], "closed_loop")
    return _build(ExperimentConfig, d, "config")


def builtin_config(name: str) -> Path:
    """The path of a shipped config (``demo`` or ``full``)."""
    path = Path(str(resources.files("octopath") / "configs" / f"{name}.json"))
    if not path.is_file():
        raise FileNotFoundError(f"no built-in config {name!r} (have: demo, full)")
    return path


def load_config(path: str | os.PathLike[str]) -> ExperimentConfig:
    """Reads a JSON config (a path, or ``demo`` / ``full`` for the shipped ones)."""
    p = Path(path)
    if not p.exists() and str(path) in ("demo", "full"):
        p = builtin_config(str(path))
    try:
        d = json.loads(p.read_text())
    except ValueError as e:
        raise ValueError(f"{p}: not valid JSON ({e})") from None
    return config_from_dict(d)


def dataset_config(cfg: ExperimentConfig, resolution: float | None = None) -> Any:
    """The :class:`~octopath.data.dataset.DatasetConfig` of the run (``resolution`` overrides)."""
    from octopath.data.dataset import DatasetConfig
    from octopath.grid import GridSpec

    d = dict(cfg.dataset)
    if resolution is not None:
        d["resolution"] = resolution
    if "grid" in d:
        d["grid"] = GridSpec(**d["grid"])
    for key in ("z_band", "splits"):
        if key in d:
            d[key] = tuple(d[key])
    return DatasetConfig(seed=cfg.seed, **d)
