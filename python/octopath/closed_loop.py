"""Closed-loop driving in the simulator: a :class:`~octopath.LocalPlanner` plans, a
:class:`~octopath.control.TrackingController` tracks, the robot moves (drive mode).

The loop of :func:`drive`, per 100 Hz physics step: the controller's command at the control
rate; every LiDAR frame (10 Hz) the scan goes into the planner at the robot's *estimated* pose
(odometry + gyro EKF, as on the robot), and when a snapshot is due (every ``dt``) the planner
plans. Controller methods (DWA, MPPI) plan at every frame from the map at the robot's pose and
command the robot directly, bypassing the tracking controller. The route is the scene's
reference route; path planners plan at the route's desired
speed. For the first ``(τi − 1)·dt`` seconds, until the ring holds τi windows, every method is
driven by the same warm-up (following the route), so all methods take over from the same state.

Metrics (:func:`drive_metrics`) per drive: collisions (contacts with the static scene or an
actor, each counted at its start) and collisions per km; progress along the route (m, and % of
the expert's on the same seed); mean and max route deviation (m); minimum clearance of the
footprint (m, :meth:`octopath.Episode.clearance`); RMS jerk of the applied speed (m/s³, from
0.1 s differences); planning latency per planning cycle (insert + window + inference; median,
p95) and deadline misses (cycles longer than the LiDAR period). A drive succeeds when it
reaches the route's end (open routes) or the episode's duration without a collision and
without stalling: its progress is at least half the expert's on the same seed.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from octopath.planner import LocalPlanner, Plan

LIDAR_PERIOD = 0.1
"""The Pandar40P's revolution period (s): the real-time deadline of one planning cycle."""


@dataclass
class DriveResult:
    """One closed-loop drive."""

    method: str
    family: str
    seed: int
    states: dict[str, np.ndarray]
    """The 100 Hz state log (:meth:`octopath.Episode.log`)."""
    stats: dict[str, Any]
    """The episode's own statistics (:meth:`octopath.Episode.stats`)."""
    scene: dict[str, Any]
    plans: list[Plan] = field(default_factory=list)
    clearance: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """``(T,)`` the footprint's clearance at each control step (m)."""
    cycles: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """``(P,)`` the planning cycles' durations (s)."""
    misses: int = 0
    metrics: dict[str, Any] = field(default_factory=dict)
    tracks: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 3)))
    """``(A, T, 3)`` the actors' poses at every tenth logged time (for top views)."""


def route_progress(route: np.ndarray, xy: np.ndarray, closed: bool = False) -> np.ndarray:
    """Arc length along ``route`` ``(M, 2)`` of each point of a drive ``xy`` ``(T, 2)``,
    followed locally (each point projects near the previous one, so loops and routes that pass
    close to themselves are tracked, and a closed route's laps accumulate)."""
    r = np.asarray(route, np.float64)
    if closed:
        r = np.vstack([r, r[:1]])
    a, b = r[:-1], r[1:]
    d = b - a
    n2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-12)
    s0 = np.concatenate([[0.0], np.cumsum(np.sqrt(n2))])
    length = s0[-1]
    out = np.zeros(len(xy))
    s_prev = None
    for i, p in enumerate(np.asarray(xy, np.float64)):
        u = np.clip(np.einsum("ij,ij->i", p - a, d) / n2, 0.0, 1.0)
        dist = np.hypot(*(a + u[:, None] * d - p).T)
        s = s0[:-1] + u * np.sqrt(n2)
        if s_prev is not None:
            base = s_prev % length if closed else s_prev
            delta = s - base
            if closed:
                delta = (delta + 0.5 * length) % length - 0.5 * length
            dist = dist + 1e3 * ((delta < -3.0) | (delta > 6.0))  # stay near the last point
            j = int(np.argmin(dist))
            out[i] = s_prev + delta[j]
        else:
            j = int(np.argmin(dist))
            out[i] = s[j]
        s_prev = out[i]
    return out


def _jerk(t: np.ndarray, v: np.ndarray, lag: float = 0.1) -> float:
    if len(t) < 3:
        return 0.0
    step = max(round(lag / max(float(np.median(np.diff(t))), 1e-9)), 1)
    vs, ts = v[::step], t[::step]
    if len(vs) < 3:
        return 0.0
    a = np.diff(vs) / np.diff(ts)
    j = np.diff(a) / np.diff(ts[1:])
    return float(np.sqrt(np.mean(j**2)))


def drive_metrics(result: DriveResult, expert_progress: float | None = None) -> dict[str, Any]:
    """The metrics of one drive (see the module docs); ``expert_progress`` (m) is the
    expert's progress on the same seed, for the relative progress and the stall test."""
    st, scene = result.states, result.scene
    xy = np.column_stack([st["gt_x"], st["gt_y"]])
    s = route_progress(scene["route"], xy[::10], bool(scene["route_closed"]))
    progress = float(s[-1] - s[0]) if len(s) else 0.0
    collisions = int(result.stats["collisions"])
    km = result.stats["distance"] / 1000.0
    reached_end = (not scene["route_closed"]) and s[-1] >= scene["route_length"] - 1.0
    duration = float(st["t"][-1]) if len(st["t"]) else 0.0
    stalled = expert_progress is not None and progress < 0.5 * expert_progress
    cycles = result.cycles
    out = {
        "method": result.method, "family": result.family, "seed": int(result.seed),
        "duration": duration, "distance": float(result.stats["distance"]),
        "collisions": collisions, "collided": collisions > 0,
        "collisions_per_km": collisions / km if km > 1e-3 else (math.inf if collisions else 0.0),
        "progress": progress,
        "progress_pct": 100.0 * progress / expert_progress if expert_progress else math.nan,
        "reached_end": bool(reached_end), "stalled": bool(stalled),
        "success": bool(collisions == 0 and not stalled),
        "mean_route_deviation": float(result.stats["mean_route_deviation"]),
        "max_route_deviation": float(result.stats["max_route_deviation"]),
        "min_clearance": float(result.clearance.min()) if len(result.clearance) else math.nan,
        "rms_jerk": _jerk(st["t"], st["control_v"]),
        "plan_ms_median": float(np.median(cycles) * 1e3) if len(cycles) else math.nan,
        "plan_ms_p95": float(np.percentile(cycles, 95) * 1e3) if len(cycles) else math.nan,
        "deadline_misses": int(np.sum(cycles > LIDAR_PERIOD)),
        "planning_cycles": len(cycles),
        "failed_plans": int(sum(p.failed for p in result.plans)),
    }  # fmt: skip
    return out


def drive(
    sim: Any,
    seed: int,
    planner: LocalPlanner,
    controller: Any = None,
    *,
    control_rate: float = 20.0,
    on_frame: Callable[[dict[str, Any]], None] | None = None,
    writer: Any = None,
    log: Any = None,
) -> DriveResult:
    """Drives episode ``seed`` of ``sim`` (an :class:`octopath.Simulator` with a LiDAR) with
    ``planner`` and ``controller`` (a :class:`~octopath.control.TrackingController` by
    default). ``on_frame(frame)`` is called for every LiDAR frame (progress bars); with a
    ``writer`` (:class:`~octopath.data.recording.RecordingWriter`) every frame is recorded and
    the recording finished, so ``octopath replay`` shows the drive. With a ``log``
    (:class:`~octopath.mcap_log.McapLog`, closed by the caller) the route, every frame's scan
    and estimated pose, every plan and the occupied cells at each plan go into an MCAP file.
    The planner is reset first."""
    from octopath.control import TrackingController
    from octopath.planners import make_method

    if not sim.has_lidar:
        raise ValueError("closed-loop driving needs a simulator with a LiDAR")
    if not (math.isfinite(control_rate) and control_rate > 0):
        raise ValueError(f"control_rate must be finite and > 0, got {control_rate}")
    controller = controller or TrackingController()
    planner.reset()
    cfg = planner.config
    ep = sim.episode(seed, "drive")
    scene = ep.scene()
    route = scene["route"]
    cruise = min(float(scene["desired_speed"]), float(controller.v_max))
    if planner.cruise_speed is None:
        planner.cruise_speed = cruise
    warm = make_method("follow-route", cfg.grid, cfg.tau_in)
    warmup_until = (cfg.tau_in - 1) * cfg.dt
    physics_dt = None
    control_every = 1
    plan: Plan | None = None
    plans, clear, cycles = [], [], []
    cmd = (0.0, 0.0)
    step = 0
    mount = np.asarray(sim.mount, np.float64)
    planner.mount = mount
    if log is not None:
        log.route(0.0, route)
    while not ep.done:
        frame = ep.step_with(*cmd)
        step += 1
        if physics_dt is None:
            physics_dt = ep.time / step
            control_every = max(round(1.0 / (control_rate * physics_dt)), 1)
        if frame is not None:
            est = np.asarray(frame["estimate"], np.float64)
            if writer is not None:
                _record(writer, frame)
            snaps = planner.observe(frame["points"], est[:3], float(frame["t"]))
            if log is not None:
                log.frame(float(frame["t"]), est[:3], frame["points"])
            if snaps or (planner.is_controller and frame["t"] >= warmup_until - 1e-9):
                speed, yaw_rate = float(est[3]), float(est[4])
                t0 = time.perf_counter()
                if frame["t"] < warmup_until - 1e-9:
                    plan = planner.plan(route, speed, yaw_rate, method=warm)
                else:
                    plan = planner.plan(route, speed, yaw_rate)
                    cycles.append(plan.timings.get("cycle", time.perf_counter() - t0))
                plans.append(plan)
                if log is not None:
                    log.plan(plan)
                    log.occupied(plan.t, planner.tree, est[:2])
                if plan.command is not None:  # a controller: its command goes to the robot
                    cmd = controller.saturate(*plan.command)
            if on_frame is not None:
                on_frame(frame)
        if step % control_every == 0:
            if plan is None or plan.command is None:
                est = ep.estimate
                cmd = controller.command(plan, est[:3], ep.time)
            clear.append(min(ep.clearance()))
    states = ep.log()
    stats = ep.stats()
    if writer is not None:
        writer.finish(states, route)
    result = DriveResult(
        method=planner.method_name, family=sim.family, seed=int(seed), states=states,
        stats=stats, scene=scene, plans=plans, clearance=np.asarray(clear),
        cycles=np.asarray(cycles), misses=planner.misses,
        tracks=ep.actor_tracks(states["t"][::10].tolist()),
    )  # fmt: skip
    result.metrics = drive_metrics(result)
    return result


def _record(writer: Any, f: dict[str, Any]) -> None:
    from octopath.data.recording import Scan

    est = f["estimate"]
    writer.add_scan(Scan(
        t=f["t"], pose=est[:3], points=f["points"], ring=f["ring"].astype(np.uint16),
        true_pose=f["pose_true"], wheel_speeds=(float(f["wheels"][0]), float(f["wheels"][1])),
        gyro=f["gyro"], column=f["column"],
    ))  # fmt: skip


def expert_drive(sim: Any, seed: int) -> DriveResult:
    """The expert's own drive on ``seed`` (record mode): the reference row. ``sim`` may have
    no LiDAR (faster: the expert does not need scans)."""
    ep = sim.episode(seed)
    clear = []
    while ep.next_frame() is not None:
        clear.append(min(ep.clearance()))
    result = DriveResult("expert", sim.family, int(seed), ep.log(), ep.stats(), ep.scene(),
                         clearance=np.asarray(clear))  # fmt: skip
    result.metrics = drive_metrics(result)
    return result
