"""Every local planning method behind :class:`octopath.LocalPlanner`, chosen by name.

A method reads one :class:`PlanInput` — the τi windows, the reference route in the ego frame of
the latest window, the robot's speed and yaw rate — and returns a :class:`MethodResult`: τo ego
points ``dt`` apart in time, and the beams and scores where it has them. Path planners (hybrid
A*, Neural RRT*, following the route) go through the one path → points conversion,
:func:`octopath.evaluate.baselines.path_to_points`, at :attr:`PlanInput.speed` (the planner's
cruise speed in closed loop, see :class:`~octopath.LocalPlanner`). A method that finds no plan
returns the robot's own position τo times (it stays) with ``failed`` set, which is the planning
core's own behaviour.

Names (``METHODS``): ``octopath`` (beam search), ``octopath-greedy``, ``hybrid-astar``,
``regression``, ``neural-rrt``, ``follow-route``, ``constant-motion``, and the controllers
``dwa`` and ``mppi`` (``CONTROLLERS``), whose answer is also a command for the robot;
:func:`make_method` builds one from its models and options.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from octopath.errors import StartOccupied, StartOutsideMap
from octopath.evaluate.baselines import constant_motion, follow_route, path_to_points
from octopath.grid import GridSpec


@dataclass(frozen=True)
class PlanInput:
    """What every method sees at planning time (all in the ego frame of the latest window)."""

    windows: np.ndarray
    """``(τi, rows, cols)`` float32 windows, oldest first (:meth:`octopath.Octree.dense_window`)."""
    route: np.ndarray
    """``(τi + τo, 2)`` reference route points, a time sequence ``v·dt`` apart at the measured
    speed ``v``: the networks' input."""
    speed: float
    """Speed (m/s) at which path planners' paths become points."""
    yaw_rate: float
    """The robot's yaw rate now (rad/s; for constant motion)."""
    grid: GridSpec
    tau_out: int
    dt: float
    path: np.ndarray | None = None
    """``(τi + τo, 2)`` the route points ``speed·dt`` apart, which path planners follow and
    aim along (``route`` itself when ``speed`` is the measured speed)."""
    measured_speed: float | None = None
    """The robot's measured speed (m/s) when it differs from :attr:`speed`."""

    @property
    def ahead(self) -> np.ndarray:
        """The route the path planners use: :attr:`path`, else :attr:`route`."""
        return self.route if self.path is None else self.path


@dataclass
class MethodResult:
    """One method's answer."""

    points: np.ndarray
    """``(τo, 2)`` ego points (m), ``dt`` apart in time from the window's time."""
    beams: np.ndarray | None = None
    """``(K, τo, 2)`` alternatives, best first, where the method has them."""
    scores: np.ndarray | None = None
    """``(K,)`` their log-probabilities."""
    failed: bool = False
    """True where the method found no plan (the points are the robot's own position)."""
    reason: str = "ok"
    """Why it failed (``"no_path"``, ``"start_occupied"``, ...), ``"ok"`` otherwise."""
    command: tuple[float, float] | None = None
    """``(v, ω)`` for the robot now, from the controllers (DWA, MPPI), which bypass the
    tracking controller."""


Method = Callable[[PlanInput], MethodResult]
"""A method: a callable from :class:`PlanInput` to :class:`MethodResult`."""

METHODS = (
    "octopath",
    "octopath-greedy",
    "hybrid-astar",
    "regression",
    "neural-rrt",
    "follow-route",
    "constant-motion",
    "dwa",
    "mppi",
)
"""The method names :func:`make_method` knows."""

CONTROLLERS = ("dwa", "mppi")
"""Methods that are controllers: they plan from the window of the robot's latest pose at every
scan and give the robot its command directly."""

NEEDS = {
    "octopath": "an exported OctoPath model (an onnx folder or a Predictor)",
    "octopath-greedy": "an exported OctoPath model (an onnx folder or a Predictor)",
    "regression": "a trained regression model (regression.pt or a RegressionNet)",
    "neural-rrt": "a trained heat-map model (heatmap.pt or a HeatmapNet)",
}
"""What each learned method needs as its ``model``."""


def _stay(inp: PlanInput, reason: str) -> MethodResult:
    return MethodResult(np.zeros((inp.tau_out, 2)), failed=True, reason=reason)


class OctoPathMethod:
    """OctoPath on onnxruntime: beam search of ``beam_width`` (1 = greedy); with
    ``mask_occupied`` the cells occupied in the latest window are masked out of the search
    (the host-loop decoder; needs the encoder and step graphs)."""

    def __init__(self, model: Any, beam_width: int = 5, mask_occupied: bool = False,
                 threads: int | None = None) -> None:  # fmt: skip
        from octopath.serve import Predictor

        self.predictor = model if isinstance(model, Predictor) else Predictor(model, threads)
        if not (isinstance(beam_width, int) and beam_width >= 1):
            raise ValueError(f"beam_width must be a whole number >= 1, got {beam_width!r}")
        self.beam_width = beam_width
        self.mask_occupied = bool(mask_occupied)

    def __call__(self, inp: PlanInput) -> MethodResult:
        blocked = inp.windows[-1] > 0 if self.mask_occupied else None
        p = self.predictor.predict_full(inp.windows, inp.route, self.beam_width, blocked=blocked)
        scores = None if np.all(np.isnan(p.scores)) else np.asarray(p.scores, np.float64)
        return MethodResult(np.asarray(p.trajectory, np.float64),
                            np.asarray(p.hypotheses, np.float64), scores)  # fmt: skip


class HybridAStarMethod:
    """Hybrid A* (the planning core's local entry) on the latest window towards the route
    point the robot would reach in τo steps; unknown cells count as free. ``options`` are
    :class:`~octopath.HybridAStar` keywords (default ``time_budget=0.5``)."""

    def __init__(self, robot: Any = None, **options: Any) -> None:
        import octopath as op

        kw = {"unknown_is_occupied": False, "time_budget": 0.5, **options}
        self.planner = op.HybridAStar(robot or op.SkidSteer.scout2(), **kw)
        self.last_goal: np.ndarray | None = None

    def __call__(self, inp: PlanInput) -> MethodResult:
        g, origin = inp.grid.planner_grid(inp.windows[-1])
        speed = max(inp.speed, 0.1)
        try:
            route = np.asarray(inp.ahead, np.float64)
            res = self.planner.plan_local(
                g, origin, inp.grid.cell, route, inp.tau_out, inp.dt, speed
            )
        except (StartOccupied, StartOutsideMap) as e:  # the robot's own cells: no plan
            self.last_goal = None
            return _stay(inp, f"invalid: {e}")
        self.last_goal = None if res.goal is None else np.asarray(res.goal)
        if not res:
            return _stay(inp, str(res.reason))
        return MethodResult(path_to_points(res.poses, inp.speed, inp.tau_out, inp.dt))


class RegressionMethod:
    """The regression LSTM baseline (torch on the CPU)."""

    def __init__(self, model: Any) -> None:
        from octopath.nn.regression import load_regression

        self.model = load_regression(model) if isinstance(model, (str, os.PathLike)) else model

    def __call__(self, inp: PlanInput) -> MethodResult:
        import torch

        with torch.no_grad():
            w = torch.from_numpy(np.ascontiguousarray(inp.windows[None], np.float32))
            r = torch.from_numpy(np.ascontiguousarray(inp.route[None], np.float32))
            return MethodResult(self.model(w, r)[0].numpy().astype(np.float64))


def route_goal(route: np.ndarray, tau_in: int) -> np.ndarray:
    """The ego goal ``(x, y, yaw)`` of the route-following planners: the last reference point
    (where the robot would be after τo steps at its speed), heading along the route there."""
    r = np.asarray(route, np.float64)
    end = r[-1]
    prev = next((p for p in r[-2::-1] if np.hypot(*(end - p)) > 1e-6), r[max(tau_in - 1, 0)])
    d = end - prev
    yaw = float(np.arctan2(d[1], d[0])) if np.hypot(*d) > 1e-6 else 0.0
    return np.array([end[0], end[1], yaw])


class NeuralRRTMethod:
    """Neural RRT* (:class:`octopath.nn.heatmap.NeuralRRTStar`) towards :func:`route_goal`;
    ``options`` are its keywords."""

    def __init__(self, model: Any, grid: GridSpec, tau_in: int, seed: int = 0,
                 **options: Any) -> None:  # fmt: skip
        from octopath.nn.heatmap import NeuralRRTStar

        self.planner = NeuralRRTStar(grid, model, seed=seed, **options)
        self.tau_in = tau_in
        self.calls = 0

    def __call__(self, inp: PlanInput) -> MethodResult:
        goal = route_goal(inp.ahead, self.tau_in)
        if np.hypot(goal[0], goal[1]) < 0.25:  # already there: stay
            return MethodResult(np.zeros((inp.tau_out, 2)))
        path = self.planner.plan(inp.windows[-1], inp.route, goal, seed=self.calls)
        self.calls += 1
        if path is None:
            return _stay(inp, str((self.planner.last_result or {}).get("reason", "no_path")))
        return MethodResult(path_to_points(path, inp.speed, inp.tau_out, inp.dt))


class ControllerMethod:
    """A local controller from the planning core (``"dwa"``: :class:`octopath.DWA`,
    ``"mppi"``: :class:`octopath.MPPI`) on the latest window towards the route ahead; its
    command goes straight to the robot, its rollout becomes the plan's τo points."""

    controller = True

    def __init__(self, kind: str, robot: Any = None, seed: int = 0, **options: Any) -> None:
        import octopath as op

        robot = robot or op.SkidSteer.scout2()
        cls = getattr(op, kind.upper(), None)
        if cls is None:
            raise ValueError(f"method {kind!r} needs op.{kind.upper()}, missing in this build")
        if kind == "mppi":
            # Planned at every scan (10 Hz): the same 2.8 s horizon in steps of one period.
            options = {"dt": 0.1, "horizon": 28, **options}
            self.ctl = cls(robot, seed=seed, **options)
        else:
            self.ctl = cls(robot, **options)
        self.last: Any = None
        """The last cycle's :class:`octopath.ControlCommand` (None before the first)."""

    def __call__(self, inp: PlanInput) -> MethodResult:
        g, origin = inp.grid.planner_grid(inp.windows[-1])
        v_now = inp.speed if inp.measured_speed is None else inp.measured_speed
        route = np.ascontiguousarray(inp.ahead, np.float64)
        cmd = self.ctl.command(g, origin, inp.grid.cell, (0.0, 0.0, 0.0),
                               (v_now, inp.yaw_rate), route)  # fmt: skip
        self.last = cmd
        roll = np.asarray(cmd.rollout, np.float64)
        ts = self.ctl.dt * np.arange(len(roll))
        at = inp.dt * np.arange(1, inp.tau_out + 1)
        pts = np.column_stack([np.interp(at, ts, roll[:, 0]), np.interp(at, ts, roll[:, 1])])
        return MethodResult(pts, command=(float(cmd.v), float(cmd.omega)))

    def reset(self) -> None:
        """Drops a warm start (a new drive)."""
        reset = getattr(self.ctl, "reset", None)
        if reset is not None:
            reset()


def _follow_route(inp: PlanInput) -> MethodResult:
    motion = np.array([[inp.speed, inp.yaw_rate]])
    return MethodResult(follow_route(inp.ahead[None], motion, inp.tau_out, inp.dt)[0])


def _constant_motion(inp: PlanInput) -> MethodResult:
    motion = np.array([[inp.speed, inp.yaw_rate]])
    return MethodResult(constant_motion(motion, inp.tau_out, inp.dt)[0])


def make_method(name: str, grid: GridSpec, tau_in: int, model: Any = None,
                **options: Any) -> Method:  # fmt: skip
    """The method ``name`` (one of :data:`METHODS`) with its ``model`` (see :data:`NEEDS`) and
    options: ``beam_width``, ``mask_occupied``, ``threads`` for OctoPath; HybridAStar keywords
    for ``hybrid-astar``; NeuralRRTStar keywords for ``neural-rrt``."""
    if name not in METHODS:
        raise ValueError(f"unknown method {name!r}; choose one of {', '.join(METHODS)}")
    if name in NEEDS and model is None:
        raise ValueError(f"method {name!r} needs {NEEDS[name]} (model=...)")
    if name in ("follow-route", "constant-motion", "regression") and options:
        raise ValueError(f"method {name!r} takes no options, got {sorted(options)}")
    if name == "octopath":
        return OctoPathMethod(model, **options)
    if name == "octopath-greedy":
        return OctoPathMethod(model, **{**options, "beam_width": 1})
    if name == "hybrid-astar":
        return HybridAStarMethod(**options)
    if name == "regression":
        return RegressionMethod(model)
    if name == "neural-rrt":
        return NeuralRRTMethod(model, grid, tau_in, **options)
    if name in CONTROLLERS:
        return ControllerMethod(name, **options)
    return _follow_route if name == "follow-route" else _constant_motion
