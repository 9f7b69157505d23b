"""The skid-steer model through the Python API, against the paper's formulas (§3.3)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import octopath as op

finite = st.floats(-20, 20, allow_nan=False)


def paper_jacobian(x_icr: float, y_l: float, y_r: float) -> np.ndarray:
    """The general J_omega of the paper, written out."""
    return np.array([[-y_r, y_l], [x_icr, -x_icr], [-1.0, 1.0]]) / (y_l - y_r)


def test_scout2_parameters():
    r = op.SkidSteer.scout2()
    assert r.wheel_radius == 0.165
    assert r.track == 0.583
    assert r.v_max == 1.5 and r.omega_max == 0.785
    assert r.chi == pytest.approx(2 * r.y_icr0 / r.track)
    assert 1.1 <= r.chi <= 1.9
    assert r.x_icr == 0 and r.y_icr_l == -r.y_icr_r == r.y_icr0


def test_symmetric_form_is_eq_ctrl_signals():
    r = op.SkidSteer(wheel_radius=0.2, track=0.6, y_icr0=0.45)
    wl = np.linspace(-5, 5, 11)
    wr = np.linspace(3, -2, 11)
    out = r.body_velocity(wl, wr)
    assert out.shape == (11, 3) and out.dtype == np.float64
    np.testing.assert_allclose(out[:, 0], 0.2 * (wl + wr) / 2, atol=1e-14)
    np.testing.assert_array_equal(out[:, 1], 0.0)
    np.testing.assert_allclose(out[:, 2], 0.2 * (wr - wl) / (2 * 0.45), atol=1e-14)


def test_general_form_matches_the_papers_matrix():
    x, yl, yr = 0.07, 0.41, -0.33
    r = op.SkidSteer(wheel_radius=0.15, track=0.6, x_icr=x, y_icr_l=yl, y_icr_r=yr)
    rng = np.random.default_rng(0)
    w = rng.uniform(-8, 8, size=(50, 2))
    expected = (paper_jacobian(x, yl, yr) @ (0.15 * w).T).T
    np.testing.assert_allclose(r.body_velocity(w[:, 0], w[:, 1]), expected, atol=1e-12)
    # eq:icr_1: x_ICR = -v_y / omega_z.
    out = r.body_velocity(w[:, 0], w[:, 1])
    np.testing.assert_allclose(-out[:, 1] / out[:, 2], x, rtol=1e-9)


def test_symmetric_and_general_agree_for_symmetric_icrs():
    a = op.SkidSteer(0.17, 0.58, y_icr0=0.4)
    b = op.SkidSteer(0.17, 0.58, y_icr_l=0.4, y_icr_r=-0.4)
    w = np.random.default_rng(1).normal(size=(20, 2)) * 5
    np.testing.assert_allclose(a.body_velocity(w[:, 0], w[:, 1]), b.body_velocity(w[:, 0], w[:, 1]))
    assert a == b


def test_broadcasting_and_shapes():
    r = op.SkidSteer.scout2()
    assert r.body_velocity(1.0, 2.0).shape == (3,)
    assert r.wheel_speeds(np.zeros((4, 5)), np.zeros(5)).shape == (4, 5, 2)
    assert r.wheel_speeds([0.5, 1.0], 0.2).shape == (2, 2)


@settings(max_examples=200, deadline=None)
@given(finite, finite, st.floats(-0.3, 0.3), st.floats(0.1, 1.0), st.floats(-1.0, -0.1))
def test_inverse_after_direct_is_identity(wl, wr, x, yl, yr):
    r = op.SkidSteer(0.165, 0.583, x_icr=x, y_icr_l=yl, y_icr_r=yr)
    v = r.body_velocity(wl, wr)
    back = r.wheel_speeds(v[0], v[2])
    np.testing.assert_allclose(back, [wl, wr], atol=1e-9)


def test_rollout_straight_rotation_and_closed_circle():
    r = op.SkidSteer.scout2()
    straight = r.rollout([1.0, 2.0, math.pi / 2], np.tile([1.0, 0.0], (10, 1)), 0.5)
    assert straight.shape == (11, 3)
    np.testing.assert_allclose(straight[-1], [1.0, 7.0, math.pi / 2], atol=1e-12)

    spin = r.rollout([0, 0, 0], np.tile([0.0, 0.5], (8, 1)), 0.25)
    np.testing.assert_allclose(spin[-1], [0, 0, 1.0], atol=1e-12)

    w, n = 0.3, 157
    circle = r.rollout([2.0, -1.0, 0.2], np.tile([0.6, w], (n, 1)), 2 * math.pi / w / n)
    np.testing.assert_allclose(circle[-1], [2.0, -1.0, 0.2 + 2 * math.pi], atol=1e-9)
    centre = np.array([2.0 - 2.0 * math.sin(0.2), -1.0 + 2.0 * math.cos(0.2)])
    np.testing.assert_allclose(np.hypot(*(circle[:, :2] - centre).T), 0.6 / w, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(st.floats(-5, 5), st.floats(-3, 3))
def test_saturation_keeps_curvature_and_limits(v, w):
    r = op.SkidSteer.scout2()
    sv, sw = r.saturate(v, w)
    assert r.v_min - 1e-9 <= sv <= r.v_max + 1e-9
    assert abs(sw) <= r.omega_max + 1e-9
    assert np.all(np.abs(r.wheel_speeds(sv, sw)) <= r.wheel_omega_max + 1e-9)
    assert abs(sv * w - sw * v) < 1e-9  # same direction in (v, omega): curvature kept


def test_saturated_rollout_respects_acceleration_limits():
    r = op.SkidSteer(
        0.165, 0.583, chi=1.5, v_min=-1, v_max=1.5, omega_max=0.8, accel_max=1.0, alpha_max=2.0
    )
    controls = np.tile([3.0, 2.0], (40, 1))
    sat = r.saturate_sequence(controls, 0.1)
    assert np.all(np.abs(np.diff(np.vstack([[0, 0], sat]), axis=0)[:, 0]) <= 0.1 + 1e-9)
    poses = r.rollout([0, 0, 0], controls, 0.1, saturate=True)
    np.testing.assert_allclose(poses, r.rollout([0, 0, 0], sat, 0.1))


def test_fit_icr_recovers_chi_within_two_percent():
    truth = op.SkidSteer(0.165, 0.583, chi=1.7)
    rng = np.random.default_rng(3)
    t = np.arange(4000) * 0.05
    v = 0.8 + 0.4 * np.sin(0.3 * t)
    w = 0.5 * np.sin(0.21 * t) + 0.2 * np.sin(0.7 * t)
    wheels = truth.wheel_speeds(v, w) + rng.normal(0, 0.05, size=(len(t), 2))
    gyro = w + rng.normal(0, 0.02, size=len(t))
    guess = op.SkidSteer(0.165, 0.583)  # chi = 1 before the fit
    fit = guess.fit_icr(wheels[:, 0], wheels[:, 1], gyro)
    assert fit.chi == pytest.approx(1.7, rel=0.02)
    assert fit.samples == len(t)
    refit = op.SkidSteer(fit.wheel_radius, 0.583, y_icr0=fit.y_icr0)
    np.testing.assert_allclose(refit.body_velocity(*wheels.T)[:, 2], gyro, atol=0.2)


def test_ekf_beats_dead_reckoning():
    robot = op.SkidSteer.scout2()
    rng = np.random.default_rng(5)
    dt, n = 0.02, 10_000
    t = np.arange(n) * dt
    controls = np.column_stack([0.9 + 0.3 * np.sin(0.2 * t), 0.4 * np.sin(0.15 * t)])
    truth = robot.rollout([0, 0, 0], controls, dt)[1:]
    wheels = robot.wheel_speeds(controls[:, 0], controls[:, 1])
    wheels = wheels * np.array([1.0, 1.03]) * (1 + rng.normal(0, 0.05, wheels.shape))
    gyro = controls[:, 1] + rng.normal(0, 0.01, n)

    dead = robot.rollout([0, 0, 0], robot.body_velocity(*wheels.T)[:, [0, 2]], dt)[1:]
    ekf = op.OdometryEKF(robot, sigma_wheel=0.35, sigma_gyro=0.01)
    states = ekf.run(wheels, gyro, dt)
    assert states.shape == (n, 5)
    err_ekf = np.hypot(*(states[:, :2] - truth[:, :2]).T)
    err_dead = np.hypot(*(dead[:, :2] - truth[:, :2]).T)
    assert err_ekf.mean() < 0.5 * err_dead.mean()
    assert err_ekf.max() < 3.0
    np.testing.assert_array_equal(ekf.state, states[-1])
    cov = ekf.covariance
    assert cov.shape == (5, 5) and np.all(np.linalg.eigvalsh(cov) > 0)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda r: r.body_velocity(np.array([1, 2]), 1.0), "float64"),
        (lambda r: r.body_velocity(np.array([1.0, np.nan]), 1.0), "omega_l.*index \\[1\\]"),
        (lambda r: r.wheel_speeds(1.0, np.array([[0.0, np.inf]])), "omega_z.*index \\[0, 1\\]"),
        (lambda r: r.body_velocity(np.zeros(3), np.zeros(4)), "broadcast"),
        (lambda r: r.rollout([0, 0], [[1.0, 0.0]], 0.1), "state0.*shape \\(3,\\)"),
        (lambda r: r.rollout([0, 0, 0], [[1.0, 0.0, 2.0]], 0.1), "controls.*shape \\(N, 2\\)"),
        (lambda r: r.rollout([0, 0, 0], [[1.0, 0.0]], 0.0), "dt"),
        (lambda r: r.rollout([0, 0, 0], "abc", 0.1), "controls"),
        (lambda r: r.fit_icr([1.0, 2.0], [1.0], [0.0, 0.0]), "length"),
        (lambda r: r.fit_icr([1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [0.0, 0.0, 0.0]), "turn"),
    ],
)
def test_bad_inputs_raise_clear_value_errors(call, message):
    with pytest.raises(ValueError, match=message):
        call(op.SkidSteer.scout2())


@pytest.mark.parametrize(
    "kwargs",
    [
        {"wheel_radius": -0.1, "track": 0.5},
        {"wheel_radius": 0.1, "track": float("nan")},
        {"wheel_radius": 0.1, "track": 0.5, "y_icr0": 0.3, "chi": 1.2},
        {"wheel_radius": 0.1, "track": 0.5, "y_icr_l": -0.3, "y_icr_r": 0.3},
        {"wheel_radius": 0.1, "track": 0.5, "v_min": 1.0},
    ],
)
def test_bad_parameters_are_rejected(kwargs):
    with pytest.raises(ValueError):
        op.SkidSteer(**kwargs)


def test_ekf_rejects_bad_logs_and_keeps_its_state():
    ekf = op.OdometryEKF(op.SkidSteer.scout2())
    ekf.run(np.ones((10, 2)), np.zeros(10), 0.1)
    before = ekf.state.copy()
    bad = np.ones((10, 2))
    bad[4, 0] = np.nan
    with pytest.raises(ValueError, match="wheel_speeds"):
        ekf.run(bad, np.zeros(10), 0.1)
    with pytest.raises(ValueError, match="yaw_rates"):
        ekf.run(np.ones((10, 2)), np.zeros(9), 0.1)
    np.testing.assert_array_equal(ekf.state, before)
