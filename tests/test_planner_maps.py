"""The planner crate's seeded maps (``crates/planner/src/maps.rs``), read through the
bindings (``octopath._core.bench_map``), and checks that they are what they claim.

The Python tests and the benchmark plan on the very maps of the Rust tests and
``examples/bench_maps.rs``. Grids follow the planner's layout: ``grid[row, col]`` with rows
along y, ``origin`` the world corner of cell (0, 0). The maps live in
:mod:`octopath.testing.planner_maps`.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from octopath._core import bench_map
from octopath.testing.planner_maps import (  # noqa: F401 (the tests import them from here)
    BenchMap,
    dead_end_box,
    dead_end_corridor,
    fill_rect,
    local_window,
    narrow_corridor,
    random_boxes,
    random_obstacles,
    s_wall,
)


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
