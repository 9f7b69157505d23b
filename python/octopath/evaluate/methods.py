"""Every method of the evaluation on the same held-out samples, as τo ego points.

Each method sees what OctoPath sees at time t — the τi windows, the reference route in the ego
frame and (for those that use it) the robot's current speed and yaw rate — and returns a
:class:`MethodOutput`. Methods that plan a *path* (hybrid A*, Neural RRT*, following the
route) all go through :func:`path_to_points`, the one conversion to τo points: the points
``v·k·dt`` (k = 1..τo) along the path from its start, at the driven speed ``v``, so a planner
is judged on where it would go, not on the speed profile it would pick. The networks predict
τo points directly. A planner that finds no path stays where it is (the planning core's own
behaviour), which the errors and the failure rate both show.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from octopath.evaluate import baselines
from octopath.evaluate.baselines import path_to_points
from octopath.grid import GridSpec


@dataclass(frozen=True)
class Entry:
    """One method of the evaluation: its report name and colour, whether it runs on the
    open-loop samples, and the :class:`~octopath.LocalPlanner` method that drives it in
    closed loop (None: open loop only)."""

    name: str
    colour: str
    open_loop: bool = True
    planner: str | None = None


REGISTRY = (
    Entry("OctoPath", "tab:red", planner="octopath"),
    Entry("OctoPath greedy", "tab:orange", planner="octopath-greedy"),
    Entry("OctoPath masked", "tab:pink", open_loop=False, planner="octopath"),
    Entry("Hybrid A*", "tab:blue", planner="hybrid-astar"),
    Entry("Regression", "tab:purple", planner="regression"),
    Entry("Neural RRT*", "tab:green", planner="neural-rrt"),
    Entry("Follow route", "tab:gray", planner="follow-route"),
    Entry("Constant motion", "tab:olive"),
    Entry("DWA", "tab:cyan", planner="dwa"),
    Entry("MPPI", "tab:brown", planner="mppi"),
)
"""Every method of the evaluation, in report order: the one list the experiment, the
closed-loop stage and the report read. "OctoPath masked" is beam search with the cells occupied
in the latest window masked out; DWA and MPPI are the controllers a robot would run instead
(Nav2's DWB and MPPI)."""

METHODS = tuple(e.name for e in REGISTRY if e.open_loop)
"""The open-loop methods: OctoPath decoded with the configured beam (the paper's) and
greedily, the paper's three baselines, the two sanity baselines and the two controllers."""

CLOSED_LOOP = {e.name: e.planner for e in REGISTRY if e.planner is not None}
"""Closed-loop method (report name) → LocalPlanner method."""

COLORS = {**{e.name: e.colour for e in REGISTRY}, "Expert": "black"}


@dataclass
class MethodOutput:
    """One method's predictions for N samples."""

    points: np.ndarray
    """``(N, τo, 2)`` ego points (m)."""
    seconds: np.ndarray
    """``(N,)`` planning time per sample (s)."""
    failed: np.ndarray
    """``(N,)`` True where the method gave no plan (its fallback was used)."""
    hypotheses: np.ndarray | None = None
    """``(N, K, τo, 2)`` alternatives, best first, where the method has them."""
    extra: dict[str, Any] = field(default_factory=dict)


def _timed(fn: Callable[[], np.ndarray]) -> MethodOutput:
    t0 = time.perf_counter()
    pts = fn()
    n = len(pts)
    return MethodOutput(pts, np.full(n, (time.perf_counter() - t0) / max(n, 1)), np.zeros(n, bool))


def follow_route(route: np.ndarray, motion: np.ndarray, tau_out: int, dt: float) -> MethodOutput:
    """Drive along the reference route at the current speed (the bar OctoPath must clear)."""
    return _timed(lambda: baselines.follow_route(route, motion, tau_out, dt))


def constant_motion(motion: np.ndarray, tau_out: int, dt: float) -> MethodOutput:
    """Keep the current speed and yaw rate: exact arcs from the ego origin."""
    return _timed(lambda: baselines.constant_motion(motion, tau_out, dt))


def hybrid_astar(
    windows: np.ndarray,
    route: np.ndarray,
    motion: np.ndarray,
    grid: GridSpec,
    tau_out: int,
    dt: float,
    progress: Callable[[], None] | None = None,
    **planner: Any,
) -> MethodOutput:
    """Hybrid A* (the planning core's local entry point) on the latest window towards the
    route point the robot would reach in τo steps at its current speed. Unknown cells count
    as free (the robot has to plan into what it has not seen yet); ``planner`` are
    :class:`~octopath.HybridAStar` keywords. ``extra["goals"]`` holds each sample's goal (NaN
    where none), which Neural RRT* then receives."""
    import octopath as op

    kw = {"unknown_is_occupied": False, "time_budget": 0.5, **planner}
    astar = op.HybridAStar(op.SkidSteer.scout2(), **kw)
    n = len(windows)
    pts, secs = np.zeros((n, tau_out, 2)), np.zeros(n)
    failed, goals = np.zeros(n, bool), np.full((n, 3), np.nan)
    for i in range(n):
        g, origin = grid.planner_grid(windows[i, -1])
        speed = max(float(motion[i, 0]), 0.1)
        t0 = time.perf_counter()
        try:
            res = astar.plan_local(g, origin, grid.cell, route[i], tau_out, dt, speed)
        except (op.StartOccupied, op.StartOutsideMap):  # the robot's own cell: no plan
            res = None
        secs[i] = time.perf_counter() - t0
        if res is not None and res.goal is not None:
            goals[i] = res.goal
        if not res:
            failed[i] = True
        else:
            pts[i] = path_to_points(res.poses, motion[i, 0], tau_out, dt)
        if progress is not None:
            progress()
    return MethodOutput(pts, secs, failed, extra={"goals": goals})


def neural_rrt(
    windows: np.ndarray,
    route: np.ndarray,
    motion: np.ndarray,
    goals: np.ndarray,
    grid: GridSpec,
    tau_out: int,
    dt: float,
    model: Any,
    progress: Callable[[], None] | None = None,
    seed: int = 0,
    **rrt: Any,
) -> MethodOutput:
    """Neural RRT*: RRT* whose samples come half from the heat-map CNN's prediction and half
    uniformly, towards the same goal as hybrid A* (:mod:`octopath.nn.heatmap`)."""
    from octopath.nn.heatmap import NeuralRRTStar

    planner = NeuralRRTStar(grid, model, **rrt)
    n = len(windows)
    pts, secs, failed = np.zeros((n, tau_out, 2)), np.zeros(n), np.zeros(n, bool)
    has_goal = np.all(np.isfinite(goals), axis=1)
    idx = np.flatnonzero(has_goal)
    paths, times = planner.plan_batch(windows[idx, -1], route[idx], goals[idx], seed=seed)
    failed[~has_goal] = True
    for i, path, t in zip(idx, paths, times):
        secs[i] = t
        if path is None:
            failed[i] = True
        else:
            pts[i] = path_to_points(path, motion[i, 0], tau_out, dt)
        if progress is not None:
            progress()
    return MethodOutput(pts, secs, failed)


def octopath_net(
    predictor: Any,
    windows: np.ndarray,
    route: np.ndarray,
    beam_width: int,
    progress: Callable[[], None] | None = None,
) -> MethodOutput:
    """OctoPath served by onnxruntime (:class:`~octopath.Predictor`), one sample at a time as
    a robot would, with beam search; the hypotheses feed minADE / minFDE."""
    n = len(windows)
    pts, hyps, secs = [], [], np.zeros(n)
    for i in range(n):
        t0 = time.perf_counter()
        p = predictor.predict_full(windows[i], route[i], beam_width=beam_width)
        secs[i] = time.perf_counter() - t0
        pts.append(p.trajectory)
        hyps.append(p.hypotheses)
        if progress is not None:
            progress()
    k = min(len(h) for h in hyps)
    alternatives = np.asarray([h[:k] for h in hyps], np.float64) if beam_width > 1 else None
    return MethodOutput(np.asarray(pts, np.float64), secs, np.zeros(n, bool), alternatives)


def controller(
    kind: str,
    windows: np.ndarray,
    route: np.ndarray,
    motion: np.ndarray,
    grid: GridSpec,
    tau_out: int,
    dt: float,
    progress: Callable[[], None] | None = None,
    seed: int = 0,
    **options: Any,
) -> MethodOutput:
    """A controller (``"dwa"`` or ``"mppi"``: :class:`octopath.DWA`, :class:`octopath.MPPI`)
    in open loop: from each sample's latest window, ego route and measured ``(v, ω)``, it plans
    once from the ego origin, and its rollout, sampled at the τo times, is its prediction.

    Two choices make one cycle a prediction of τo·dt seconds. The rollout spans the whole
    horizon τo·dt in the controller's own period (the closed loop's: 0.1 s), where the closed
    loop plans 1.7 s (DWA) or 2.8 s (MPPI) ahead, so no point lies past its end. MPPI has no
    earlier cycle to warm-start from, so each sample starts from the measured motion held
    (``MPPI.reset(hold=...)``), not from rest; it then runs its configured iterations (1, as
    Nav2). ``extra["collision_free"]`` says whether each rollout stays free on the window.
    ``options`` are the controller's keywords."""
    from octopath.planners import ControllerMethod, PlanInput

    step = float(options.get("dt", 0.1))
    horizon = max(1, math.ceil(tau_out * dt / step - 1e-9))
    method = ControllerMethod(kind, seed=seed, **{"dt": step, "horizon": horizon, **options})
    n = len(windows)
    pts, secs = np.zeros((n, tau_out, 2)), np.zeros(n)
    free = np.zeros(n, bool)
    for i in range(n):
        v, w = (float(x) for x in motion[i, :2])
        t0 = time.perf_counter()
        if kind == "mppi":
            method.ctl.reset(hold=(v, w))
        inp = PlanInput(windows[i], route[i], v, w, grid, tau_out, dt)
        res = method(inp)
        secs[i] = time.perf_counter() - t0
        pts[i] = res.points
        free[i] = bool(method.last.collision_free) if method.last is not None else False
        if progress is not None:
            progress()
    return MethodOutput(pts, secs, np.zeros(n, bool), extra={"collision_free": free})


def regression(
    model: Any, windows: np.ndarray, route: np.ndarray, progress: Callable[[], None] | None = None
) -> MethodOutput:
    """The regression baseline (torch, one sample at a time)."""
    import torch

    n = len(windows)
    pts, secs = np.zeros((n, model.cfg.tau_out, 2)), np.zeros(n)
    with torch.no_grad():
        for i in range(n):
            w = torch.from_numpy(np.ascontiguousarray(windows[i : i + 1], np.float32))
            r = torch.from_numpy(np.ascontiguousarray(route[i : i + 1], np.float32))
            t0 = time.perf_counter()
            pts[i] = model(w, r)[0].numpy()
            secs[i] = time.perf_counter() - t0
            if progress is not None:
                progress()
    return MethodOutput(pts, secs, np.zeros(n, bool))
