"""Seeded synthetic point clouds for the octree tests (no project code): random ranges and a
sphere. The street scan is :func:`octopath.scans.street_scan`, the package's one."""

from __future__ import annotations

import numpy as np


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
