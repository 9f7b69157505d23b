"""Typed stubs of the Rust extension module ``octopath._core``."""

import os
from typing import Any, Sequence, TypedDict, final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
    "DWA",
    "MPPI",
    "CollisionChecker",
    "ControlCommand",
    "Dubins",
    "Episode",
    "FormatError",
    "HybridAStar",
    "IcrFit",
    "Octree",
    "OdometryEKF",
    "PandarDecoder",
    "RRTStar",
    "RangeCodec",
    "ReedsShepp",
    "Simulator",
    "SkidSteer",
    "__version__",
    "grid_astar",
    "smooth_path",
    "time_parameterise",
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
    ``threads`` defaults to every CPU; results never depend on it. The sensor model needs
    ``clamp_min <= occupancy_threshold <= clamp_max``. A tree may be shared between threads
    (a mapping thread inserting, planning threads querying): a readers-writer lock, taken with
    the GIL released, serialises inserts against queries.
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
    def clear_outside(self, bbx_min: _ArrayLike, bbx_max: _ArrayLike) -> int:
        """Forget every cell outside the box (world, metres); returns the leaves removed."""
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
        """Ego-centred window rotated by ``yaw``; values in [-1, 1], unknown exactly 0.

        Raises ``ValueError`` past 2**27 point look-ups (cells x sub-samples x heights).
        """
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
    Calls from several threads are serialised by a lock taken with the GIL released.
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

@final
class RangeCodec:
    """Lossless range images of one sensor: 40 rings × C columns of ranges in 4 mm units
    (0 = no return). With ``azimuth_step`` the columns are the simulator's grid; without, each
    column is one decoded firing with its raw azimuth (0.01°)."""

    def __new__(
        cls,
        elevation_deg: Sequence[float],
        azimuth_offset_deg: Sequence[float],
        *,
        azimuth_step: float | None = None,
    ) -> RangeCodec: ...
    @property
    def columns(self) -> int | None:
        """Columns of a grid codec; None for firings."""
    def encode(
        self,
        points: _F32,
        ring: npt.NDArray[np.uint16],
        column: npt.NDArray[np.uint16] | None = None,
    ) -> tuple[npt.NDArray[np.uint16], npt.NDArray[np.uint16]] | None:
        """``(range (40, C), azimuth (C,))`` or None when not exact to the bit."""
    def decode(
        self, range: npt.NDArray[np.uint16], azimuth: npt.NDArray[np.uint16] | None = None
    ) -> tuple[_F32, npt.NDArray[np.uint16]]:
        """Points ``(N, 3)`` and rings, column by column, rings ascending."""

# ---- planner ---------------------------------------------------------------------------------
# Grids: 2-D arrays ``grid[row, col]``, rows along y, ``origin`` the world (x, y) of the outer
# corner of cell (0, 0) (``Octree.projection_2d``'s layout). dtypes: float32 / float64 (< 0
# unknown, >= occupied_threshold occupied, NaN refused), int8 (1 occupied, 0 free, -1 unknown),
# uint8 (0 free, 255 unknown, else occupied), bool (True occupied).

_Grid = (
    npt.NDArray[np.float32]
    | npt.NDArray[np.float64]
    | npt.NDArray[np.int8]
    | npt.NDArray[np.uint8]
    | npt.NDArray[np.bool_]
)
_Origin = tuple[float, float] | Sequence[float] | npt.NDArray[np.float64]

class _PlanSummary(TypedDict):
    found: bool
    reason: str | None
    message: str | None
    directions: npt.NDArray[np.int8]
    length: float
    cost: float
    expansions: int
    nodes: int
    analytic_attempts: int
    analytic_success: bool
    elapsed: float
    setup: float
    refinements: int
    goal: tuple[float, float, float] | None

class _PlanDetail(_PlanSummary):
    poses: _FloatArray | None

class _LocalDetail(_PlanDetail):
    points: _FloatArray

@final
class HybridAStar:
    """Hybrid A* (Dolgov et al. 2008) on a 2-D occupancy grid.

    Skid-steer mode (``robot`` given): arcs up to ``max_curvature`` (1/m) plus turns on the spot;
    reverse allowed when the robot's ``v_min < 0``. Car-like mode: ``car_min_turning_radius``
    (m), reverse allowed by default. ``footprint = (length, width)`` (m, default the Scout 2.0's
    0.930 x 0.699) with its centre ``center_offset`` (m along x, or (x, y)) from the rotation
    centre, grown by ``safety_margin`` (m). Costs are in metres; ``time_budget`` in seconds;
    ``turn_in_place_step`` (default 15 deg) and ``goal_tolerance_theta`` (5 deg) in radians.
    ``min_reverse_length`` (m, default the footprint length) is the shortest reversing run a
    path holds unless none keeps it; after an exhausted search the bins are refined up to
    ``refinements`` times before "search_exhausted" is reported.
    """

    def __new__(
        cls,
        robot: SkidSteer | None = None,
        *,
        footprint: tuple[float, float] | None = None,
        center_offset: float | tuple[float, float] | None = None,
        safety_margin: float = 0.05,
        car_min_turning_radius: float | None = None,
        max_curvature: float = 1.0,
        turn_in_place: bool = True,
        allow_reverse: bool | None = None,
        heading_bins: int = 72,
        curvature_steps: int = 2,
        step_length: float = 0.0,
        turn_in_place_step: float = ...,
        reverse_cost: float = 2.0,
        direction_switch_cost: float = 3.0,
        steering_cost: float = 0.1,
        steering_change_cost: float = 0.2,
        turn_in_place_cost: float = 0.5,
        heuristic_weight: float = 1.5,
        analytic_scale: float = 5.0,
        max_expansions: int = 200000,
        time_budget: float = 2.0,
        goal_tolerance_xy: float = 0.1,
        goal_tolerance_theta: float = ...,
        output_step: float = 0.1,
        unknown_is_occupied: bool = True,
        outside_is_occupied: bool = True,
        occupied_threshold: float = 0.5,
        min_reverse_length: float | None = None,
        refinements: int = 2,
    ) -> HybridAStar: ...
    def plan(
        self,
        grid: _Grid,
        origin: _Origin,
        resolution: float,
        start: _ArrayLike,
        goal: _ArrayLike,
    ) -> _FloatArray | None:
        """``(M, 3)`` poses ``(x, y, theta)`` from start to goal, or None (see ``last_result``)."""
    def plan_ex(
        self,
        grid: _Grid,
        origin: _Origin,
        resolution: float,
        start: _ArrayLike,
        goal: _ArrayLike,
    ) -> _PlanDetail:
        """Like ``plan``, with directions, length, cost, counters and the no-path reason."""
    def plan_local(
        self,
        grid: _Grid,
        origin: _Origin,
        resolution: float,
        route: npt.ArrayLike,
        horizon: int = 10,
        dt: float = 0.5,
        speed: float | None = None,
        *,
        goal_search_radius: float = 2.0,
    ) -> _FloatArray:
        """Ego-frame local plan towards the route goal: ``(horizon, 3)`` poses at ``k * dt``."""
    def plan_local_ex(
        self,
        grid: _Grid,
        origin: _Origin,
        resolution: float,
        route: npt.ArrayLike,
        horizon: int = 10,
        dt: float = 0.5,
        speed: float | None = None,
        *,
        goal_search_radius: float = 2.0,
    ) -> _LocalDetail:
        """``plan_local`` as a dict: ``plan_ex``'s keys (``poses``: the whole plan) + ``points``."""
    def checker(self, grid: _Grid, origin: _Origin, resolution: float) -> CollisionChecker:
        """A checker with this planner's footprint, margin and unknown/outside settings."""
    def clear_cache(self) -> None: ...
    @property
    def last_result(self) -> _PlanSummary | None: ...
    @property
    def car_like(self) -> bool: ...
    @property
    def max_curvature(self) -> float: ...
    @property
    def allow_reverse(self) -> bool: ...
    @property
    def footprint(self) -> tuple[float, float]: ...
    @property
    def center_offset(self) -> tuple[float, float]: ...
    @property
    def safety_margin(self) -> float: ...

@final
class RRTStar:
    """RRT* (``star=False``: RRT) with Reeds-Shepp steering; uniform or heat-map sampling.

    ``robot_or_radius``: a turning radius (m), or a SkidSteer (1 m, the hybrid A* default).
    """

    def __new__(
        cls,
        robot_or_radius: SkidSteer | float | None = None,
        *,
        footprint: tuple[float, float] | None = None,
        center_offset: float | tuple[float, float] | None = None,
        safety_margin: float = 0.05,
        step_size: float = 2.0,
        clearance: float = 0.0,
        goal_bias: float = 0.05,
        connect_radius: float = 5.0,
        rewire_radius: float = 4.0,
        star: bool = True,
        max_iterations: int = 5000,
        time_budget: float = 1.0,
        seed: int = 0,
        output_step: float = 0.1,
        uniform_ratio: float = 0.5,
        unknown_is_occupied: bool = True,
        outside_is_occupied: bool = True,
        occupied_threshold: float = 0.5,
    ) -> RRTStar: ...
    def plan(
        self,
        grid: _Grid,
        origin: _Origin,
        resolution: float,
        start: _ArrayLike,
        goal: _ArrayLike,
        heatmap: npt.NDArray[np.float32] | npt.NDArray[np.float64] | None = None,
    ) -> _FloatArray | None:
        """``(M, 3)`` poses or None; ``heatmap`` (grid-shaped weights) mixed with uniform."""
    @property
    def last_result(self) -> _PlanSummary | None: ...
    @property
    def turning_radius(self) -> float: ...

@final
class ControlCommand:
    """One controller cycle: the command, the rollout of its sequence and what it cost."""

    @property
    def v(self) -> float:
        """Forward speed (m/s), within the limits and one period's acceleration."""
    @property
    def omega(self) -> float:
        """Yaw rate (rad/s), within the same limits."""
    @property
    def rollout(self) -> _FloatArray:
        """``(horizon + 1, 3)`` poses ``(x, y, yaw)`` of the chosen sequence, grid frame."""
    @property
    def cost(self) -> float:
        """Cost of the rollout; inf when DWA found no admissible command and brakes."""
    @property
    def costs(self) -> list[float]:
        """MPPI: the nominal sequence's cost before and after each iteration; DWA: ``[cost]``."""
    @property
    def elapsed(self) -> float:
        """Wall time of the call (s)."""
    @property
    def collision_free(self) -> bool:
        """Whether the rollout is free over the whole horizon."""

@final
class DWA:
    """The Dynamic Window Approach (Fox, Burgard & Thrun 1997; Nav2's DWB).

    Samples ``v_samples x omega_samples`` commands in the window reachable within ``dt``, holds
    each over ``horizon`` steps through the ICR model and commands the best admissible one.
    Accelerations: the robot's when finite, else ``accel_max`` / ``alpha_max``.
    """

    def __new__(
        cls,
        robot: SkidSteer,
        *,
        dt: float = 0.1,
        horizon: int = 17,
        v_samples: int = 20,
        omega_samples: int = 20,
        allow_reverse: bool = False,
        accel_max: float = 2.5,
        alpha_max: float = 3.2,
        footprint: tuple[float, float] | None = None,
        center_offset: tuple[float, float] = ...,
        safety_margin: float = 0.05,
        unknown_is_occupied: bool = False,
        route_weight: float = 20.0,
        heading_weight: float = 10.0,
        progress_weight: float = 30.0,
        clearance_weight: float = 10.0,
        inflation: float = 0.5,
        speed_weight: float = 5.0,
        goal_weight: float = 20.0,
        collision_weight: float = 1000.0,
    ) -> DWA: ...
    def command(
        self,
        grid: _Grid,
        origin: _Origin,
        resolution: float,
        pose: _ArrayLike,
        velocity: _ArrayLike,
        route: npt.ArrayLike,
    ) -> ControlCommand:
        """One cycle from ``pose`` at ``velocity`` (v, omega) along ``route`` ((M, 2))."""
    def reset(self) -> None:
        """Nothing to forget; for symmetry with ``MPPI``."""
    @property
    def dt(self) -> float: ...
    @property
    def horizon(self) -> int: ...
    @property
    def accel_max(self) -> float: ...
    @property
    def alpha_max(self) -> float: ...

@final
class MPPI:
    """Model Predictive Path Integral control (Williams et al. 2017; Nav2's MPPI controller).

    Defaults after Nav2's MPPI documentation: 2000 samples, 56 steps of 0.05 s, temperature
    0.3, noise 0.2 m/s and 0.4 rad/s. Warm-started: call once per ``dt``; ``reset`` forgets.
    """

    def __new__(
        cls,
        robot: SkidSteer,
        seed: int = 0,
        *,
        dt: float = 0.05,
        horizon: int = 56,
        samples: int = 2000,
        iterations: int = 1,
        threads: int = 1,
        temperature: float = 0.3,
        gamma: float = 0.005,
        v_std: float = 0.2,
        omega_std: float = 0.4,
        allow_reverse: bool = False,
        accel_max: float = 2.5,
        alpha_max: float = 3.2,
        footprint: tuple[float, float] | None = None,
        center_offset: tuple[float, float] = ...,
        safety_margin: float = 0.05,
        unknown_is_occupied: bool = False,
        route_weight: float = 20.0,
        heading_weight: float = 10.0,
        progress_weight: float = 30.0,
        clearance_weight: float = 10.0,
        inflation: float = 0.5,
        speed_weight: float = 5.0,
        goal_weight: float = 20.0,
        collision_weight: float = 1000.0,
    ) -> MPPI: ...
    def command(
        self,
        grid: _Grid,
        origin: _Origin,
        resolution: float,
        pose: _ArrayLike,
        velocity: _ArrayLike,
        route: npt.ArrayLike,
    ) -> ControlCommand:
        """One cycle: optimise the warm-started sequence and return its first control."""
    def reset(self, hold: tuple[float, float] | None = None) -> None:
        """Drops the warm start and reseeds the noise; with ``hold`` ``(v, omega)`` the next
        cycle starts from that motion held over the horizon instead of from rest."""
    @property
    def dt(self) -> float: ...
    @property
    def horizon(self) -> int: ...
    @property
    def samples(self) -> int: ...
    @property
    def seed(self) -> int: ...
    @property
    def iterations(self) -> int: ...
    @property
    def threads(self) -> int: ...
    @property
    def accel_max(self) -> float: ...
    @property
    def alpha_max(self) -> float: ...

@final
class CollisionChecker:
    """The shared checker: footprint rectangle + margin against the grid's blocked cells."""

    def __new__(
        cls,
        grid: _Grid,
        origin: _Origin,
        resolution: float,
        footprint: tuple[float, float] | None = None,
        *,
        center_offset: float | tuple[float, float] | None = None,
        safety_margin: float = 0.05,
        unknown_is_occupied: bool = True,
        outside_is_occupied: bool = True,
        occupied_threshold: float = 0.5,
    ) -> CollisionChecker: ...
    def check(self, poses: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """True where a pose ``(x, y, theta)`` is collision-free; ``(N,)`` for ``(N, 3)``."""
    def check_path(self, poses: npt.ArrayLike, step: float | None = None) -> bool:
        """True when every pose and the interpolation between neighbours is free."""
    def first_collision(self, poses: npt.ArrayLike, step: float | None = None) -> int | None: ...
    def clearance(self, points: npt.ArrayLike) -> _FloatArray:
        """Distance (m) from each point's cell to the nearest blocked cell centre."""
    def nearest_free_pose(self, pose: _ArrayLike, max_distance: float) -> _FloatArray | None: ...
    @property
    def distance_field(self) -> _F32: ...
    @property
    def shape(self) -> tuple[int, int]: ...
    @property
    def origin(self) -> tuple[float, float]: ...
    @property
    def resolution(self) -> float: ...
    @property
    def footprint(self) -> tuple[float, float]: ...
    @property
    def center_offset(self) -> tuple[float, float]: ...
    @property
    def safety_margin(self) -> float: ...

@final
class ReedsShepp:
    """Exact shortest Reeds-Shepp paths (forward and reverse) for turning radius ``radius`` (m)."""

    def __new__(cls, radius: float) -> ReedsShepp: ...
    @property
    def radius(self) -> float: ...
    def distance(self, q0: _ArrayLike, q1: _ArrayLike) -> float: ...
    def distances(self, q0: npt.ArrayLike, q1: npt.ArrayLike) -> _FloatArray:
        """Lengths for ``(N, 3)`` pose arrays (either may be one pose)."""
    def path(self, q0: _ArrayLike, q1: _ArrayLike) -> tuple[str, _FloatArray]:
        """``(word, signed segment lengths)``, e.g. ``("L+S+R-", [...])``."""
    def sample(self, q0: _ArrayLike, q1: _ArrayLike, step: float) -> _FloatArray: ...

@final
class Dubins:
    """Exact shortest forward-only Dubins paths for turning radius ``radius`` (m)."""

    def __new__(cls, radius: float) -> Dubins: ...
    @property
    def radius(self) -> float: ...
    def distance(self, q0: _ArrayLike, q1: _ArrayLike) -> float: ...
    def distances(self, q0: npt.ArrayLike, q1: npt.ArrayLike) -> _FloatArray: ...
    def path(self, q0: _ArrayLike, q1: _ArrayLike) -> tuple[str, _FloatArray]: ...
    def sample(self, q0: _ArrayLike, q1: _ArrayLike, step: float) -> _FloatArray: ...

def smooth_path(
    checker: CollisionChecker,
    poses: npt.ArrayLike,
    directions: npt.ArrayLike | None = None,
    *,
    iterations: int = 100,
    step: float = 0.1,
    w_smooth: float = 1.0,
    w_obstacle: float = 0.5,
    w_curvature: float = 0.5,
    w_voronoi: float = 0.0,
    d_max: float = 1.0,
    voronoi_alpha: float = 1.0,
    kappa_max: float | None = None,
) -> _FloatArray:
    """Gradient smoothing that keeps the path collision-free; ``(N, 3)`` poses."""

def time_parameterise(
    poses: npt.ArrayLike,
    robot: SkidSteer | None,
    times: npt.ArrayLike,
    *,
    directions: npt.ArrayLike | None = None,
    v_max: float | None = None,
    v_reverse: float | None = None,
    omega_max: float | None = None,
    accel_max: float | None = None,
    alpha_max: float | None = None,
) -> _FloatArray:
    """The path's poses at ``times`` (s) under the robot's limits: ``(len(times), 3)``."""

def grid_astar(
    grid: _Grid,
    start_cell: tuple[int, int],
    goal_cell: tuple[int, int],
    clearance: int = 4,
    unknown_is_occupied: bool = False,
    occupied_threshold: float = 0.5,
) -> tuple[npt.NDArray[np.int64], int] | None:
    """8-connected A* over cells ``(row, col)`` keeping ``clearance`` cells from obstacles
    (retrying with less, down to 0): ``((M, 2) int64 cells, clearance_used)`` or None."""

# ---- simulator -------------------------------------------------------------------------------
# World REP-103 (x, y on the ground, z up); scan points in the LiDAR's REP-103 sensor frame.

class _Frame(TypedDict):
    index: int
    t: float
    points: _F32
    ring: npt.NDArray[np.uint8]
    column: npt.NDArray[np.uint16]
    time: _FloatArray
    pose_true: _FloatArray
    estimate: _FloatArray
    wheels: _FloatArray
    gyro: float
    scan_seed: int

class _ReplayScan(TypedDict):
    points: _F32
    ring: npt.NDArray[np.uint8]
    column: npt.NDArray[np.uint16]
    time: _FloatArray

@final
class Simulator:
    """A validated simulator configuration; bad parameters raise ``ValueError`` here.

    ``calibration``: the Pandar40P's vendor CSV, or None for no scans (fast expert-only runs).
    """

    def __new__(
        cls,
        family: str = "indoor",
        calibration: _Path | None = None,
        *,
        duration: float = 30.0,
        obstacle_density: float = 6.0,
        on_route_fraction: float = 0.4,
        actor_count: int = 6,
        actor_speed_scale: float = 1.0,
        size: float = 1.0,
        route_shape: str | None = None,
        azimuth_step: float = 0.2,
        range_noise: float = 0.02,
        dropout: float = 0.0,
        min_range: float = 0.3,
        max_range: float = 200.0,
        mount_height: float = 0.9,
        parallel: bool = True,
        perturb_rate: float = 0.0,
        perturb_duration: tuple[float, float] = ...,
        perturb_yaw_rate: float = 0.5,
    ) -> Simulator: ...
    def episode(self, seed: int, mode: str = "record") -> Episode:
        """Starts episode ``seed``: ``"record"`` (the expert drives) or ``"drive"``."""
    def scene(self, seed: int) -> dict[str, Any]:
        """The scene of episode ``seed`` (see ``Episode.scene``)."""
    @property
    def params(self) -> dict[str, Any]: ...
    @property
    def mount(self) -> tuple[float, float, float, float, float, float] | None: ...
    @property
    def has_lidar(self) -> bool: ...
    @property
    def beams(self) -> int: ...
    @property
    def duration(self) -> float: ...
    @property
    def family(self) -> str: ...

@final
class Episode:
    """An episode in progress: ``next_frame`` (record mode) or ``step_with`` (drive mode)."""

    def next_frame(self) -> _Frame | None:
        """The expert drives to the next LiDAR frame; None once the episode is over."""
    def step_with(self, v: float, omega: float) -> _Frame | None:
        """Drive mode: one physics step under ``(v, omega)``; the frame it completes, if any."""
    @property
    def done(self) -> bool: ...
    @property
    def time(self) -> float: ...
    @property
    def seed(self) -> int: ...
    @property
    def pose(self) -> _FloatArray: ...
    @property
    def estimate(self) -> _FloatArray: ...
    def log(self) -> dict[str, npt.NDArray[Any]]:
        """Takes out the 100 Hz state log since the last call, ``(T,)`` arrays by name."""
    def stats(self) -> dict[str, Any]: ...
    def clearance(self) -> tuple[float, float]:
        """Clearance (m) of the footprint now: ``(static, actors)``, negative in contact."""
    def scene(self) -> dict[str, Any]: ...
    def actor_tracks(self, times: Sequence[float]) -> _FloatArray:
        """``(A, T, 3)`` actor poses (world x, y, yaw) at ``times``."""
    def ground_truth_grid(
        self,
        times: Sequence[float],
        origin: _ArrayLike,
        shape: tuple[int, int],
        resolution: float,
        z_band: tuple[float, float] = ...,
    ) -> npt.NDArray[np.bool_]:
        """``(T, ny, nx)``: true where the scene (actors at each time) overlaps a cell."""
    def scan_at(self, pose: _ArrayLike, t: float, frame: int) -> _ReplayScan:
        """Replay: frame ``frame``'s scan from ``pose`` at ``t`` (world frozen)."""
