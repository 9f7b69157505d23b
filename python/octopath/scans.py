"""The synthetic street scan: one Pandar40P-like revolution in a street, made with NumPy ray
casting (no project code), seeded. The one definition used by ``octopath bench-latency``, the
benchmarks, the tests and the octree crate's ``street_bench`` example (which reads the file
:func:`write_scan` makes).

The street: the ground plane, building fronts at y = ±12 m (15 m tall), parked cars along both
kerbs (4.4 × 1.8 × 1.5 m boxes, placed from the seed) and a ring wall at 40 m (the far end of
the street), so that every beam hits something: 40 rings × 1800 azimuths give 72,000 points.
"""

from __future__ import annotations

import os
from typing import Sequence

import numpy as np

ELEVATIONS = np.concatenate([np.linspace(15.0, 2.0, 6), np.linspace(1.67, -6.0, 24),
                             np.linspace(-7.0, -25.0, 10)])  # fmt: skip
"""Pandar40P's nominal elevations (deg), spread from +15 to -25 as in its calibration file."""


def _parked_cars(rng: np.random.Generator, n: int = 14) -> np.ndarray:
    """Parked cars along both kerbs: rows of (xmin, xmax, ymin, ymax, zmin, zmax)."""
    x = rng.uniform(-40, 40, n)
    side = rng.choice([-1.0, 1.0], n)
    y = side * rng.uniform(4.0, 5.5, n)
    return np.column_stack([x - 2.2, x + 2.2, y - 0.9, y + 0.9, np.zeros(n), np.full(n, 1.5)])


def street_scan(
    seed: int = 0,
    azimuths: int = 1800,
    origin: Sequence[float] = (0.0, 0.0, 1.8),
    noise: float = 0.02,
    max_range: float = 80.0,
) -> np.ndarray:
    """World-frame end points (float32, ``(N, 3)``) of the beams of a sensor at ``origin``
    that hit something within ``max_range`` (m), ranges jittered by Gaussian ``noise`` (m)."""
    rng = np.random.default_rng(seed)
    el = np.radians(ELEVATIONS)[:, None]
    az = np.linspace(0, 2 * np.pi, azimuths, endpoint=False)[None, :]
    d = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az),
                  np.sin(el) * np.ones_like(az)], axis=-1).reshape(-1, 3)  # fmt: skip
    o = np.asarray(origin, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = 40.0 / np.hypot(d[:, 0], d[:, 1])  # the ring wall
        ground = -o[2] / d[:, 2]
        t = np.where(ground > 0, np.minimum(t, ground), t)
        for wall in (-12.0, 12.0):  # building fronts
            tw = (wall - o[1]) / d[:, 1]
            hz = o[2] + tw * d[:, 2]
            t = np.where((tw > 0) & (hz < 15.0), np.minimum(t, tw), t)
        for b in _parked_cars(rng):
            lo = (b[[0, 2, 4]] - o) / d
            hi = (b[[1, 3, 5]] - o) / d
            t0 = np.nanmax(np.minimum(lo, hi), axis=1)
            t1 = np.nanmin(np.maximum(lo, hi), axis=1)
            t = np.where((t1 >= t0) & (t0 > 0), np.minimum(t, t0), t)
    keep = t < max_range
    r = t[keep] + rng.normal(0, noise, keep.sum())
    return (o + d[keep] * r[:, None]).astype(np.float32)


def write_scan(path: str | os.PathLike[str], points: np.ndarray) -> None:
    """Writes ``points`` as raw little-endian float32 ``x, y, z`` triples (the format of
    ``cargo run --example street_bench -- FILE``)."""
    from octopath.atomic import write_atomic

    write_atomic(path, np.ascontiguousarray(points, dtype="<f4").tobytes())
