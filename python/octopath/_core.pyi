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
    "GoalOccupied",
    "GoalOutsideMap",
    "HybridAStar",
    "IcrFit",
    "Octree",
    "OdometryEKF",
    "PandarDecoder",
    "PandarReceiver",
    "PlanResult",
    "RRTStar",
    "RangeCodec",
    "ReedsShepp",
    "Simulator",
    "SkidSteer",
    "StartOccupied",
    "StartOutsideMap",
    "__version__",
    "bench_map",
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
    def scout2() -> SkidSteer: ...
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
    def body_velocity(self, omega_l: _ArrayLike, omega_r: _ArrayLike) -> _FloatArray: ...
    def wheel_speeds(self, v_x: _ArrayLike, omega_z: _ArrayLike) -> _FloatArray: ...
    def saturate(self, v_x: _ArrayLike, omega_z: _ArrayLike) -> _FloatArray: ...
    def saturate_sequence(
        self, controls: _FloatArray, dt: float, initial: _ArrayLike | None = None
    ) -> _FloatArray: ...
    def rollout(
        self, state0: _ArrayLike, controls: _FloatArray, dt: float, saturate: bool = False
    ) -> _FloatArray: ...
    def fit_icr(
        self,
        omega_l: _ArrayLike,
        omega_r: _ArrayLike,
        yaw_rate: _ArrayLike,
        v_x: _ArrayLike | None = None,
    ) -> IcrFit: ...
    def __eq__(self, other: object, /) -> bool: ...

@final
class IcrFit:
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
    def state(self) -> _FloatArray: ...
    @property
    def covariance(self) -> _FloatArray: ...
    def predict(self, dt: float) -> None: ...
    def update_wheels(self, omega_l: float, omega_r: float) -> None: ...
    def update_gyro(self, yaw_rate: float) -> None: ...
    def run(
        self, wheel_speeds: _FloatArray, yaw_rates: _ArrayLike | None, dt: float
    ) -> _FloatArray: ...

class FormatError(ValueError): ...
class StartOccupied(ValueError): ...  # noqa: N818 (Nav2's names)
class GoalOccupied(ValueError): ...  # noqa: N818 (Nav2's names)
class StartOutsideMap(ValueError): ...  # noqa: N818 (Nav2's names)
class GoalOutsideMap(ValueError): ...  # noqa: N818 (Nav2's names)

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
        *,
        lazy_eval: bool = False,
        discretize: bool = False,
    ) -> _InsertStats: ...
    def insert_ray(
        self,
        origin: _ArrayLike,
        end: _ArrayLike,
        max_range: float = -1.0,
        *,
        lazy_eval: bool = False,
    ) -> None: ...
    def update_inner_occupancy(self) -> None: ...
    def prune(self) -> None: ...
    def expand(self) -> None: ...
    def clear(self) -> None: ...
    def clear_outside(self, bbx_min: _ArrayLike, bbx_max: _ArrayLike) -> int: ...
    def occupancy(self, points: _F32, depth: int = 16) -> _F32: ...
    def log_odds(self, points: _F32) -> _F32: ...
    def classify(self, points: _F32) -> npt.NDArray[np.int8]: ...
    def cast_ray(
        self,
        origin: _ArrayLike,
        direction: _ArrayLike,
        *,
        ignore_unknown: bool = False,
        max_range: float = -1.0,
    ) -> _F32 | None: ...
    def leaves_in_bbox(self, min: _ArrayLike, max: _ArrayLike) -> tuple[_F32, _F32, _F32]: ...
    def dense_window(
        self,
        center_xy: _ArrayLike,
        yaw: float,
        shape: Sequence[int],
        cell: float,
        z_range: tuple[float, float],
    ) -> _F32: ...
    def projection_2d(
        self, z_min: float, z_max: float
    ) -> tuple[npt.NDArray[np.int8], tuple[float, float]]: ...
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
    def __new__(
        cls,
        calibration: _Path,
        *,
        min_range: float = 0.3,
        max_range: float = 200.0,
        cut_azimuth: float = 0.0,
        emit_partial: bool = False,
    ) -> PandarDecoder: ...
    def decode_packet(self, payload: bytes) -> _Cloud: ...
    def push(self, payloads: Sequence[bytes]) -> int: ...
    def pop(self) -> _Revolution | None: ...
    def finish(self) -> int: ...
    def reset(self) -> None: ...
    @property
    def stats(self) -> dict[str, Any]: ...
    @property
    def elevations(self) -> _FloatArray: ...
    @property
    def azimuth_offsets(self) -> _FloatArray: ...

class _Received(_Revolution):
    host_time: float
    host_time_completed: float

@final
class PandarReceiver:
    def __new__(
        cls,
        calibration: _Path,
        port: int = 2368,
        *,
        host: str = "0.0.0.0",
        timeout: float = 1.0,
        queue: int = 4,
        recv_buffer: int = 4194304,
        min_range: float = 0.3,
        max_range: float = 200.0,
        cut_azimuth: float = 0.0,
        emit_partial: bool = False,
    ) -> PandarReceiver: ...
    @property
    def port(self) -> int: ...
    @property
    def host(self) -> str: ...
    def next(self, wait: float | None = None) -> _Received | None: ...
    @property
    def ended(self) -> str | None: ...
    @property
    def stats(self) -> dict[str, Any]: ...
    def stop(self) -> None: ...

@final
class RangeCodec:
    def __new__(
        cls,
        elevation_deg: Sequence[float],
        azimuth_offset_deg: Sequence[float],
        *,
        azimuth_step: float | None = None,
    ) -> RangeCodec: ...
    @property
    def columns(self) -> int | None: ...
    def encode(
        self,
        points: _F32,
        ring: npt.NDArray[np.uint16],
        column: npt.NDArray[np.uint16] | None = None,
    ) -> tuple[npt.NDArray[np.uint16], npt.NDArray[np.uint16]] | None: ...
    def decode(
        self, range: npt.NDArray[np.uint16], azimuth: npt.NDArray[np.uint16] | None = None
    ) -> tuple[_F32, npt.NDArray[np.uint16]]: ...
    def encode_chunk(
        self,
        points: _F32,
        ring: npt.NDArray[np.uint16],
        column: npt.NDArray[np.uint16] | None = None,
        intensity: npt.NDArray[np.uint8] | None = None,
        compress: bool = True,
        units: npt.NDArray[np.uint16] | None = None,
    ) -> tuple[bytes, int, int, int, int] | None: ...
    def decode_chunk(
        self,
        stored: npt.NDArray[np.uint8],
        *,
        codec: int,
        raw_bytes: int,
        crc32: int,
        columns: int,
        count: int,
        has_intensity: bool,
    ) -> tuple[_F32, npt.NDArray[np.uint16], npt.NDArray[np.float32] | None]: ...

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
class PlanResult:
    def __bool__(self) -> bool: ...
    @property
    def found(self) -> bool: ...
    @property
    def poses(self) -> _FloatArray | None: ...
    @property
    def reason(self) -> str | None: ...
    @property
    def message(self) -> str | None: ...
    @property
    def directions(self) -> npt.NDArray[np.int8] | None: ...
    @property
    def length(self) -> float: ...
    @property
    def cost(self) -> float: ...
    @property
    def expansions(self) -> int: ...
    @property
    def nodes(self) -> int: ...
    @property
    def analytic_attempts(self) -> int: ...
    @property
    def analytic_success(self) -> bool: ...
    @property
    def elapsed(self) -> float: ...
    @property
    def setup(self) -> float: ...
    @property
    def refinements(self) -> int: ...
    @property
    def goal(self) -> tuple[float, float, float] | None: ...
    @property
    def points(self) -> _FloatArray | None: ...
    def to_dict(self) -> dict[str, Any]: ...
    def __array__(self, dtype: Any = None, copy: bool | None = None) -> _FloatArray: ...
    def __len__(self) -> int: ...
    def __getitem__(self, key: Any, /) -> Any: ...
    @property
    def shape(self) -> tuple[int, ...]: ...

class _BenchMap(TypedDict):
    name: str
    grid: npt.NDArray[np.uint8]
    origin: tuple[float, float]
    resolution: float
    start: tuple[float, float, float]
    goal: tuple[float, float, float]

def bench_map(
    kind: str,
    *,
    fraction: float = 0.2,
    seed: int = 0,
    width: float = 4.0,
    count: int = 25,
) -> _BenchMap: ...

@final
class HybridAStar:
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
        max_expansions: int = 1000000,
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
    ) -> PlanResult: ...
    def plan_ex(
        self,
        grid: _Grid,
        origin: _Origin,
        resolution: float,
        start: _ArrayLike,
        goal: _ArrayLike,
    ) -> _PlanDetail: ...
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
    ) -> PlanResult: ...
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
    ) -> _LocalDetail: ...
    def checker(self, grid: _Grid, origin: _Origin, resolution: float) -> CollisionChecker: ...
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
    ) -> PlanResult: ...
    @property
    def last_result(self) -> _PlanSummary | None: ...
    @property
    def turning_radius(self) -> float: ...

@final
class ControlCommand:
    @property
    def v(self) -> float: ...
    @property
    def omega(self) -> float: ...
    @property
    def rollout(self) -> _FloatArray: ...
    @property
    def cost(self) -> float: ...
    @property
    def costs(self) -> list[float]: ...
    @property
    def elapsed(self) -> float: ...
    @property
    def collision_free(self) -> bool: ...

@final
class DWA:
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
    ) -> ControlCommand: ...
    def reset(self) -> None: ...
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
    ) -> ControlCommand: ...
    def reset(self, hold: tuple[float, float] | None = None) -> None: ...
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
    def is_free(self, poses: npt.ArrayLike) -> npt.NDArray[np.bool_]: ...
    def collides(self, poses: npt.ArrayLike) -> npt.NDArray[np.bool_]: ...
    def check(self, poses: npt.ArrayLike) -> npt.NDArray[np.bool_]: ...
    def check_path(self, poses: npt.ArrayLike, step: float | None = None) -> bool: ...
    def first_collision(self, poses: npt.ArrayLike, step: float | None = None) -> int | None: ...
    def clearance(self, points: npt.ArrayLike) -> _FloatArray: ...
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
    def __new__(cls, radius: float) -> ReedsShepp: ...
    @property
    def radius(self) -> float: ...
    def distance(self, q0: _ArrayLike, q1: _ArrayLike) -> float: ...
    def distances(self, q0: npt.ArrayLike, q1: npt.ArrayLike) -> _FloatArray: ...
    def path(self, q0: _ArrayLike, q1: _ArrayLike) -> tuple[str, _FloatArray]: ...
    def sample(self, q0: _ArrayLike, q1: _ArrayLike, step: float) -> _FloatArray: ...

@final
class Dubins:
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
) -> _FloatArray: ...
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
) -> _FloatArray: ...
def grid_astar(
    grid: _Grid,
    start_cell: tuple[int, int],
    goal_cell: tuple[int, int],
    clearance: int = 4,
    unknown_is_occupied: bool = False,
    occupied_threshold: float = 0.5,
) -> tuple[npt.NDArray[np.int64], int] | None: ...

# ---- simulator -------------------------------------------------------------------------------
# World REP-103 (x, y on the ground, z up); scan points in the LiDAR's REP-103 sensor frame.

class _Frame(TypedDict):
    index: int
    t: float
    points: _F32
    ring: npt.NDArray[np.uint8]
    column: npt.NDArray[np.uint16]
    units: npt.NDArray[np.uint16] | None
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
    units: npt.NDArray[np.uint16] | None
    time: _FloatArray

@final
class Simulator:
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
    def episode(self, seed: int, mode: str = "record") -> Episode: ...
    def scene(self, seed: int) -> dict[str, Any]: ...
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
    def next_frame(self) -> _Frame | None: ...
    def step_with(self, v: float, omega: float) -> _Frame | None: ...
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
    def log(self) -> dict[str, npt.NDArray[Any]]: ...
    def stats(self) -> dict[str, Any]: ...
    def clearance(self) -> tuple[float, float]: ...
    def scene(self) -> dict[str, Any]: ...
    def actor_tracks(self, times: Sequence[float]) -> _FloatArray: ...
    def ground_truth_grid(
        self,
        times: Sequence[float],
        origin: _ArrayLike,
        shape: tuple[int, int],
        resolution: float,
        z_band: tuple[float, float] = ...,
    ) -> npt.NDArray[np.bool_]: ...
    def scan_at(self, pose: _ArrayLike, t: float, frame: int) -> _ReplayScan: ...
