"""Seeded synthetic drives written as recordings (NumPy ray casting, no project simulator).

A straight corridor (walls at y = ±4 m) with boxes on the route; the "driver" swerves around
each box with a smooth lateral bump, so the driven path leaves the straight reference route.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from octopath.data.recording import RecordingWriter, Scan

MOUNT = (0.0, 0.0, 1.0, 0.0, 0.0, 0.0)  # sensor 1 m above the base, axes aligned


def _boxes(rng: np.random.Generator, length: float, obstacles: bool) -> np.ndarray:
    """Boxes (x0, x1, y0, y1, z0, z1) every 8-12 m, offset to one side of the route."""
    if not obstacles:
        return np.zeros((0, 6))
    xs = np.arange(8.0, length - 5.0, 10.0) + rng.uniform(-2, 2, int(np.ceil((length - 13) / 10)))
    side = rng.choice([-1.0, 1.0], len(xs))
    ys = side * rng.uniform(0.0, 0.6, len(xs))
    return np.column_stack([xs - 0.5, xs + 0.5, ys - 0.5, ys + 0.5, np.zeros(len(xs)),
                            np.full(len(xs), 1.5)])  # fmt: skip


def lateral(x: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """The driven lateral offset: a bump of 1.4 m away from each box's side."""
    y = np.zeros_like(x)
    for b in boxes:
        centre = 0.5 * (b[2] + b[3])
        away = -1.0 if centre > 0 else 1.0
        y += away * 1.4 * np.exp(-(((x - 0.5 * (b[0] + b[1])) / 2.5) ** 2))
    return y


def cast(origin: np.ndarray, dirs: np.ndarray, boxes: np.ndarray, max_range: float = 30.0):
    """End points of rays against the ground (z = 0), the walls and the boxes."""
    t = np.full(len(dirs), np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = -origin[2] / dirs[:, 2]
        t = np.where(g > 0, np.minimum(t, g), t)
        for wall in (-4.0, 4.0):
            tw = (wall - origin[1]) / dirs[:, 1]
            z = origin[2] + tw * dirs[:, 2]
            t = np.where((tw > 0) & (z < 2.5), np.minimum(t, tw), t)
        for b in boxes:
            lo = (b[[0, 2, 4]] - origin) / dirs
            hi = (b[[1, 3, 5]] - origin) / dirs
            t0 = np.nanmax(np.minimum(lo, hi), axis=1)
            t1 = np.nanmin(np.maximum(lo, hi), axis=1)
            t = np.where((t1 >= t0) & (t0 > 0), np.minimum(t, t0), t)
    keep = t < max_range
    return origin + dirs[keep] * t[keep, None]


def write_drive(path: Path, seed: int = 0, *, speed: float = 1.0, duration: float = 20.0,
                obstacles: bool = True) -> None:  # fmt: skip
    """Writes one drive as a recording at ``path``."""
    rng = np.random.default_rng(seed)
    length = speed * duration + 10.0
    boxes = _boxes(rng, length, obstacles)
    el = np.radians([-20.0, -14.0, -9.0, -5.0, -2.0, 0.0, 3.0])
    az = np.radians(np.arange(0.0, 360.0, 2.0))
    e, a = np.meshgrid(el, az, indexing="ij")
    dirs = np.column_stack([(np.cos(e) * np.cos(a)).ravel(), (np.cos(e) * np.sin(a)).ravel(),
                            np.sin(e).ravel()])  # fmt: skip

    def pose(t: np.ndarray) -> np.ndarray:
        x = speed * t
        y = lateral(x, boxes)
        dy = np.gradient(y, x) if len(np.atleast_1d(x)) > 1 else np.zeros_like(x)
        return np.column_stack([x, y, np.arctan(dy)])

    writer = RecordingWriter(path, source="tests.drives", seed=seed, sensor_mount=MOUNT,
                             scenario="corridor", route_id=f"straight-{seed}")  # fmt: skip
    frame_t = np.arange(0.0, duration + 1e-9, 0.1)
    poses = pose(np.arange(0.0, duration + 1e-9, 0.01))[::10]
    for t, p in zip(frame_t, poses):
        origin = np.array([p[0], p[1], MOUNT[2]])
        c, s = math.cos(p[2]), math.sin(p[2])
        rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        world_dirs = dirs @ rot.T
        hits = cast(origin, world_dirs, boxes)
        sensor = (hits - origin) @ rot  # world -> sensor (mount has no rotation)
        writer.add_scan(Scan(float(t), p, sensor.astype(np.float32), true_pose=p))
    st = np.arange(0.0, duration + 1e-9, 0.02)
    sp = pose(st)
    v = np.full(len(st), speed)
    omega = np.gradient(np.unwrap(sp[:, 2]), st)
    states = {"t": st, "x": sp[:, 0], "y": sp[:, 1], "yaw": sp[:, 2], "v": v, "omega": omega,
              "gt_x": sp[:, 0], "gt_y": sp[:, 1], "gt_yaw": sp[:, 2]}  # fmt: skip
    route = np.column_stack([np.linspace(-5, length, 200), np.zeros(200)])
    writer.finish(states, route)
