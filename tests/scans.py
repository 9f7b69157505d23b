"""Seeded synthetic LiDAR scans for tests and benchmarks (NumPy ray casting, no project code).

``street_scan`` casts Pandar40P-like beams (40 rings, given elevations) at a street: ground
plane, two building fronts and parked cars as boxes.
"""

from __future__ import annotations

import numpy as np

# Pandar40P's nominal elevations (deg), spread from +15 to -25 as in its calibration file.
ELEVATIONS = np.concatenate([np.linspace(15.0, 2.0, 6), np.linspace(1.67, -6.0, 24),
                             np.linspace(-7.0, -25.0, 10)])  # fmt: skip


def _boxes(rng: np.random.Generator, n: int = 14) -> np.ndarray:
    """Parked cars along both kerbs: rows of (xmin, xmax, ymin, ymax, zmin, zmax)."""
    x = rng.uniform(-40, 40, n)
    side = rng.choice([-1.0, 1.0], n)
    y = side * rng.uniform(4.0, 5.5, n)
    return np.column_stack([x - 2.2, x + 2.2, y - 0.9, y + 0.9, np.zeros(n), np.full(n, 1.5)])


def street_scan(
    seed: int = 0, azimuths: int = 1800, origin=(0.0, 0.0, 1.8), noise: float = 0.02,
    max_range: float = 80.0,
) -> np.ndarray:  # fmt: skip
    """World-frame end points (float32, ``(N, 3)``) of beams that hit something."""
    rng = np.random.default_rng(seed)
    el = np.radians(ELEVATIONS)[:, None]
    az = np.linspace(0, 2 * np.pi, azimuths, endpoint=False)[None, :]
    d = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az),
                  np.sin(el) * np.ones_like(az)], axis=-1).reshape(-1, 3)  # fmt: skip
    o = np.asarray(origin, dtype=np.float64)
    t = np.full(len(d), np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        ground = -o[2] / d[:, 2]
        t = np.where(ground > 0, np.minimum(t, ground), t)
        for wall in (-12.0, 12.0):  # building fronts y = +-12
            tw = (wall - o[1]) / d[:, 1]
            hz = o[2] + tw * d[:, 2]
            t = np.where((tw > 0) & (hz < 15.0), np.minimum(t, tw), t)
        for b in _boxes(rng):
            lo = (b[[0, 2, 4]] - o) / d
            hi = (b[[1, 3, 5]] - o) / d
            t0 = np.nanmax(np.minimum(lo, hi), axis=1)
            t1 = np.nanmin(np.maximum(lo, hi), axis=1)
            t = np.where((t1 >= t0) & (t0 > 0), np.minimum(t, t0), t)
    keep = t < max_range
    r = t[keep] + rng.normal(0, noise, keep.sum())
    return (o + d[keep] * r[:, None]).astype(np.float32)


def random_scan(seed: int = 0, n: int = 20_000, origin=(0.0, 0.0, 0.0)) -> np.ndarray:
    """End points in uniformly random directions at ranges uniform in 1-50 m."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return (np.asarray(origin) + d * rng.uniform(1, 50, (n, 1))).astype(np.float32)


def sphere_scan(seed: int = 0, n: int = 20_000, radius: float = 5.0, centre=(0.3, -0.2, 0.1)):
    """End points on a sphere around ``centre`` (the sensor sits at the centre)."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return (np.asarray(centre) + radius * d).astype(np.float32)
