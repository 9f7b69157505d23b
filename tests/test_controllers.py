"""DWA and MPPI local controllers: behaviour in closed loop against closed-form scenes.

The truths are the scenes themselves (a corridor's walls, a wall across it, a straight route),
the robot's limits, the shared collision checker run independently on the driven poses, and
the simulator's own collision count.
"""

from __future__ import annotations

import numpy as np
import pytest

import octopath as op

RES = 0.25
ORIGIN = (-4.0, -8.0)  # the ego window: x in [-4, 12), y in [-8, 8)
SHAPE = (64, 64)


@pytest.fixture(scope="module")
def robot() -> op.SkidSteer:
    return op.SkidSteer.scout2()


def centres() -> tuple[np.ndarray, np.ndarray]:
    xs = ORIGIN[0] + (np.arange(SHAPE[1]) + 0.5) * RES
    ys = ORIGIN[1] + (np.arange(SHAPE[0]) + 0.5) * RES
    return xs, ys


def corridor(half_width: float = 1.5, wall_x: float | None = None) -> np.ndarray:
    """Walls at |y| > half_width; with wall_x, a wall across the corridor from x = wall_x on."""
    xs, ys = centres()
    grid = np.zeros(SHAPE, np.int8)
    grid[np.abs(ys) > half_width, :] = 1
    if wall_x is not None:
        grid[:, xs > wall_x] = 1
    return grid


def line_route(y: float = 0.0) -> np.ndarray:
    x = np.linspace(-4.0, 40.0, 221)
    return np.column_stack([x, np.full_like(x, y)])


def drive(ctl, robot, grid, route, pose, seconds, velocity=(0.0, 0.0)):
    """Closed loop on a static grid: the robot follows each command exactly for one period."""
    pose = np.asarray(pose, float)
    vel = np.asarray(velocity, float)
    poses, cmds = [pose], []
    for _ in range(round(seconds / ctl.dt)):
        c = ctl.command(grid, ORIGIN, RES, pose, vel, route)
        cmds.append((c.v, c.omega))
        pose = robot.rollout(pose, [[c.v, c.omega]], ctl.dt)[-1]
        vel = np.array([c.v, c.omega])
        poses.append(pose)
    return np.array(poses), np.array(cmds)


def within_limits(ctl, robot, v0, w0, v, w):
    eps = 1e-9
    assert -eps <= v <= robot.v_max + eps  # forward only by default
    assert abs(w) <= robot.omega_max + eps
    assert abs(v - v0) <= ctl.accel_max * ctl.dt + eps
    assert abs(w - w0) <= ctl.alpha_max * ctl.dt + eps
    wl, wr = robot.wheel_speeds(v, w)
    assert max(abs(wl), abs(wr)) <= robot.wheel_omega_max + 1e-6


def test_dwa_drives_a_straight_corridor_at_the_speed_limit(robot):
    ctl = op.DWA(robot)
    poses, cmds = drive(ctl, robot, corridor(), line_route(), (0.0, 0.0, 0.0), 4.0)
    # from rest, 2.5 m/s^2 reaches 1.5 m/s in 0.6 s; the last two seconds are at the limit
    assert np.all(cmds[-20:, 0] >= 0.99 * robot.v_max)
    assert np.all(np.abs(poses[:, 1]) < 0.2)
    checker = op.CollisionChecker(corridor(), ORIGIN, RES, outside_is_occupied=False)
    assert checker.is_free(poses).all()


def test_dwa_stops_or_turns_before_a_wall(robot):
    grid = corridor(wall_x=6.0)
    ctl = op.DWA(robot)
    poses, cmds = drive(ctl, robot, grid, line_route(), (0.0, 0.0, 0.0), 6.0)
    checker = op.CollisionChecker(grid, ORIGIN, RES, outside_is_occupied=False)
    assert checker.check_path(poses, 0.02)
    # it got going, then either came (nearly) to rest or turned away from the wall
    assert cmds[:, 0].max() > 1.0
    stopped = abs(cmds[-1, 0]) < 0.3
    turned = abs(poses[-1, 2]) > 0.5
    assert stopped or turned
    # the footprint's front (0.465 m + 0.05 m margin ahead of the centre) never reaches it
    assert poses[:, 0].max() + 0.515 < 6.0


@pytest.mark.parametrize("kind", ["dwa", "mppi"])
def test_commands_never_exceed_the_limits(robot, kind):
    rng = np.random.default_rng(5)
    ctl = op.DWA(robot) if kind == "dwa" else op.MPPI(robot, seed=1, samples=300)
    xs, ys = centres()
    for _ in range(12):
        grid = (rng.random(SHAPE) < 0.03).astype(np.int8)
        grid[np.ix_(np.abs(ys) < 1.0, np.abs(xs) < 1.0)] = 0  # the robot's own cells are free
        v0 = rng.uniform(0.0, robot.v_max)
        w0 = rng.uniform(-robot.omega_max, robot.omega_max)
        v0, w0 = robot.saturate(v0, w0)
        route = np.column_stack([np.linspace(0, 10, 30), rng.uniform(-2, 2) * np.ones(30)])
        ctl.reset()
        c = ctl.command(grid, ORIGIN, RES, (0.0, 0.0, rng.uniform(-1, 1)), (v0, w0), route)
        within_limits(ctl, robot, v0, w0, c.v, c.omega)
        assert c.rollout.shape == (ctl.horizon + 1, 3)
        assert np.allclose(c.rollout[0, :2], 0.0)


def test_mppi_converges_to_an_obstacle_free_route(robot):
    ctl = op.MPPI(robot, seed=0)
    route = line_route(y=1.0)
    # start 1 m beside the route; stated error: within 0.1 m of the route and 0.05 rad of its
    # heading over the last 0.5 s of 4.5 s
    poses, _ = drive(ctl, robot, np.zeros(SHAPE, np.int8), route, (0.0, 0.0, 0.0), 4.5)
    assert np.all(np.abs(poses[-10:, 1] - 1.0) < 0.1)
    assert np.all(np.abs(poses[-10:, 2]) < 0.05)
    assert poses[-1, 0] > 4.0  # and it made progress along it


def test_mppi_is_deterministic_for_a_seed(robot):
    grid = corridor()
    route = line_route(0.5)

    def run(seed, threads=1):
        ctl = op.MPPI(robot, seed=seed, samples=500, threads=threads)
        out = [ctl.command(grid, ORIGIN, RES, (0, 0, 0), (0.5, 0), route) for _ in range(3)]
        return np.concatenate([c.rollout.ravel() for c in out] + [[c.v for c in out]])

    a = run(3)
    assert np.array_equal(a, run(3))
    assert np.array_equal(a, run(3, threads=2))  # the threads share fixed noise blocks
    assert not np.array_equal(a, run(4))
    ctl = op.MPPI(robot, seed=3, samples=500)
    ctl.command(grid, ORIGIN, RES, (0, 0, 0), (0.5, 0), route)
    ctl.reset()  # forgets the warm start and the noise drawn so far
    again = ctl.command(grid, ORIGIN, RES, (0, 0, 0), (0.5, 0), route)
    assert np.array_equal(again.rollout.ravel(), a[: again.rollout.size])


def test_mppi_reset_holding_a_motion_starts_from_it(robot):
    grid, route = np.zeros(SHAPE, np.int8), line_route()
    ctl = op.MPPI(robot, seed=1, samples=300)
    cold = ctl.command(grid, ORIGIN, RES, (0, 0, 0), (1.0, 0), route)
    ctl.reset(hold=(1.0, 0.0))
    warm = ctl.command(grid, ORIGIN, RES, (0, 0, 0), (1.0, 0), route)
    # held at 1 m/s over 2.8 s the nominal sequence goes about 2.8 m; from rest it brakes
    assert warm.rollout[-1, 0] > 2.5 and warm.rollout[-1, 0] > cold.rollout[-1, 0] + 0.5
    with pytest.raises(ValueError, match="hold"):
        ctl.reset(hold=(np.nan, 0.0))
    # the refused call changed nothing: the next cycle is the warm-started one's successor
    ref = op.MPPI(robot, seed=1, samples=300)
    ref.reset(hold=(1.0, 0.0))
    ref.command(grid, ORIGIN, RES, (0, 0, 0), (1.0, 0), route)
    a = ctl.command(grid, ORIGIN, RES, (0, 0, 0), (1.0, 0), route)
    b = ref.command(grid, ORIGIN, RES, (0, 0, 0), (1.0, 0), route)
    assert np.array_equal(a.rollout, b.rollout)


def test_mppi_cost_decreases_over_iterations(robot):
    xs, ys = centres()
    grid = np.zeros(SHAPE, np.int8)
    grid[np.ix_((ys > -1.0) & (ys < 0.5), (xs > 3.0) & (xs < 4.0))] = 1  # a box on the route
    t = np.linspace(0, 12, 100)
    route = np.column_stack([t, 0.5 * np.sin(t / 3)])
    for seed in (0, 1):
        c = op.MPPI(robot, seed=seed, iterations=10).command(
            grid, ORIGIN, RES, (0, 0, 0), (0.5, 0), route
        )
        costs = np.array(c.costs)
        assert len(costs) == 11 and np.isclose(costs[-1], c.cost)
        assert costs[-1] < costs[0] - 5.0
        assert np.sum(np.diff(costs) < 0) >= 8
        assert c.collision_free


def test_bad_input_raises_and_changes_nothing(robot):
    grid, route = corridor(), line_route()
    for kwargs in [dict(samples=0), dict(temperature=0.0), dict(dt=-1.0), dict(v_std=np.nan)]:
        with pytest.raises(ValueError):
            op.MPPI(robot, **kwargs)
    for kwargs in [dict(v_samples=0), dict(horizon=0), dict(footprint=(0.0, 1.0))]:
        with pytest.raises(ValueError):
            op.DWA(robot, **kwargs)
    ctl = op.MPPI(robot, seed=2, samples=200)
    ref = op.MPPI(robot, seed=2, samples=200)
    bad = [
        (np.zeros((3, 4, 5), np.int8), ORIGIN, RES, (0, 0, 0), (0, 0), route),
        (grid, ORIGIN, 0.0, (0, 0, 0), (0, 0), route),
        (grid, ORIGIN, RES, (0, np.nan, 0), (0, 0), route),
        (grid, ORIGIN, RES, (0, 0, 0), (0, 0, 0), route),
        (grid, ORIGIN, RES, (0, 0, 0), (0, 0), np.zeros((0, 2))),
        (grid, ORIGIN, RES, (0, 0, 0), (0, 0), np.zeros((4, 3))),
        (grid, ORIGIN, RES, (0, 0, 0), (0, 0), np.array([[0.0, np.inf]])),
    ]
    for args in bad:
        with pytest.raises(ValueError):
            ctl.command(*args)
        with pytest.raises(ValueError):
            op.DWA(robot).command(*args)
    a = ctl.command(grid, ORIGIN, RES, (0, 0, 0), (0.5, 0), route)
    b = ref.command(grid, ORIGIN, RES, (0, 0, 0), (0.5, 0), route)
    assert np.array_equal(a.rollout, b.rollout)


@pytest.mark.parametrize("kind", ["dwa", "mppi"])
def test_closed_loop_in_the_simulator_without_collision(robot, kind):
    sim = op.Simulator("indoor", None, duration=6.0, actor_count=0, obstacle_density=2.0)
    ep = sim.episode(1, "drive")
    route = np.asarray(ep.scene()["route"], float)
    ctl = op.DWA(robot) if kind == "dwa" else op.MPPI(robot, seed=0, samples=1000)
    steps = round(ctl.dt / 0.01)  # the simulator steps at 100 Hz
    vel = np.zeros(2)
    while not ep.done and ep.time < 5.0:
        pose = np.asarray(ep.estimate, float)[:3]
        origin = (pose[0] - 8.0, pose[1] - 8.0)
        grid = ep.ground_truth_grid([ep.time], origin, SHAPE, RES)[0].astype(np.int8)
        c = ctl.command(grid, origin, RES, pose, vel, route)
        for _ in range(steps):
            ep.step_with(c.v, c.omega)
        vel = np.array([c.v, c.omega])
    stats = ep.stats()
    assert stats["collisions"] == 0
    assert stats["distance"] > 2.0  # it drove, not just stood still
    assert stats["max_route_deviation"] < 1.0
