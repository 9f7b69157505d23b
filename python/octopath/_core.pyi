"""Typed stubs of the Rust extension module ``octopath._core``."""

from typing import Sequence, final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = ["IcrFit", "OdometryEKF", "SkidSteer", "__version__"]

_ArrayLike = float | Sequence[float] | npt.NDArray[np.float64]
_FloatArray = npt.NDArray[np.float64]

@final
class SkidSteer:
    """A skid-steer robot with the ICR kinematic model of the paper (§3.3).

    Give the symmetric model's ``y_icr0`` (m), or the expansion factor ``chi``
    (``y_icr0 = chi * track / 2``), or the general ICR geometry ``x_icr``, ``y_icr_l``,
    ``y_icr_r``; with none of them the robot is an ideal differential drive (``chi = 1``).
    Limits are in m/s, rad/s, m/s² and rad/s²; infinite means unlimited.
    """

    def __new__(
        cls,
        wheel_radius: float,
        track: float,
        y_icr0: float | None = None,
        *,
        chi: float | None = None,
        x_icr: float = 0.0,
        y_icr_l: float | None = None,
        y_icr_r: float | None = None,
        v_min: float = ...,
        v_max: float = ...,
        omega_max: float = ...,
        wheel_omega_max: float = ...,
        accel_max: float = ...,
        alpha_max: float = ...,
    ) -> SkidSteer: ...
    @staticmethod
    def scout2() -> SkidSteer:
        """The paper's robot class, an AgileX Scout 2.0 (track 0.583 m, wheel radius 0.165 m)."""
    @property
    def wheel_radius(self) -> float: ...
    @property
    def track(self) -> float: ...
    @property
    def y_icr0(self) -> float: ...
    @property
    def x_icr(self) -> float: ...
    @property
    def y_icr_l(self) -> float: ...
    @property
    def y_icr_r(self) -> float: ...
    @property
    def chi(self) -> float: ...
    @property
    def v_min(self) -> float: ...
    @property
    def v_max(self) -> float: ...
    @property
    def omega_max(self) -> float: ...
    @property
    def wheel_omega_max(self) -> float: ...
    @property
    def accel_max(self) -> float: ...
    @property
    def alpha_max(self) -> float: ...
    def body_velocity(self, omega_l: _ArrayLike, omega_r: _ArrayLike) -> _FloatArray:
        """Body velocities ``(v_x, v_y, omega_z)`` from wheel angular speeds; shape ``(..., 3)``."""
    def wheel_speeds(self, v_x: _ArrayLike, omega_z: _ArrayLike) -> _FloatArray:
        """Wheel angular speeds ``(omega_l, omega_r)`` for controls; shape ``(..., 2)``."""
    def saturate(self, v_x: _ArrayLike, omega_z: _ArrayLike) -> _FloatArray:
        """Controls scaled into the velocity and wheel limits, curvature kept; ``(..., 2)``."""
    def saturate_sequence(
        self, controls: _FloatArray, dt: float, initial: _ArrayLike | None = None
    ) -> _FloatArray:
        """A ``(T, 2)`` control sequence saturated step by step, accelerations included."""
    def rollout(
        self, state0: _ArrayLike, controls: _FloatArray, dt: float, saturate: bool = False
    ) -> _FloatArray:
        """Exact integration of ``(T, 2)`` controls from ``(x, y, theta)``; ``(T + 1, 3)`` poses."""
    def fit_icr(
        self,
        omega_l: _ArrayLike,
        omega_r: _ArrayLike,
        yaw_rate: _ArrayLike,
        v_x: _ArrayLike | None = None,
    ) -> IcrFit:
        """Least-squares fit of ``y_icr0`` (and the wheel radius when ``v_x`` is given)."""
    def __eq__(self, other: object, /) -> bool: ...

@final
class IcrFit:
    """The result of :meth:`SkidSteer.fit_icr`."""

    @property
    def y_icr0(self) -> float: ...
    @property
    def chi(self) -> float: ...
    @property
    def wheel_radius(self) -> float: ...
    @property
    def rms_yaw_rate(self) -> float: ...
    @property
    def samples(self) -> int: ...

@final
class OdometryEKF:
    """EKF over ``(x, y, theta, v, omega)`` fusing wheel odometry with a gyro's yaw rate."""

    def __new__(
        cls,
        robot: SkidSteer,
        *,
        sigma_wheel: float = 0.5,
        sigma_gyro: float = 0.01,
        gyro_bias: float = 0.0,
        sigma_accel: float = 1.0,
        sigma_alpha: float = 1.0,
        start: _ArrayLike | None = None,
    ) -> OdometryEKF: ...
    @property
    def state(self) -> _FloatArray:
        """``[x, y, theta, v, omega]``."""
    @property
    def covariance(self) -> _FloatArray:
        """The 5 × 5 state covariance."""
    def predict(self, dt: float) -> None: ...
    def update_wheels(self, omega_l: float, omega_r: float) -> None: ...
    def update_gyro(self, yaw_rate: float) -> None: ...
    def run(
        self, wheel_speeds: _FloatArray, yaw_rates: _ArrayLike | None, dt: float
    ) -> _FloatArray:
        """Predict and update over a whole log; the ``(T, 5)`` states after each sample."""
