"""The planner's seeded maps, rebuilt in NumPy, and checks that they are what they claim.

These are bit-for-bit the maps of ``crates/planner/src/maps.rs`` (the same xoshiro256** stream
seeded through SplitMix64, the same rectangle filling), so the Python tests and benchmark plan
on the same maps as the Rust tests and ``examples/bench_maps.rs``. Grids follow the planner's
layout: ``grid[row, col]`` with rows along y, ``origin`` the world corner of cell (0, 0).
The benchmark imports this module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

_MASK = (1 << 64) - 1


class Rng:
    """xoshiro256** seeded through SplitMix64, as ``octopath_planner::rng::Rng``."""

    def __init__(self, seed: int) -> None:
        z = seed & _MASK
        s = []
        for _ in range(4):
            z = (z + 0x9E3779B97F4A7C15) & _MASK
            x = z
            x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
            x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & _MASK
            s.append(x ^ (x >> 31))
        self.s = s

    @staticmethod
    def _rotl(x: int, k: int) -> int:
        return ((x << k) | (x >> (64 - k))) & _MASK

    def next_u64(self) -> int:
        s = self.s
        result = (self._rotl((s[1] * 5) & _MASK, 7) * 9) & _MASK
        t = (s[1] << 17) & _MASK
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = self._rotl(s[3], 45)
        return result

    def uniform(self) -> float:
        return (self.next_u64() >> 11) * (1.0 / (1 << 53))

    def range(self, lo: float, hi: float) -> float:
        return lo + (hi - lo) * self.uniform()

    def below(self, n: int) -> int:
        return min(int(self.uniform() * n), max(n - 1, 0))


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
    """Marks ``[x0, x1] × [y0, y1]`` occupied (cells it touches, as the crate); returns how
    many cells changed."""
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


def _empty(name, rows, cols, res, start, goal, origin=(0.0, 0.0)) -> BenchMap:
    return BenchMap(name, np.zeros((rows, cols), np.uint8), origin, res, start, goal)


def random_obstacles(fraction: float, seed: int) -> BenchMap:
    """100 × 100 m, random 0.5–2.5 m squares over ``fraction`` of the area; 6 × 6 m kept free
    around start (5, 5, 0) and goal (95, 95, 0)."""
    start, goal = (5.0, 5.0, 0.0), (95.0, 95.0, 0.0)
    m = _empty(f"random{round(fraction * 100)}", 200, 200, 0.5, start, goal)
    rng = Rng(seed)
    target = int(min(max(fraction, 0.0), 0.6) * 40000.0)

    def keep(x: float, y: float) -> bool:
        return (abs(x - start[0]) < 3.0 and abs(y - start[1]) < 3.0) or (
            abs(x - goal[0]) < 3.0 and abs(y - goal[1]) < 3.0
        )

    occupied, guard = 0, 0
    while occupied < target and guard < 1_000_000:
        guard += 1
        side = 0.5 * (1 + rng.below(5))
        x = 0.5 * rng.below(200)
        y = 0.5 * rng.below(200)
        if keep(x, y) or keep(x + side, y + side) or keep(x, y + side) or keep(x + side, y):
            continue
        occupied += fill_rect(m, x, y, x + side, y + side)
    return m


def narrow_corridor(width: float) -> BenchMap:
    """A 40 m wide wall across the map pierced by one straight corridor ``width`` m wide."""
    m = _empty(f"corridor{width:g}", 200, 200, 0.5, (10.0, 20.0, 0.0), (90.0, 80.0, 0.0))
    lo, hi = 50.0 - 0.5 * width, 50.0 + 0.5 * width
    fill_rect(m, 30.0, 0.0, 70.0, lo)
    fill_rect(m, 30.0, hi, 70.0, 100.0)
    return m


def s_wall() -> BenchMap:
    """Two 1 m walls forcing an S-shaped route (6 m gaps on the right, then on the left)."""
    m = _empty("s_wall", 200, 200, 0.5, (10.0, 10.0, 0.0), (90.0, 90.0, math.pi))
    fill_rect(m, 0.0, 33.0, 94.0, 34.0)
    fill_rect(m, 6.0, 66.0, 100.0, 67.0)
    return m


def dead_end_box() -> BenchMap:
    """The goal inside a closed 10 × 10 m box: no path (2-D disconnected)."""
    m = _empty("dead_end", 200, 200, 0.5, (10.0, 10.0, 0.0), (65.5, 65.5, 0.0))
    fill_rect(m, 60.0, 60.0, 71.0, 61.0)
    fill_rect(m, 60.0, 70.0, 71.0, 71.0)
    fill_rect(m, 60.0, 60.0, 61.0, 71.0)
    fill_rect(m, 70.0, 60.0, 71.0, 71.0)
    return m


def dead_end_corridor() -> BenchMap:
    """A 2 m wide, 20 m long dead-end corridor with the start inside facing its closed end and
    the goal outside behind it (40 × 20 m at 0.25 m): connected in 2-D, but a forward-only car
    cannot turn round."""
    m = _empty("dead_end_corridor", 80, 160, 0.25, (20.0, 10.0, 0.0), (5.0, 10.0, math.pi))
    fill_rect(m, 10.0, 8.0, 31.0, 9.0)
    fill_rect(m, 10.0, 11.0, 31.0, 12.0)
    fill_rect(m, 30.0, 8.0, 31.0, 12.0)
    return m


def local_window(count: int, seed: int) -> BenchMap:
    """A 16 × 16 m ego window at 0.25 m (origin (−8, −8)) with ``count`` 0.5–1.5 m boxes kept
    off a 2 m circle around the ego pose and off the goal (6, 2, 0)."""
    goal = (6.0, 2.0, 0.0)
    m = _empty("local16", 64, 64, 0.25, (0.0, 0.0, 0.0), goal, origin=(-8.0, -8.0))
    rng = Rng(seed)
    placed = guard = 0
    while placed < count and guard < 10_000:
        guard += 1
        side = rng.range(0.5, 1.5)
        x = rng.range(-8.0, 8.0)
        y = rng.range(-8.0, 8.0)
        cx, cy = x + 0.5 * side, y + 0.5 * side
        if math.hypot(cx, cy) < 2.0 + side or math.hypot(cx - goal[0], cy - goal[1]) < 1.5 + side:
            continue
        fill_rect(m, x, y, x + side, y + side)
        placed += 1
    return m


def random_boxes(fraction: float, seed: int) -> BenchMap:
    """100 × 100 m with random 2–6 m boxes (0.5 m steps) over ``fraction`` of the area, 8 × 8 m
    kept free around start (8, 8, 0) and goal (92, 92, 0): obstacles scaled for a 4.3 × 2 m
    car (the benchmark's peers' setting), which :func:`random_obstacles`' 0.5–2.5 m squares
    leave no way through at 20 %. Python only (not in the crate)."""
    start, goal = (8.0, 8.0, 0.0), (92.0, 92.0, 0.0)
    m = _empty(f"boxes{round(fraction * 100)}", 200, 200, 0.5, start, goal)
    rng = Rng(seed)
    target = int(min(max(fraction, 0.0), 0.6) * 40000.0)
    occupied = guard = 0
    while occupied < target and guard < 100_000:
        guard += 1
        side = 0.5 * round(rng.range(2.0, 6.0) / 0.5)
        x = 0.5 * rng.below(200)
        y = 0.5 * rng.below(200)
        cx, cy = x + 0.5 * side, y + 0.5 * side
        if any(abs(cx - p[0]) < 4.0 + 0.5 * side and abs(cy - p[1]) < 4.0 + 0.5 * side
               for p in (start, goal)):  # fmt: skip
            continue
        occupied += fill_rect(m, x, y, x + side, y + side)
    return m


# ---- checks ----------------------------------------------------------------------------------


def test_rng_matches_the_reference_stream():
    # xoshiro256** reference: state (1, 2, 3, 4) gives 11520, 0, 1509978240, 1215971899390074240
    r = Rng(0)
    r.s = [1, 2, 3, 4]
    assert [r.next_u64() for _ in range(4)] == [11520, 0, 1509978240, 1215971899390074240]


def test_random_maps_have_their_density_and_free_ends():
    for frac in (0.10, 0.15, 0.20):
        m = random_obstacles(frac, 3)
        assert m.grid.shape == (200, 200)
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
