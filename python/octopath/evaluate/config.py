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
import shutil
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, Iterator

from octopath import checks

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
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"name must be a non-empty string, got {self.name!r}")
        for group in GROUPS:
            if not isinstance(getattr(self, group), dict):
                raise ValueError(f"setting {self.name!r}: {group} must map route shapes to counts")
        if self.family not in ("streets", "indoor", "outdoor"):
            raise ValueError(f"setting {self.name!r}: unknown family {self.family!r}")
        for group in GROUPS:
            for shape, n in getattr(self, group).items():
                if isinstance(n, bool) or not isinstance(n, int) or n < 0:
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


@contextmanager
def _at(where: str) -> Iterator[None]:
    """Puts the key path ``where`` in front of the errors raised inside."""
    try:
        yield
    except (ValueError, TypeError) as e:
        message = str(e)
        raise ValueError(message if message.startswith(where) else f"{where}: {e}") from None


def _build(cls: type, d: Any, where: str) -> Any:
    if not isinstance(d, dict):
        raise ValueError(f"{where}: must be an object of keys, got {d!r}")
    names = {f.name for f in fields(cls)}
    unknown = sorted(set(d) - names)
    if unknown:
        raise ValueError(f"{where}: unknown keys {unknown} (known: {sorted(names)})")
    with _at(where):
        return cls(**d)


def config_from_dict(d: dict[str, Any]) -> ExperimentConfig:
    """An :class:`ExperimentConfig` from plain values (as in the JSON files), with every
    section checked against what it feeds (:func:`check_sections`)."""
    if not isinstance(d, dict):
        raise ValueError(f"config: must be an object of keys, got {type(d).__name__}")
    d = dict(d)
    if "settings" not in d:
        raise ValueError("config: an experiment config needs `settings`")
    if not isinstance(d["settings"], list):
        raise ValueError("config.settings: must be a list of settings")
    d["settings"] = [_build(Setting, s, f"config.settings[{i}]")
                     for i, s in enumerate(d["settings"])]  # fmt: skip
    names = [s.name for s in d["settings"]]
    if len(set(names)) != len(names):
        raise ValueError(f"config.settings: setting names must be distinct, got {names}")
    if "ablation" in d:
        d["ablation"] = _build(AblationConfig, d["ablation"], "config.ablation")
    if not isinstance(d.get("perturb", {}), dict):
        raise ValueError("config.perturb: must be an object of keys")
    bad = sorted(set(d.get("perturb", {})) - {"perturb_rate", "perturb_duration",
                                              "perturb_yaw_rate"})  # fmt: skip
    if bad:
        raise ValueError(f"config.perturb: unknown keys {bad} (known: perturb_rate, "
                         "perturb_duration, perturb_yaw_rate)")  # fmt: skip
    if "closed_loop" in d:
        d["closed_loop"] = _build(ClosedLoopConfig, d["closed_loop"], "config.closed_loop")
    cfg = _build(ExperimentConfig, d, "config")
    check_sections(cfg)
    return cfg


def check_sections(cfg: ExperimentConfig) -> None:
    """Builds what every section feeds — :class:`~octopath.data.dataset.DatasetConfig`,
    :class:`~octopath.nn.train.TrainConfig` and :class:`~octopath.nn.model.ModelConfig` for
    each trained method and ablation variant, the heat-map network's options,
    :class:`~octopath.HybridAStar` and Neural RRT* — so that a bad value fails before any work,
    with its key path (``config.octopath.model.hidden: ...``)."""
    import octopath as op
    from octopath.data.dataset import DatasetConfig
    from octopath.grid import GridSpec
    from octopath.nn.heatmap import NeuralRRTStar
    from octopath.nn.model import ModelConfig
    from octopath.nn.train import TrainConfig, can_mirror

    scalars = {
        "seed": (checks.integer, 0),
        "beam_width": (checks.integer, 1),
        "max_test_samples": (checks.integer, 0),
        "plot_samples": (checks.integer, 0),
    }
    for key, (check, low) in scalars.items():
        check(getattr(cfg, key), f"config.{key}", low)
    checks.real(cfg.duration, "config.duration", above=0.0)
    checks.real(cfg.azimuth_step, "config.azimuth_step", above=0.0)
    if cfg.workers is not None:
        checks.integer(cfg.workers, "config.workers", 1)
    a = cfg.ablation
    checks.integer(a.epochs, "config.ablation.epochs", 1)
    if not isinstance(a.models, list) or not isinstance(a.resolutions, list):
        raise ValueError("config.ablation: `models` and `resolutions` must be lists")
    for i, r in enumerate(a.resolutions):
        checks.real(r, f"config.ablation.resolutions[{i}]", above=0.0)
    if not isinstance(cfg.recordings, dict) or not all(
        isinstance(v, list) and all(isinstance(p, str) for p in v) for v in cfg.recordings.values()
    ):
        raise ValueError("config.recordings: must map names to lists of recording folders")

    if not isinstance(cfg.dataset, dict):
        raise ValueError("config.dataset: must be an object of keys")
    section = dict(cfg.dataset)
    if "seed" in section:
        raise ValueError("config.dataset.seed: the dataset uses the experiment's `seed`")
    if "grid" in section:
        section["grid"] = _build(GridSpec, section["grid"], "config.dataset.grid")
    data = _build(DatasetConfig, {**section, "seed": cfg.seed}, "config.dataset")
    grid = data.grid
    sizes = {"rows": grid.rows, "cols": grid.cols, "tau_in": data.tau_in,
             "tau_out": data.tau_out}  # fmt: skip

    def model(overrides: Any, where: str) -> None:
        if not isinstance(overrides, dict):
            raise ValueError(f"{where}: must be an object of keys, got {overrides!r}")
        taken = sorted(set(overrides) & set(sizes))
        if taken:
            raise ValueError(f"{where}: {taken} come from the dataset, not the model")
        _build(ModelConfig, {**sizes, **overrides}, where)

    def training(overrides: dict[str, Any], where: str) -> TrainConfig:
        train = _build(TrainConfig, {"seed": cfg.seed, **overrides}, where)
        if train.mirror and not can_mirror(grid):
            raise ValueError(f"{where}.mirror: needs a grid symmetric about the ego x axis "
                             f"(y_min = -cols·cell/2), got {grid}")  # fmt: skip
        return train

    model(training(cfg.octopath, "config.octopath").model, "config.octopath.model")
    model(training(cfg.regression, "config.regression").model, "config.regression.model")
    heat = dict(training(cfg.heatmap, "config.heatmap").model)
    unknown = sorted(set(heat) - {"width", "clearance"})
    if unknown:
        raise ValueError(f"config.heatmap.model: unknown keys {unknown} (known: clearance, width)")
    if "width" in heat:
        checks.integer(heat["width"], "config.heatmap.model.width", 1)
    if "clearance" in heat:
        checks.integer(heat["clearance"], "config.heatmap.model.clearance", 0)
    for i, variant in enumerate(a.models):
        where = f"config.ablation.models[{i}]"
        if not isinstance(variant, dict):
            raise ValueError(f"{where}: must be an object of model keys, got {variant!r}")
        model({**cfg.octopath.get("model", {}), **variant}, where)

    if not isinstance(cfg.hybrid_astar, dict):
        raise ValueError("config.hybrid_astar: must be an object of keys")
    with _at("config.hybrid_astar"):
        op.HybridAStar(
            op.SkidSteer.scout2(),
            **{"unknown_is_occupied": False, "time_budget": 0.5, **cfg.hybrid_astar},
        )
    if not isinstance(cfg.rrt, dict):
        raise ValueError("config.rrt: must be an object of keys")
    if "seed" in cfg.rrt:
        raise ValueError("config.rrt.seed: Neural RRT* uses the experiment's `seed`")
    with _at("config.rrt"):
        NeuralRRTStar(grid, None, **cfg.rrt)
    with _at("config.perturb"):
        op.Simulator("indoor", None, **perturb_kwargs(cfg))


@dataclass(frozen=True)
class Stage:
    """What one stage of :func:`octopath.evaluate.experiment.run` reads and writes, for
    reusing a run folder (:func:`stale_stages`)."""

    keys: tuple[str, ...]
    """Top-level config keys it reads."""
    needs: tuple[str, ...] = ()
    """Stages whose outputs it reads."""
    outputs: tuple[str, ...] = ()
    """Glob patterns, under the run folder, of what it keeps between runs."""


STAGES: dict[str, Stage] = {
    "simulate": Stage(
        ("settings", "seed", "duration", "azimuth_step", "perturb"), (), ("recordings",)
    ),
    "dataset": Stage(("dataset", "recordings"), ("simulate",), ("dataset", "dataset-*")),
    "octopath": Stage(("octopath",), ("dataset",), ("models/octopath",)),
    "regression": Stage(("regression",), ("dataset",), ("models/regression",)),
    "heatmap": Stage(("heatmap",), ("dataset",), ("models/heatmap",)),
    "export": Stage(("beam_width",), ("octopath",), ("models/octopath/onnx",)),
    "evaluate": Stage(
        ("hybrid_astar", "rrt", "max_test_samples", "beam_width"),
        ("export", "regression", "heatmap"),
    ),
    "closed_loop": Stage(
        ("closed_loop", "beam_width", "hybrid_astar", "rrt"),
        ("export", "regression", "heatmap"),
        ("closed_loop",),
    ),
    "ablation": Stage(("ablation", "octopath"), ("dataset",), ("ablation",)),
    "report": Stage(("plot_samples",), ("evaluate", "closed_loop", "ablation")),
}
"""Every stage in run order (a stage's ``needs`` come before it). Stages without outputs are
redone on every run. A key that no stage lists cannot change in a reused folder."""

IGNORED_KEYS = ("workers",)
"""Keys that change how a run works, not what it computes."""


def stale_stages(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    """The stages to redo when a run folder made with config ``old`` is run with ``new``
    (plain dicts, as in ``config.json``): those reading a changed key and those that need a
    stale stage. Raises ``ValueError`` when the recordings would change (the folder cannot be
    reused) or when a key no stage lists changed."""
    changed = {k for k in set(old) | set(new) if old.get(k) != new.get(k)} - set(IGNORED_KEYS)
    unlisted = sorted(changed - {k for s in STAGES.values() for k in s.keys})
    if unlisted:
        raise ValueError(f"config.{unlisted[0]} differs from the run in this folder and "
                         "no stage can redo it; use a new folder")  # fmt: skip
    stale: list[str] = []
    for name, stage in STAGES.items():
        if changed & set(stage.keys) or set(stage.needs) & set(stale):
            stale.append(name)
    if "simulate" in stale:
        key = sorted(changed & set(STAGES["simulate"].keys))[0]
        raise ValueError(f"config.{key} differs from the run in this folder, and the "
                         "recordings depend on it; use a new folder")  # fmt: skip
    return stale


def clear_stages(root: str | os.PathLike[str], stages: list[str]) -> None:
    """Removes what ``stages`` keep in the run folder ``root``, so the run redoes them."""
    root = Path(root)
    for name in stages:
        for pattern in STAGES[name].outputs:
            for path in sorted(root.glob(pattern)):
                if path.is_dir():
                    shutil.rmtree(path)
                else:
                    path.unlink()


def builtin_config(name: str) -> Path:
    """The path of a shipped config (``demo`` or ``full``)."""
    path = Path(__file__).resolve().parents[1] / "configs" / f"{name}.json"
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


def perturb_kwargs(cfg: ExperimentConfig) -> dict[str, Any]:
    """The :class:`~octopath.Simulator` keywords of the training drives' perturbations (the
    duration pair as a tuple, as JSON keeps it as a list)."""
    kw = dict(cfg.perturb)
    if "perturb_duration" in kw and isinstance(kw["perturb_duration"], list):
        kw["perturb_duration"] = tuple(kw["perturb_duration"])
    return kw
