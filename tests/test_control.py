"""The tracking controller: closed-form lines and arcs, the robot's limits, and the expert's own
drive reproduced in the simulator's drive mode (so a method that fails in closed loop fails on
its own plans, not on the controller)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import octopath as op
from octopath.control import TrackingController
from octopath.grid import world_to_ego
from octopath.planner import Plan

ROBOT = op.SkidSteer.scout2()


def _plan(t0: float, fn, dt: float = 0.5, n: int = 10) -> Plan:
    """A plan whose points are the closed-form trajectory ``fn(t)`` -> (x, y, yaw)."""
    times = t0 + dt * np.arange(1, n + 1)
    pose = np.asarray(fn(t0), np.float64)
    world = np.array([fn(t)[:2] for t in times])
    return Plan("closed-form", t0, pose, world_to_ego(world, pose), world, times)


def _track(fn, duration: float, mode: str, start=(0.0, 0.0, 0.0), rate: float = 20.0):
    ctl = TrackingController(ROBOT, mode=mode)
    pose, t, dt = np.asarray(start, np.float64), 0.0, 1.0 / rate
    poses, cmds, plan = [], [], None
    while t < duration - 1e-9:
        if plan is None or t >= plan.t + 0.5 - 1e-9:  # replanned every 0.5 s, as in closed loop
            plan = _plan(t, fn)
        cmd = ctl.command(plan, pose, t)
        cmds.append(cmd)
        pose = ROBOT.rollout(pose, np.array([cmd]), dt)[-1]
        t += dt
        poses.append((t, *pose))
    return np.array(poses), np.array(cmds)


@pytest.mark.parametrize("mode", ["pure-pursuit", "mpc"])
def test_tracks_a_straight_line_in_space_and_time(mode):
    v = 1.2
    poses, _ = _track(lambda t: (v * t, 0.0, 0.0), 12.0, mode)
    t = poses[:, 0]
    lateral = np.abs(poses[:, 2])
    lag = np.abs(v * t - poses[:, 1])
    assert lateral.max() < 0.02  # m
    assert lag[t > 3].max() < 0.2  # on schedule once up to speed (acceleration from rest)


@pytest.mark.parametrize("mode", ["pure-pursuit", "mpc"])
def test_tracks_a_closed_form_arc(mode):
    r, v = 3.0, 1.0  # yaw rate 0.33 rad/s, inside the Scout's 0.785

    def arc(t):
        a = v * t / r
        return (r * math.sin(a), r - r * math.cos(a), a)

    poses, _ = _track(arc, 15.0, mode)
    radial = np.abs(np.hypot(poses[:, 1], poses[:, 2] - r) - r)
    assert radial[poses[:, 0] > 2].max() < 0.08  # m off the circle once settled
    along = np.array([np.hypot(*(np.array(arc(t)[:2]) - p)) for t, *p in poses[:, :3]])
    assert along[poses[:, 0] > 3].max() < 0.35  # and on schedule


def test_commands_respect_the_robot_limits():
    rng = np.random.default_rng(3)
    for mode in ("pure-pursuit", "mpc"):
        ctl = TrackingController(ROBOT, mode=mode)
        for _ in range(200):
            world = np.cumsum(rng.normal(0, 2.0, (10, 2)), axis=0)
            pose = rng.normal(0, 1, 3)
            plan = Plan("random", 0.0, pose, world_to_ego(world, pose), world,
                        0.1 * np.arange(1, 11))  # fmt: skip
            v, w = ctl.command(plan, rng.normal(0, 1, 3), float(rng.uniform(0, 1)))
            assert abs(v) <= ROBOT.v_max + 1e-9 and abs(w) <= ROBOT.omega_max + 1e-9
            wheels = ROBOT.wheel_speeds(v, w)
            assert np.all(np.abs(wheels) <= ROBOT.wheel_omega_max + 1e-6)
            np.testing.assert_allclose(ROBOT.saturate(v, w), (v, w), atol=1e-12)


def test_bad_controller_arguments():
    with pytest.raises(ValueError, match="mode"):
        TrackingController(mode="bang-bang")
    with pytest.raises(ValueError, match="lookahead"):
        TrackingController(lookahead=-1.0)
    ctl = TrackingController()
    with pytest.raises(ValueError, match="finite"):
        ctl.command(None, (0.0, np.nan, 0.0), 0.0)
    assert ctl.command(None, (0.0, 0.0, 0.0), 0.0) == (0.0, 0.0)  # no plan yet: stand still


def test_expert_drive_is_reproduced_from_its_own_plans():
    """The expert drives an indoor episode (record mode); then, in drive mode on the same seed,
    the controller is given the expert's own next τo points every 0.5 s. It steers from the
    odometry + gyro EKF estimate, as on the robot, so it must follow the expert's path within
    0.25 m in its own estimate (within 0.25 m plus the estimate's drift in truth) without
    touching anything."""
    sim = op.Simulator("indoor", None, duration=20.0)
    seed = 7
    rec = sim.episode(seed)
    while rec.next_frame() is not None:
        pass
    log = rec.log()
    assert rec.stats()["collisions"] == 0
    t_e, xs, ys = log["t"], log["gt_x"], log["gt_y"]
    yaw = np.unwrap(log["gt_yaw"])

    def expert(t):
        return (np.interp(t, t_e, xs), np.interp(t, t_e, ys), np.interp(t, t_e, yaw))

    ep = sim.episode(seed, "drive")
    ctl = TrackingController()
    plan, cmd, step = None, (0.0, 0.0), 0
    while not ep.done:
        ep.step_with(*cmd)
        step += 1
        t = ep.time
        if plan is None or t >= plan.t + 0.5 - 1e-9:
            plan = _plan(t, expert)
        if step % 5 == 0:
            cmd = ctl.command(plan, ep.estimate[:3], t)
    drove = ep.log()
    assert ep.stats()["collisions"] == 0
    ex = np.column_stack([np.interp(drove["t"], t_e, xs), np.interp(drove["t"], t_e, ys)])
    gap_est = np.hypot(drove["x"] - ex[:, 0], drove["y"] - ex[:, 1])
    assert gap_est.max() < 0.25, gap_est.max()
    drift = np.hypot(drove["gt_x"] - drove["x"], drove["gt_y"] - drove["y"])
    gap = np.hypot(drove["gt_x"] - ex[:, 0], drove["gt_y"] - ex[:, 1])
    assert np.all(gap <= 0.25 + drift)
    assert ep.stats()["distance"] > 0.9 * rec.stats()["distance"]
