"""The octree's Python API: queries, exports, files, bad input, properties."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import octopath as op
from octopath.scans import street_scan


@pytest.fixture(scope="module")
def street_tree() -> op.Octree:
    tree = op.Octree(0.1)
    tree.insert_point_cloud(street_scan(0, 900), (0.0, 0.0, 1.8))
    return tree


def wall(x: float, n: int = 60, z0: float = 0.05) -> np.ndarray:
    """A dense patch of points on the plane ``x = const``."""
    y, z = np.meshgrid(np.linspace(-2, 2, n), np.linspace(z0, z0 + 2, n))
    return np.column_stack([np.full(y.size, x), y.ravel(), z.ravel()]).astype(np.float32)


def test_defaults_are_octomaps_sensor_model():
    tree = op.Octree()
    assert tree.resolution == 0.1
    model = tree.sensor_model
    expected = {"prob_hit": 0.7, "prob_miss": 0.4, "clamp_min": 0.1192, "clamp_max": 0.971,
                "occupancy_threshold": 0.5}  # fmt: skip
    for k, v in expected.items():
        assert model[k] == pytest.approx(v, abs=1e-6)


def test_a_ray_frees_its_path_and_occupies_its_end():
    tree = op.Octree(0.1)
    stats = tree.insert_point_cloud(np.array([[2.05, 0.05, 0.05]], np.float32), (0.05, 0.05, 0.05))
    assert stats["occupied_cells"] == 1 and stats["free_cells"] == 20
    probe = np.array([[x, 0.05, 0.05] for x in np.arange(0.05, 2.1, 0.1)], np.float32)
    labels = tree.classify(probe)
    assert list(labels[:-1]) == [0] * 20 and labels[-1] == 1
    p_hit, p_miss = 0.7, 0.4
    np.testing.assert_allclose(tree.occupancy(probe[-1:]), [p_hit], rtol=1e-6)
    np.testing.assert_allclose(tree.occupancy(probe[:1]), [p_miss], rtol=1e-6)
    assert math.isnan(tree.occupancy(np.array([[9.0, 9.0, 9.0]], np.float32))[0])


def test_coarser_depth_is_the_max_of_children(street_tree: op.Octree):
    pts = np.random.default_rng(0).uniform(-20, 20, (20_000, 3)).astype(np.float32)
    fine = street_tree.occupancy(pts)
    coarse = street_tree.occupancy(pts, depth=13)
    known = ~np.isnan(fine)
    assert known.sum() > 300
    assert np.all(coarse[known] >= fine[known])
    with pytest.raises(ValueError, match="depth"):
        street_tree.occupancy(pts, depth=17)


def test_cast_ray_hits_the_first_wall():
    tree = op.Octree(0.1)
    origin = (0.05, 0.05, 1.05)
    tree.insert_point_cloud(wall(5.05), origin)
    hit = tree.cast_ray(origin, (1.0, 0.0, 0.0))
    assert hit is not None and hit[0] == pytest.approx(5.05, abs=1e-5)
    assert tree.cast_ray(origin, (-1.0, 0.0, 0.0)) is None  # unknown space behind
    with pytest.raises(ValueError):
        tree.cast_ray(origin, (0.0, 0.0, 0.0))


def test_dense_window_is_the_scaled_log_odds_at_cell_centres(street_tree: op.Octree):
    rows, cols, cell, z = 80, 60, 0.1, 0.55  # one voxel thick band around z = 0.55
    centre, yaw = np.array([3.0, -1.0]), 0.3
    win = street_tree.dense_window(centre, yaw, (rows, cols), cell, (z - 0.04, z + 0.04))
    assert win.shape == (rows, cols) and win.dtype == np.float32
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    ex, ey = (rows / 2 - r - 0.5) * cell, (cols / 2 - c - 0.5) * cell
    wx = centre[0] + math.cos(yaw) * ex - math.sin(yaw) * ey
    wy = centre[1] + math.sin(yaw) * ex + math.cos(yaw) * ey
    pts = np.column_stack([wx.ravel(), wy.ravel(), np.full(wx.size, z)]).astype(np.float32)
    lo = street_tree.log_odds(pts).reshape(rows, cols)
    m = street_tree.sensor_model
    lmax, lmin = (
        math.log(m["clamp_max"] / (1 - m["clamp_max"])),
        math.log(m["clamp_min"] / (1 - m["clamp_min"])),
    )
    expected = np.where(np.isnan(lo), 0.0, np.where(lo > 0, lo / lmax, lo / -lmin))
    np.testing.assert_allclose(win, np.clip(expected, -1, 1), atol=1e-6)
    assert (win == 0).any() and (win > 0).any() and (win < 0).any()
    assert np.all(np.abs(win) <= 1)


def test_dense_window_3d_slices_and_rotation(street_tree: op.Octree):
    win = street_tree.dense_window((0.0, 0.0), 0.0, (64, 64, 8), 0.25, (0.0, 2.0))
    assert win.shape == (64, 64, 8)
    flat = street_tree.dense_window((0.0, 0.0), 0.0, (64, 64), 0.25, (0.0, 2.0))
    # The 2-D window is the max over height; occupied evidence dominates.
    np.testing.assert_array_equal(flat > 0, (win > 0).any(axis=2))
    # A quarter turn of the robot is a quarter turn of the window.
    turned = street_tree.dense_window((0.0, 0.0), math.pi / 2, (40, 40), 0.1, (0.5, 0.6))
    base = street_tree.dense_window((0.0, 0.0), 0.0, (40, 40), 0.1, (0.5, 0.6))
    np.testing.assert_array_equal(turned, np.rot90(base, k=-1))


def test_projection_2d_marks_obstacles_not_ground(street_tree: op.Octree):
    grid, (x0, y0) = street_tree.projection_2d(0.3, 1.5)
    assert grid.dtype == np.int8 and set(np.unique(grid)) <= {-1, 0, 1}
    iy, ix = np.nonzero(grid == 1)
    centres = np.column_stack([x0 + (ix + 0.5) * 0.1, y0 + (iy + 0.5) * 0.1])
    # Obstacles in the band are the parked cars near the kerbs, the building fronts and the
    # ring wall 40 m away (octopath.scans), never the street itself.
    assert np.all((np.abs(centres[:, 1]) > 3.0) | (np.hypot(*centres.T) > 39.0))
    ground, _ = street_tree.projection_2d(-0.1, 0.1)
    assert (ground == 1).sum() > 10 * (grid == 1).sum() / 10


def test_leaves_in_bbox(street_tree: op.Octree):
    centres, sizes, log_odds = street_tree.leaves_in_bbox((-5, -5, 0), (5, 5, 2))
    assert centres.shape == (len(sizes), 3) and len(log_odds) == len(sizes)
    assert np.all(centres + sizes[:, None] / 2 >= np.array([-5, -5, 0]) - 1e-5)
    assert np.all(centres - sizes[:, None] / 2 <= np.array([5, 5, 2]) + 1e-5)
    np.testing.assert_array_equal(street_tree.log_odds(centres), log_odds)


def test_moving_obstacles_are_cleared_and_decay_speeds_it_up():
    origin = (0.05, 0.05, 1.05)
    for decay in (None, 0.5):
        tree = op.Octree(0.1)
        tree.set_decay_per_insert(decay)
        w = wall(3.05)
        # A person at 3 m, small enough to sit inside the far wall's ray cone.
        person = np.ascontiguousarray(w[(np.abs(w[:, 1]) < 0.5) & (np.abs(w[:, 2] - 1.05) < 0.25)])
        tree.insert_point_cloud(person, origin)
        assert np.all(tree.classify(person) == 1)
        scans = 0
        while (tree.classify(person) == 1).any():
            tree.insert_point_cloud(wall(8.05), origin)  # it walked away: rays reach 8 m
            scans += 1
            assert scans < 20
        if decay is None:
            slow = scans
    assert scans < slow


def test_prune_and_expand_do_not_change_queries(street_tree: op.Octree):
    probe = np.random.default_rng(3).uniform(-15, 15, (50_000, 3)).astype(np.float32)
    before = street_tree.log_odds(probe)
    copy = op.Octree(0.1)
    copy.insert_point_cloud(street_scan(0, 900), (0.0, 0.0, 1.8))
    nodes = copy.num_nodes()
    copy.expand()
    assert copy.num_nodes() > nodes
    np.testing.assert_array_equal(copy.log_odds(probe), before)
    copy.prune()
    assert copy.num_nodes() == nodes
    np.testing.assert_array_equal(copy.log_odds(probe), before)


def test_memory_per_node_is_under_16_bytes(street_tree: op.Octree):
    assert street_tree.memory_bytes() / street_tree.num_nodes() <= 16


@pytest.mark.parametrize(
    ("points", "origin", "message"),
    [
        (np.array([[1, 2, 3], [np.nan, 0, 0]], np.float32), (0, 0, 0), "point 1.*non-finite"),
        (np.array([[1, 2, 3], [0, np.inf, 0]], np.float32), (0, 0, 0), "point 1"),
        (np.array([[1, 2, 3], [1e6, 0, 0]], np.float32), (0, 0, 0), "point 1.*key range"),
        (np.zeros((0, 3), np.float32), (0, 0, 0), "empty"),
        (np.zeros((5, 3), np.float64), (0, 0, 0), "float32"),
        (np.zeros((5, 2), np.float32), (0, 0, 0), "shape"),
        (np.zeros((5, 6), np.float32)[:, :3], (0, 0, 0), "strided"),
        ([[1.0, 2.0, 3.0]], (0, 0, 0), "float32"),
        (np.ones((5, 3), np.float32), (0, np.nan, 0), "origin"),
        (np.ones((5, 3), np.float32), (0, 0), "origin"),
    ],
)
def test_bad_input_is_rejected_and_the_tree_unchanged(street_tree, points, origin, message):
    probe = np.random.default_rng(0).uniform(-10, 10, (5000, 3)).astype(np.float32)
    nodes, before = street_tree.num_nodes(), street_tree.log_odds(probe)
    with pytest.raises(ValueError, match=message):
        street_tree.insert_point_cloud(points, origin)
    assert street_tree.num_nodes() == nodes
    np.testing.assert_array_equal(street_tree.log_odds(probe), before)


def test_bad_parameters():
    for kwargs in ({"resolution": 0.0}, {"resolution": float("nan")}, {"prob_hit": 1.5},
                   {"clamp_min": 0.9, "clamp_max": 0.2}, {"threads": 0}):  # fmt: skip
        with pytest.raises(ValueError):
            op.Octree(**kwargs)


def test_corrupt_truncated_and_missing_files(tmp_path: Path, street_tree: op.Octree):
    street_tree.write_bt(tmp_path / "a.bt")
    street_tree.write_ot(tmp_path / "a.ot")
    for name in ("a.bt", "a.ot"):
        raw = (tmp_path / name).read_bytes()
        read = op.Octree.read_bt if name.endswith("bt") else op.Octree.read_ot
        for cut in (10, len(raw) // 3, len(raw) - 1):
            (tmp_path / "cut").write_bytes(raw[:cut])
            with pytest.raises(op.FormatError):
                read(tmp_path / "cut")
        huge = raw.replace(b"size ", b"size 99999999999", 1)
        (tmp_path / "huge").write_bytes(huge)
        with pytest.raises(op.FormatError):
            read(tmp_path / "huge")
    (tmp_path / "noise").write_bytes(np.random.default_rng(0).bytes(5000))
    with pytest.raises(op.FormatError):
        op.Octree.read_bt(tmp_path / "noise")
    with pytest.raises(OSError):
        op.Octree.read_bt(tmp_path / "missing.bt")
    assert issubclass(op.FormatError, ValueError)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31), st.sampled_from([0.05, 0.1, 0.2]))
def test_bt_round_trip_keeps_every_class(seed, res):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-8, 8, (rng.integers(1, 400), 3)).astype(np.float32)
    tree = op.Octree(res)
    tree.insert_point_cloud(pts, rng.uniform(-1, 1, 3))
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        tree.write_bt(Path(d) / "t.bt")
        back = op.Octree.read_bt(Path(d) / "t.bt")
    probe = rng.uniform(-9, 9, (3000, 3)).astype(np.float32)
    np.testing.assert_array_equal(back.classify(probe), tree.classify(probe))


def test_dense_window_with_wide_cells_and_slices_matches_point_queries(street_tree: op.Octree):
    """The column descent behind ``dense_window`` against one point query per sample."""
    rows, cols, slices, cell, (z0, z1) = 12, 10, 3, 0.25, (0.0, 1.8)
    centre = np.array([2.0, -3.0], np.float32)  # exactly representable, so f64 or f32 alike
    win = street_tree.dense_window((2.0, -3.0), 0.0, (rows, cols, slices), cell, (z0, z1))
    f32 = np.float32
    m = math.ceil(f32(cell) / f32(street_tree.resolution))
    offsets = [((f32(i) + f32(0.5)) / f32(m) - f32(0.5)) * f32(cell) for i in range(m)]
    dz = (f32(z1) - f32(z0)) / f32(slices)
    n = max(math.ceil(dz / f32(street_tree.resolution)), 1)
    model = street_tree.sensor_model
    lmax = math.log(model["clamp_max"] / (1 - model["clamp_max"]))
    lmin = math.log(model["clamp_min"] / (1 - model["clamp_min"]))
    expected = np.zeros((rows, cols, slices), np.float32)
    for r in range(rows):
        lx = (f32(rows) / f32(2) - f32(r) - f32(0.5)) * f32(cell)
        for c in range(cols):
            ly = (f32(cols) / f32(2) - f32(c) - f32(0.5)) * f32(cell)
            for s in range(slices):
                zs = [f32(z0) + f32(s) * dz + (f32(j) + f32(0.5)) * dz / f32(n) for j in range(n)]
                samples = [(ox, oy, z) for ox in offsets for oy in offsets for z in zs]
                pts = np.array([[centre[0] + (lx + ox), centre[1] + (ly + oy), z]
                                for ox, oy, z in samples], np.float32)  # fmt: skip
                lo = street_tree.log_odds(pts)
                if np.isnan(lo).all():
                    continue
                best = np.nanmax(lo)
                expected[r, c, s] = np.clip(best / lmax if best > 0 else best / -lmin, -1, 1)
    np.testing.assert_allclose(win, expected, atol=1e-6)
    assert (win != 0).sum() > 20


def test_clear_outside_forgets_the_outside_only():
    tree = op.Octree(0.1)
    for k in range(3):
        tree.insert_point_cloud(street_scan(30 + k, 600, (k, 0.0, 1.8)), (k, 0.0, 1.8))
    probe = np.random.default_rng(2).uniform(-25, 25, (200_000, 3)).astype(np.float32)
    probe[:, 2] = np.random.default_rng(3).uniform(-1, 6, len(probe))
    before = tree.log_odds(probe)
    lo, hi = np.array([-10.0, -6.0, 0.0]), np.array([14.0, 8.0, 3.0])
    nodes, memory = tree.num_nodes(), tree.memory_bytes()
    removed = tree.clear_outside(lo, hi)
    after = tree.log_odds(probe)
    cell = np.floor(probe.astype(np.float64) / 0.1)
    inside = np.all((cell >= np.floor(lo / 0.1)) & (cell <= np.floor(hi / 0.1)), axis=1)
    assert inside.sum() > 10_000 and (~inside & ~np.isnan(before)).sum() > 10_000
    np.testing.assert_array_equal(after[inside], before[inside])
    assert np.all(np.isnan(after[~inside]))
    assert removed > 0 and tree.num_nodes() < nodes and tree.memory_bytes() < memory
    assert tree.clear_outside(lo, hi) == 0
    for bad in ([np.nan, 0, 0], [1, 2]):
        with pytest.raises(ValueError, match="bbx_min"):
            tree.clear_outside(bad, hi)
    with pytest.raises(ValueError, match="bbx_min"):
        tree.clear_outside(hi, lo)
