"""Hybrid A*'s completeness, budgets, analytic costs, reversing rule and smoothing (issue 17).

Independent truths: a path built by hand on each map and proved free by the brute-force
footprint test of ``tests/test_planner`` (so "no path" would be wrong), OMPL's RRT* over the
Reeds-Shepp space for where paths exist, and the Reeds-Shepp candidates themselves.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import octopath as op
from octopath.testing.planner_maps import (
    CAR,
    BenchMap,
    fill_rect,
    narrow_corridor,
    parking_lot,
    s_wall,
)
from tests.test_planner import brute_collides, densify, validate

SLOW_OK = {"time_budget": 60.0}


def dead_end_corridor_robot(res: float) -> BenchMap:
    """A Scout 2.0 deep in a 1.1 m wide, 8 m long dead-end corridor facing its closed end: too
    narrow to turn on the spot (the footprint's diagonal is 1.2 m), so it must back out."""
    n = round(20 / res)
    m = BenchMap("dead_end_robot", np.zeros((n, n), np.uint8), (0.0, 0.0), res, (0, 0, 0),
                 (0, 0, 0))  # fmt: skip
    fill_rect(m, 8.0, 9.45 - 1.0, 17.0, 9.45)
    fill_rect(m, 8.0, 10.55, 17.0, 10.55 + 1.0)
    fill_rect(m, 16.0, 9.0, 17.0, 11.0)
    m.start, m.goal = (14.0, 10.0, 0.0), (5.0, 10.0, 0.0)
    return m


def straight(a, b, step=0.05) -> np.ndarray:
    """Poses on the straight segment a -> b, heading kept (a hand-made known path)."""
    n = max(2, math.ceil(math.hypot(b[0] - a[0], b[1] - a[1]) / step) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    return np.asarray(a, float) + t * (np.asarray(b, float) - np.asarray(a, float))


def reverse_runs(poses: np.ndarray, directions: np.ndarray) -> list[float]:
    """Lengths (m) of the maximal reversing runs of a returned path."""
    ds = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    runs, cur = [], 0.0
    for d, s in zip(directions[1:], ds):
        if d < 0:
            cur += s
        elif d > 0 and cur > 0:
            runs.append(cur)
            cur = 0.0
    if cur > 0:
        runs.append(cur)
    return runs


# ---- never "exhausted" because of the discretisation -------------------------------------------


@pytest.mark.parametrize("res", [0.5, 0.25])
@pytest.mark.parametrize("step", [0.0, 0.25, 0.5])
def test_tight_start_between_parked_cars(res, step):
    m = parking_lot(res)
    known = straight(m.start, m.goal)  # drive straight out of the bay
    assert not brute_collides(m, known, 4.3, 1.96, 1.15, 0.0).any()
    for goal in (m.goal, (80.0, 40.5, 0.0)):  # the aisle in front, then down the aisle
        m.goal = goal
        planner = op.HybridAStar(**CAR, step_length=step, **SLOW_OK)
        r = planner.plan(*m.args())
        assert r.found, (r.reason, r.expansions)
        validate(planner, m, r.poses)


@pytest.mark.parametrize("res", [0.1, 0.05])
@pytest.mark.parametrize("step", [0.0, 0.1, 0.4])
def test_robot_backs_out_of_a_dead_end_corridor(res, step):
    m = dead_end_corridor_robot(res)
    known = straight(m.start, m.goal)  # straight back out
    assert not brute_collides(m, known, 0.93, 0.699, 0.0, 0.05).any()
    # the corridor is too narrow to turn round in: some heading halfway round collides
    turned = np.array([[m.start[0], m.start[1], a] for a in np.linspace(0, math.pi, 37)])
    assert brute_collides(m, turned, 0.93, 0.699, 0.0, 0.05).any()
    robot = op.SkidSteer.scout2()
    planner = op.HybridAStar(robot, allow_reverse=True, step_length=step, **SLOW_OK)
    r = planner.plan(*m.args())
    assert r.found, (r.reason, r.expansions)
    validate(planner, m, r.poses)
    assert (r.directions == -1).any()


def test_exhausted_only_after_every_refinement():
    """A forward-only car facing a dead end has no path: the verdict comes after the refined
    searches too, and `refinements` reports how far it went."""
    from tests.test_planner_maps import dead_end_corridor

    m = dead_end_corridor()
    p = op.HybridAStar(car_min_turning_radius=2.0, footprint=(1.2, 0.8), center_offset=0.3,
                       safety_margin=0.1, allow_reverse=False, **SLOW_OK)  # fmt: skip
    r = p.plan(*m.args())
    assert r.reason == "search_exhausted" and r.refinements == 2


# ---- the budget covers the set-up ------------------------------------------------------------


def test_zero_budget_stops_before_the_set_up():
    grid = np.zeros((3000, 3000), np.uint8)
    planner = op.HybridAStar(**CAR, time_budget=0.0)
    r = planner.plan(grid, (0.0, 0.0), 0.05, (10.0, 10.0, 0.0), (140.0, 140.0, 0.0))
    assert r.reason == "time_limit" and r.expansions == 0 and not r.found
    # a bad pose is still an error, not a time limit
    with pytest.raises(ValueError, match="start"):
        planner.plan(grid, (0.0, 0.0), 0.05, (-10.0, 10.0, 0.0), (140.0, 140.0, 0.0))


def test_replanning_on_the_same_map_reuses_its_set_up():
    m = parking_lot(0.5)
    planner = op.HybridAStar(**CAR, **SLOW_OK)
    a = planner.plan(*m.args())
    b = planner.plan(*m.args())
    assert a.found and b.found
    np.testing.assert_array_equal(a.poses, b.poses)
    planner.clear_cache()
    c = planner.plan(*m.args())
    np.testing.assert_array_equal(a.poses, c.poses)


# ---- analytic expansion with the search's costs, no tiny reversing runs ------------------------


def test_analytic_shot_pays_for_reversing():
    """A goal to the left, facing back: the shortest Reeds-Shepp path (5.1 m) reverses; when
    reversing costs 10x, a forward-only candidate (a Dubins path, over 11 m) is cheaper in the
    search's own cost and the shot must take it."""
    m = BenchMap("empty", np.zeros((200, 200), np.uint8), (0.0, 0.0), 0.25, (25.0, 25.0, 0.0),
                 (21.0, 27.0, -math.pi / 2))  # fmt: skip
    shortest = op.ReedsShepp(2.0).distance(m.start, m.goal)
    forward = op.Dubins(2.0).distance(m.start, m.goal)
    assert forward > 2 * shortest
    base = {"car_min_turning_radius": 2.0, "footprint": (1.2, 0.8), "center_offset": 0.3,
            "min_reverse_length": 0.0}  # fmt: skip
    cheap = op.HybridAStar(**base).plan(*m.args())
    assert cheap.found and cheap.analytic_success and (cheap.directions == -1).any()
    assert cheap.length == pytest.approx(shortest, rel=1e-6)
    dear = op.HybridAStar(**base, reverse_cost=10.0).plan(*m.args())
    assert dear.found and dear.analytic_success and (dear.directions >= 0).all()
    assert dear.length >= forward - 1e-6 and dear.cost < 10.0 * shortest


def test_no_reversing_run_shorter_than_the_footprint():
    """A turn in a 3.5 m wide street (a U-turn needs over 5 m): without the rule a short
    reversal appears; with the default (one footprint length) every reversing run is at least
    that long."""
    m = BenchMap("street", np.zeros((80, 160), np.uint8), (0.0, 0.0), 0.25, (20.0, 9.25, 0.0),
                 (20.0, 10.75, math.pi))  # fmt: skip
    fill_rect(m, 0.0, 0.0, 40.0, 8.25)
    fill_rect(m, 0.0, 11.75, 40.0, 20.0)
    car = {"car_min_turning_radius": 2.0, "footprint": (1.2, 0.8), "center_offset": 0.3,
           "safety_margin": 0.1, **SLOW_OK}  # fmt: skip
    free = op.HybridAStar(**car, min_reverse_length=0.0).plan(*m.args())
    ruled = op.HybridAStar(**car).plan(*m.args())
    assert free.found and ruled.found
    runs = reverse_runs(ruled.poses, ruled.directions)
    assert runs and all(r >= 1.2 - 0.02 for r in runs), runs
    assert min(reverse_runs(free.poses, free.directions), default=9.0) < 1.2


# ---- smoothing never returns a colliding path ----------------------------------------------------


@pytest.mark.parametrize("m", [narrow_corridor(2.0), s_wall()], ids=["corridor2", "s_wall"])
def test_smoothing_never_collides(m):
    planner = op.HybridAStar(op.SkidSteer.scout2(), **SLOW_OK)
    r = planner.plan(*m.args())
    assert r.found
    checker = planner.checker(m.grid, m.origin, m.resolution)
    # aggressive settings that pull pieces into the walls: they must fall back, not collide
    for kw in ({}, {"w_smooth": 4.0, "w_obstacle": 0.0, "iterations": 400},
               {"w_voronoi": 1.0, "w_obstacle": 2.0}):  # fmt: skip
        s = op.smooth_path(checker, r.poses, r.directions, **kw)
        hits = brute_collides(m, densify(s, 0.05), *planner.footprint, 0.0, 0.05)
        assert not hits.any(), kw


# ---- wherever a long-budget OMPL RRT* finds a path, hybrid A* finds one -------------------------


@pytest.mark.parametrize("seed", range(4))
def test_finds_a_path_wherever_ompl_rrtstar_does(seed):
    """Seeded 16 x 16 m windows with 40 boxes (denser than the evaluation's 25), the 1.2 x 0.8 m
    car at default settings; OMPL's RRT* over the Reeds-Shepp space gets 2 s (up to three
    times). No exceptions are known: every query OMPL solves, ours solves."""
    from tests.test_planner import ompl_rrtstar_length
    from tests.test_planner_maps import local_window

    m = local_window(40, 100 + seed)
    planner = op.HybridAStar(car_min_turning_radius=2.0, footprint=(1.2, 0.8),
                             center_offset=0.3, safety_margin=0.1, **SLOW_OK)  # fmt: skip
    checker = planner.checker(m.grid, m.origin, m.resolution)
    try:
        ompl_rrtstar_length(m, 2.0, checker, 2.0)
    except AssertionError:
        pytest.skip("OMPL's RRT* found no path: nothing to compare")
    r = planner.plan(*m.args())
    assert r.found, (r.reason, r.expansions)
    validate(planner, m, r.poses)
