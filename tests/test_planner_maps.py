"""The planner crate's seeded maps (``crates/planner/src/maps.rs``), read through the
bindings (``octopath._core.bench_map``), and checks that they are what they claim.

The Python tests and the benchmark plan on the very maps of the Rust tests and
``examples/bench_maps.rs``. Grids follow the planner's layout: ``grid[row, col]`` with rows
along y, ``origin`` the world corner of cell (0, 0). The benchmark imports this module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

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


def test_random_maps_have_their_density_and_free_ends():
    for frac in (0.10, 0.15, 0.20):
        m = random_obstacles(frac, 3)
        assert m.grid.shape == (200, 200) and m.grid.dtype == np.uint8
        assert frac <= m.grid.mean() < frac + 0.01
        for x, y, _ in (m.start, m.goal):
            c, r = int(x / 0.5), int(y / 0.5)
            assert not m.grid[r - 5 : r + 6, c - 5 : c + 6].any()
    assert not np.array_equal(random_obstacles(0.2, 0).grid, random_obstacles(0.2, 1).grid)
    assert np.array_equal(random_obstacles(0.2, 7).grid, random_obstacles(0.2, 7).grid)


def test_box_maps_have_their_density_and_free_ends():
    for frac in (0.10, 0.15, 0.20):
        m = random_boxes(frac, 5)
        assert frac <= m.grid.mean() < frac + 0.01
        for x, y, _ in (m.start, m.goal):
            c, r = int(x / 0.5), int(y / 0.5)
            assert not m.grid[r - 8 : r + 8, c - 8 : c + 8].any()


def test_structured_maps():
    c = narrow_corridor(4.0)
    assert c.grid[:, 60:140].sum(axis=0).min() == 200 - 8  # 4 m gap = 8 cells in the wall
    s = s_wall()
    assert s.grid[66:68, :188].all() and not s.grid[66:68, 188:].any()  # gap on the right
    assert not s.grid[132:134, :12].any() and s.grid[132:134, 12:].all()  # gap on the left
    assert s.grid.sum() == 2 * (188 + 188)
    d = dead_end_box()
    assert d.grid[120:142, 120:122].all() and not d.grid[122:140, 122:140].any()
    w = local_window(25, 0)
    assert w.grid.shape == (64, 64) and w.grid.any() and not w.grid[28:36, 28:36].any()
    assert w.origin == (-8.0, -8.0) and w.resolution == 0.25


def test_hand_made_rectangles_fill_the_cells_they_touch():
    m = BenchMap("hand", np.zeros((10, 10), np.uint8), (0.0, 0.0), 1.0, (0, 0, 0), (0, 0, 0))
    assert fill_rect(m, 1.5, 2.0, 3.0, 2.5) == 2  # columns 1..2 of row 2
    assert fill_rect(m, 1.0, 2.0, 3.0, 3.0) == 0 and m.grid.sum() == 2


def test_bad_map_arguments_are_refused():
    bad = [("nope", {}), ("random_obstacles", {"fraction": math.nan}),
           ("narrow_corridor", {"width": -1.0}), ("local_window", {"count": 10**6})]  # fmt: skip
    for kind, kw in bad:
        with pytest.raises(ValueError):
            bench_map(kind, **kw)
