"""Sanity baselines that need no learning, and the one path → τo points conversion.

* :func:`path_to_points` — the τo points ``v·k·dt`` along a path at speed ``v``; every method
  that plans a path (hybrid A*, Neural RRT*, following the route) goes through it.
* :func:`follow_route` — drive along the reference route at the current speed: the bar OctoPath
  must clear, since it receives the route as input.
* :func:`constant_motion` — keep the current speed and yaw rate (exact arcs).
"""

from __future__ import annotations

import numpy as np


def path_to_points(path: np.ndarray, speed: float, tau_out: int, dt: float) -> np.ndarray:
    """The τo points ``speed·k·dt`` (k = 1..τo) of arc length along a path ``(M, ≥ 2)`` from
    its first point, held at its end once it is shorter: ``(τo, 2)``. A robot that does not
    move (speed ≤ 0) stays at the path's start."""
    xy = np.asarray(path, np.float64)[:, :2]
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    at = max(float(speed), 0.0) * dt * np.arange(1, tau_out + 1)
    return np.column_stack([np.interp(at, s, xy[:, 0]), np.interp(at, s, xy[:, 1])])


def follow_route(route: np.ndarray, motion: np.ndarray, tau_out: int, dt: float) -> np.ndarray:
    """:func:`path_to_points` along each ego route ``(N, K, 2)`` from its point nearest the
    robot; ``motion`` ``(N, 2)`` holds speed and yaw rate. Returns ``(N, τo, 2)``."""
    out = np.empty((len(route), tau_out, 2))
    for i, (r, (v, _)) in enumerate(zip(np.asarray(route, np.float64), np.asarray(motion))):
        out[i] = path_to_points(r[int(np.argmin(np.hypot(r[:, 0], r[:, 1]))) :], v, tau_out, dt)
    return out


def constant_motion(motion: np.ndarray, tau_out: int, dt: float) -> np.ndarray:
    """The arcs of constant speed and yaw rate from the ego origin, ``(N, τo, 2)``."""
    m = np.asarray(motion, np.float64)
    v, w = m[:, :1], m[:, 1:2]
    t = dt * np.arange(1, tau_out + 1)[None, :]
    th = w * t
    small = np.abs(w) < 1e-9
    safe = np.where(small, 1.0, w)
    x = np.where(small, v * t, v / safe * np.sin(th))
    y = np.where(small, 0.5 * v * w * t**2, v / safe * (1 - np.cos(th)))
    return np.stack([x, y], axis=-1)
