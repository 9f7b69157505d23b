"""The planner on the robot: :class:`LiveRunner` ties a live :class:`~octopath.live.PandarStream`
to a :class:`~octopath.LocalPlanner` and a tracking controller.

Each revolution the stream hands over is one cycle: the scan is inserted at the robot's pose at
the revolution's host receive time (the newest revolution only: if planning fell behind, older
waiting ones are skipped and counted), and when a snapshot is due the planner plans. At the
control rate (20 Hz by default) the controller turns the latest plan into ``(v, ω)``, handed to
``on_command`` and written with the plan's setpoint to a CSV or MCAP log. The receiver is a
Rust thread of its own, so nothing here (planning, logging) ever blocks it; MCAP messages are
serialised and compressed on a worker thread of their own, so a log slows planning little
(up to 32 writes wait for it; then the loop waits rather than cut the log).

Odometry comes in through :meth:`LiveRunner.odometry` ``(t, x, y, yaw, v)``, called by whatever
the robot has (a CAN reader, a ROS subscriber), from any thread; ``t`` is on the host clock of
the stream's stamps (``time.time()``). Poses between samples are interpolated, beyond them held.
With no odometry at all the robot is taken to stand at the origin.
"""

from __future__ import annotations

import csv
import math
import queue
import threading
import time
from bisect import bisect_left
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

HESAI_MOUNT = (0.0, 0.0, 0.0, 0.0, 0.0, -math.pi / 2)
"""The Hesai sensor frame (y forward, x right) on a base at the origin: a yaw of −90°."""


@dataclass
class RunSummary:
    """What a live run did."""

    revolutions: int = 0
    """Revolutions inserted into the map."""
    skipped: int = 0
    """Revolutions skipped because a newer one was already waiting."""
    plans: int = 0
    ticks: int = 0
    """Control ticks (commands sent and rows written)."""
    cycles: list[float] = field(default_factory=list)
    """Each plan's cycle time (insert + window + inference, s)."""
    misses: int = 0
    """The planner's deadline misses."""
    stream: dict[str, Any] = field(default_factory=dict)
    """The stream's counts at the end."""
    ended: str | None = None


class _Worker:
    """Runs calls in order on one thread of its own; at most ``size`` wait. The first error
    stops the work and is raised by the next :meth:`submit` or by :meth:`close`."""

    def __init__(self, size: int = 32) -> None:
        self._calls: queue.Queue[tuple[Callable[..., Any], tuple[Any, ...]] | None] = queue.Queue(
            maxsize=size
        )
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._loop, name="octopath-log", daemon=True)
        self._thread.start()

    def _loop(self) -> None:
        while (item := self._calls.get()) is not None:
            fn, args = item
            if self.error is None:
                try:
                    fn(*args)
                except BaseException as e:  # handed to the loop's thread
                    self.error = e

    def submit(self, fn: Callable[..., Any], *args: Any) -> None:
        if self.error is not None:
            raise self.error
        self._calls.put((fn, args))

    def close(self) -> None:
        self._calls.put(None)
        self._thread.join()
        if self.error is not None:
            raise self.error


class LiveRunner:
    """Runs ``planner`` (a :class:`~octopath.LocalPlanner`) on ``stream`` along ``route``
    ``(M, 2)`` (world frame); see the module docs. ``controller`` is a
    :class:`~octopath.TrackingController` (default one); ``mount`` the sensor's pose on the
    base (default :data:`HESAI_MOUNT`); ``log`` an :class:`~octopath.mcap_log.McapLog` or
    ``csv`` a path for the control-rate rows; ``on_command(t, v, ω)`` and ``on_plan(plan)`` are
    called as they happen; ``clock`` is the host clock of the stream's stamps."""

    def __init__(
        self,
        planner: Any,
        stream: Any,
        route: Any,
        *,
        controller: Any = None,
        control_rate: float = 20.0,
        mount: Any = HESAI_MOUNT,
        log: Any = None,
        csv_path: str | Path | None = None,
        on_command: Callable[[float, float, float], None] | None = None,
        on_plan: Callable[[Any], None] | None = None,
        clock: Callable[[], float] = time.time,
    ) -> None:
        from octopath.control import TrackingController

        r = np.asarray(route, dtype=np.float64)
        if r.ndim != 2 or r.shape[1] != 2 or len(r) < 2 or not np.all(np.isfinite(r)):
            raise ValueError(f"`route` must be (M >= 2, 2) finite points, got shape {r.shape}")
        if not (math.isfinite(control_rate) and 0 < control_rate <= 1000):
            raise ValueError(f"`control_rate` must be in (0, 1000] Hz, got {control_rate}")
        m = np.asarray(mount, dtype=np.float64)
        if m.shape != (6,) or not np.all(np.isfinite(m)):
            raise ValueError(f"`mount` must be 6 finite numbers, got {mount!r}")
        self.planner, self.stream, self.route = planner, stream, r
        self.controller = controller or TrackingController()
        self.period = 1.0 / control_rate
        self.mount = m
        self.log, self.on_command, self.on_plan, self.clock = log, on_command, on_plan, clock
        self.csv_path = None if csv_path is None else Path(csv_path)
        self.plan: Any = None
        self.summary = RunSummary()
        self._odom: deque[tuple[float, float, float, float, float]] = deque(maxlen=10_000)
        self._lock = threading.Lock()
        self._last_t: float | None = None
        self._log: _Worker | None = None

    # -- odometry -------------------------------------------------------------------------------

    def odometry(self, t: float, x: float, y: float, yaw: float, v: float) -> None:
        """One odometry sample: world pose ``(x, y, yaw)`` and forward speed ``v`` (m/s) at host
        time ``t`` (s). Samples must come in time order; thread-safe."""
        sample = tuple(float(a) for a in (t, x, y, yaw, v))
        if not all(math.isfinite(a) for a in sample):
            raise ValueError(f"odometry must be finite, got {sample}")
        with self._lock:
            if self._odom and sample[0] < self._odom[-1][0]:
                raise ValueError(f"odometry times must not go back: {t} after {self._odom[-1][0]}")
            self._odom.append(sample)  # type: ignore[arg-type]

    def pose_at(self, t: float) -> tuple[np.ndarray, float, float]:
        """The world pose ``(3,)``, speed and yaw rate at host time ``t``, from the odometry
        (interpolated between samples, held beyond them; the origin at rest without any)."""
        with self._lock:
            odom = list(self._odom)
        if not odom:
            return np.zeros(3), 0.0, 0.0
        ts = [s[0] for s in odom]
        i = bisect_left(ts, t)
        if i == 0 or i == len(odom):
            s = odom[0] if i == 0 else odom[-1]
            return np.array(s[1:4]), s[4], 0.0
        a, b = odom[i - 1], odom[i]
        u = (t - a[0]) / (b[0] - a[0]) if b[0] > a[0] else 1.0
        dyaw = math.atan2(math.sin(b[3] - a[3]), math.cos(b[3] - a[3]))
        pose = np.array([a[1] + u * (b[1] - a[1]), a[2] + u * (b[2] - a[2]), a[3] + u * dyaw])
        rate = dyaw / (b[0] - a[0]) if b[0] > a[0] else 0.0
        return pose, a[4] + u * (b[4] - a[4]), rate

    # -- the loop -------------------------------------------------------------------------------

    def _cycle(self, rev: dict[str, Any]) -> None:
        t = float(rev["host_time_completed"])
        if self._last_t is not None and t <= self._last_t:
            self.summary.skipped += 1
            return
        self._last_t = t
        pose, v, rate = self.pose_at(t)
        snaps = self.planner.observe(rev["xyz"], pose, t, self.mount)
        self.summary.revolutions += 1
        if self._log is not None:
            self._log.submit(self.log.frame, t, pose, rev["xyz"], rev.get("intensity"))
        if not (snaps or self.planner.is_controller):
            return
        plan = self.planner.plan(self.route, v, rate)
        self.plan = plan
        self.summary.plans += 1
        self.summary.cycles.append(float(plan.timings.get("cycle", 0.0)))
        if self._log is not None:
            from octopath.mcap_log import occupied_cells

            cells = occupied_cells(self.planner.tree, plan.pose[:2])  # the map as planned
            self._log.submit(self.log.plan, plan)
            self._log.submit(self.log.cells, plan.t, cells)
        if self.on_plan is not None:
            self.on_plan(plan)

    def _tick(self, now: float, rows: Any) -> None:
        pose, _, _ = self.pose_at(now)
        plan = self.plan
        if plan is not None and plan.command is not None:
            v, w = self.controller.saturate(*plan.command)
        else:
            v, w = self.controller.command(plan, pose, now)
        self.summary.ticks += 1
        if self.on_command is not None:
            self.on_command(now, v, w)
        if self._log is not None:
            self._log.submit(self.log.command, now, v, w)
        if rows is not None:
            sx, sy = plan.at(now) if plan is not None else (math.nan, math.nan)
            rows.writerow([f"{now:.6f}", f"{plan.t:.6f}" if plan is not None else "",
                           f"{sx:.4f}", f"{sy:.4f}", f"{v:.4f}", f"{w:.4f}"])  # fmt: skip

    def run(self, duration: float | None = None) -> RunSummary:
        """Runs until the stream ends (its timeout) or for ``duration`` seconds; returns the
        summary (also :attr:`summary`). The log, if any, is left open for the caller."""
        if duration is not None and not (math.isfinite(duration) and duration > 0):
            raise ValueError(f"`duration` must be finite and > 0 (or None), got {duration}")
        out = None
        rows = None
        if self.csv_path is not None:
            out = open(self.csv_path, "w", newline="")
            rows = csv.writer(out)
            rows.writerow(["t", "plan_t", "setpoint_x", "setpoint_y", "v", "omega"])
        self._log = _Worker() if self.log is not None else None
        try:
            start = self.clock()
            tick = start
            while duration is None or self.clock() - start < duration:
                rev = self.stream.next(max(tick - self.clock(), 0.0))
                if rev is None and self.stream.ended is not None:
                    break
                if rev is not None:
                    while (newer := self.stream.next(0.0)) is not None:
                        rev = newer
                        self.summary.skipped += 1
                    self._cycle(rev)
                now = self.clock()
                if now >= tick:
                    self._tick(now, rows)
                    tick += self.period
                    if tick < now:  # fell behind: the next tick a period from now, no burst
                        tick = now + self.period
        finally:
            if out is not None:
                out.close()
            if self._log is not None:
                worker, self._log = self._log, None
                worker.close()  # every message written before the log is closed
        self.summary.misses = int(self.planner.misses)
        self.summary.stream = self.stream.stats
        self.summary.ended = self.stream.ended
        return self.summary
