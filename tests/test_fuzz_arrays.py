"""Property tests (hypothesis) for the array entry points of the Rust core.

Arbitrary arrays and numbers, NaN, infinities and huge values included, go into the Octree,
the collision checker, the curves and the time parameterisation. The properties: every call
either answers with the documented shape and range or raises `ValueError` / `MemoryError`, a
refused call changes nothing, and the answers keep their invariants (Reeds-Shepp lengths are
at least the straight-line distance, a known cell is never NaN). The runs are derandomized and
bounded in count so that `make test` stays short and repeatable; `make fuzz` runs them longer
(`HYPOTHESIS_PROFILE=fuzz`).
"""

from __future__ import annotations

import math
import os

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import octopath as op

settings.register_profile(
    "short",
    max_examples=30,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("fuzz", max_examples=5000, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "short"))

ERRORS = (ValueError, MemoryError)

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
coords = st.one_of(
    st.floats(-20, 20), st.sampled_from([math.nan, math.inf, -math.inf, 1e30, -1e30, 0.0])
)
heights = st.one_of(st.floats(-3, 3), st.sampled_from([math.nan, math.inf, 1e30, -1e9, 0.0]))
clouds = hnp.arrays(
    np.float32,
    st.tuples(st.integers(0, 64), st.just(3)),
    # beyond the tree's key range (±6.5 km at 0.2 m) a point is refused; within it, rays of
    # kilometres are valid but slow, so the magnitudes stay at tens of metres or far out
    elements=st.floats(-50, 50, width=32) | st.sampled_from([np.nan, np.inf, 0.0, 1e7]),
)


def small_tree() -> op.Octree:
    tree = op.Octree(0.2, threads=1)
    rng = np.random.default_rng(0)
    tree.insert_point_cloud(rng.uniform(-3, 3, (300, 3)).astype(np.float32), (0.0, 0.0, 0.0))
    return tree


TREE = small_tree()


@given(points=clouds)
def test_octree_queries_answer_for_any_points(points):
    occ = TREE.occupancy(points)
    cls = TREE.classify(points)
    assert occ.shape == cls.shape == (len(points),)
    assert set(np.unique(cls)) <= {-1, 0, 1}
    # unknown exactly where NaN; known probabilities in (0, 1)
    np.testing.assert_array_equal(np.isnan(occ), cls == -1)
    known = occ[~np.isnan(occ)]
    assert np.all((known > 0) & (known < 1))


@given(points=clouds, origin=st.tuples(coords, coords, coords), max_range=floats)
def test_octree_insert_either_applies_or_changes_nothing(points, origin, max_range):
    tree = small_tree()
    before = (tree.num_nodes(), tree.memory_bytes())
    try:
        tree.insert_point_cloud(points, origin, max_range=max_range)
    except ERRORS:
        assert (tree.num_nodes(), tree.memory_bytes()) == before


@given(
    center=st.tuples(coords, coords),
    yaw=coords,
    shape=st.lists(st.integers(0, 8), min_size=1, max_size=4),
    cell=st.one_of(st.floats(-1, 1), st.sampled_from([1e4, 1e-6, math.nan])),
    z_range=st.tuples(heights, heights),
)
def test_dense_window_answers_in_range_or_refuses(center, yaw, shape, cell, z_range):
    try:
        w = TREE.dense_window(center, yaw, shape, cell, z_range)
    except ERRORS:
        return
    assert list(w.shape) == shape
    assert np.all(np.abs(w) <= 1.0)


grid_dtypes = st.sampled_from([np.uint8, np.int8, np.bool_, np.float32, np.float64])


@st.composite
def grids(draw):
    dtype = draw(grid_dtypes)
    shape = draw(st.tuples(st.integers(0, 24), st.integers(0, 24)))
    if dtype in (np.float32, np.float64):
        elements = st.floats(-2, 2, width=32) | st.sampled_from([np.nan, np.inf])
    elif dtype == np.bool_:
        elements = st.booleans()
    else:
        info = np.iinfo(dtype)
        elements = st.integers(int(info.min), int(info.max))
    return draw(hnp.arrays(dtype, shape, elements=elements))


@given(
    grid=grids(),
    resolution=st.one_of(st.floats(0.05, 5), st.sampled_from([0.0, -1.0, math.nan, 1e300])),
    # footprints up to a few metres (a table near the 2**24-test limit takes seconds), and
    # one far past it, which must be refused at once
    footprint=st.one_of(st.tuples(st.floats(1e-3, 2.0), st.floats(1e-3, 2.0)), st.just((1e5, 1e5))),
    poses=hnp.arrays(np.float64, st.tuples(st.integers(1, 8), st.just(3)), elements=coords),
)
def test_collision_checker_answers_or_refuses(grid, resolution, footprint, poses):
    try:
        checker = op.CollisionChecker(grid, (0.0, 0.0), resolution, footprint)
    except ERRORS:
        return
    finite = bool(np.all(np.isfinite(poses)))
    try:
        free = checker.is_free(poses)
    except ERRORS:
        assert not finite  # only a non-finite pose is refused
        return
    assert free.shape == (len(poses),) and free.dtype == np.bool_
    p = checker.nearest_free_pose(poses[0], 3.0)
    if p is not None:
        assert bool(np.all(checker.is_free(p)))
        assert math.hypot(p[0] - poses[0][0], p[1] - poses[0][1]) <= 3.0 + 1e-9


poses3 = st.tuples(coords, coords, st.floats(-10, 10))


@given(q0=poses3, q1=poses3, radius=st.one_of(st.floats(1e-3, 1e3), st.just(0.0)))
def test_reeds_shepp_length_is_at_least_the_straight_line(q0, q1, radius):
    try:
        d = op.ReedsShepp(radius).distance(q0, q1)
    except ERRORS:
        return
    straight = math.hypot(q1[0] - q0[0], q1[1] - q0[1])
    assert math.isfinite(d) and d >= straight * (1 - 1e-9) - 1e-9


@given(
    poses=hnp.arrays(np.float64, st.tuples(st.integers(0, 12), st.just(3)), elements=coords),
    times=hnp.arrays(np.float64, st.integers(0, 8), elements=st.floats(-5, 50)),
)
def test_time_parameterise_answers_or_refuses(poses, times):
    try:
        out = op.time_parameterise(poses, op.SkidSteer.scout2(), times)
    except ERRORS:
        return
    assert out.shape == (len(times), 3)
    assert np.all(np.isfinite(out))
