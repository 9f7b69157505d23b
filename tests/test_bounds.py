"""Bounded work on accepted parameters, and the silent wrong results of the hardening issue.

Each test is one reproducer of the issue: before, each was a `PanicException`, an abort of the
interpreter, a run past 30 s or a wrong answer. The truth each asserts is the documented limit
(a clear `ValueError` / `MemoryError` naming the argument), a closed-form value, or a property
(a shared tree serves a mapping thread and a query thread and ends as the serial inserts do).
"""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest

import octopath as op

SCOUT = op.SkidSteer.scout2()


def free_grid(n: int = 40) -> np.ndarray:
    return np.zeros((n, n), dtype=np.uint8)


# --- item 1: dense_window ---------------------------------------------------------------------


def test_dense_window_z_range_1e30_is_refused():
    tree = op.Octree(0.1)
    with pytest.raises(ValueError, match="z_range"):
        tree.dense_window((0, 0), 0.0, (4, 4), 0.25, (-1e30, 1e30))


def test_dense_window_z_range_1e9_is_refused():
    tree = op.Octree(0.1)
    with pytest.raises(ValueError, match="z_range"):
        tree.dense_window((0, 0), 0.0, (4, 4), 0.25, (-1e9, 1e9))


def test_dense_window_cell_1e4_is_refused():
    tree = op.Octree(0.1)
    with pytest.raises(ValueError, match="`cell`"):
        tree.dense_window((0, 0), 0.0, (1, 1), 1e4, (0, 1))


def test_dense_window_below_the_limit_still_answers():
    # a wide cell over a thin band is fine and sees the occupied voxel inside it
    tree = op.Octree(0.1)
    tree.insert_ray((0.0, 0.0, 0.5), (3.0, 0.0, 0.5))
    w = tree.dense_window((0, 0), 0.0, (1, 1), 8.0, (0.4, 0.6))
    # one hit: log-odds of 0.7, scaled by the upper clamp's log-odds (0.971)
    logit = lambda p: math.log(p / (1 - p))  # noqa: E731
    assert w.shape == (1, 1)
    assert w[0, 0] == pytest.approx(logit(0.7) / logit(0.971), rel=1e-5)


# --- item 1: HybridAStar sizes ----------------------------------------------------------------


def test_hybrid_astar_output_step_1e_12_is_refused():
    planner = op.HybridAStar(SCOUT, output_step=1e-12)
    with pytest.raises(ValueError, match="output_step"):
        planner.plan(free_grid(), (0, 0), 0.1, (1.0, 1.0, 0.0), (3.0, 3.0, 0.0))


def test_hybrid_astar_footprint_1e6_is_refused():
    planner = op.HybridAStar(SCOUT, footprint=(1e6, 1e6))
    with pytest.raises(ValueError, match="footprint"):
        planner.plan(free_grid(), (0, 0), 0.1, (1.0, 1.0, 0.0), (3.0, 3.0, 0.0))


def test_hybrid_astar_huge_turn_in_place_step_is_refused():
    planner = op.HybridAStar(SCOUT, turn_in_place_step=1e9)
    with pytest.raises(ValueError, match="turn_in_place_step"):
        planner.plan(free_grid(), (0, 0), 0.1, (1.0, 1.0, 0.0), (3.0, 3.0, 0.0))


# --- item 1: curves ---------------------------------------------------------------------------


@pytest.mark.parametrize("curve", [op.ReedsShepp(1.0), op.Dubins(1.0)], ids=["rs", "dubins"])
def test_curve_sample_tiny_step_is_refused(curve):
    with pytest.raises(ValueError, match="step"):
        curve.sample((0, 0, 0), (1e3, 0, 0), 1e-9)


@pytest.mark.parametrize("curve", [op.ReedsShepp(1.0), op.Dubins(1.0)], ids=["rs", "dubins"])
def test_curve_sample_within_the_limit_is_exact(curve):
    # a straight 1000 m run at 1 m spacing: 1001 poses on the x axis
    s = curve.sample((0, 0, 0), (1e3, 0, 0), 1.0)
    assert s.shape == (1001, 3)
    np.testing.assert_allclose(s[:, 0], np.arange(1001.0), atol=1e-9)


def test_reeds_shepp_distance_1e200_is_refused_not_minus_zero():
    with pytest.raises(ValueError, match="q1"):
        op.ReedsShepp(1).distance((0, 0, 0), (1e200, 0, 0))
    # within the limit a straight run is exact: its length is the separation
    assert op.ReedsShepp(1).distance((0, 0, 0), (1e8, 0, 0)) == pytest.approx(1e8)


# --- item 1: Episode.ground_truth_grid --------------------------------------------------------


def test_ground_truth_grid_huge_shapes_raise_memory_error():
    ep = op.Simulator("indoor", None, duration=5.0).episode(0)
    with pytest.raises(MemoryError, match="times"):
        ep.ground_truth_grid([0.0] * 2000, (0, 0), (8192, 8192), 0.1)


# --- item 1: CollisionChecker -----------------------------------------------------------------


def test_collision_checker_footprint_1e5_is_refused():
    with pytest.raises(ValueError, match="footprint"):
        op.CollisionChecker(free_grid(), (0, 0), 0.1, (1e5, 1e5))


def test_nearest_free_pose_1e9_finishes_with_the_nearest_pose():
    grid = free_grid()
    grid[15:25, 15:25] = 1
    checker = op.CollisionChecker(grid, (0, 0), 0.1, (0.3, 0.3), safety_margin=0.0)
    p = checker.nearest_free_pose((2.0, 2.0, 0.0), 1e9)
    assert p is not None and bool(np.all(checker.is_free(p)))
    # the block spans [1.5, 2.5]; the 0.3 m square clears it 0.65 m from the centre, on the
    # lattice of 0.1 m steps through (2, 2): 0.7 m along an axis
    assert math.hypot(p[0] - 2.0, p[1] - 2.0) == pytest.approx(0.7)
    # a fully blocked grid with the outside occupied has no free pose: None, promptly
    checker = op.CollisionChecker(np.ones((200, 200), np.uint8), (0, 0), 0.1)
    assert checker.nearest_free_pose((10.0, 10.0, 0.0), 1e9) is None


# --- item 2: RRT* time budget -----------------------------------------------------------------


def test_rrt_star_time_budget_zero_returns_time_limit():
    planner = op.RRTStar(1.0, time_budget=0.0, footprint=(0.3, 0.3))
    r = planner.plan(free_grid(100), (0, 0), 0.1, (1.0, 1.0, 0.0), (9.0, 9.0, 0.0))
    assert not r
    assert r.reason == "time_limit"
    assert r.expansions == 0


def test_rrt_star_time_budget_covers_the_checker_set_up():
    """A 3000² grid's collision checker (its distance transform) takes far longer than the
    10 ms budget: the budget stops the set-up itself, before any iteration, with the budget's
    reason (it used to run the whole set-up first)."""
    planner = op.RRTStar(1.0, time_budget=0.01, footprint=(0.3, 0.3))
    grid = np.zeros((3000, 3000), np.int8)
    result = planner.plan(grid, (0, 0), 0.1, (1.0, 1.0, 0.0), (290.0, 290.0, 0.0))
    assert not result
    assert result.reason == "time_limit"
    assert result.expansions == 0
    # a start off the grid is still refused first, whatever the budget
    with pytest.raises(op.StartOutsideMap, match="start"):
        planner.plan(grid, (0, 0), 0.1, (-5.0, 1.0, 0.0), (290.0, 290.0, 0.0))
    # hybrid A* builds the same checker inside its budget
    astar = op.HybridAStar(SCOUT, time_budget=0.01)
    result = astar.plan(grid, (0, 0), 0.1, (1.0, 1.0, 0.0), (290.0, 290.0, 0.0))
    assert not result and result.reason == "time_limit"
    assert result.expansions == 0


def test_hybrid_astar_time_budget_covers_the_whole_set_up():
    """Issue #17: with a budget far below its set-up, hybrid A* stops inside the set-up with the
    budget's reason, and overruns the budget by a small fraction of that set-up. The overrun
    used to be the set-up's uninterruptible passes (the distance transform's buffer fill, the
    blocked map, the Dijkstra field's fill, the footprint tables): a tenth of the whole set-up,
    now every pass asks the deadline. The budget and the bound are ratios of the unbudgeted
    call's own set-up, measured here, so the test does not depend on the machine's speed."""
    grid = np.zeros((4000, 4000), np.int8)
    grid[1000:3000, 2000] = 100
    full = op.HybridAStar(SCOUT, time_budget=60.0).plan(
        grid, (0, 0), 0.1, (5.0, 5.0, 0.0), (8.0, 5.0, 0.0)
    )
    assert full, full.reason
    budget = full.setup / 40
    cut = op.HybridAStar(SCOUT, time_budget=budget).plan(
        grid, (0, 0), 0.1, (5.0, 5.0, 0.0), (390.0, 390.0, 0.0)
    )
    assert not cut
    assert cut.reason == "time_limit"
    assert cut.expansions == 0 and cut.nodes == 0
    assert cut.elapsed - budget < full.setup / 20, (cut.elapsed, budget, full.setup)
    # the grid's conversion is budgeted too, but a pose off the grid is refused first, and a
    # bad value is named at its index in the whole grid (the conversion goes by bands of rows)
    tiny = op.HybridAStar(SCOUT, time_budget=1e-9)
    with pytest.raises(op.StartOutsideMap, match="start"):
        tiny.plan(grid, (0, 0), 0.1, (-5.0, 1.0, 0.0), (390.0, 390.0, 0.0))
    bad = np.zeros((300, 200), np.float32)
    bad[130, 7] = np.nan
    with pytest.raises(ValueError, match=r"non-finite value at index \[130, 7\]"):
        op.HybridAStar(SCOUT).plan(bad, (0, 0), 0.1, (5.0, 5.0, 0.0), (15.0, 5.0, 0.0))


def test_rrt_star_tiny_turning_radius_is_refused():
    planner = op.RRTStar(1e-12, footprint=(0.3, 0.3))
    with pytest.raises(ValueError, match="turning_radius"):
        planner.plan(free_grid(), (0, 0), 0.1, (1.0, 1.0, 0.0), (3.0, 3.0, 0.0))


# --- item 6: silent wrong results -------------------------------------------------------------


def test_octree_clamp_above_threshold_is_refused():
    with pytest.raises(ValueError, match="occupancy_threshold"):
        op.Octree(0.1, clamp_min=0.6, clamp_max=0.9)
    with pytest.raises(ValueError, match="occupancy_threshold"):
        op.Octree(0.1, clamp_min=0.1, clamp_max=0.4)
    # the threshold may sit on a clamp: saturated cells are then exactly at it
    op.Octree(0.1, clamp_min=0.5, clamp_max=0.9)


def test_time_parameterise_of_an_empty_path_is_refused():
    with pytest.raises(ValueError, match="poses"):
        op.time_parameterise(np.zeros((0, 3)), SCOUT, [0.0, 1.0])


# --- item 7: shared Octree and PandarDecoder --------------------------------------------------


def test_octree_shared_by_a_mapping_and_a_planning_thread():
    """A concurrent insert and query never raise `Already borrowed`, and the tree ends as the
    same inserts made serially."""
    rng = np.random.default_rng(4)
    scans = [(rng.uniform(-5, 5, (2000, 3)).astype(np.float32), (0.0, 0.0, 0.0)) for _ in range(12)]
    shared = op.Octree(0.1, threads=1)
    errors: list[BaseException] = []
    done = threading.Event()

    def mapping():
        try:
            for pts, origin in scans:
                shared.insert_point_cloud(pts, origin)
        except BaseException as e:
            errors.append(e)
        finally:
            done.set()

    def planning():
        try:
            probe = rng.uniform(-5, 5, (500, 3)).astype(np.float32)
            while not done.is_set():
                shared.occupancy(probe)
                shared.dense_window((0, 0), 0.0, (16, 16), 0.25, (-1.0, 1.0))
                shared.num_nodes()
        except BaseException as e:
            errors.append(e)

    threads = [threading.Thread(target=mapping), threading.Thread(target=planning)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    serial = op.Octree(0.1, threads=1)
    for pts, origin in scans:
        serial.insert_point_cloud(pts, origin)
    probe = rng.uniform(-5, 5, (5000, 3)).astype(np.float32)
    np.testing.assert_array_equal(shared.occupancy(probe), serial.occupancy(probe))
    assert shared.num_nodes() == serial.num_nodes()


def test_check_path_between_far_poses_is_refused():
    checker = op.CollisionChecker(free_grid(), (0, 0), 0.1, outside_is_occupied=False)
    with pytest.raises(ValueError, match="poses"):
        checker.check_path([(1.0, 1.0, 0.0), (1e12, 1.0, 0.0)])
