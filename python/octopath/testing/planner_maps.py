"""The planner crate's seeded maps (``crates/planner/src/maps.rs``) read through the bindings
(``octopath._core.bench_map``), plus the hand-built parking lot of issue 17: the maps the
Python tests and ``benches/bench_planner.py`` plan on (the Rust tests and
``examples/bench_maps.rs`` use the same ones). Grids follow the planner's layout:
``grid[row, col]`` with rows along y, ``origin`` the world corner of cell (0, 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from octopath._core import bench_map


@dataclass
class BenchMap:
    """A grid (uint8 0 free / 1 occupied, rows = y) with its geometry and one query."""

    name: str
    grid: np.ndarray
    origin: tuple[float, float]
    resolution: float
    start: tuple[float, float, float]
    goal: tuple[float, float, float]

    def args(self) -> tuple:
        """``(grid, origin, resolution, start, goal)`` for ``plan``."""
        return self.grid, self.origin, self.resolution, self.start, self.goal


def fill_rect(m: BenchMap, x0: float, y0: float, x1: float, y1: float) -> int:
    """Marks ``[x0, x1] × [y0, y1]`` occupied (every cell it touches, as the crate's
    ``fill_rect``) on a hand-made map; returns how many cells changed."""
    res, (ox, oy) = m.resolution, m.origin
    rows, cols = m.grid.shape
    c0 = int(max(math.floor((x0 - ox) / res), 0.0))
    r0 = int(max(math.floor((y0 - oy) / res), 0.0))
    c1 = min(int(max(math.ceil((x1 - ox) / res), 0.0)), cols)
    r1 = min(int(max(math.ceil((y1 - oy) / res), 0.0)), rows)
    if r1 <= r0 or c1 <= c0:
        return 0
    block = m.grid[r0:r1, c0:c1]
    changed = int(np.count_nonzero(block == 0))
    block[...] = 1
    return changed


def _map(kind: str, **kw: float) -> BenchMap:
    return BenchMap(**bench_map(kind, **kw))


def random_obstacles(fraction: float, seed: int) -> BenchMap:
    """100 × 100 m, random 0.5–2.5 m squares over ``fraction`` of the area; 6 × 6 m kept free
    around start (5, 5, 0) and goal (95, 95, 0)."""
    return _map("random_obstacles", fraction=fraction, seed=seed)


def random_boxes(fraction: float, seed: int) -> BenchMap:
    """100 × 100 m, random 2–6 m boxes over ``fraction`` of the area; 8 × 8 m kept free around
    start (8, 8, 0) and goal (92, 92, 0) (obstacles scaled for a 4.3 × 2 m car)."""
    return _map("random_boxes", fraction=fraction, seed=seed)


def narrow_corridor(width: float) -> BenchMap:
    """A 40 m wide wall across the map pierced by one straight corridor ``width`` m wide."""
    return _map("narrow_corridor", width=width)


def s_wall() -> BenchMap:
    """Two 1 m walls forcing an S-shaped route (6 m gaps on the right, then on the left)."""
    return _map("s_wall")


def dead_end_box() -> BenchMap:
    """The goal inside a closed 10 × 10 m box: no path (2-D disconnected)."""
    return _map("dead_end_box")


def dead_end_corridor() -> BenchMap:
    """A 2 m wide, 20 m long dead-end corridor with the start inside facing its closed end and
    the goal outside behind it (40 × 20 m at 0.25 m): connected in 2-D, but a forward-only car
    cannot turn round."""
    return _map("dead_end_corridor")


def local_window(count: int, seed: int) -> BenchMap:
    """A 16 × 16 m ego window at 0.25 m (origin (−8, −8)) with ``count`` 0.5–1.5 m boxes kept
    off a 2 m circle around the ego pose and off the goal (6, 2, 0)."""
    return _map("local_window", count=count, seed=seed)


# ---- checks ----------------------------------------------------------------------------------


# the car, 4 cm narrower so that the known path out of the tight bay below is free by
# 2 cm a side rather than by rounding
CAR = {"car_min_turning_radius": 4.39, "footprint": (4.3, 1.96), "center_offset": 1.15,
       "safety_margin": 0.0}  # fmt: skip


def parking_lot(res: float) -> BenchMap:
    """The issue's lot: 100 x 100 m, rows of 2.5 x 5 m bays holding 4.3 x 2 m cars, 7 m
    aisles. Bay (20, y=44) is empty; its left neighbour is parked 0.55 m off-centre towards
    it, leaving 2 m at 0.5 m cells. The start is a car parked nose-in there (rear axle 1 m
    from the back), 2 cm from the cells of both neighbours."""
    n = round(100 / res)
    m = BenchMap("parking", np.zeros((n, n), np.uint8), (0.0, 0.0), res, (0, 0, 0), (0, 0, 0))
    shift = {19: 0.55}
    for y0 in (10.0, 27.0, 44.0, 61.0, 78.0):
        for k in range(4, 36):
            for ys in (y0, y0 + 5.0):
                if (k, ys) != (20, 44.0):
                    dx = shift.get(k, 0.0) if ys == 44.0 else 0.0
                    fill_rect(m, k * 2.5 + 0.25 + dx, ys + 0.35, k * 2.5 + 2.25 + dx, ys + 4.65)
    m.start = (51.5, 48.65 - 1.0, -math.pi / 2)  # nose towards the aisle below
    m.goal = (51.5, 40.5, -math.pi / 2)
    return m
