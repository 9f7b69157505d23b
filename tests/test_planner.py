"""Hybrid A*, RRT*, the shared collision checker, smoothing and timing from Python.

Independent truths: a brute-force NumPy footprint test (every cell, separating axes) for the
checker and for every returned path sampled densely; OMPL's RRT* over the Reeds-Shepp space
(with the same footprint as its state validity checker) for path length; closed-form
kinematics for the time parameterisation; the maps' own construction for "no path".
"""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest

import octopath as op
from tests.test_planner_maps import (
    BenchMap,
    dead_end_box,
    dead_end_corridor,
    local_window,
    narrow_corridor,
    random_obstacles,
    s_wall,
)

SMALL_CAR = {"car_min_turning_radius": 2.0, "footprint": (1.2, 0.8), "center_offset": 0.3,
             "safety_margin": 0.1}  # fmt: skip
SCOUT = op.SkidSteer.scout2()
# generous time: the expansion limit, not the clock, bounds these searches (deterministic)
SLOW_OK = {"time_budget": 60.0}


def small_car(**kw) -> op.HybridAStar:
    return op.HybridAStar(**SMALL_CAR, **SLOW_OK, **kw)


def scout(**kw) -> op.HybridAStar:
    return op.HybridAStar(SCOUT, **SLOW_OK, **kw)


# ---- independent footprint test --------------------------------------------------------------


def brute_collides(m: BenchMap, poses, length, width, offset, margin) -> np.ndarray:
    """Whether the rectangle (grown by ``margin``) overlaps a blocked cell or leaves the grid,
    testing every cell near it with separating axes; written apart from the crate."""
    blocked = np.asarray(m.grid) != 0
    rows, cols = blocked.shape
    res, (ox, oy) = m.resolution, m.origin
    hx, hy, hc = 0.5 * length + margin, 0.5 * width + margin, 0.5 * res
    ox_, oy_ = (offset, 0.0) if np.ndim(offset) == 0 else offset
    out = np.zeros(len(poses), bool)
    for i, (x, y, th) in enumerate(np.asarray(poses, float)):
        c, s = math.cos(th), math.sin(th)
        px, py = x + c * ox_ - s * oy_, y + s * ox_ + c * oy_
        ex, ey = hx * abs(c) + hy * abs(s), hx * abs(s) + hy * abs(c)
        if px - ex < ox or py - ey < oy or px + ex > ox + cols * res or py + ey > oy + rows * res:
            out[i] = True  # pokes out of the map, which counts as an obstacle
            continue
        c0, c1 = int((px - ex - ox) // res), int((px + ex - ox) // res) + 1
        r0, r1 = int((py - ey - oy) // res), int((py + ey - oy) // res) + 1
        rr, cc = np.nonzero(blocked[max(r0, 0) : r1, max(c0, 0) : c1])
        if len(rr) == 0:
            continue
        dx = px - (ox + (cc + max(c0, 0) + 0.5) * res)
        dy = py - (oy + (rr + max(r0, 0) + 0.5) * res)
        proj = hc * (abs(c) + abs(s))
        hit = (
            (np.abs(dx) < ex + hc)
            & (np.abs(dy) < ey + hc)
            & (np.abs(dx * c + dy * s) < hx + proj)
            & (np.abs(-dx * s + dy * c) < hy + proj)
        )
        out[i] = bool(hit.any())
    return out


def densify(path: np.ndarray, step: float) -> np.ndarray:
    """Poses linearly interpolated at most ``step`` metres / 2 degrees apart."""
    out = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):
        dth = (b[2] - a[2] + math.pi) % (2 * math.pi) - math.pi
        n = max(1, math.ceil(math.hypot(*(b[:2] - a[:2])) / step), math.ceil(abs(dth) / 0.035))
        t = np.arange(1, n + 1)[:, None] / n
        seg = a + t * np.array([b[0] - a[0], b[1] - a[1], dth])
        out.append(seg)
    return np.concatenate(out)


def validate(planner: op.HybridAStar, m: BenchMap, path: np.ndarray) -> None:
    """The path starts and ends where asked, is free for the shared checker and the brute-force
    test sampled densely, and never turns tighter than the planner's curvature limit."""
    assert path.ndim == 2 and path.shape[1] == 3 and path.dtype == np.float64
    np.testing.assert_allclose(path[0], m.start, atol=1e-9)
    assert math.hypot(path[-1, 0] - m.goal[0], path[-1, 1] - m.goal[1]) <= 0.1 + 1e-9
    dth_goal = (path[-1, 2] - m.goal[2] + math.pi) % (2 * math.pi) - math.pi
    assert abs(dth_goal) <= math.radians(5) + 1e-9
    checker = planner.checker(m.grid, m.origin, m.resolution)
    assert checker.check_path(path, step=0.02)
    assert checker.is_free(path).all()
    fp, off, margin = planner.footprint, planner.center_offset, planner.safety_margin
    dense = densify(path, 0.05)
    hits = brute_collides(m, dense, *fp, off, margin)
    assert not hits.any(), f"{hits.sum()} of {len(dense)} poses collide: {dense[hits][0]}"
    ds = np.hypot(*np.diff(path[:, :2], axis=0).T)
    dth = np.abs((np.diff(path[:, 2]) + math.pi) % (2 * math.pi) - math.pi)
    moving = ds > 1e-6
    kappa = dth[moving] / ds[moving]
    assert kappa.max() <= planner.max_curvature * 1.01 + 1e-6, kappa.max()
    if planner.car_like:
        assert moving.all(), "a car never turns on the spot"


# ---- the checker -----------------------------------------------------------------------------


def test_checker_equals_brute_force_footprint():
    m = random_obstacles(0.15, 4)
    rng = np.random.default_rng(1)
    poses = np.column_stack([rng.uniform(-1, 101, (3000, 2)), rng.uniform(-7, 7, 3000)])
    for fp, off, margin in (((1.2, 0.8), 0.3, 0.1), ((0.93, 0.699), (0.1, -0.05), 0.05),
                            ((4.3, 2.0), 0.0, 0.0)):  # fmt: skip
        ch = op.CollisionChecker(m.grid, m.origin, m.resolution, fp, center_offset=off,
                                 safety_margin=margin)  # fmt: skip
        free = ch.is_free(poses)
        assert free.dtype == np.bool_ and free.shape == (3000,)
        np.testing.assert_array_equal(~free, brute_collides(m, poses, *fp, off, margin))
        assert 0.05 < free.mean() < 0.95
    assert ch.is_free(poses[0]).shape == ()


def test_checker_clearance_and_grid_dtypes():
    grid = np.zeros((40, 60), np.float64)
    grid[20, 30] = 1.0
    grid[5, 5] = -1.0  # unknown
    ch = op.CollisionChecker(grid, (-3.0, -2.0), 0.1, (0.3, 0.2), safety_margin=0.0)
    assert ch.shape == (40, 60) and ch.origin == (-3.0, -2.0) and ch.resolution == 0.1
    # centre of cell (20, 30) is at (-3 + 3.05, -2 + 2.05)
    c = ch.clearance(np.array([[0.05, 0.05], [0.05 + 0.4, 0.05 + 0.3], [100.0, 0.0]]))
    np.testing.assert_allclose(c[:2], [0.0, 0.5], atol=1e-6)
    assert c[2] == 0.0  # off the grid
    assert ch.distance_field.shape == (40, 60) and ch.distance_field.dtype == np.float32
    unknown = (-3.0 + 0.55, -2.0 + 0.55, 0.0)
    assert not ch.is_free(unknown)
    lenient = op.CollisionChecker(grid, (-3.0, -2.0), 0.1, (0.3, 0.2), safety_margin=0.0,
                                  unknown_is_occupied=False)  # fmt: skip
    assert lenient.is_free(unknown)
    # every accepted dtype gives the same checker
    occ = np.zeros((40, 60), bool)
    occ[20, 30] = True
    probe = np.column_stack([np.linspace(-3, 3, 400), np.linspace(-2, 2, 400), np.zeros(400)])
    ref = op.CollisionChecker(occ, (-3.0, -2.0), 0.1, (0.3, 0.2)).is_free(probe)
    for g in (occ.astype(np.uint8), occ.astype(np.int8), occ.astype(np.float32),
              occ.astype(np.float64) * 0.7, np.asfortranarray(occ.astype(np.float32)),
              np.ascontiguousarray(occ.T).T):  # fmt: skip
        np.testing.assert_array_equal(op.CollisionChecker(g, (-3.0, -2.0), 0.1, (0.3, 0.2))
                                      .is_free(probe), ref)  # fmt: skip
    through = np.array([[-1.0, 0.05, 0.0], [-0.5, 0.05, 0.0], [0.5, 0.05, 0.0], [1.0, 0.0, 0.0]])
    assert ch.is_free(through).all() and ch.first_collision(through) == 2
    assert not ch.check_path(through) and ch.check_path(through[:2])
    nearest = ch.nearest_free_pose((0.05, 0.05, 0.0), 1.0)
    assert nearest is not None and ch.is_free(nearest)


# ---- hybrid A* on the seeded maps ------------------------------------------------------------

RANDOM = [(f, s) for f in (0.10, 0.15, 0.20) for s in range(3)]


@pytest.mark.parametrize(("fraction", "seed"), RANDOM)
@pytest.mark.parametrize("make", [small_car, scout], ids=["car", "scout"])
def test_random_maps(make, fraction, seed):
    planner = make()
    m = random_obstacles(fraction, seed)
    r = planner.plan(*m.args())
    assert r.found, r.message
    validate(planner, m, r.poses)
    assert r.directions.shape == (len(r.poses),)
    assert set(np.unique(r.directions)) <= {-1, 0, 1}
    straight = math.hypot(m.goal[0] - m.start[0], m.goal[1] - m.start[1])
    assert straight <= r.length < 1.5 * straight


@pytest.mark.parametrize("make", [small_car, scout], ids=["car", "scout"])
@pytest.mark.parametrize("m", [narrow_corridor(2.0), narrow_corridor(4.0), s_wall()],
                         ids=["corridor2", "corridor4", "s_wall"])  # fmt: skip
def test_structured_maps(make, m):
    planner = make()
    r = planner.plan(*m.args())
    assert r, r.message
    path = r.poses
    validate(planner, m, path)
    if m.name == "s_wall":  # the S: it must pass both gaps, at x > 94 and then at x < 6
        y = path[:, 1]
        assert path[(y > 33) & (y < 34), 0].min() > 94 - 1e-9
        assert path[(y > 66) & (y < 67), 0].max() < 6 + 1e-9


def test_no_path_where_none_exists():
    m = dead_end_box()
    for planner in (small_car(), scout()):
        r = planner.plan(*m.args())
        assert not r and not r.found and r.reason == "disconnected"
        assert r.expansions == 0 and "not connected" in r.message
    # 2-D connected, but a forward-only car cannot turn round in the dead-end corridor
    m = dead_end_corridor()
    r = small_car(allow_reverse=False).plan(*m.args())
    assert not r.found and r.reason == "search_exhausted" and r.poses is None
    # ...and one that may reverse backs out
    planner = small_car()
    r = planner.plan(*m.args())
    assert r.found and (r.directions == -1).any()
    validate(planner, m, r.poses)


def test_limits_end_every_search():
    m = random_obstacles(0.2, 1)
    r = small_car(max_expansions=5).plan(*m.args())
    assert r.reason == "expansion_limit" and r.expansions == 5
    r = op.HybridAStar(**SMALL_CAR, time_budget=0.0, heuristic_weight=1.0).plan(*m.args())
    assert r.reason == "time_limit"


def test_deterministic_and_cached():
    m = random_obstacles(0.15, 1)
    planner = small_car()
    a = planner.plan(*m.args()).poses
    b = planner.plan(*m.args()).poses
    planner.clear_cache()
    c = small_car().plan(*m.args()).poses
    assert a is not None and np.array_equal(a, b) and np.array_equal(a, c)


def test_trajectory_respects_speed_limits():
    m = s_wall()
    planner = scout()
    r = planner.plan(*m.args())
    robot = op.SkidSteer(0.165, 0.583, chi=1.5, v_min=-1.0, v_max=1.5, omega_max=0.785,
                         accel_max=1.0, alpha_max=2.0)  # fmt: skip
    dt = 0.02
    times = np.arange(0.0, 400.0, dt)
    traj = op.time_parameterise(r.poses, robot, times, directions=r.directions)
    assert traj.shape == (len(times), 3)
    np.testing.assert_allclose(traj[0], m.start)
    np.testing.assert_allclose(traj[-1], r.poses[-1])  # held at the end
    v = np.hypot(*np.diff(traj[:, :2], axis=0).T) / dt
    w = np.abs((np.diff(traj[:, 2]) + math.pi) % (2 * math.pi) - math.pi) / dt
    assert v.max() <= 1.5 * (1 + 1e-6)
    assert w.max() <= 0.785 * 1.05
    # accelerations, over 1 s (poses are interpolated linearly in time between path poses,
    # so the sampled speed steps from one path interval's mean to the next)
    v1 = np.hypot(*np.diff(traj[::50, :2], axis=0).T)
    assert np.abs(np.diff(v1)).max() <= 1.0 * 1.5
    # a longer time than the geometric lower bound
    moving = np.flatnonzero(v > 1e-9)
    assert (moving[-1] + 1) * dt >= r.length / 1.5


def test_time_parameterisation_matches_the_trapezoid():
    # 10 m straight at 1 m/s with 0.5 m/s²: 2 s up (1 m), 8 s cruise, 2 s down; ends at 12 s
    x = np.linspace(0.0, 10.0, 1001)
    poses = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    t = np.array([0.0, 1.0, 2.0, 6.0, 11.0, 12.0, 20.0])
    got = op.time_parameterise(poses, None, t, v_max=1.0, accel_max=0.5)
    want = [0.0, 0.25, 1.0, 5.0, 10.0 - 0.25, 10.0, 10.0]
    np.testing.assert_allclose(got[:, 0], want, atol=2e-3)
    # reverse is read off the poses: the same path backwards at the reverse limit
    back = op.time_parameterise(poses[:, [0, 1, 2]] * [-1, 1, 1], None, [6.0], v_max=2.0,
                                v_reverse=1.0, accel_max=0.5)  # fmt: skip
    assert back[0, 0] == pytest.approx(-5.0, abs=2e-3)
    with pytest.raises(ValueError, match="v_max"):
        op.time_parameterise(poses, None, t)


def test_smoothing_keeps_paths_free_and_ends_fixed():
    m = random_obstacles(0.15, 2)
    planner = scout()
    r = planner.plan(*m.args())
    checker = planner.checker(m.grid, m.origin, m.resolution)
    for w_voronoi in (0.0, 0.2):
        s = op.smooth_path(checker, r.poses, r.directions, w_voronoi=w_voronoi)
        assert s.shape == r.poses.shape
        np.testing.assert_array_equal(s[0], r.poses[0])
        np.testing.assert_array_equal(s[-1], r.poses[-1])
        assert checker.check_path(s, step=0.02)
        assert not brute_collides(m, densify(s, 0.05), *planner.footprint, 0.0, 0.05).any()

        def turning(p):
            return np.abs(np.diff(p[:, 2])).sum()

        assert turning(s) <= turning(r.poses) + 1e-9


def test_gil_is_released_while_planning():
    m = s_wall()
    planner = small_car(heuristic_weight=1.0)
    planner.plan(*m.args())  # warm caches
    planner.clear_cache()
    count, stop = [0], threading.Event()

    def spin():
        while not stop.is_set():
            count[0] += 1

    t = threading.Thread(target=spin)
    t.start()
    try:
        before = count[0]
        planner.plan(*m.args())
        during = count[0] - before
    finally:
        stop.set()
        t.join()
    assert during > 1000, "the other thread did not run while planning"


# ---- OMPL RRT* reference ---------------------------------------------------------------------


_OMPL_SEEDED: list[bool] = []


def ompl_rrtstar_length(m: BenchMap, radius: float, checker: op.CollisionChecker, seconds: float):
    """Length of OMPL's RRT* solution (then simplified) over the Reeds-Shepp space, with our
    checker's footprint test as its state validity checker."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    if not _OMPL_SEEDED:  # OMPL takes a seed only before its first draw
        ou.RNG.setSeed(1)
        _OMPL_SEEDED.append(True)
    space = ob.ReedsSheppStateSpace(radius)
    bounds = ob.RealVectorBounds(2)
    rows, cols = m.grid.shape
    bounds.setLow(0, m.origin[0])
    bounds.setHigh(0, m.origin[0] + cols * m.resolution)
    bounds.setLow(1, m.origin[1])
    bounds.setHigh(1, m.origin[1] + rows * m.resolution)
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(lambda s: bool(checker.is_free((s.getX(), s.getY(), s.getYaw()))))
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(0.25 * m.resolution / space.getMaximumExtent())
    start, goal = space.allocState(), space.allocState()
    for state, (x, y, th) in ((start, m.start), (goal, m.goal)):
        state.setX(x)
        state.setY(y)
        state.setYaw(th)
        space.enforceBounds(state)
    ss.setStartAndGoalStates(start, goal, 0.05)
    ss.setPlanner(og.RRTstar(si))
    for _ in range(3):  # a slow machine gets more time rather than a failure
        ss.solve(seconds)
        if ss.haveExactSolutionPath():
            break
    assert ss.haveExactSolutionPath(), "OMPL's RRT* found no reference path"
    ss.simplifySolution(1.0)
    return ss.getSolutionPath().length()


@pytest.mark.parametrize("m", [s_wall(), random_obstacles(0.10, 0)], ids=["s_wall", "random10"])
def test_not_longer_than_ompl_rrtstar(m):
    planner = small_car()
    r = planner.plan(*m.args())
    assert r.found
    checker = planner.checker(m.grid, m.origin, m.resolution)
    ref = ompl_rrtstar_length(m, 2.0, checker, 3.0)
    ours = float(np.hypot(*np.diff(r.poses[:, :2], axis=0).T).sum())
    assert ours == pytest.approx(r.length, rel=1e-3)
    assert ours <= 1.2 * ref, f"ours {ours:.1f} m vs OMPL RRT* {ref:.1f} m"


# ---- RRT* -------------------------------------------------------------------------------------


def test_rrtstar_plans_free_paths_reproducibly():
    m = random_obstacles(0.10, 0)
    kw = {"footprint": (1.2, 0.8), "center_offset": 0.3, "safety_margin": 0.1, "time_budget": 60.0,
          "max_iterations": 3000, "seed": 3, "step_size": 4.0, "connect_radius": 10.0}  # fmt: skip
    rrt = op.RRTStar(2.0, **kw)
    first = rrt.plan(*m.args())
    assert first, first.message
    a = first.poses
    b = op.RRTStar(2.0, **kw).plan(*m.args()).poses
    assert b is not None and np.array_equal(a, b)
    np.testing.assert_allclose(a[0], m.start)
    assert math.hypot(a[-1, 0] - m.goal[0], a[-1, 1] - m.goal[1]) < 1e-6
    assert not brute_collides(m, densify(a, 0.05), 1.2, 0.8, 0.3, 0.1).any()
    kappa = np.abs(np.diff(a[:, 2])) / np.maximum(np.hypot(*np.diff(a[:, :2], axis=0).T), 1e-9)
    assert kappa.max() <= 0.5 * 1.01 + 1e-6
    # a heat map on the free cells of a band along the diagonal (the Neural RRT* sampler):
    # with the same seed and iterations it finds a shorter path than uniform sampling
    r, c = np.mgrid[0:200, 0:200]
    heat = ((np.abs(r - c) < 10) & (m.grid == 0)).astype(np.float32)
    hr = op.RRTStar(2.0, **kw, uniform_ratio=0.3)
    second = hr.plan(*m.args(), heatmap=heat)
    h = second.poses
    assert second and not np.array_equal(h, a)
    assert second.length < first.length
    assert not brute_collides(m, densify(h, 0.05), 1.2, 0.8, 0.3, 0.1).any()
    # RRT stops at its first solution
    assert op.RRTStar(2.0, **kw, star=False).plan(*m.args())
    with pytest.raises(ValueError, match="heatmap"):
        rrt.plan(*m.args(), heatmap=heat[:10])
    with pytest.raises(ValueError, match="heatmap"):
        rrt.plan(*m.args(), heatmap=-heat)
    with pytest.raises(ValueError, match="uniform_ratio"):
        op.RRTStar(2.0, uniform_ratio=1.5)
    with pytest.raises(ValueError, match="robot_or_radius"):
        op.RRTStar("two")  # type: ignore[arg-type]
    assert op.RRTStar(SCOUT).turning_radius == 1.0


# ---- local entry point -----------------------------------------------------------------------


def test_plan_local_follows_the_route():
    planner = scout()
    route = np.array([[-2.0, 0.0], [2.0, 0.0], [6.0, 2.0], [12.0, 2.0]])
    for seed in range(5):
        m = local_window(25, seed)
        r = planner.plan_local(m.grid, m.origin, m.resolution, route, horizon=10, dt=0.5)
        out = r.points
        assert out.shape == (10, 3)
        assert r, r.message
        # the goal: 1.5 m/s x 10 x 0.5 s = 7.5 m along the route from the robot's projection
        # (0, 0): 2 m to (2, 0), sqrt(20) m to (6, 2), the rest towards (12, 2); moved at most
        # goal_search_radius (2 m) when that pose is occupied
        on_route = (6.0 + 7.5 - 2.0 - math.sqrt(20.0), 2.0)
        gx, gy, _ = r.goal
        assert math.hypot(gx - on_route[0], gy - on_route[1]) <= 2.0 + 1e-9
        checker = planner.checker(m.grid, m.origin, m.resolution)
        assert checker.is_free(r.goal)
        assert checker.is_free(out).all()
        v = np.hypot(*np.diff(np.vstack([[0.0, 0.0, 0.0], out])[:, :2], axis=0).T) / 0.5
        assert v.max() <= 1.5 + 1e-9
    # a window whose route leaves it entirely
    m = local_window(0, 0)
    r = planner.plan_local(m.grid, m.origin, m.resolution, [[50.0, 50.0], [60.0, 50.0]])
    assert (r.points == 0).all() and r.reason == "route_outside_window"
    car = op.HybridAStar(car_min_turning_radius=2.0, footprint=(1.2, 0.8))
    with pytest.raises(ValueError, match="speed"):
        car.plan_local(m.grid, m.origin, m.resolution, route)
    assert car.plan_local(m.grid, m.origin, m.resolution, route, speed=2.0).points.shape == (10, 3)


# ---- octree projection -> plan ---------------------------------------------------------------


def test_octree_projection_to_plan():
    """Boxes seen by a horizontal scanner go through the octree and its 2-D projection; the
    planner takes ``projection_2d``'s output as it is and drives round the box in the way."""
    boxes = [(4.0, -1.5, 6.0, 1.5), (-10.0, -10.0, 10.0, -9.5), (-10.0, 9.5, 10.0, 10.0),
             (-10.0, -10.0, -9.5, 10.0), (9.5, -10.0, 10.0, 10.0)]  # fmt: skip
    tree = op.Octree(0.1)
    for sx, sy in ((0.0, 0.0), (8.0, 5.0), (8.0, -5.0), (-5.0, 5.0), (-5.0, -5.0)):
        az = np.linspace(-math.pi, math.pi, 7200, endpoint=False)
        d = np.column_stack([np.cos(az), np.sin(az)])
        hit = np.full(len(az), np.inf)
        for x0, y0, x1, y1 in boxes:  # slab method per axis-aligned box
            lo, hi = np.array([x0, y0]) - [sx, sy], np.array([x1, y1]) - [sx, sy]
            inside = (lo <= 0) & (hi >= 0)  # for rays parallel to a slab
            with np.errstate(divide="ignore", invalid="ignore"):
                t0 = np.where(d != 0, lo / d, np.where(inside, -np.inf, np.inf))
                t1 = np.where(d != 0, hi / d, np.inf)  # (inf, inf): never in the slab
            near = np.minimum(t0, t1).max(axis=1)
            far = np.maximum(t0, t1).min(axis=1)
            ok = (far >= near) & (far > 0)
            hit = np.where(ok, np.minimum(hit, np.maximum(near, 0) + 0.02), hit)
        pts = []
        for z in (0.3, 0.6, 0.9):
            p = np.column_stack([sx + d[:, 0] * hit, sy + d[:, 1] * hit, np.full(len(az), z)])
            pts.append(p)
        tree.insert_point_cloud(np.concatenate(pts).astype(np.float32), (sx, sy, 0.6))
    grid, origin = tree.projection_2d(0.2, 1.0)
    assert grid.dtype == np.int8 and set(np.unique(grid)) <= {-1, 0, 1}
    planner = op.HybridAStar(SCOUT, time_budget=60.0)
    start, goal = (0.0, 0.0, 0.0), (8.0, 0.0, 0.0)
    r = planner.plan(grid, origin, tree.resolution, start, goal)
    assert r, r.message
    path = r.poses
    checker = planner.checker(grid, origin, tree.resolution)
    assert checker.check_path(path, step=0.02)
    assert not checker.check_path(np.array([start, goal]), step=0.02)  # the box is in the way
    # the footprint's corners never enter the real box
    fp = planner.footprint
    for x, y, th in densify(path, 0.05):
        c, s = math.cos(th), math.sin(th)
        for u, v in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
            cx = x + c * u * fp[0] / 2 - s * v * fp[1] / 2
            cy = y + s * u * fp[0] / 2 + c * v * fp[1] / 2
            assert not (4.0 < cx < 6.0 and -1.5 < cy < 1.5)
    assert np.abs(path[:, 1]).max() > 1.5  # it went round


# ---- bad inputs ------------------------------------------------------------------------------


def test_bad_grids_and_poses():
    m = random_obstacles(0.10, 0)
    planner = small_car()
    g = m.grid.astype(np.float32)
    g[17, 42] = np.nan
    with pytest.raises(ValueError, match=r"`grid` has a non-finite value at index \[17, 42\]"):
        planner.plan(g, m.origin, m.resolution, m.start, m.goal)
    with pytest.raises(ValueError, match="non-finite"):
        planner.plan(g.astype(np.float64), m.origin, m.resolution, m.start, m.goal)
    for bad, what in ((m.grid.astype(np.int64), "dtype"), (m.grid.astype(np.float16), "dtype"),
                      (m.grid[0], "2-D"), (m.grid[None], "2-D"), (m.grid[:0], "2-D"),
                      (m.grid.tolist(), "NumPy array")):  # fmt: skip
        with pytest.raises(ValueError, match=what):
            planner.plan(bad, m.origin, m.resolution, m.start, m.goal)
    with pytest.raises(ValueError, match="origin"):
        planner.plan(m.grid, (0.0, math.nan), m.resolution, m.start, m.goal)
    with pytest.raises(ValueError, match="origin"):
        planner.plan(m.grid, (0.0,), m.resolution, m.start, m.goal)
    for res in (0.0, -0.5, math.nan):
        with pytest.raises(ValueError, match="resolution"):
            planner.plan(m.grid, m.origin, res, m.start, m.goal)
    with pytest.raises(ValueError, match=r"`start`.*outside"):
        planner.plan(m.grid, m.origin, m.resolution, (-5.0, 5.0, 0.0), m.goal)
    with pytest.raises(ValueError, match=r"`goal`.*outside"):
        planner.plan(m.grid, m.origin, m.resolution, m.start, (95.0, 100.5, 0.0))
    occupied = np.argwhere(m.grid)[0]
    in_wall = ((occupied[1] + 0.5) * 0.5, (occupied[0] + 0.5) * 0.5, 0.0)
    with pytest.raises(ValueError, match=r"`goal`.*collision"):
        planner.plan(m.grid, m.origin, m.resolution, m.start, in_wall)
    with pytest.raises(ValueError, match=r"`start`.*collision"):
        planner.plan(m.grid, m.origin, m.resolution, in_wall, m.goal)
    with pytest.raises(ValueError, match="start"):
        planner.plan(m.grid, m.origin, m.resolution, (5.0, 5.0, math.inf), m.goal)
    with pytest.raises(ValueError, match="goal"):
        planner.plan(m.grid, m.origin, m.resolution, m.start, (5.0, 5.0))
    with pytest.raises(ValueError, match="route"):
        planner.plan_local(m.grid, m.origin, m.resolution, np.zeros((0, 2)), speed=1.0)
    with pytest.raises(ValueError, match="horizon"):
        planner.plan_local(m.grid, (-50, -50), m.resolution, [[1.0, 0.0]], horizon=0, speed=1.0)
    with pytest.raises(ValueError, match="dt"):
        planner.plan_local(m.grid, (-50, -50), m.resolution, [[1.0, 0.0]], dt=0.0, speed=1.0)
    with pytest.raises(ValueError, match="poses"):
        planner.checker(m.grid, m.origin, m.resolution).is_free(np.zeros((4, 2)))


@pytest.mark.parametrize(
    ("kwargs", "what"),
    [
        ({}, "robot"),
        ({"car_min_turning_radius": 0.0}, "car_min_turning_radius"),
        ({"car_min_turning_radius": math.nan}, "car_min_turning_radius"),
        ({"car_min_turning_radius": 2.0, "heading_bins": 2}, "heading_bins"),
        ({"car_min_turning_radius": 2.0, "footprint": (0.0, 1.0)}, "footprint"),
        ({"car_min_turning_radius": 2.0, "center_offset": (0.0, 1.0, 2.0)}, "center_offset"),
        ({"car_min_turning_radius": 2.0, "center_offset": math.nan}, "center_offset"),
        ({"car_min_turning_radius": 2.0, "safety_margin": -0.1}, "safety_margin"),
        ({"car_min_turning_radius": 2.0, "reverse_cost": 0.5}, "reverse_cost"),
        ({"car_min_turning_radius": 2.0, "direction_switch_cost": -1.0}, "direction_switch_cost"),
        ({"car_min_turning_radius": 2.0, "time_budget": -1.0}, "time_budget"),
        ({"car_min_turning_radius": 2.0, "max_expansions": 0}, "max_expansions"),
        ({"car_min_turning_radius": 2.0, "heuristic_weight": 0.0}, "heuristic_weight"),
        ({"car_min_turning_radius": 2.0, "output_step": 0.0}, "output_step"),
        ({"car_min_turning_radius": 2.0, "occupied_threshold": math.nan}, "occupied_threshold"),
    ],
)
def test_bad_planner_parameters(kwargs, what):
    with pytest.raises(ValueError, match=what):
        op.HybridAStar(**kwargs)


def test_skid_steer_defaults_follow_the_robot():
    assert op.HybridAStar(SCOUT).allow_reverse  # the Scout reverses (v_min < 0)
    forward_only = op.SkidSteer(0.165, 0.583, v_min=0.0, v_max=1.0)
    p = op.HybridAStar(forward_only)
    assert not p.allow_reverse and not p.car_like and p.max_curvature == 1.0
    assert p.footprint == (0.93, 0.699)
    car = op.HybridAStar(car_min_turning_radius=4.0, footprint=(4.3, 2.0), center_offset=1.3)
    assert car.car_like and car.allow_reverse and car.max_curvature == 0.25
    assert car.center_offset == (1.3, 0.0)
    assert "car_min_turning_radius=4" in repr(car)
