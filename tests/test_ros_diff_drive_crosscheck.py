"""Independent cross-check: ROS's diff-drive odometry with ``wheel_separation_multiplier = chi``.

Written from the published formulas of ``diff_drive_controller``'s ``Odometry`` (ros_controllers):
per update the wheels' travelled distances give ``linear = (left + right) / 2`` and
``angular = (right - left) / (multiplier * separation)``, integrated with ``integrateExact``
(an exact arc, or second-order Runge-Kutta when ``|angular| < 1e-6``).
"""

from __future__ import annotations

import math

import numpy as np

import octopath as op


def ros_odometry(
    wheels: np.ndarray, radius: float, separation: float, multiplier: float, dt: float
) -> np.ndarray:
    x = y = heading = 0.0
    out = [(x, y, heading)]
    for wl, wr in wheels:
        left, right = wl * radius * dt, wr * radius * dt
        linear = (left + right) / 2
        angular = (right - left) / (multiplier * separation)
        if abs(angular) < 1e-6:
            direction = heading + angular * 0.5
            x += linear * math.cos(direction)
            y += linear * math.sin(direction)
            heading += angular
        else:
            heading_old = heading
            r = linear / angular
            heading += angular
            x += r * (math.sin(heading) - math.sin(heading_old))
            y += -r * (math.cos(heading) - math.cos(heading_old))
        out.append((x, y, heading))
    return np.array(out)


def test_matches_ros_diff_drive_odometry():
    chi = 1.43
    robot = op.SkidSteer(0.165, 0.583, chi=chi)
    rng = np.random.default_rng(11)
    wheels = np.cumsum(rng.normal(0, 0.3, size=(2000, 2)), axis=0) + 4.0
    wheels[100:110] = 5.0  # equal speeds: the straight-line branch
    dt = 0.02
    ours = robot.rollout([0, 0, 0], robot.body_velocity(*wheels.T)[:, [0, 2]], dt)
    ros = ros_odometry(wheels, 0.165, 0.583, chi, dt)
    np.testing.assert_allclose(ours, ros, atol=1e-9)
