"""Time per cycle of the DWA and MPPI controllers on the 64 x 64, 0.25 m ego window.

Targets (issue 22): DWA <= 2 ms and MPPI <= 10 ms per cycle on this 2-core machine (Nav2 runs
MPPI at 30+ Hz on a laptop CPU). Peer: the same algorithms written with vectorised NumPy, as a
research script would (same sample counts and horizons, unicycle arcs, component-wise
acceleration clamps, route offset from a distance field, a circle footprint against the
obstacle distance transform), so the ratio says what the Rust core buys. Times are CPU time per
cycle (process time, best of several rounds), which a loaded shared machine distorts less than
wall time; wall time is given beside it. "vs target" is the target over our CPU time (above 1:
within it).

Settings: the MPPI rows run Nav2's documented configuration (2000 samples, 56 steps of 0.05 s,
temperature 0.3), the issue's target; the closed-loop row runs what `LocalPlanner` uses (the
same 2000 samples and 2.8 s horizon in 28 steps of 0.1 s, since it plans once per 10 Hz scan).
"""

from __future__ import annotations

import time

import numpy as np

import octopath as op

RES, ORIGIN, SHAPE = 0.25, (-4.0, -8.0), (64, 64)


def scene() -> tuple[np.ndarray, np.ndarray]:
    xs = ORIGIN[0] + (np.arange(SHAPE[1]) + 0.5) * RES
    ys = ORIGIN[1] + (np.arange(SHAPE[0]) + 0.5) * RES
    grid = np.zeros(SHAPE, np.int8)
    grid[np.abs(ys) > 2.5, :] = 1
    for cx, cy in [(4.0, 1.0), (7.0, -1.2), (9.5, 0.8)]:
        grid[np.ix_(np.abs(ys - cy) < 0.4, np.abs(xs - cx) < 0.4)] = 1
    t = np.linspace(-4.0, 16.0, 81)
    route = np.column_stack([t, 0.6 * np.sin(t / 3.0)])
    return grid, route


class NumpyPeer:
    """DWA / MPPI in vectorised NumPy on the same window."""

    def __init__(self, grid: np.ndarray, route: np.ndarray) -> None:
        xs = ORIGIN[0] + (np.arange(SHAPE[1]) + 0.5) * RES
        ys = ORIGIN[1] + (np.arange(SHAPE[0]) + 0.5) * RES
        px, py = np.meshgrid(xs, ys)
        d = np.hypot(px[..., None] - route[:, 0], py[..., None] - route[:, 1])
        self.route_dist = d.min(axis=-1)
        occ = np.argwhere(grid > 0)
        oy, ox = ys[occ[:, 0]], xs[occ[:, 1]]
        self.obst = np.hypot(px[..., None] - ox, py[..., None] - oy).min(axis=-1)
        self.rng = np.random.default_rng(0)

    def lookup(self, field: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        c = np.clip(((x - ORIGIN[0]) / RES).astype(int), 0, SHAPE[1] - 1)
        r = np.clip(((y - ORIGIN[1]) / RES).astype(int), 0, SHAPE[0] - 1)
        return field[r, c]

    def rollout_cost(self, v: np.ndarray, w: np.ndarray, dt: float) -> np.ndarray:
        th = np.cumsum(w * dt, axis=1)
        mid = th - 0.5 * w * dt
        x = np.cumsum(v * dt * np.cos(mid), axis=1)
        y = np.cumsum(v * dt * np.sin(mid), axis=1)
        track = self.lookup(self.route_dist, x, y) ** 2
        clear = self.lookup(self.obst, x, y)
        hit = (clear < 0.45).any(axis=1)
        return 20 * track.mean(axis=1) - 30 * x[:, -1] / 4.2 + 1000 * hit

    def dwa(self, v0: float, w0: float) -> tuple[float, float]:
        vs = np.linspace(max(0.0, v0 - 0.25), min(1.5, v0 + 0.25), 20)
        ws = np.linspace(w0 - 0.32, w0 + 0.32, 20)
        vv, ww = np.meshgrid(vs, ws)
        v = np.repeat(vv.reshape(-1, 1), 17, axis=1)
        w = np.repeat(ww.reshape(-1, 1), 17, axis=1)
        k = int(np.argmin(self.rollout_cost(v, w, 0.1)))
        return float(v[k, 0]), float(w[k, 0])

    def mppi(self, u: np.ndarray, v0: float, w0: float, dt: float = 0.05) -> np.ndarray:
        k, t = 2000, u.shape[0]
        eps = self.rng.normal(size=(k, t, 2)) * np.array([0.2, 0.4])
        want = u[None] + eps
        dv = np.clip(np.diff(want[..., 0], axis=1, prepend=v0), -2.5 * dt, 2.5 * dt)
        dw = np.clip(np.diff(want[..., 1], axis=1, prepend=w0), -3.2 * dt, 3.2 * dt)
        v = np.clip(v0 + np.cumsum(dv, axis=1), 0.0, 1.5)
        w = np.clip(w0 + np.cumsum(dw, axis=1), -0.785, 0.785)
        s = self.rollout_cost(v, w, dt)
        wts = np.exp(-(s - s.min()) / 0.3)
        wts /= wts.sum()
        return np.stack([wts @ v, wts @ w], axis=-1)


def best_of(fn, cycles: int, rounds: int = 3) -> tuple[float, float, float]:
    """(CPU, wall, calling thread's CPU) seconds per cycle, best of `rounds`. With threads the
    calling thread runs its share of the rollouts, so its CPU time is what a cycle takes on an
    idle machine."""
    cpu, wall, mine = [], [], []
    for _ in range(rounds):
        c0, w0, t0 = time.process_time(), time.perf_counter(), time.thread_time()
        for _ in range(cycles):
            fn()
        cpu.append((time.process_time() - c0) / cycles)
        wall.append((time.perf_counter() - w0) / cycles)
        mine.append((time.thread_time() - t0) / cycles)
    return min(cpu), min(wall), min(mine)


def main() -> str:
    grid, route = scene()
    robot = op.SkidSteer.scout2()
    pose, vel = (0.0, 0.0, 0.0), (1.0, 0.0)
    peer = NumpyPeer(grid, route)
    dwa = op.DWA(robot)
    mppi1 = op.MPPI(robot, seed=0)
    mppi2 = op.MPPI(robot, seed=0, threads=2)
    mppi_loop = op.MPPI(robot, seed=0, dt=0.1, horizon=28)
    u = np.tile([1.0, 0.0], (56, 1))
    rows = []
    ours = best_of(lambda: dwa.command(grid, ORIGIN, RES, pose, vel, route), 100)
    theirs = best_of(lambda: peer.dwa(*vel), 20)
    rows.append(("DWA, 20 x 20 samples x 17 steps", 2.0, ours, theirs))
    ours = best_of(lambda: mppi1.command(grid, ORIGIN, RES, pose, vel, route), 10)
    theirs = best_of(lambda: peer.mppi(u, *vel), 3)
    rows.append(("MPPI, 2000 samples x 56 steps, 1 thread", 10.0, ours, theirs))
    ours = best_of(lambda: mppi2.command(grid, ORIGIN, RES, pose, vel, route), 10)
    rows.append(("MPPI, 2000 samples x 56 steps, 2 threads", 10.0, ours, theirs))
    ours = best_of(lambda: mppi_loop.command(grid, ORIGIN, RES, pose, vel, route), 10)
    u = np.tile([1.0, 0.0], (28, 1))
    theirs = best_of(lambda: peer.mppi(u, *vel, dt=0.1), 3)
    rows.append(("MPPI, closed-loop setting: 2000 x 28 steps of 0.1 s", 10.0, ours, theirs))
    lines = [
        "| controller | target (ms) | octopath CPU (ms) | calling thread CPU (ms) "
        "| vs target | octopath wall (ms) | NumPy CPU (ms) | NumPy wall (ms) | speed-up (CPU) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, target, (c, w, t), (pc, pw, _) in rows:
        lines.append(
            f"| {name} | {target:.0f} | {c * 1e3:.2f} | {t * 1e3:.2f} "
            f"| {target / (t * 1e3):.2f}x | {w * 1e3:.2f} | {pc * 1e3:.1f} | {pw * 1e3:.1f} "
            f"| {pc / c:.1f}x |"
        )
    lines.append(
        "\nCPU time of the 2-thread row sums both threads; the calling thread's CPU time is its"
        " share, what a cycle takes on an idle 2-core machine (vs target uses it). Wall times"
        " are those of a machine shared with other jobs."
    )
    return "\n".join(lines)


if __name__ == "__main__":
    print(main())
