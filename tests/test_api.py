"""The API's typed surface: ``PlanResult``, the planner exceptions, ``FormatError`` for a bad
calibration, keyword-only octree flags, ``is_free`` / ``collides``, and the deprecated old
forms that keep working (with a ``DeprecationWarning``) for one release.

Maps here are drawn by hand so that the truth is visible: a 20 x 10 m free grid at 0.1 m with
one occupied block at x in [8, 12], y in [0, 4].
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest

import octopath as op
import octopath.errors
from tests.test_planner_maps import dead_end_box, dead_end_corridor

RES = 0.1
CAR = {"car_min_turning_radius": 1.0, "footprint": (1.0, 0.6), "safety_margin": 0.0}


def block_map() -> np.ndarray:
    """``grid[row, col]`` (rows along y), origin (0, 0): 20 x 10 m, the block occupied."""
    grid = np.zeros((100, 200), np.uint8)
    grid[0:40, 80:120] = 1
    return grid


FREE = (2.0, 7.0, 0.0)
IN_BLOCK = (10.0, 2.0, 0.0)
OFF_MAP = (25.0, 5.0, 0.0)
BEHIND = (-1.0, 5.0, 0.0)


def chords(poses: np.ndarray) -> float:
    return float(np.hypot(*np.diff(poses[:, :2], axis=0).T).sum())


def motion_directions(poses: np.ndarray) -> np.ndarray:
    """+1 / -1 where a pose's displacement points along / against the previous heading, 0
    where it does not move (independent of the planner's bookkeeping)."""
    d = np.diff(poses[:, :2], axis=0)
    dot = d[:, 0] * np.cos(poses[:-1, 2]) + d[:, 1] * np.sin(poses[:-1, 2])
    return np.where(np.hypot(*d.T) < 1e-9, 0, np.sign(dot)).astype(int)


# ---- exceptions ------------------------------------------------------------------------------


def test_the_planner_exceptions_are_value_errors_defined_once():
    for name in ("StartOccupied", "GoalOccupied", "StartOutsideMap", "GoalOutsideMap"):
        cls = getattr(op, name)
        assert issubclass(cls, ValueError) and cls is getattr(octopath.errors, name)
        assert cls.__module__ == "octopath"
    assert len({op.StartOccupied, op.GoalOccupied, op.StartOutsideMap, op.GoalOutsideMap}) == 4


@pytest.mark.parametrize(
    "make",
    [lambda: op.HybridAStar(**CAR), lambda: op.RRTStar(1.0, footprint=(1.0, 0.6))],
    ids=["hybrid", "rrt"],
)
def test_each_bad_pose_raises_its_exception(make):
    planner, grid = make(), block_map()
    cases = [
        (IN_BLOCK, FREE, op.StartOccupied),
        (FREE, IN_BLOCK, op.GoalOccupied),
        (BEHIND, FREE, op.StartOutsideMap),
        (FREE, OFF_MAP, op.GoalOutsideMap),
    ]
    for start, goal, exc in cases:
        with pytest.raises(exc, match="start" if "Start" in exc.__name__ else "goal"):
            planner.plan(grid, (0.0, 0.0), RES, start, goal)
        others = {op.StartOccupied, op.GoalOccupied, op.StartOutsideMap, op.GoalOutsideMap}
        with pytest.raises(ValueError) as e:
            planner.plan(grid, (0.0, 0.0), RES, start, goal)
        assert [c for c in others if isinstance(e.value, c)] == [exc]


def test_the_local_planner_and_the_grid_search_raise_them_too():
    planner = op.HybridAStar(**CAR)
    route = [[0.0, 0.0], [5.0, 0.0]]
    # the ego window has the robot (0, 0) inside the block, then outside the window
    with pytest.raises(op.StartOccupied):
        planner.plan_local(block_map(), (-10.0, -2.0), RES, route, speed=1.0)
    with pytest.raises(op.StartOutsideMap):
        planner.plan_local(block_map(), (1.0, 1.0), RES, route, speed=1.0)
    with pytest.raises(op.StartOccupied):
        op.grid_astar(block_map(), (20, 100), (50, 10), clearance=0)
    with pytest.raises(op.GoalOutsideMap):
        op.grid_astar(block_map(), (50, 10), (500, 10), clearance=0)


def test_a_calibration_that_does_not_parse_is_a_format_error(tmp_path, pandar_dir):
    good = (pandar_dir / "Pandar40P.csv").read_text().splitlines()
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join([*good[:5], "6,not-a-number,1.0", *good[6:]]) + "\n")
    with pytest.raises(op.FormatError, match=r"bad\.csv: line 6"):
        op.PandarDecoder(bad)
    short = tmp_path / "short.csv"
    short.write_text("\n".join(good[:10]) + "\n")
    with pytest.raises(op.FormatError, match=r"short\.csv"):
        op.PandarDecoder(short)
    with pytest.raises(OSError):
        op.PandarDecoder(tmp_path / "missing.csv")
    assert op.PandarDecoder(pandar_dir / "Pandar40P.csv").elevations.shape == (40,)


# ---- PlanResult ------------------------------------------------------------------------------


def test_a_straight_plan_has_its_closed_form_length():
    r = op.HybridAStar(**CAR).plan(block_map(), (0.0, 0.0), RES, (2.0, 7.0, 0.0), (16.0, 7.0, 0.0))
    assert r and r.found and r.reason is None and r.message is None
    assert r.poses.shape == (len(r.directions), 3)
    assert r.length == pytest.approx(14.0, abs=1e-9)
    assert chords(r.poses) == pytest.approx(14.0, abs=1e-9)
    assert (r.directions == 1).all() and r.directions.dtype == np.int8
    assert r.expansions >= 0 and r.cost >= r.length and 0.0 < r.elapsed < 60.0
    np.testing.assert_allclose(r.poses[[0, -1]], [(2.0, 7.0, 0.0), (16.0, 7.0, 0.0)])
    assert r.goal == (16.0, 7.0, 0.0) and r.points is None


def test_plan_result_fields_agree_with_the_poses():
    m = dead_end_corridor()  # the car must back out: both directions occur
    car = {"car_min_turning_radius": 2.0, "footprint": (1.2, 0.8), "center_offset": 0.3}
    r = op.HybridAStar(**car, safety_margin=0.1, time_budget=60.0).plan(*m.args())
    assert r
    arcs = chords(r.poses)
    assert arcs <= r.length * (1 + 1e-9) and arcs >= r.length * (1 - 2e-3)  # chords of arcs
    seen = motion_directions(r.poses)
    moving = seen != 0
    np.testing.assert_array_equal(r.directions[1:][moving], seen[moving])
    assert {-1, 1} <= set(r.directions.tolist())
    assert r.directions[0] == r.directions[1]
    rrt = op.RRTStar(1.0, footprint=(1.0, 0.6), seed=3).plan(
        block_map(), (0.0, 0.0), RES, FREE, (16.0, 7.0, 0.0)
    )
    assert rrt and chords(rrt.poses) <= rrt.length * (1 + 1e-9)
    assert chords(rrt.poses) >= rrt.length * (1 - 2e-3)


def test_a_failed_plan_is_falsy_with_its_reason():
    for planner in (op.HybridAStar(**CAR), op.RRTStar(1.0, max_iterations=50)):
        r = planner.plan(*dead_end_box().args())
        assert not r and not r.found and r.poses is None and r.directions is None
        assert r.reason in {"disconnected", "search_exhausted", "expansion_limit", "time_limit"}
        assert isinstance(r.message, str) and r.message
    assert op.HybridAStar(**CAR).plan(*dead_end_box().args()).reason == "disconnected"


def test_plan_local_returns_points_and_the_whole_plan():
    grid = np.zeros((64, 64), np.uint8)
    route = np.column_stack([np.linspace(0, 7, 15), np.zeros(15)])
    r = op.HybridAStar(**CAR).plan_local(grid, (-8.0, -8.0), 0.25, route, 10, 0.5, 1.0)
    assert r and r.points.shape == (10, 3) and r.poses is not None
    # the goal is 1 m/s x 10 x 0.5 s = 5 m ahead; without a robot the accelerations are
    # unlimited, so the points are 0.5 m apart on the straight path (behind 1 m/s x t by at
    # most the first pose interval, 0.1 m, which the time parameterisation starts from rest)
    assert r.goal == pytest.approx((5.0, 0.0, 0.0)) and r.length == pytest.approx(5.0)
    np.testing.assert_allclose(np.diff(r.points[:, 0]), 0.5, atol=1e-6)
    np.testing.assert_allclose(r.points[:, 1:], 0.0, atol=1e-9)
    assert 0.5 - 0.1 - 1e-9 <= r.points[0, 0] <= 0.5
    off = op.HybridAStar(**CAR).plan_local(grid, (-8.0, -8.0), 0.25, [[50.0, 50.0]], speed=1.0)
    assert not off and off.reason == "route_outside_window" and (off.points == 0).all()


# ---- deprecations ----------------------------------------------------------------------------


def test_old_planner_forms_warn_and_still_answer():
    planner, grid = op.HybridAStar(**CAR), block_map()
    args = (grid, (0.0, 0.0), RES, FREE, (16.0, 7.0, 0.0))
    new = planner.plan(*args)
    with pytest.warns(DeprecationWarning, match="plan_ex"):
        old = planner.plan_ex(*args)
    assert old["found"] and np.array_equal(old["poses"], new.poses)
    assert old["length"] == new.length and np.array_equal(old["directions"], new.directions)
    with pytest.warns(DeprecationWarning, match="last_result"):
        assert planner.last_result["found"]
    with pytest.warns(DeprecationWarning, match="PlanResult"):
        as_array = np.asarray(new)
    np.testing.assert_array_equal(as_array, new.poses)
    with pytest.warns(DeprecationWarning):
        assert len(new) == len(new.poses) and new.shape == new.poses.shape
    with pytest.warns(DeprecationWarning):
        np.testing.assert_array_equal(new[:, :2], new.poses[:, :2])
    route = [[0.0, 0.0], [5.0, 0.0]]
    local = planner.plan_local(np.zeros((64, 64), np.uint8), (-8.0, -8.0), 0.25, route, speed=1.0)
    with pytest.warns(DeprecationWarning, match="plan_local_ex"):
        d = planner.plan_local_ex(np.zeros((64, 64), np.uint8), (-8.0, -8.0), 0.25, route,
                                  speed=1.0)  # fmt: skip
    np.testing.assert_array_equal(d["points"], local.points)
    with pytest.warns(DeprecationWarning):
        np.testing.assert_array_equal(np.asarray(local), local.points)  # old plan_local
    failed = planner.plan(*dead_end_box().args())
    with pytest.warns(DeprecationWarning), pytest.raises(ValueError, match="is None"):
        np.asarray(failed)


def test_is_free_and_collides_are_each_others_negation():
    checker = op.CollisionChecker(block_map(), (0.0, 0.0), RES, (1.0, 0.6), safety_margin=0.0)
    poses = np.array([FREE, IN_BLOCK, (7.4, 2.0, 0.0), (7.6, 2.0, 0.0), (10.0, 4.4, 0.0)])
    # the footprint's front edge is 0.5 m ahead: x = 7.4 stops at 7.9 (free), 7.6 reaches 8.1
    truth = np.array([True, False, True, False, True])
    np.testing.assert_array_equal(checker.is_free(poses), truth)
    np.testing.assert_array_equal(checker.collides(poses), ~truth)
    assert checker.collides(np.array(IN_BLOCK)).shape == ()
    with pytest.warns(DeprecationWarning, match="is_free"):
        np.testing.assert_array_equal(checker.check(poses), truth)


# ---- OctoMap's argument order ----------------------------------------------------------------


def scan() -> tuple[np.ndarray, tuple[float, float, float]]:
    rng = np.random.default_rng(4)
    d = rng.normal(size=(400, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return (d * rng.uniform(1.0, 3.0, (400, 1))).astype(np.float32), (0.0, 0.0, 0.0)


def test_octree_flags_are_keyword_only_in_octomaps_order():
    for method, flags in ((op.Octree.insert_point_cloud, ("lazy_eval", "discretize")),
                          (op.Octree.insert_ray, ("lazy_eval",)),
                          (op.Octree.cast_ray, ("ignore_unknown", "max_range"))):  # fmt: skip
        params = inspect.signature(method).parameters
        assert [p for p in params if params[p].kind is inspect.Parameter.KEYWORD_ONLY] == [*flags]
    octomap = pytest.importorskip("octomap")
    points, origin = scan()
    ref = octomap.OcTree(0.1)
    ref.insertPointCloud(points.astype(np.float64), np.array(origin), -1.0, False, True)
    ours = op.Octree(0.1)
    ours.insert_point_cloud(points, origin, -1.0, lazy_eval=False, discretize=True)
    assert ours.num_nodes() == ref.size()


def test_octree_positional_flags_warn_and_keep_their_old_meaning():
    points, origin = scan()
    new = op.Octree(0.1)
    new.insert_point_cloud(points, origin, -1.0, discretize=True)
    old = op.Octree(0.1)
    with pytest.warns(DeprecationWarning, match="keyword"):
        old.insert_point_cloud(points, origin, -1.0, True)  # old order: discretize first
    assert old.num_nodes() == new.num_nodes()
    lazy = op.Octree(0.1)
    with pytest.warns(DeprecationWarning, match="lazy_eval"):
        lazy.insert_point_cloud(points, origin, lazy=True)
    eager = op.Octree(0.1)
    eager.insert_point_cloud(points, origin, lazy_eval=False)
    probe = np.concatenate([points, 0.5 * points])
    np.testing.assert_array_equal(lazy.log_odds(probe), eager.log_odds(probe))
    with pytest.raises(TypeError):
        new.insert_point_cloud(points, origin, -1.0, True, False, True)
    o, d = (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)
    want = new.cast_ray(o, d, ignore_unknown=True, max_range=2.0)
    with pytest.warns(DeprecationWarning):
        got = new.cast_ray(o, d, 2.0, True)  # old order: max_range, ignore_unknown
    assert (want is None and got is None) or np.array_equal(want, got)
    with pytest.warns(DeprecationWarning):
        new.insert_ray(o, (1.5, 0.0, 0.0), -1.0, False)
