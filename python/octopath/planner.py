"""The runtime planning loop as one object: :class:`LocalPlanner`.

One cycle is what the robot does every LiDAR frame: :meth:`LocalPlanner.observe` inserts the
scan into the local octree and, when a snapshot is due, exports the ego window into the ring of
the last τi windows; :meth:`LocalPlanner.plan` turns the ring and the reference route into a
:class:`Plan` with the chosen method (:mod:`octopath.planners`). The dataset builder, the
closed-loop evaluation, ``octopath drive``, ``octopath bench-latency`` and the benchmarks all go
through it, so what a network is trained on is exactly what it is served.

Snapshots are ``dt`` apart from the first scan's time, ``t0 + k·dt``. Snapshot ``k`` is the
window of the map right after the last scan at or before its time, in that scan's ego pose:
the scan of that time itself at a steady sensor rate, the previous one across a gap (then it
is taken when the next scan arrives, before that scan is inserted). Until τi snapshots exist,
the ring is padded with its oldest window (a robot that has just started).

The map is bounded: every ``crop_every`` metres driven, everything farther than ``map_radius``
from the robot (a square box in x and y) is dropped from the octree (it becomes unknown), so
memory stays bounded on a drive of any length.

Deadline: with ``deadline`` (s), a cycle whose insert, window and predicted inference time
(its previous inference time) would run past it is not planned: the last
plan is returned shifted to now (``Plan.stale``) and the miss is counted; a plan that finishes
late is returned and counted too (``Plan.late``).
"""

from __future__ import annotations

import math
import os
import time
from collections import deque
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from octopath.data.inputs import DatasetConfig, route_points, sensor_to_world
from octopath.grid import GridSpec, ego_to_world, world_to_ego
from octopath.planners import METHODS, Method, MethodResult, PlanInput, make_method

_EPS = 1e-9


@dataclass(frozen=True)
class Snapshot:
    """One window of the ring."""

    t: float
    """Its scheduled time ``t0 + k·dt`` (s)."""
    pose: np.ndarray
    """``(3,)`` the world pose ``(x, y, yaw)`` of its ego frame (the scan's pose)."""
    window: np.ndarray
    """``(rows, cols)`` float32 :meth:`~octopath.Octree.dense_window`."""


@dataclass
class Plan:
    """A local plan: τo points ``dt`` apart in time, in the ego frame of the latest snapshot
    and in the world frame."""

    method: str
    t: float
    """Time (s) of the ego frame (the latest snapshot's)."""
    pose: np.ndarray
    """``(3,)`` the world pose of the ego frame."""
    ego: np.ndarray
    """``(τo, 2)`` points in the ego frame (m)."""
    world: np.ndarray
    """``(τo, 2)`` the same points in the world frame (m)."""
    times: np.ndarray
    """``(τo,)`` their times (s): ``t + dt·k``, k = 1..τo."""
    beams: np.ndarray | None = None
    """``(K, τo, 2)`` ego alternatives, best first, where the method has them."""
    scores: np.ndarray | None = None
    """``(K,)`` their log-probabilities."""
    timings: dict[str, float] = field(default_factory=dict)
    """Seconds spent per stage: ``insert``, ``window`` (of the last observed scan) and
    ``inference``; ``cycle`` is their sum."""
    failed: bool = False
    """The method found no plan (the robot stays)."""
    reason: str = "ok"
    stale: bool = False
    """The deadline fallback: the previous plan, shifted to now."""
    late: bool = False
    """Planned, but the cycle ran past the deadline."""
    warmup: bool = False
    """Planned before τi snapshots existed (the ring was padded)."""
    command: tuple[float, float] | None = None
    """``(v, ω)`` for the robot now, from a controller method (DWA, MPPI)."""

    def at(self, t: float) -> np.ndarray:
        """The world point ``(2,)`` at time ``t``, linear between points, from the ego origin
        before the first (held at the last point after the end)."""
        ts = np.concatenate([[self.t], self.times])
        xy = np.vstack([self.pose[None, :2], self.world])
        return np.array([np.interp(t, ts, xy[:, 0]), np.interp(t, ts, xy[:, 1])])


def _finite_array(a: Any, name: str, shape: tuple[int | None, ...]) -> np.ndarray:
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim != len(shape) or any(s is not None and s != n for s, n in zip(shape, arr.shape)):
        want = ", ".join("N" if s is None else str(s) for s in shape)
        raise ValueError(f"`{name}` must have shape ({want}), got {np.shape(a)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"`{name}` has non-finite values")
    return arr


class LocalPlanner:
    """The planning loop of one robot: local map, window ring, route and method.

    ``method`` is one of :data:`octopath.planners.METHODS` with its ``model`` (an OctoPath
    export folder or :class:`~octopath.Predictor`, ``regression.pt``, ``heatmap.pt``) and
    method ``options``. ``config`` (a :class:`~octopath.data.dataset.DatasetConfig`) fixes the
    grid, τi, τo, dt, octree resolution, ``max_range``, height band and route spacing; it
    defaults to an OctoPath model's own metadata, else to ``DatasetConfig()``. ``cruise_speed``
    (m/s), when given, is the speed at which path planners' paths become points (in closed
    loop a robot at rest would otherwise plan to stay); the networks always see the measured
    speed, as in training. ``mount`` is the sensor's pose on the base ``(x, y, z, roll, pitch,
    yaw)``; ``threads`` the octree's insert threads.
    """

    def __init__(
        self,
        method: str = "follow-route",
        *,
        model: Any = None,
        config: DatasetConfig | None = None,
        mount: Any = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        cruise_speed: float | None = None,
        deadline: float | None = None,
        map_radius: float = 40.0,
        crop_every: float = 5.0,
        threads: int = 1,
        **options: Any,
    ) -> None:
        import octopath as op

        if method not in METHODS:
            raise ValueError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
        if method.startswith("octopath") and isinstance(model, (str, os.PathLike)):
            from octopath.serve import Predictor

            model = Predictor(model, options.pop("threads", None))
        if config is None:
            config = _config_of(model) or DatasetConfig()
        if not isinstance(config, DatasetConfig):
            raise ValueError(f"`config` must be a DatasetConfig, got {type(config).__name__}")
        for name, v in (("cruise_speed", cruise_speed), ("deadline", deadline)):
            if v is not None and not (math.isfinite(v) and v > 0):
                raise ValueError(f"`{name}` must be finite and > 0 (or None), got {v}")
        for name, v in (("map_radius", map_radius), ("crop_every", crop_every)):
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"`{name}` must be finite and > 0, got {v}")
        self.config = config
        self.method_name = method
        self.method: Method = make_method(method, config.grid, config.tau_in, model, **options)
        _check_model(self.method, config)
        self.mount = _finite_array(mount, "mount", (6,))
        self.cruise_speed = cruise_speed
        self.deadline = deadline
        self.map_radius = float(map_radius)
        self.crop_every = float(crop_every)
        self.tree = op.Octree(config.resolution, threads=threads)
        self.ring: deque[Snapshot] = deque(maxlen=config.tau_in)
        self.misses = 0
        self.last_plan: Plan | None = None
        self._inference: deque[float] = deque(maxlen=1)
        self._t0: float | None = None
        self._k = 0  # the next snapshot's index
        self._last: tuple[float, np.ndarray] | None = None  # (t, pose) of the last scan
        self._crop_at: np.ndarray | None = None
        self._stage = {"insert": 0.0, "window": 0.0}

    # -- the map and the ring ------------------------------------------------------------------

    @property
    def is_controller(self) -> bool:
        """Whether the method is a controller (DWA, MPPI): it plans from the map at the latest
        scan's pose, and its plans carry the robot's command."""
        return bool(getattr(self.method, "controller", False))

    @property
    def grid(self) -> GridSpec:
        """The local grid of the windows and outputs."""
        return self.config.grid

    @property
    def ready(self) -> bool:
        """Whether the ring holds τi snapshots."""
        return len(self.ring) == self.config.tau_in

    @property
    def windows(self) -> np.ndarray:
        """``(τi, rows, cols)`` the ring, oldest first, padded with its oldest window."""
        if not self.ring:
            raise ValueError("no scan observed yet")
        ws = [s.window for s in self.ring]
        return np.stack([ws[0]] * (self.config.tau_in - len(ws)) + ws)

    def _snap_time(self, k: int) -> float:
        assert self._t0 is not None
        return float(np.float64(self._t0) + k * np.float64(self.config.dt))

    def window_at(self, pose: Any) -> np.ndarray:
        """The ego window ``(rows, cols)`` of the map now, at world pose ``(x, y, yaw)``."""
        pose = _finite_array(pose, "pose", (3,))
        g, cfg = self.config.grid, self.config
        cx, cy = g.center
        c, s = math.cos(pose[2]), math.sin(pose[2])
        centre = (pose[0] + c * cx - s * cy, pose[1] + s * cx + c * cy)
        return self.tree.dense_window(centre, float(pose[2]), (g.rows, g.cols), g.cell,
                                      cfg.z_band)  # fmt: skip

    def _snapshot(self, pose: np.ndarray) -> Snapshot:
        t0 = time.perf_counter()
        snap = Snapshot(self._snap_time(self._k), pose.copy(), self.window_at(pose))
        self._stage["window"] += time.perf_counter() - t0
        self.ring.append(snap)
        self._k += 1
        return snap

    def observe(self, points: Any, pose: Any, t: float, mount: Any = None) -> list[Snapshot]:
        """Takes one scan: ``points`` ``(N, 3)`` in the sensor frame, the base's world ``pose``
        ``(x, y, yaw)`` at time ``t`` (s, increasing), the sensor ``mount`` on the base
        (default: the planner's). Returns the snapshots it completed (usually none or one).
        Bad input raises ``ValueError`` and leaves the planner as it was."""
        pts = np.asarray(points)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"`points` must have shape (N, 3), got {np.shape(points)}")
        if not np.issubdtype(pts.dtype, np.number):
            raise ValueError(f"`points` must be numeric, got dtype {pts.dtype}")
        if not np.all(np.isfinite(pts)):
            raise ValueError("`points` has non-finite values (NaN or inf)")
        pose = _finite_array(pose, "pose", (3,))
        mount = self.mount if mount is None else _finite_array(mount, "mount", (6,))
        if not math.isfinite(t):
            raise ValueError(f"`t` must be finite, got {t}")
        if self._last is not None and not t > self._last[0]:
            raise ValueError(f"scan times must increase: got t = {t} after {self._last[0]}")
        if self._t0 is None:
            self._t0 = float(t)
        self._stage = {"insert": 0.0, "window": 0.0}
        done = []
        # Snapshots due before this scan belong to the map as the previous scan left it.
        while self._last is not None and self._snap_time(self._k) < t - _EPS:
            done.append(self._snapshot(self._last[1]))
        t_ins = time.perf_counter()
        if len(pts):
            world, origin = sensor_to_world(pts, pose, mount)
            self.tree.insert_point_cloud(world, origin, max_range=self.config.max_range)
        self._crop(pose)
        self._stage["insert"] = time.perf_counter() - t_ins
        while self._snap_time(self._k) <= t + _EPS:
            done.append(self._snapshot(pose))
        self._last = (float(t), pose)
        return done

    def _crop(self, pose: np.ndarray) -> None:
        if self._crop_at is not None and np.hypot(*(pose[:2] - self._crop_at)) < self.crop_every:
            return
        self._crop_at = pose[:2].copy()
        r = self.map_radius
        lo = (float(pose[0] - r), float(pose[1] - r), -1e4)
        self.tree.clear_outside(lo, (float(pose[0] + r), float(pose[1] + r), 1e4))

    # -- planning -------------------------------------------------------------------------------

    def plan_input(self, route: Any, speed: float, yaw_rate: float = 0.0) -> PlanInput:
        """What the method sees for a world ``route`` ``(M >= 2, 2)`` at the robot's ``speed``:
        the ring and the route points in the latest snapshot's ego frame."""
        r = _finite_array(route, "route", (None, 2))
        if len(r) < 2:
            raise ValueError(f"`route` needs at least two points, got {len(r)}")
        for name, v in (("speed", speed), ("yaw_rate", yaw_rate)):
            if not math.isfinite(v):
                raise ValueError(f"`{name}` must be finite, got {v}")
        if not self.ring:
            raise ValueError("no scan observed yet: call observe() first")
        cfg = self.config
        pose = self.ring[-1].pose
        windows = self.windows
        if self.is_controller:  # controllers see the map now, from the latest scan's pose
            assert self._last is not None
            pose = self._last[1]
            windows = np.repeat(self.window_at(pose)[None], cfg.tau_in, axis=0)
        ego_route = route_points(r, pose, cfg, speed).astype(np.float32)
        plan_speed = float(speed) if self.cruise_speed is None else max(speed, self.cruise_speed)
        path = None
        if plan_speed != speed:
            path = route_points(r, pose, cfg, plan_speed)
        return PlanInput(windows, ego_route, plan_speed, float(yaw_rate), cfg.grid,
                         cfg.tau_out, cfg.dt, path, float(speed))  # fmt: skip

    def plan(
        self, route: Any, speed: float, yaw_rate: float = 0.0, *, method: Method | None = None
    ) -> Plan:
        """The plan for a world ``route`` ``(M >= 2, 2)`` at the robot's ``speed`` (m/s) and
        ``yaw_rate`` (rad/s) from the ring as it stands (see the module docs for the
        deadline). ``method`` overrides the planner's method for this call (a warm-up).
        Bad input raises ``ValueError`` and changes nothing."""
        inp = self.plan_input(route, speed, yaw_rate)
        run = self.method if method is None else method
        snap = self.ring[-1]
        if self.is_controller:
            assert self._last is not None
            snap = Snapshot(self._last[0], self._last[1], inp.windows[-1])
        spent = self._stage["insert"] + self._stage["window"]
        timings = {**self._stage}
        if self.deadline is not None and self.last_plan is not None and self._inference:
            predicted = self._inference[-1]
            if spent + predicted > self.deadline:
                self.misses += 1
                timings.update(inference=0.0, cycle=spent)
                stale = self.shifted(self.last_plan, snap.t, snap.pose)
                return replace(stale, timings=timings, stale=True, late=False)
        t0 = time.perf_counter()
        res: MethodResult = run(inp)
        took = time.perf_counter() - t0
        if method is None:
            self._inference.append(took)
        timings.update(inference=took, cycle=spent + took)
        late = self.deadline is not None and spent + took > self.deadline
        self.misses += int(late)
        cfg = self.config
        plan = Plan(
            method=self.method_name, t=snap.t, pose=snap.pose.copy(), ego=res.points,
            world=ego_to_world(res.points, snap.pose),
            times=snap.t + cfg.dt * np.arange(1, cfg.tau_out + 1), beams=res.beams,
            scores=res.scores, timings=timings, failed=res.failed, reason=res.reason,
            late=late, warmup=not self.ready, command=res.command,
        )  # fmt: skip
        self.last_plan = plan
        return plan

    @staticmethod
    def shifted(plan: Plan, t: float, pose: np.ndarray) -> Plan:
        """``plan`` re-expressed at time ``t`` and pose ``pose``: its world trajectory sampled
        at ``t + dt·k`` (held at its end), in the new ego frame."""
        dt = float(plan.times[1] - plan.times[0]) if len(plan.times) > 1 else 0.5
        times = t + dt * np.arange(1, len(plan.times) + 1)
        world = np.stack([plan.at(s) for s in times])
        ego = world_to_ego(world, pose)
        return replace(plan, t=float(t), pose=np.asarray(pose, np.float64).copy(), ego=ego,
                       world=world, times=times, beams=None, scores=None)  # fmt: skip

    def reset(self) -> None:
        """Forgets the map, the ring, the last plan and the counters (a new drive)."""
        self.tree.clear()
        self.ring.clear()
        reset = getattr(self.method, "reset", None)
        if reset is not None:
            reset()
        self.last_plan = None
        self.misses = 0
        self._inference.clear()
        self._t0, self._k, self._last, self._crop_at = None, 0, None, None


def _config_of(model: Any) -> DatasetConfig | None:
    """The dataset config an OctoPath model (a Predictor) was trained with, else None."""
    import json

    from octopath.serve import Predictor

    if not isinstance(model, Predictor):
        return None
    pred = model
    m = pred.metadata
    return DatasetConfig(
        grid=pred.grid, resolution=float(m["resolution"]), tau_in=pred.tau_in,
        tau_out=pred.tau_out, dt=float(m["dt"]), z_band=tuple(json.loads(m["z_band"])),
        route_spacing=float(m["route_spacing"]), route_speed=m.get("route_speed") == "True",
        max_range=float(m.get("max_range", -1.0)),
    )  # fmt: skip


def _check_model(method: Method, cfg: DatasetConfig) -> None:
    """Refuses an OctoPath model whose grid, τi or τo differ from the planner's config."""
    pred = getattr(method, "predictor", None)
    if pred is None:
        return
    if (pred.grid, pred.tau_in, pred.tau_out) != (cfg.grid, cfg.tau_in, cfg.tau_out):
        raise ValueError(
            f"the model was trained for grid {pred.grid}, tau_in {pred.tau_in}, tau_out "
            f"{pred.tau_out}; the planner's config has {cfg.grid}, {cfg.tau_in}, {cfg.tau_out}"
        )
