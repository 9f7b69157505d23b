"""Tracking a :class:`~octopath.planner.Plan` with the skid-steer robot (TrackingController).

A plan is a time-indexed trajectory (τo world points ``dt`` apart). The controller turns it into
``(v, ω)`` at the control rate, inside the robot's limits (:meth:`octopath.SkidSteer.saturate`:
speed, yaw rate and wheel speeds, curvature kept):

* ``"pure-pursuit"`` (default): steer towards the point ``L`` metres ahead of the robot's
  projection onto the plan, ``ω = v·2·y_L / L²`` (Coulter 1992), with the lookahead growing
  with speed, ``L = clip(lookahead + lookahead_gain·v, lookahead, max_lookahead)``. The speed is
  the plan's own (its arc length per second at the current time) plus ``speed_gain`` times the
  along-track error to where the plan says the robot should be now, so a plan that slows or
  stops is followed in time, not only in space. A target more than ``turn_in_place`` radians
  off the heading is first faced by turning on the spot (a skid-steer robot can), at
  ``heading_gain`` times the angle.
* ``"mpc"``: a short-horizon sampling MPC on the ICR model: every ``(v, ω)`` of a grid inside
  the limits is held for ``horizon`` seconds, its closed-form arc is compared with the plan at
  the same times, and the one with the least squared tracking error plus a small effort and
  change penalty wins. No solver, deterministic, about 300 arcs per call.

Tuning (the defaults, for the Scout 2.0 at up to 1.5 m/s and plans 0.5 s apart): a lookahead of
0.6 m + 0.5 s·v keeps the lateral error of a 3 m-radius arc at 1 m/s within about 5 cm without
oscillation on straight lines; ``speed_gain`` 0.8 1/s closes an along-track lag of 1 m within
about a second without overshoot; ``turn_in_place`` 1.0 rad lets the robot face a plan that
starts sideways (after a dodge) instead of swinging wide. Shorter lookaheads track tighter and
oscillate sooner.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

MODES = ("pure-pursuit", "mpc")


def _polyline(plan: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The plan as a polyline from its ego origin: points ``(K, 2)``, times, arc lengths."""
    xy = np.vstack([np.asarray(plan.pose, np.float64)[None, :2], plan.world])
    ts = np.concatenate([[plan.t], plan.times])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    return xy, ts, s


def _project(xy: np.ndarray, s: np.ndarray, p: np.ndarray) -> float:
    """Arc length of the point of the polyline nearest to ``p``."""
    a, b = xy[:-1], xy[1:]
    d = b - a
    n2 = np.einsum("ij,ij->i", d, d)
    u = np.where(n2 > 1e-12, np.einsum("ij,ij->i", p - a, d) / np.maximum(n2, 1e-12), 0.0)
    u = np.clip(u, 0.0, 1.0)
    q = a + u[:, None] * d
    i = int(np.argmin(np.hypot(*(q - p).T)))
    return float(s[i] + u[i] * math.sqrt(n2[i]))


def _at_s(xy: np.ndarray, s: np.ndarray, at: float) -> np.ndarray:
    return np.array([np.interp(at, s, xy[:, 0]), np.interp(at, s, xy[:, 1])])


class TrackingController:
    """A :class:`~octopath.planner.Plan` in, ``(v, ω)`` out (see the module docs)."""

    def __init__(
        self,
        robot: Any = None,
        *,
        mode: str = "pure-pursuit",
        lookahead: float = 0.6,
        lookahead_gain: float = 0.5,
        max_lookahead: float = 2.0,
        speed_gain: float = 0.8,
        turn_in_place: float = 1.0,
        heading_gain: float = 1.5,
        horizon: float = 1.0,
    ) -> None:
        import octopath as op

        if mode not in MODES:
            raise ValueError(f"unknown controller mode {mode!r}; choose one of {MODES}")
        values = {"lookahead": lookahead, "lookahead_gain": lookahead_gain,
                  "max_lookahead": max_lookahead, "speed_gain": speed_gain,
                  "turn_in_place": turn_in_place, "heading_gain": heading_gain,
                  "horizon": horizon}  # fmt: skip
        for name, v in values.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"`{name}` must be a finite number >= 0, got {v!r}")
        if lookahead <= 0 or max_lookahead < lookahead or horizon <= 0:
            raise ValueError("need lookahead > 0, max_lookahead >= lookahead and horizon > 0")
        self.robot = robot or op.SkidSteer.scout2()
        self.mode = mode
        self.lookahead, self.lookahead_gain, self.max_lookahead = (lookahead, lookahead_gain,
                                                                   max_lookahead)  # fmt: skip
        self.speed_gain, self.turn_in_place, self.heading_gain = (speed_gain, turn_in_place,
                                                                  heading_gain)  # fmt: skip
        self.horizon = horizon
        self.v_max, self.w_max = float(self.robot.v_max), float(self.robot.omega_max)
        self._last = (0.0, 0.0)

    def saturate(self, v: float, omega: float) -> tuple[float, float]:
        """``(v, ω)`` inside the robot's limits, curvature kept."""
        out = self.robot.saturate(float(v), float(omega))
        return float(out[0]), float(out[1])

    def command(self, plan: Any, pose: Any, t: float) -> tuple[float, float]:
        """The command at time ``t`` (s) for the robot at world ``pose`` ``(x, y, yaw)``."""
        pose = np.asarray(pose, np.float64)
        if pose.shape != (3,) or not np.all(np.isfinite(pose)) or not math.isfinite(t):
            raise ValueError(f"pose must be a finite (x, y, yaw) and t finite, got {pose}, {t}")
        if plan is None:
            cmd = (0.0, 0.0)
        elif self.mode == "mpc":
            cmd = self._mpc(plan, pose, t)
        else:
            cmd = self._pursuit(plan, pose, t)
        self._last = self.saturate(*cmd)
        return self._last

    def _pursuit(self, plan: Any, pose: np.ndarray, t: float) -> tuple[float, float]:
        xy, ts, s = _polyline(plan)
        s_robot = _project(xy, s, pose[:2])
        s_ref = float(np.interp(t, ts, s))
        # The plan's own speed now: arc length per second over the segment holding t.
        k = int(np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(ts) - 2))
        v_plan = (s[k + 1] - s[k]) / max(ts[k + 1] - ts[k], 1e-9)
        v = max(0.0, v_plan + self.speed_gain * (s_ref - s_robot))
        if s[-1] - s_robot < 0.05 and v_plan < 1e-3:
            return 0.0, 0.0  # at the end of a plan that stops there
        look = float(np.clip(self.lookahead + self.lookahead_gain * v, self.lookahead,
                             self.max_lookahead))  # fmt: skip
        target = _at_s(xy, s, s_robot + look)
        c, sn = math.cos(pose[2]), math.sin(pose[2])
        dx, dy = target - pose[:2]
        x_l, y_l = c * dx + sn * dy, -sn * dx + c * dy
        dist2 = x_l * x_l + y_l * y_l
        if dist2 < 1e-6:
            return v, 0.0
        angle = math.atan2(y_l, x_l)
        if abs(angle) > self.turn_in_place and v > 0:
            return 0.0, self.heading_gain * angle
        return v, v * 2.0 * y_l / dist2

    def _mpc(self, plan: Any, pose: np.ndarray, t: float) -> tuple[float, float]:
        vs = np.linspace(0.0, self.v_max, 16)
        ws = np.linspace(-self.w_max, self.w_max, 21)
        v, w = (a.ravel() for a in np.meshgrid(vs, ws, indexing="ij"))
        steps = 10
        tau = self.horizon * np.arange(1, steps + 1) / steps
        th = w[:, None] * tau[None, :]
        small = np.abs(w) < 1e-9
        safe = np.where(small, 1.0, w)[:, None]
        x_b = np.where(small[:, None], v[:, None] * tau, v[:, None] / safe * np.sin(th))
        y_b = np.where(small[:, None], 0.0, v[:, None] / safe * (1 - np.cos(th)))
        c, sn = math.cos(pose[2]), math.sin(pose[2])
        x = pose[0] + c * x_b - sn * y_b
        y = pose[1] + sn * x_b + c * y_b
        ref = np.stack([plan.at(t + d) for d in tau])
        err = (x - ref[None, :, 0]) ** 2 + (y - ref[None, :, 1]) ** 2
        v0, w0 = self._last
        cost = err.mean(axis=1) + 0.01 * w**2 + 0.05 * ((v - v0) ** 2 + 0.2 * (w - w0) ** 2)
        i = int(np.argmin(cost))
        return float(v[i]), float(w[i])
