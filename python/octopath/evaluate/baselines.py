"""Sanity baselines that need no learning: they see what OctoPath sees at time t.

* :func:`follow_route` — drive along the reference route at the current speed: the bar OctoPath
  must clear, since it receives the route as input.
* :func:`constant_motion` — keep the current speed and yaw rate (exact arcs).
"""

from __future__ import annotations

import numpy as np


def follow_route(route: np.ndarray, motion: np.ndarray, tau_out: int, dt: float) -> np.ndarray:
    """Points ``v·k·dt`` (k = 1..τo) along each ego route ``(N, K, 2)`` from the route point
    nearest the robot; ``motion`` ``(N, 2)`` holds speed and yaw rate. Returns ``(N, τo, 2)``."""
    route = np.asarray(route, np.float64)
    out = np.empty((len(route), tau_out, 2))
    for i, (r, (v, _)) in enumerate(zip(route, np.asarray(motion, np.float64))):
        s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(r, axis=0).T))])
        s0 = s[int(np.argmin(np.hypot(r[:, 0], r[:, 1])))]
        at = s0 + max(v, 0.0) * dt * np.arange(1, tau_out + 1)
        out[i] = np.column_stack([np.interp(at, s, r[:, 0]), np.interp(at, s, r[:, 1])])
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
