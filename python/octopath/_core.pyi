"""Typed stubs of the Rust extension module ``octopath._core``."""

import os
from typing import Any, Sequence, TypedDict, final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
    "FormatError",
    "IcrFit",
    "Octree",
    "OdometryEKF",
    "PandarDecoder",
    "SkidSteer",
    "__version__",
]

_ArrayLike = float | Sequence[float] | npt.NDArray[np.float64]
_FloatArray = npt.NDArray[np.float64]
_F32 = npt.NDArray[np.float32]
_Path = str | os.PathLike[str]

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

class FormatError(ValueError):
    """A file is truncated, corrupt, or not of the format it claims to be."""

class _InsertStats(TypedDict):
    points: int
    rays: int
    free_cells: int
    occupied_cells: int
    num_nodes: int

class _SensorModel(TypedDict):
    prob_hit: float
    prob_miss: float
    clamp_min: float
    clamp_max: float
    occupancy_threshold: float

@final
class Octree:
    """A sparse probabilistic octree with OctoMap 1.10's semantics (world frame, metres).

    Keys, sensor model (log-odds with clamping), ray casting, pruning and the ``.bt`` /
    ``.ot`` files are OctoMap's, so maps are interchangeable with OctoMap and its tools.
    ``threads`` defaults to every CPU; results never depend on it.
    """

    def __new__(
        cls,
        resolution: float = 0.1,
        *,
        prob_hit: float = 0.7,
        prob_miss: float = 0.4,
        clamp_min: float = 0.1192,
        clamp_max: float = 0.971,
        occupancy_threshold: float = 0.5,
        threads: int | None = None,
    ) -> Octree: ...
    @property
    def resolution(self) -> float: ...
    @property
    def threads(self) -> int: ...
    @threads.setter
    def threads(self, value: int) -> None: ...
    @property
    def sensor_model(self) -> _SensorModel: ...
    def insert_point_cloud(
        self,
        points: _F32,
        origin: _ArrayLike,
        max_range: float = -1.0,
        discretize: bool = False,
        lazy: bool = False,
    ) -> _InsertStats:
        """Inserts a scan (float32 ``(N, 3)``, world frame) cast from ``origin``."""
    def insert_ray(
        self, origin: _ArrayLike, end: _ArrayLike, max_range: float = -1.0, lazy: bool = False
    ) -> None: ...
    def update_inner_occupancy(self) -> None: ...
    def prune(self) -> None: ...
    def expand(self) -> None: ...
    def clear(self) -> None: ...
    def occupancy(self, points: _F32, depth: int = 16) -> _F32:
        """Occupancy probability per point, NaN where unknown; ``depth < 16`` is coarser."""
    def log_odds(self, points: _F32) -> _F32: ...
    def classify(self, points: _F32) -> npt.NDArray[np.int8]:
        """1 occupied, 0 free, -1 unknown per point (OctoMap's ``getLabels``)."""
    def cast_ray(
        self,
        origin: _ArrayLike,
        direction: _ArrayLike,
        max_range: float = -1.0,
        ignore_unknown: bool = False,
    ) -> _F32 | None: ...
    def leaves_in_bbox(self, min: _ArrayLike, max: _ArrayLike) -> tuple[_F32, _F32, _F32]:
        """Centres ``(N, 3)``, edge lengths ``(N,)`` and log-odds ``(N,)`` of leaves in a box."""
    def dense_window(
        self,
        center_xy: _ArrayLike,
        yaw: float,
        shape: Sequence[int],
        cell: float,
        z_range: tuple[float, float],
    ) -> _F32:
        """Ego-centred window rotated by ``yaw``; values in [-1, 1], unknown exactly 0."""
    def projection_2d(
        self, z_min: float, z_max: float
    ) -> tuple[npt.NDArray[np.int8], tuple[float, float]]:
        """``(grid[iy, ix], (x0, y0))``: 1 occupied, 0 free, -1 unknown in a height band."""
    def decay_occupied(self, amount: float) -> None: ...
    def set_decay_per_insert(self, amount: float | None) -> None: ...
    def num_nodes(self) -> int: ...
    def num_leaves(self) -> int: ...
    def memory_bytes(self) -> int: ...
    def write_bt(self, path: _Path) -> None: ...
    def write_ot(self, path: _Path) -> None: ...
    @staticmethod
    def read_bt(path: _Path) -> Octree: ...
    @staticmethod
    def read_ot(path: _Path) -> Octree: ...

class _Cloud(TypedDict):
    xyz: _F32
    intensity: npt.NDArray[np.uint8]
    time: _FloatArray
    ring: npt.NDArray[np.uint16]

class _Revolution(_Cloud):
    index: int
    complete: bool
    packets: int
    azimuth_gaps: int

@final
class PandarDecoder:
    """Hesai Pandar40 / Pandar40P decoder: UDP payloads in, whole revolutions out.

    ``calibration`` is the vendor's CSV (laser id, elevation, azimuth offset in degrees).
    Points are in Hesai's sensor frame (y towards azimuth 0, x towards azimuth 90°, z up).
    """

    def __new__(
        cls,
        calibration: _Path,
        *,
        min_range: float = 0.3,
        max_range: float = 200.0,
        cut_azimuth: float = 0.0,
        emit_partial: bool = False,
    ) -> PandarDecoder: ...
    def decode_packet(self, payload: bytes) -> _Cloud:
        """One packet on its own; ``ValueError`` says why a packet is rejected."""
    def push(self, payloads: Sequence[bytes]) -> int:
        """Feeds packets in order; returns the number of revolutions ready."""
    def pop(self) -> _Revolution | None: ...
    def finish(self) -> int: ...
    def reset(self) -> None: ...
    @property
    def stats(self) -> dict[str, Any]: ...
    @property
    def elevations(self) -> _FloatArray: ...
    @property
    def azimuth_offsets(self) -> _FloatArray: ...
