"""The configuration of an experiment (paper §5): what to simulate, how to build the data, how
to train every learned method and how to evaluate them. It lives in one JSON file —
``octopath/configs/demo.json`` is the demo's, ``full.json`` the documented larger run — that a
user copies and scales up.

Settings mirror the paper's three (simulation streets, indoor, outdoor). Each lists route
shapes and episode counts for training, for held-out *test* scenarios (the same kind of map,
new seeds: other routes and obstacle placements) and for a held-out *map* never seen in
training (the indoor hallway, as the paper did; the highway for streets). One network is
trained on the training scenarios of every setting together and evaluated per setting.

Every section is typed: ``dataset`` is a :class:`~octopath.data.inputs.DatasetConfig` (its
seed is the experiment's), ``octopath`` and ``regression`` are
:class:`~octopath.nn.config.TrainConfig` with a :class:`~octopath.nn.config.ModelConfig` (its
sizes are the dataset's), ``heatmap`` a ``TrainConfig`` with the CNN's options,
``hybrid_astar`` a :class:`HybridAStarConfig`, ``rrt`` an :class:`RRTConfig`, ``ablation`` and
``closed_loop`` their own. A JSON file gives each as an object of keys; making an
:class:`ExperimentConfig` builds and checks them all, so a typo or a bad value fails before any
work starts, naming its key path (``config.hybrid_astar.step_lenght: unknown key``). None of
this needs PyTorch, except the check of the ``rrt`` section against Neural RRT* (without torch,
which Neural RRT* needs to run, that section is checked for its keys only).
"""

from __future__ import annotations

import difflib
import json
import os
import warnings
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterator

from octopath import checks
from octopath.evaluate.stages import (  # noqa: F401 (their names, as before)
    IGNORED_KEYS,
    STAGES,
    Stage,
    clear_stages,
    stale_stages,
)

if TYPE_CHECKING:
    from octopath.data.inputs import DatasetConfig
    from octopath.nn.config import TrainConfig

GROUPS = ("train", "test", "heldout")
DEFAULT_CLOSED_LOOP = ("OctoPath", "OctoPath masked", "Hybrid A*", "Regression", "Neural RRT*",
                       "Follow route", "DWA", "MPPI")  # fmt: skip
HYBRID_ASTAR_DEFAULTS = {"unknown_is_occupied": False, "time_budget": 0.5}
"""What the evaluation gives hybrid A* unless the config says otherwise
(:func:`octopath.evaluate.methods.hybrid_astar`): a local window is mostly unobserved, so
unknown cells count as free, and half a second per plan."""
PERTURB_KEYS = ("perturb_rate", "perturb_duration", "perturb_yaw_rate")
RRT_SEED = "Neural RRT* uses the experiment's `seed`"


# -- key paths ---------------------------------------------------------------------------------


@contextmanager
def _at(where: str, cls: type | None = None) -> Iterator[None]:
    """Puts the key path ``where`` in front of the errors raised inside; a message that names
    a field of ``cls`` (``DatasetConfig.splits must ...``) names it by its path instead
    (``config.dataset.splits must ...``)."""
    try:
        yield
    except (ValueError, TypeError, OverflowError) as e:
        message = str(e)
        if message.startswith(where):
            raise ValueError(message) from None
        if cls is not None and message.startswith(f"{cls.__name__}."):
            rest = message[len(cls.__name__) :]  # ".splits[0] must ..."
            if rest[1:].split(" ")[0].split("[")[0].rstrip(":") in {f.name for f in fields(cls)}:
                raise ValueError(where + rest) from None
        if cls is not None and message.startswith(f"{cls.__name__}: "):
            message = message[len(cls.__name__) + 2 :]
        raise ValueError(f"{where}: {message}") from None


def _check_keys(d: Any, known: Any, where: str, reserved: dict[str, str] | None = None) -> None:
    """``d`` is an object whose keys are all ``known``; else a ``ValueError`` naming the path
    of the first that is not (``reserved`` keys: the reason they cannot be set here)."""
    if not isinstance(d, dict):
        raise ValueError(f"{where}: must be an object of keys, got {d!r}")
    for key in d:
        if reserved and key in reserved:
            raise ValueError(f"{where}.{key}: {reserved[key]}")
        if key not in known:
            close = difflib.get_close_matches(str(key), list(known), 1)
            hint = f"did you mean `{close[0]}`?" if close else f"known: {', '.join(sorted(known))}"
            raise ValueError(f"{where}.{key}: unknown key ({hint})")


def _typed(cls: type, value: Any, where: str, reserved: dict[str, str] | None = None,
           **derived: Any) -> Any:  # fmt: skip
    """``value`` as a ``cls``: an object of keys (as in JSON) is built with the ``derived``
    values added; a ``cls`` is kept. Errors name their key path under ``where``."""
    if isinstance(value, cls):
        return value
    _check_keys(value, {f.name for f in fields(cls)}, where, reserved)
    with _at(where, cls):
        return cls(**{**value, **derived})


def _tuples(obj: Any) -> None:
    """JSON lists as tuples (a footprint ``[4.3, 1.96]``), as the planners take them."""
    for f in fields(obj):
        value = getattr(obj, f.name)
        if isinstance(value, list):
            checks.assign(obj, **{f.name: tuple(value)})


# -- the sections ------------------------------------------------------------------------------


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
    """Model overrides (``layers``, ``hidden``, ``cell``) per variant, over the ``octopath``
    section's model; ``{}`` is that model."""
    resolutions: list[float] = field(default_factory=list)
    """Further octree resolutions (m); each rebuilds the dataset from the same drives."""

    def __post_init__(self) -> None:
        checks.integer(self.epochs, "AblationConfig.epochs", 1)
        if not isinstance(self.models, list) or not isinstance(self.resolutions, list):
            raise ValueError("AblationConfig: `models` and `resolutions` must be lists")
        for i, r in enumerate(self.resolutions):
            checks.real(r, f"AblationConfig.resolutions[{i}]", above=0.0)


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
        from octopath.control import TrackingController
        from octopath.evaluate.methods import CLOSED_LOOP

        checks.integer(self.episodes, "ClosedLoopConfig.episodes", 0)
        checks.real(self.duration, "ClosedLoopConfig.duration", minimum=0.0)
        checks.real(self.control_rate, "ClosedLoopConfig.control_rate", above=0.0)
        if not isinstance(self.methods, list):
            raise ValueError("ClosedLoopConfig.methods must be a list of method names")
        unknown = [m for m in self.methods if m not in CLOSED_LOOP]
        if unknown:
            raise ValueError(f"ClosedLoopConfig.methods: unknown {unknown} "
                             f"(known: {list(CLOSED_LOOP)})")  # fmt: skip
        if not isinstance(self.controller, dict):
            raise ValueError("ClosedLoopConfig.controller must be an object of keys")
        try:
            TrackingController(**self.controller)
        except (TypeError, ValueError) as e:
            raise ValueError(f"ClosedLoopConfig.controller: {e}") from None


class _Keywords:
    """A section that holds a planner's keyword arguments: :meth:`kwargs` gives those set
    (None keeps the planner's own default). Reading the section as the dict it used to be
    (``**section``, ``section[key]``, ``section.get(key)``) still works, with a
    ``DeprecationWarning``."""

    def kwargs(self) -> dict[str, Any]:
        """The keywords that are set, as the planner takes them."""
        return {f.name: getattr(self, f.name) for f in fields(self)  # type: ignore[arg-type]
                if getattr(self, f.name) is not None}  # fmt: skip

    def _as_dict(self) -> dict[str, Any]:
        warnings.warn(f"{type(self).__name__} is not a dict any more: use .kwargs()",
                      DeprecationWarning, stacklevel=3)  # fmt: skip
        return self.kwargs()

    def keys(self) -> Any:
        """Deprecated: ``kwargs().keys()``."""
        return self._as_dict().keys()

    def __getitem__(self, key: str) -> Any:
        return self._as_dict()[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._as_dict())

    def __contains__(self, key: object) -> bool:
        return key in self._as_dict()

    def get(self, key: str, default: Any = None) -> Any:
        """Deprecated: ``kwargs().get(key, default)``."""
        return self._as_dict().get(key, default)


@dataclass(frozen=True)
class HybridAStarConfig(_Keywords):
    """The hybrid A* baseline's :class:`~octopath.HybridAStar` keywords, open and closed loop
    (each is documented there; None keeps its default). Unless set here the evaluation plans
    with unknown cells free and a 0.5 s budget (:data:`HYBRID_ASTAR_DEFAULTS`)."""

    footprint: tuple[float, float] | None = None
    center_offset: float | tuple[float, float] | None = None
    safety_margin: float | None = None
    car_min_turning_radius: float | None = None
    max_curvature: float | None = None
    turn_in_place: bool | None = None
    allow_reverse: bool | None = None
    heading_bins: int | None = None
    curvature_steps: int | None = None
    step_length: float | None = None
    turn_in_place_step: float | None = None
    reverse_cost: float | None = None
    direction_switch_cost: float | None = None
    steering_cost: float | None = None
    steering_change_cost: float | None = None
    turn_in_place_cost: float | None = None
    heuristic_weight: float | None = None
    analytic_scale: float | None = None
    max_expansions: int | None = None
    time_budget: float | None = None
    goal_tolerance_xy: float | None = None
    goal_tolerance_theta: float | None = None
    output_step: float | None = None
    unknown_is_occupied: bool | None = None
    outside_is_occupied: bool | None = None
    occupied_threshold: float | None = None
    min_reverse_length: float | None = None
    refinements: int | None = None

    def __post_init__(self) -> None:
        import octopath as op

        _tuples(self)
        try:  # the planner checks its own values
            op.HybridAStar(op.SkidSteer.scout2(), **{**HYBRID_ASTAR_DEFAULTS, **self.kwargs()})
        except (TypeError, ValueError, OverflowError) as e:
            raise ValueError(f"HybridAStarConfig: {e}") from None


@dataclass(frozen=True)
class RRTConfig(_Keywords):
    """Neural RRT*'s keywords (:class:`~octopath.nn.heatmap.NeuralRRTStar`; those it does not
    name go to :class:`~octopath.RRTStar`); None keeps the default. The seed is the
    experiment's."""

    step_cells: float | None = None
    clearance: float | None = None
    safety_margin: float | None = None
    uniform_ratio: float | None = None
    max_iterations: int | None = None
    time_budget: float | None = None
    goal_bias: float | None = None
    connect_radius: float | None = None
    rewire_radius: float | None = None
    star: bool | None = None
    output_step: float | None = None
    unknown_is_occupied: bool | None = None
    outside_is_occupied: bool | None = None
    occupied_threshold: float | None = None
    footprint: tuple[float, float] | None = None
    center_offset: float | tuple[float, float] | None = None

    def __post_init__(self) -> None:
        _tuples(self)
        try:
            from octopath.nn.heatmap import NeuralRRTStar
        except ImportError:  # no torch: Neural RRT* cannot run here, its keys are checked
            return
        from octopath.grid import GridSpec

        try:  # the planner checks its own values (the grid only scales the step)
            NeuralRRTStar(GridSpec(), None, **self.kwargs())
        except (TypeError, ValueError, OverflowError) as e:
            raise ValueError(f"RRTConfig: {e}") from None


@dataclass(frozen=True)
class ExperimentConfig:
    """Everything an experiment needs; the exact file is copied into its report.

    Sections may be given as objects of keys (as in JSON); they are built into their types
    and checked when the config is made (see the module documentation)."""

    settings: list[Setting]
    seed: int = 0
    duration: float = 30.0
    """Episode length (s)."""
    azimuth_step: float = 0.2
    """LiDAR azimuth step (deg); 0.4 halves the points per scan."""
    dataset: DatasetConfig = field(default_factory=dict)  # type: ignore[assignment]
    """How the dataset is built (its ``seed`` is the experiment's)."""
    octopath: TrainConfig = field(default_factory=dict)  # type: ignore[assignment]
    """Training of OctoPath; ``model`` is a :class:`~octopath.nn.config.ModelConfig` whose
    sizes (grid, horizons) are the dataset's."""
    regression: TrainConfig = field(default_factory=dict)  # type: ignore[assignment]
    """Training of the regression baseline (``model`` as for OctoPath)."""
    heatmap: TrainConfig = field(default_factory=dict)  # type: ignore[assignment]
    """Training of the Neural RRT* heat-map CNN; ``model`` may set ``width`` and
    ``clearance``."""
    ablation: AblationConfig = field(default_factory=AblationConfig)
    beam_width: int = 5
    hybrid_astar: HybridAStarConfig = field(default_factory=HybridAStarConfig)
    rrt: RRTConfig = field(default_factory=RRTConfig)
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

    def __post_init__(self) -> None:
        from octopath.data.inputs import DatasetConfig
        from octopath.grid import GridSpec

        # the scalars first: the sections derive from them
        checks.assign(
            self,
            seed=checks.integer(self.seed, "config.seed", 0),
            duration=checks.real(self.duration, "config.duration", above=0.0),
            azimuth_step=checks.real(self.azimuth_step, "config.azimuth_step", above=0.0),
            beam_width=checks.integer(self.beam_width, "config.beam_width", 1),
            max_test_samples=checks.integer(self.max_test_samples, "config.max_test_samples", 0),
            plot_samples=checks.integer(self.plot_samples, "config.plot_samples", 0),
        )
        if self.workers is not None:
            checks.assign(self, workers=checks.integer(self.workers, "config.workers", 1))
        if not isinstance(self.settings, list):
            raise ValueError("config.settings: must be a list of settings")
        settings = [_typed(Setting, s, f"config.settings[{i}]")
                    for i, s in enumerate(self.settings)]  # fmt: skip
        names = [s.name for s in settings]
        if len(set(names)) != len(names):
            raise ValueError(f"config.settings: setting names must be distinct, got {names}")

        dataset = self.dataset
        if isinstance(dataset, DatasetConfig):
            if dataset.seed != self.seed:
                raise ValueError(f"config.dataset.seed: is {dataset.seed}, the experiment's "
                                 f"is {self.seed}")  # fmt: skip
        else:
            if isinstance(dataset, dict) and "grid" in dataset:
                grid = _typed(GridSpec, dataset["grid"], "config.dataset.grid")
                dataset = {**dataset, "grid": grid}
            dataset = _typed(DatasetConfig, dataset, "config.dataset",
                             {"seed": "the dataset uses the experiment's `seed`"},
                             seed=self.seed)  # fmt: skip
        sizes = {"rows": dataset.grid.rows, "cols": dataset.grid.cols,
                 "tau_in": dataset.tau_in, "tau_out": dataset.tau_out}  # fmt: skip
        octopath = _training(self.octopath, "config.octopath", self.seed, sizes)
        ablation = _typed(AblationConfig, self.ablation, "config.ablation")
        for i, variant in enumerate(ablation.models):
            _variant(octopath.model, variant, f"config.ablation.models[{i}]")
        if not isinstance(self.recordings, dict) or not all(
            isinstance(v, list) and all(isinstance(p, str) for p in v)
            for v in self.recordings.values()
        ):
            raise ValueError("config.recordings: must map names to lists of recording folders")
        _check_keys(self.perturb, PERTURB_KEYS, "config.perturb")
        checks.assign(
            self,
            settings=settings,
            dataset=dataset,
            octopath=octopath,
            regression=_training(self.regression, "config.regression", self.seed, sizes),
            heatmap=_training(self.heatmap, "config.heatmap", self.seed, None),
            ablation=ablation,
            hybrid_astar=_typed(HybridAStarConfig, self.hybrid_astar, "config.hybrid_astar"),
            rrt=_typed(RRTConfig, self.rrt, "config.rrt", {"seed": RRT_SEED}),
            closed_loop=_typed(ClosedLoopConfig, self.closed_loop, "config.closed_loop"),
        )
        check_sections(self)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON values, as in the config files: :func:`config_from_dict` gives this
        config back. Values the experiment derives (the dataset's seed, the models' sizes, a
        training seed equal to the experiment's) and planner keywords left unset are left
        out."""
        d: dict[str, Any] = {f.name: getattr(self, f.name) for f in fields(self)}
        d["settings"] = [asdict(s) for s in self.settings]
        d["dataset"] = {k: v for k, v in asdict(self.dataset).items() if k != "seed"}
        for name in ("octopath", "regression", "heatmap"):
            train = asdict(getattr(self, name))
            if train["seed"] == self.seed:
                del train["seed"]
            if name != "heatmap":
                train["model"] = {k: v for k, v in train["model"].items() if k not in _sizes()}
            d[name] = train
        d["ablation"] = asdict(self.ablation)
        d["closed_loop"] = asdict(self.closed_loop)
        d["hybrid_astar"] = self.hybrid_astar.kwargs()
        d["rrt"] = self.rrt.kwargs()
        return json.loads(json.dumps(d))


def _sizes() -> tuple[str, ...]:
    from octopath.nn.config import DATASET_SIZES

    return DATASET_SIZES


def _model_keys() -> set[str]:
    from octopath.nn.config import ModelConfig

    return {f.name for f in fields(ModelConfig)} - set(_sizes())


def _training(value: Any, where: str, seed: int, sizes: dict[str, int] | None) -> TrainConfig:
    """A training section as a :class:`~octopath.nn.config.TrainConfig`, its seed the
    experiment's unless it sets one; with the dataset's ``sizes``, its model a
    :class:`~octopath.nn.config.ModelConfig` of those sizes; without, the heat-map CNN's
    options (``width``, ``clearance``)."""
    from octopath.nn.config import ModelConfig, TrainConfig

    if isinstance(value, TrainConfig):
        value = {f.name: getattr(value, f.name) for f in fields(value)}
    _check_keys(value, {f.name for f in fields(TrainConfig)}, where)
    value = {"seed": seed, **value}
    model = value.get("model", {})
    if sizes is None:
        _check_keys(model, ("width", "clearance"), f"{where}.model")
        if "width" in model:
            checks.integer(model["width"], f"{where}.model.width", 1)
        if "clearance" in model:
            checks.integer(model["clearance"], f"{where}.model.clearance", 0)
    elif isinstance(model, ModelConfig):
        with _at(f"{where}.model", ModelConfig):
            model.fit(**sizes)
    else:
        reserved = dict.fromkeys(sizes, "comes from the dataset, not the model")
        model = _typed(ModelConfig, model, f"{where}.model", reserved, **sizes)
    return _typed(TrainConfig, {**value, "model": model}, where)


def _variant(base: Any, variant: Any, where: str) -> Any:
    """An ablation variant: the ``octopath`` model with the variant's overrides."""
    from octopath.nn.config import ModelConfig

    reserved = dict.fromkeys(_sizes(), "comes from the dataset, not the model")
    _check_keys(variant, _model_keys(), where, reserved)
    with _at(where, ModelConfig):
        return replace(base, **variant)


def config_from_dict(d: dict[str, Any]) -> ExperimentConfig:
    """An :class:`ExperimentConfig` from plain values (as in the JSON files), every section
    built and checked."""
    if not isinstance(d, dict):
        raise ValueError(f"config: must be an object of keys, got {type(d).__name__}")
    if "settings" not in d:
        raise ValueError("config: an experiment config needs `settings`")
    return _typed(ExperimentConfig, d, "config")


def check_sections(cfg: ExperimentConfig) -> None:
    """The checks that need more than one section — mirroring needs a grid symmetric about
    the ego x axis, the perturbations are the simulator's — with their key paths.
    :class:`ExperimentConfig` runs them when it is made (every section is checked alone
    there), :func:`octopath.evaluate.experiment.run` again before any work."""
    import octopath as op
    from octopath.nn.config import can_mirror

    grid = cfg.dataset.grid
    for name in ("octopath", "regression", "heatmap"):
        if getattr(cfg, name).mirror and not can_mirror(grid):
            raise ValueError(f"config.{name}.mirror: needs a grid symmetric about the ego x "
                             f"axis (y_min = -cols·cell/2), got {grid}")  # fmt: skip
    with _at("config.perturb"):
        op.Simulator("indoor", None, **perturb_kwargs(cfg))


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


def dataset_config(cfg: ExperimentConfig, resolution: float | None = None) -> DatasetConfig:
    """The :class:`~octopath.data.inputs.DatasetConfig` of the run (``resolution`` overrides)."""
    return cfg.dataset if resolution is None else replace(cfg.dataset, resolution=resolution)


def perturb_kwargs(cfg: ExperimentConfig) -> dict[str, Any]:
    """The :class:`~octopath.Simulator` keywords of the training drives' perturbations (the
    duration pair as a tuple, as JSON keeps it as a list)."""
    kw = dict(cfg.perturb)
    if "perturb_duration" in kw and isinstance(kw["perturb_duration"], list):
        kw["perturb_duration"] = tuple(kw["perturb_duration"])
    return kw
