"""Kinematics against the NumPy/Python code it replaces in research scripts.

Peers: a per-step Python loop of the same exact-arc integration (what a script does without
OctoPath), and vectorised NumPy for the direct kinematics. Timings are interleaved best-of-N
process times, so the ratios are comparable within one run.
"""

from __future__ import annotations

import math
import time

import numpy as np

import octopath as op


def python_rollout(state0, controls, dt):
    x, y, th = state0
    out = [(x, y, th)]
    for v, w in controls:
        h = 0.5 * w * dt
        k = dt * (math.sin(h) / h if abs(h) > 1e-4 else 1.0)
        m = th + h
        x += k * v * math.cos(m)
        y += k * v * math.sin(m)
        th += 2 * h
        out.append((x, y, th))
    return np.array(out)


def numpy_body_velocity(wl, wr, r, y0):
    return np.stack([r * (wl + wr) / 2, np.zeros_like(wl), r * (wr - wl) / (2 * y0)], axis=-1)


def best(fn, repeats=5):
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return min(times)


def main() -> str:
    robot = op.SkidSteer.scout2()
    rng = np.random.default_rng(0)
    controls = np.column_stack([rng.uniform(0, 1.5, 200_000), rng.uniform(-0.7, 0.7, 200_000)])
    ours = robot.rollout([0, 0, 0], controls, 0.05)
    np.testing.assert_allclose(python_rollout((0, 0, 0), controls, 0.05), ours, atol=1e-6)
    wl, wr = rng.normal(size=(2, 2_000_000)) * 5
    np.testing.assert_allclose(
        robot.body_velocity(wl, wr), numpy_body_velocity(wl, wr, 0.165, robot.y_icr0)
    )
    rows = []
    t_ours = best(lambda: robot.rollout([0, 0, 0], controls, 0.05))
    t_peer = best(lambda: python_rollout((0, 0, 0), controls, 0.05), repeats=2)
    rows.append(("rollout, 200k steps", "Python loop", t_ours, t_peer))
    t_ours = best(lambda: robot.body_velocity(wl, wr))
    t_peer = best(lambda: numpy_body_velocity(wl, wr, 0.165, robot.y_icr0))
    rows.append(("body_velocity, 2M wheel pairs", "NumPy", t_ours, t_peer))
    lines = ["| task | peer | octopath (ms) | peer (ms) | speed-up |", "|---|---|---|---|---|"]
    for task, peer, a, b in rows:
        lines.append(f"| {task} | {peer} | {a * 1e3:.1f} | {b * 1e3:.1f} | {b / a:.1f}x |")
    return "\n".join(lines)
