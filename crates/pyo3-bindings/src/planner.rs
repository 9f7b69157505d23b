//! Bindings of `octopath-planner`: `HybridAStar`, `RRTStar`, `CollisionChecker`, `ReedsShepp`,
//! `Dubins`, `smooth_path` and `time_parameterise`.
//!
//! Grids are 2-D NumPy arrays `grid[row, col]` with rows along y and columns along x; `origin`
//! is the world `(x, y)` of the outer (minimum) corner of cell `(0, 0)` and `resolution` the cell
//! size in metres — the layout `Octree.projection_2d` returns. Accepted dtypes and their values:
//! float32 / float64 (`< 0` unknown, `>= occupied_threshold` occupied, else free; NaN or ±inf
//! refused), int8 (`> 0` occupied, `0` free, `< 0` unknown: the projection's 1 / 0 / −1), uint8
//! (`0` free, `255` unknown, anything else occupied) and bool (`True` occupied).

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use numpy::ndarray::{ArrayView2, ArrayViewD, Ix2};
use numpy::{
    PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArray,
    PyUntypedArrayMethods,
};
use octopath_kinematics::SkidSteer;
use octopath_planner::local::{plan_local, LocalConfig, LocalFailure};
use octopath_planner::rrt::{HeatmapSampler, Rrt, RrtConfig, UniformSampler};
use octopath_planner::smooth::{smooth_path, SmoothConfig};
use octopath_planner::timing::{time_parameterise, VelocityLimits};
use octopath_planner::{
    CellState, CollisionChecker, CollisionConfig, CostWeights, CurvePath, Dubins, Footprint,
    FootprintTable, GridGeometry, HybridAStar, HybridAStarConfig, MotionModel, NoPathReason,
    OccupancyGrid, PlanResult, PlannerError, ReedsShepp, SearchStats,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyInt};

use crate::arrays::{broadcast_shape, check_finite, check_shape, f64_array, into_numpy, vector};
use crate::errors::value_error;
use crate::kinematics::PySkidSteer;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyHybridAStar>()?;
    m.add_class::<PyRrtStar>()?;
    m.add_class::<PyCollisionChecker>()?;
    m.add_class::<PyReedsShepp>()?;
    m.add_class::<PyDubins>()?;
    m.add_function(wrap_pyfunction!(py_smooth_path, m)?)?;
    m.add_function(wrap_pyfunction!(py_time_parameterise, m)?)?;
    Ok(())
}

// ------------------------------------------------------------------------------------------------
// Inputs
// ------------------------------------------------------------------------------------------------

/// A borrowed 2-D grid of one of the accepted dtypes.
enum GridArray<'py> {
    F32(PyReadonlyArrayDyn<'py, f32>),
    F64(PyReadonlyArrayDyn<'py, f64>),
    I8(PyReadonlyArrayDyn<'py, i8>),
    U8(PyReadonlyArrayDyn<'py, u8>),
    Bool(PyReadonlyArrayDyn<'py, bool>),
}

/// A grid view that can cross `py.detach` (views of `Sync` data are `Send`).
enum GridView<'a> {
    F32(ArrayView2<'a, f32>),
    F64(ArrayView2<'a, f64>),
    I8(ArrayView2<'a, i8>),
    U8(ArrayView2<'a, u8>),
    Bool(ArrayView2<'a, bool>),
}

const GRID_DTYPES: &str = "float32, float64, int8, uint8 or bool";

fn borrow<'py, T: numpy::Element>(
    array: &Bound<'py, PyUntypedArray>,
    name: &str,
) -> PyResult<Option<PyReadonlyArrayDyn<'py, T>>> {
    match array.cast::<PyArrayDyn<T>>() {
        Ok(typed) => typed
            .try_readonly()
            .map(Some)
            .map_err(|e| PyValueError::new_err(format!("`{name}` cannot be borrowed: {e}"))),
        Err(_) => Ok(None),
    }
}

impl<'py> GridArray<'py> {
    fn new(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Self> {
        let array = obj.cast::<PyUntypedArray>().map_err(|_| {
            PyValueError::new_err(format!(
                "`{name}` must be a 2-D NumPy array ({GRID_DTYPES}), got {}",
                obj.get_type()
                    .name()
                    .map_or_else(|_| "an object".into(), |n| n.to_string())
            ))
        })?;
        if array.ndim() != 2 || array.shape().contains(&0) {
            return Err(PyValueError::new_err(format!(
                "`{name}` must be a non-empty 2-D array (rows = y, cols = x), got shape {:?}",
                array.shape()
            )));
        }
        if let Some(a) = borrow::<f32>(array, name)? {
            return Ok(Self::F32(a));
        }
        if let Some(a) = borrow::<f64>(array, name)? {
            return Ok(Self::F64(a));
        }
        if let Some(a) = borrow::<i8>(array, name)? {
            return Ok(Self::I8(a));
        }
        if let Some(a) = borrow::<u8>(array, name)? {
            return Ok(Self::U8(a));
        }
        if let Some(a) = borrow::<bool>(array, name)? {
            return Ok(Self::Bool(a));
        }
        Err(PyValueError::new_err(format!(
            "`{name}` must have dtype {GRID_DTYPES}, got {}",
            array.dtype()
        )))
    }

    fn shape(&self) -> (usize, usize) {
        let s = match self {
            Self::F32(a) => a.shape().to_vec(),
            Self::F64(a) => a.shape().to_vec(),
            Self::I8(a) => a.shape().to_vec(),
            Self::U8(a) => a.shape().to_vec(),
            Self::Bool(a) => a.shape().to_vec(),
        };
        (s[0], s[1])
    }

    fn view(&self) -> PyResult<GridView<'_>> {
        fn two<T>(v: ArrayViewD<'_, T>) -> PyResult<ArrayView2<'_, T>> {
            v.into_dimensionality::<Ix2>()
                .map_err(|e| PyValueError::new_err(format!("`grid` is not 2-D: {e}")))
        }
        Ok(match self {
            Self::F32(a) => GridView::F32(two(a.as_array())?),
            Self::F64(a) => GridView::F64(two(a.as_array())?),
            Self::I8(a) => GridView::I8(two(a.as_array())?),
            Self::U8(a) => GridView::U8(two(a.as_array())?),
            Self::Bool(a) => GridView::Bool(two(a.as_array())?),
        })
    }
}

fn float_cells<T: Copy + Into<f64>>(
    v: &ArrayView2<'_, T>,
    threshold: f64,
) -> Result<Vec<CellState>, String> {
    let mut cells = Vec::with_capacity(v.len());
    for ((r, c), &x) in v.indexed_iter() {
        let x: f64 = x.into();
        if !x.is_finite() {
            return Err(format!("`grid` has a non-finite value at index [{r}, {c}]"));
        }
        cells.push(if x < 0.0 {
            CellState::Unknown
        } else if x >= threshold {
            CellState::Occupied
        } else {
            CellState::Free
        });
    }
    Ok(cells)
}

impl GridView<'_> {
    /// Cell states in row-major order (any strides).
    fn cells(&self, threshold: f64) -> Result<Vec<CellState>, String> {
        Ok(match self {
            Self::F32(v) => float_cells(v, threshold)?,
            Self::F64(v) => float_cells(v, threshold)?,
            Self::I8(v) => v
                .iter()
                .map(|&x| match x {
                    0 => CellState::Free,
                    x if x < 0 => CellState::Unknown,
                    _ => CellState::Occupied,
                })
                .collect(),
            Self::U8(v) => v
                .iter()
                .map(|&x| match x {
                    0 => CellState::Free,
                    255 => CellState::Unknown,
                    _ => CellState::Occupied,
                })
                .collect(),
            Self::Bool(v) => v
                .iter()
                .map(|&x| {
                    if x {
                        CellState::Occupied
                    } else {
                        CellState::Free
                    }
                })
                .collect(),
        })
    }

    /// The occupancy grid (converted without the GIL where the caller detaches).
    fn grid(&self, geometry: GridGeometry, threshold: f64) -> Result<OccupancyGrid, String> {
        let cells = self.cells(threshold)?;
        OccupancyGrid::new(geometry, cells).map_err(|e| e.to_string())
    }
}

/// A checked grid input: the borrowed array and its geometry.
struct GridInput<'py> {
    array: GridArray<'py>,
    geometry: GridGeometry,
}

impl<'py> GridInput<'py> {
    fn new(
        grid: &Bound<'py, PyAny>,
        origin: &Bound<'py, PyAny>,
        resolution: f64,
    ) -> PyResult<Self> {
        let array = GridArray::new(grid, "grid")?;
        let origin = vector::<2>(origin, "origin")?;
        let (rows, cols) = array.shape();
        let geometry = GridGeometry::new(rows, cols, origin, resolution).map_err(value_error)?;
        Ok(Self { array, geometry })
    }
}

/// The grid `obj` (any accepted dtype) as an `OccupancyGrid` with corner `origin` and cell
/// `resolution`, for bindings outside this module (the grid search).
pub(crate) fn read_grid(
    obj: &Bound<'_, PyAny>,
    origin: [f64; 2],
    resolution: f64,
    threshold: f64,
) -> PyResult<OccupancyGrid> {
    let array = GridArray::new(obj, "grid")?;
    let (rows, cols) = array.shape();
    let geometry = GridGeometry::new(rows, cols, origin, resolution).map_err(value_error)?;
    let view = array.view()?;
    view.grid(geometry, check_threshold(threshold)?)
        .map_err(PyValueError::new_err)
}

fn check_threshold(t: f64) -> PyResult<f64> {
    if t.is_finite() && t >= 0.0 {
        Ok(t)
    } else {
        Err(PyValueError::new_err(format!(
            "`occupied_threshold` must be finite and >= 0, got {t}"
        )))
    }
}

fn pose3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; 3]> {
    vector::<3>(obj, name)
}

/// An `(N, W)` float64 array (a single `(W,)` row counts as `N = 1`) as rows.
fn rows<const W: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[f64; W]>> {
    let a = f64_array(obj, name)?;
    let v = a.as_array();
    if v.ndim() == 1 {
        check_shape(&v, name, &[Some(W)])?;
    } else {
        check_shape(&v, name, &[None, Some(W)])?;
    }
    check_finite(&v, name)?;
    let flat: Vec<f64> = v.iter().copied().collect();
    Ok(flat
        .chunks_exact(W)
        .map(|c| std::array::from_fn(|i| c[i]))
        .collect())
}

/// `footprint=(length, width)` and `center_offset` (a float along x, or `(x, y)`).
fn footprint(
    footprint: Option<(f64, f64)>,
    center_offset: &Bound<'_, PyAny>,
) -> PyResult<Footprint> {
    let (length, width) = footprint.unwrap_or_else(|| {
        let s = Footprint::scout2();
        (s.length, s.width)
    });
    let off = f64_array(center_offset, "center_offset")?;
    let v = off.as_array();
    check_finite(&v, "center_offset")?;
    let center_offset = match v.shape() {
        [] => [v[[]], 0.0],
        [2] => [v[0], v[1]],
        s => {
            return Err(PyValueError::new_err(format!(
                "`center_offset` must be a float (along x) or (x, y), got shape {s:?}"
            )))
        }
    };
    Ok(Footprint {
        length,
        width,
        center_offset,
    })
}

/// A configuration error naming the Python keyword rather than the crate's field.
fn config_error(e: PlannerError) -> PyErr {
    match e {
        PlannerError::InvalidParameter { name, reason } => {
            let name = match name {
                "costs.reverse" => "reverse_cost",
                "costs.direction_switch" => "direction_switch_cost",
                "costs.steering" => "steering_cost",
                "costs.steering_change" => "steering_change_cost",
                "costs.turn_in_place" => "turn_in_place_cost",
                "footprint.length" | "footprint.width" => "footprint",
                other => other,
            };
            PyValueError::new_err(format!("invalid parameter `{name}`: {reason}"))
        }
        PlannerError::NonFinite {
            name: "footprint.center_offset",
            ..
        } => PyValueError::new_err("`center_offset` must be finite"),
        e => value_error(e),
    }
}

fn duration(seconds: f64, name: &str) -> PyResult<Duration> {
    if seconds.is_nan() || seconds < 0.0 {
        return Err(PyValueError::new_err(format!(
            "`{name}` must be >= 0 seconds, got {seconds}"
        )));
    }
    Ok(Duration::try_from_secs_f64(seconds).unwrap_or(Duration::MAX))
}

/// Directions (`1` forward, `-1` reverse, `0` on the spot) read off the poses: the motion into
/// pose `i` is forward when the displacement points along pose `i-1`'s heading.
fn infer_directions(poses: &[[f64; 3]]) -> Vec<i8> {
    let mut d = vec![1i8; poses.len()];
    for i in 1..poses.len() {
        let (a, b) = (poses[i - 1], poses[i]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        d[i] = if dx.hypot(dy) < 1e-9 {
            if (b[2] - a[2]).abs() > 1e-9 {
                0
            } else {
                d[i - 1]
            }
        } else if dx * a[2].cos() + dy * a[2].sin() < 0.0 {
            -1
        } else {
            1
        };
    }
    if poses.len() > 1 {
        d[0] = d[1];
    }
    d
}

fn directions_arg(obj: Option<&Bound<'_, PyAny>>, poses: &[[f64; 3]]) -> PyResult<Vec<i8>> {
    let Some(obj) = obj else {
        return Ok(infer_directions(poses));
    };
    let a = f64_array(
        &obj.py()
            .import("numpy")?
            .call_method1("asarray", (obj, "float64"))?,
        "directions",
    )?;
    let v = a.as_array();
    check_shape(&v, "directions", &[Some(poses.len())])?;
    v.iter()
        .map(|&x| match x {
            1.0 => Ok(1),
            -1.0 => Ok(-1),
            0.0 => Ok(0),
            _ => Err(PyValueError::new_err(format!(
                "`directions` must hold 1, -1 or 0, got {x}"
            ))),
        })
        .collect()
}

// ------------------------------------------------------------------------------------------------
// Results
// ------------------------------------------------------------------------------------------------

/// What a planning call reports besides the poses.
#[derive(Clone, Default)]
struct Summary {
    found: bool,
    reason: Option<&'static str>,
    message: Option<String>,
    directions: Vec<i8>,
    length: f64,
    cost: f64,
    stats: SearchStats,
    goal: Option<[f64; 3]>,
}

fn reason_name(r: NoPathReason) -> &'static str {
    match r {
        NoPathReason::Disconnected => "disconnected",
        NoPathReason::SearchExhausted => "search_exhausted",
        NoPathReason::ExpansionLimit => "expansion_limit",
        NoPathReason::TimeLimit => "time_limit",
    }
}

/// Splits a search result into the poses and the summary.
fn split(result: PlanResult, goal: Option<[f64; 3]>) -> (Option<Vec<[f64; 3]>>, Summary) {
    match result {
        Ok(plan) => (
            Some(plan.poses),
            Summary {
                found: true,
                directions: plan.directions,
                length: plan.length,
                cost: plan.cost,
                stats: plan.stats,
                goal,
                ..Summary::default()
            },
        ),
        Err(np) => (
            None,
            Summary {
                reason: Some(reason_name(np.reason)),
                message: Some(np.reason.to_string()),
                stats: np.stats,
                goal,
                ..Summary::default()
            },
        ),
    }
}

impl Summary {
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("found", self.found)?;
        d.set_item("reason", self.reason)?;
        d.set_item("message", self.message.as_deref())?;
        let n = self.directions.len();
        d.set_item(
            "directions",
            into_numpy(py, self.directions.clone(), vec![n])?,
        )?;
        d.set_item("length", self.length)?;
        d.set_item("cost", self.cost)?;
        d.set_item("expansions", self.stats.expansions)?;
        d.set_item("nodes", self.stats.nodes)?;
        d.set_item("analytic_attempts", self.stats.analytic_attempts)?;
        d.set_item("analytic_success", self.stats.analytic_success)?;
        d.set_item("elapsed", self.stats.elapsed.as_secs_f64())?;
        d.set_item("setup", self.stats.setup.as_secs_f64())?;
        d.set_item("refinements", self.stats.refinements)?;
        d.set_item("goal", self.goal.map(|g| (g[0], g[1], g[2])))?;
        Ok(d)
    }
}

fn poses_array<'py>(
    py: Python<'py>,
    poses: Vec<[f64; 3]>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let n = poses.len();
    into_numpy(py, poses.into_flattened(), vec![n, 3])
}

fn store(slot: &Mutex<Option<Summary>>, summary: &Summary) {
    *slot.lock().unwrap_or_else(|e| e.into_inner()) = Some(summary.clone());
}

fn last(py: Python<'_>, slot: &Mutex<Option<Summary>>) -> PyResult<Option<Py<PyDict>>> {
    let s = slot.lock().unwrap_or_else(|e| e.into_inner()).clone();
    s.map(|s| s.to_dict(py).map(Bound::unbind)).transpose()
}

// ------------------------------------------------------------------------------------------------
// HybridAStar
// ------------------------------------------------------------------------------------------------

/// Hybrid A* (Dolgov et al. 2008) on a 2-D occupancy grid.
///
/// Grids are `grid[row, col]` with rows along y; `origin` is the world `(x, y)` of cell
/// (0, 0)'s outer corner, `resolution` the cell size (m) — `Octree.projection_2d`'s layout.
/// dtypes: float32/float64 (`< 0` unknown, `>= occupied_threshold` occupied, NaN refused),
/// int8 (1 occupied, 0 free, −1 unknown), uint8 (0 free, 255 unknown, else occupied), bool.
/// Poses are `(x, y, θ)` of the robot's rotation centre (m, m, rad), world frame of the grid.
///
/// Skid-steer mode (`robot`, a SkidSteer): arcs up to `max_curvature` (1/m) and, with
/// `turn_in_place`, turns on the spot; reverse when the robot's `v_min < 0`. Car-like mode:
/// `car_min_turning_radius` (m); reverse allowed unless `allow_reverse=False`.
/// `footprint = (length, width)` (m; default the Scout 2.0's 0.930 × 0.699) with its centre
/// `center_offset` (m along x, or `(x, y)`) from the rotation centre, grown by `safety_margin`
/// (m); unknown cells and the outside of the grid block unless told otherwise. Costs:
/// `reverse_cost` multiplies reversed length, the others are metre-equivalents per switch,
/// per metre of full steering, per full steering change and per radian turned on the spot.
/// Every search ends: `max_expansions`, `time_budget` (s). Angles (`turn_in_place_step`,
/// default 15°, `goal_tolerance_theta`, default 5°) are in radians.
#[pyclass(name = "HybridAStar", module = "octopath", frozen)]
pub struct PyHybridAStar {
    inner: HybridAStar,
    robot: Option<SkidSteer>,
    threshold: f64,
    last: Mutex<Option<Summary>>,
}

/// Most interpolated poses one `CollisionChecker.check_path` call may test (2²⁶, seconds).
const MAX_PATH_CHECKS: f64 = 67_108_864.0;

/// Most poses one motion primitive of `HybridAStar` may hold (its collision-check poses, its
/// output poses or its turn-in-place steps). The search precomputes every primitive for the
/// grid's resolution, so a step far finer than the primitive's length would allocate without
/// bound (`output_step=1e-12` asked for terabytes); 4096 is 1000 times the default's need.
const MAX_PRIMITIVE_SAMPLES: f64 = 4096.0;

/// Refuses settings whose motion primitives at `resolution` would exceed
/// [`MAX_PRIMITIVE_SAMPLES`], naming the Python keyword to change. The counts are those of the
/// search's primitive set-up (collision checks every `min(resolution/4, output_step/2)` and
/// every 2.5°, output poses every `output_step` and 5°).
fn check_primitive_sizes(cfg: &HybridAStarConfig, resolution: f64) -> PyResult<()> {
    if !(resolution.is_finite() && resolution > 0.0) {
        return Ok(()); // the grid's geometry reports it
    }
    let step = if cfg.step_length > 0.0 {
        cfg.step_length
    } else {
        1.5 * resolution * std::f64::consts::SQRT_2
    };
    let check = (0.25 * resolution).min(0.5 * cfg.output_step);
    let turning = match cfg.model {
        MotionModel::CarLike { .. } => "car_min_turning_radius",
        MotionModel::SkidSteer { .. } => "max_curvature",
    };
    let spacing = if 0.5 * cfg.output_step < 0.25 * resolution {
        "output_step"
    } else {
        "step_length"
    };
    let turn_in_place = if cfg.model.turns_in_place() {
        cfg.turn_in_place_step / 2.5f64.to_radians()
    } else {
        0.0
    };
    let counts = [
        (step / check, spacing),
        (step / cfg.output_step, "output_step"),
        (
            step * cfg.model.max_curvature() / 2.5f64.to_radians(),
            turning,
        ),
        (turn_in_place, "turn_in_place_step"),
    ];
    for (n, name) in counts {
        if n.is_nan() || n > MAX_PRIMITIVE_SAMPLES {
            return Err(PyValueError::new_err(format!(
                "invalid parameter `{name}`: the {step} m motion primitives at resolution \
                 {resolution} m would need {n:.3e} poses each, more than the limit of \
                 {MAX_PRIMITIVE_SAMPLES}"
            )));
        }
    }
    Ok(())
}

impl PyHybridAStar {
    fn run_plan(
        &self,
        py: Python<'_>,
        grid: &Bound<'_, PyAny>,
        origin: &Bound<'_, PyAny>,
        resolution: f64,
        start: &Bound<'_, PyAny>,
        goal: &Bound<'_, PyAny>,
    ) -> PyResult<(Option<Vec<[f64; 3]>>, Summary)> {
        let started = Instant::now();
        let input = GridInput::new(grid, origin, resolution)?;
        check_primitive_sizes(self.inner.config(), resolution)?;
        let (start, goal) = (pose3(start, "start")?, pose3(goal, "goal")?);
        let view = input.array.view()?;
        let (geometry, threshold, planner) = (input.geometry, self.threshold, &self.inner);
        let result = py
            .detach(|| -> Result<PlanResult, String> {
                let g = view.grid(geometry, threshold)?;
                planner
                    .plan_since(g, start, goal, started)
                    .map_err(|e| e.to_string())
            })
            .map_err(PyValueError::new_err)?;
        let (poses, summary) = split(result, Some(goal));
        store(&self.last, &summary);
        Ok((poses, summary))
    }
}

/// What `run_local` returns: the sampled points, the whole plan (if any), the summary.
type LocalResult = (Vec<[f64; 3]>, Option<Vec<[f64; 3]>>, Summary);

impl PyHybridAStar {
    /// The body of `plan_local` / `plan_local_ex`: the sampled points, the whole plan (if
    /// any) and the summary (also stored for `last_result`).
    #[allow(clippy::too_many_arguments)]
    fn run_local<'py>(
        &self,
        py: Python<'py>,
        grid: &Bound<'py, PyAny>,
        origin: &Bound<'py, PyAny>,
        resolution: f64,
        route: &Bound<'py, PyAny>,
        horizon: usize,
        dt: f64,
        speed: Option<f64>,
        goal_search_radius: f64,
    ) -> PyResult<LocalResult> {
        let input = GridInput::new(grid, origin, resolution)?;
        check_primitive_sizes(self.inner.config(), resolution)?;
        let route = rows::<2>(route, "route")?;
        let limits = match self.robot {
            Some(r) => VelocityLimits::from_limits(&r.limits()),
            None => {
                let s = speed.ok_or_else(|| {
                    PyValueError::new_err("`speed` is needed: this planner has no robot")
                })?;
                VelocityLimits {
                    v_forward: s,
                    v_reverse: s,
                    omega_max: f64::INFINITY,
                    accel_max: f64::INFINITY,
                    alpha_max: f64::INFINITY,
                }
            }
        };
        let speed = speed.unwrap_or(limits.v_forward);
        if !(speed.is_finite() && speed > 0.0) {
            return Err(PyValueError::new_err(format!(
                "`speed` must be finite and > 0, got {speed} (give it when the robot's v_max \
                 is unlimited)"
            )));
        }
        let mut limits = limits;
        if !limits.v_forward.is_finite() {
            limits.v_forward = speed;
        }
        if !limits.v_reverse.is_finite() {
            limits.v_reverse = speed;
        }
        if !(goal_search_radius.is_finite() && goal_search_radius >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "`goal_search_radius` must be finite and >= 0, got {goal_search_radius}"
            )));
        }
        let cfg = LocalConfig {
            speed,
            goal_search_radius,
            limits,
        };
        let view = input.array.view()?;
        let (geometry, threshold, planner) = (input.geometry, self.threshold, &self.inner);
        let local = py
            .detach(|| {
                let g = view.grid(geometry, threshold)?;
                plan_local(planner, g, &route, horizon, dt, &cfg).map_err(|e| e.to_string())
            })
            .map_err(PyValueError::new_err)?;
        let poses = local.plan.as_ref().map(|p| p.poses.clone());
        let mut summary = match local.plan {
            Some(plan) => Summary {
                found: true,
                directions: plan.directions,
                length: plan.length,
                cost: plan.cost,
                stats: plan.stats,
                ..Summary::default()
            },
            None => Summary::default(),
        };
        summary.goal = local.goal;
        if let Some(f) = local.failure {
            let (reason, message) = match f {
                LocalFailure::RouteOutsideWindow => (
                    "route_outside_window",
                    "the route has no point inside the window".to_string(),
                ),
                LocalFailure::NoFreeGoal => (
                    "no_free_goal",
                    "no free pose near the route goal".to_string(),
                ),
                LocalFailure::NoPath(r) => (reason_name(r), r.to_string()),
            };
            summary.reason = Some(reason);
            summary.message = Some(message);
        }
        store(&self.last, &summary);
        Ok((local.points, poses, summary))
    }
}

#[pymethods]
impl PyHybridAStar {
    #[new]
    #[pyo3(signature = (robot = None, *, footprint = None, center_offset = None,
        safety_margin = 0.05, car_min_turning_radius = None, max_curvature = 1.0,
        turn_in_place = true, allow_reverse = None, heading_bins = 72, curvature_steps = 2,
        step_length = 0.0, turn_in_place_step = 15f64.to_radians(), reverse_cost = 2.0,
        direction_switch_cost = 3.0, steering_cost = 0.1, steering_change_cost = 0.2,
        turn_in_place_cost = 0.5, heuristic_weight = 1.5, analytic_scale = 5.0,
        max_expansions = 200_000, time_budget = 2.0, goal_tolerance_xy = 0.1,
        goal_tolerance_theta = 5f64.to_radians(), output_step = 0.1,
        unknown_is_occupied = true, outside_is_occupied = true, occupied_threshold = 0.5,
        min_reverse_length = None, refinements = 2))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        robot: Option<&PySkidSteer>,
        footprint: Option<(f64, f64)>,
        center_offset: Option<&Bound<'_, PyAny>>,
        safety_margin: f64,
        car_min_turning_radius: Option<f64>,
        max_curvature: f64,
        turn_in_place: bool,
        allow_reverse: Option<bool>,
        heading_bins: usize,
        curvature_steps: usize,
        step_length: f64,
        turn_in_place_step: f64,
        reverse_cost: f64,
        direction_switch_cost: f64,
        steering_cost: f64,
        steering_change_cost: f64,
        turn_in_place_cost: f64,
        heuristic_weight: f64,
        analytic_scale: f64,
        max_expansions: usize,
        time_budget: f64,
        goal_tolerance_xy: f64,
        goal_tolerance_theta: f64,
        output_step: f64,
        unknown_is_occupied: bool,
        outside_is_occupied: bool,
        occupied_threshold: f64,
        min_reverse_length: Option<f64>,
        refinements: usize,
    ) -> PyResult<Self> {
        let robot = robot.map(|r| r.inner);
        let zero = PyFloat::new(py, 0.0).into_any();
        let fp = self::footprint(footprint, center_offset.unwrap_or(&zero))?;
        let model = match car_min_turning_radius {
            Some(r) => MotionModel::CarLike {
                min_turning_radius: r,
            },
            None if robot.is_some() => MotionModel::SkidSteer {
                max_curvature,
                turn_in_place,
            },
            None => {
                return Err(PyValueError::new_err(
                    "give `robot` (a SkidSteer) or `car_min_turning_radius` (car-like mode)",
                ))
            }
        };
        if let MotionModel::CarLike { min_turning_radius } = model {
            if !(min_turning_radius.is_finite() && min_turning_radius > 0.0) {
                return Err(PyValueError::new_err(format!(
                    "`car_min_turning_radius` must be finite and > 0, got {min_turning_radius}"
                )));
            }
        }
        let allow_reverse = allow_reverse.unwrap_or(match (&model, &robot) {
            (MotionModel::SkidSteer { .. }, Some(r)) => r.limits().v_min < 0.0,
            _ => true,
        });
        let config = HybridAStarConfig {
            collision: CollisionConfig {
                footprint: fp,
                safety_margin,
                unknown_is_occupied,
                outside_is_occupied,
                ..CollisionConfig::default()
            },
            model,
            allow_reverse,
            heading_bins,
            curvature_steps,
            step_length,
            turn_in_place_step,
            costs: CostWeights {
                reverse: reverse_cost,
                direction_switch: direction_switch_cost,
                steering: steering_cost,
                steering_change: steering_change_cost,
                turn_in_place: turn_in_place_cost,
            },
            heuristic_weight,
            analytic_scale,
            max_expansions,
            time_budget: duration(time_budget, "time_budget")?,
            goal_tolerance_xy,
            goal_tolerance_theta,
            output_step,
            min_reverse_length: min_reverse_length.unwrap_or(fp.length),
            refinements,
        };
        let inner = HybridAStar::new(config).map_err(config_error)?;
        Ok(Self {
            inner,
            robot,
            threshold: check_threshold(occupied_threshold)?,
            last: Mutex::new(None),
        })
    }

    /// Plans from `start` to `goal` (`(x, y, θ)`, world frame of the grid).
    ///
    /// Returns the `(M, 3)` poses (start first, goal last, at most `output_step` apart, θ
    /// continuous) or None when no path is found; `last_result` then says why. Raises
    /// `ValueError` for a bad grid, or a start / goal outside the grid or in collision.
    fn plan<'py>(
        &self,
        py: Python<'py>,
        grid: &Bound<'py, PyAny>,
        origin: &Bound<'py, PyAny>,
        resolution: f64,
        start: &Bound<'py, PyAny>,
        goal: &Bound<'py, PyAny>,
    ) -> PyResult<Option<Bound<'py, PyArrayDyn<f64>>>> {
        let (poses, _) = self.run_plan(py, grid, origin, resolution, start, goal)?;
        poses.map(|p| poses_array(py, p)).transpose()
    }

    /// Like `plan`, returning the whole result as a dict: `poses` ((M, 3) or None), `found`,
    /// `reason` (None, "disconnected", "search_exhausted", "expansion_limit", "time_limit"),
    /// `message`, `directions` ((M,) int8: 1 forward, −1 reverse, 0 on the spot, the motion
    /// into each pose), `length` (m), `cost`, `expansions`, `nodes`, `analytic_attempts`,
    /// `analytic_success`, `elapsed` (s) and `goal`.
    fn plan_ex<'py>(
        &self,
        py: Python<'py>,
        grid: &Bound<'py, PyAny>,
        origin: &Bound<'py, PyAny>,
        resolution: f64,
        start: &Bound<'py, PyAny>,
        goal: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (poses, summary) = self.run_plan(py, grid, origin, resolution, start, goal)?;
        let d = summary.to_dict(py)?;
        d.set_item("poses", poses.map(|p| poses_array(py, p)).transpose()?)?;
        Ok(d)
    }

    /// The evaluation's local entry point, in the **ego frame** (robot at `(0, 0, 0)`).
    ///
    /// `route` is the `(K, 2)` reference route; the goal is the route point `speed · horizon ·
    /// dt` metres ahead (pulled into the window, moved to the nearest free pose within
    /// `goal_search_radius` m if occupied). Returns the `(horizon, 3)` poses at
    /// `t = dt, 2 dt, …, horizon · dt` of the time-parameterised plan (all zeros when none is
    /// found; `last_result` says why). Speed limits come from the robot (`speed` defaults to
    /// its `v_max`); without a robot the plan is driven at `speed` (which must then be given).
    #[pyo3(signature = (grid, origin, resolution, route, horizon = 10, dt = 0.5, speed = None,
        *, goal_search_radius = 2.0))]
    #[allow(clippy::too_many_arguments)]
    fn plan_local<'py>(
        &self,
        py: Python<'py>,
        grid: &Bound<'py, PyAny>,
        origin: &Bound<'py, PyAny>,
        resolution: f64,
        route: &Bound<'py, PyAny>,
        horizon: usize,
        dt: f64,
        speed: Option<f64>,
        goal_search_radius: f64,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (points, _, _) = self.run_local(
            py,
            grid,
            origin,
            resolution,
            route,
            horizon,
            dt,
            speed,
            goal_search_radius,
        )?;
        poses_array(py, points)
    }

    /// Like `plan_local`, as a dict: `plan_ex`'s keys (`poses` is the whole plan in the ego
    /// frame, or None) plus `points`, the `(horizon, 3)` poses `plan_local` returns. The
    /// evaluation converts `poses` to its τo points the same way for every planner.
    #[pyo3(signature = (grid, origin, resolution, route, horizon = 10, dt = 0.5, speed = None,
        *, goal_search_radius = 2.0))]
    #[allow(clippy::too_many_arguments)]
    fn plan_local_ex<'py>(
        &self,
        py: Python<'py>,
        grid: &Bound<'py, PyAny>,
        origin: &Bound<'py, PyAny>,
        resolution: f64,
        route: &Bound<'py, PyAny>,
        horizon: usize,
        dt: f64,
        speed: Option<f64>,
        goal_search_radius: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (points, poses, summary) = self.run_local(
            py,
            grid,
            origin,
            resolution,
            route,
            horizon,
            dt,
            speed,
            goal_search_radius,
        )?;
        let d = summary.to_dict(py)?;
        d.set_item("poses", poses.map(|p| poses_array(py, p)).transpose()?)?;
        d.set_item("points", poses_array(py, points)?)?;
        Ok(d)
    }

    /// A `CollisionChecker` for `grid` with this planner's footprint, margin and unknown /
    /// outside settings (the nominal footprint the planner guarantees paths against).
    fn checker(
        &self,
        py: Python<'_>,
        grid: &Bound<'_, PyAny>,
        origin: &Bound<'_, PyAny>,
        resolution: f64,
    ) -> PyResult<PyCollisionChecker> {
        let input = GridInput::new(grid, origin, resolution)?;
        let view = input.array.view()?;
        let (geometry, threshold, planner) = (input.geometry, self.threshold, &self.inner);
        let inner = py
            .detach(|| {
                let g = view.grid(geometry, threshold)?;
                planner.checker(g).map_err(|e| e.to_string())
            })
            .map_err(PyValueError::new_err)?;
        Ok(PyCollisionChecker { inner })
    }

    /// Drops the cached 2-D Dijkstra field (computed once per grid and goal cell).
    fn clear_cache(&self) {
        self.inner.clear_heuristic_cache();
    }

    /// The summary dict of the last `plan` / `plan_ex` / `plan_local` call (as `plan_ex`
    /// without `poses`), or None before the first.
    #[getter]
    fn last_result(&self, py: Python<'_>) -> PyResult<Option<Py<PyDict>>> {
        last(py, &self.last)
    }

    /// Whether the car-like model (a minimum turning radius) is used.
    #[getter]
    fn car_like(&self) -> bool {
        matches!(self.inner.config().model, MotionModel::CarLike { .. })
    }

    /// Largest curvature of the arc primitives (1/m).
    #[getter]
    fn max_curvature(&self) -> f64 {
        self.inner.config().model.max_curvature()
    }

    /// Whether reverse motions are allowed.
    #[getter]
    fn allow_reverse(&self) -> bool {
        self.inner.config().allow_reverse
    }

    /// `(length, width)` of the footprint rectangle (m).
    #[getter]
    fn footprint(&self) -> (f64, f64) {
        let f = self.inner.config().collision.footprint;
        (f.length, f.width)
    }

    /// Offset `(x, y)` of the footprint centre from the rotation centre, body frame (m).
    #[getter]
    fn center_offset(&self) -> (f64, f64) {
        let o = self.inner.config().collision.footprint.center_offset;
        (o[0], o[1])
    }

    /// Margin added on every side of the footprint (m).
    #[getter]
    fn safety_margin(&self) -> f64 {
        self.inner.config().collision.safety_margin
    }

    fn __repr__(&self) -> String {
        let c = self.inner.config();
        let f = c.collision.footprint;
        format!(
            "HybridAStar(footprint=({}, {}), {}, allow_reverse={}, heading_bins={})",
            f.length,
            f.width,
            match c.model {
                MotionModel::CarLike { min_turning_radius } =>
                    format!("car_min_turning_radius={min_turning_radius}"),
                MotionModel::SkidSteer {
                    max_curvature,
                    turn_in_place,
                } => format!("max_curvature={max_curvature}, turn_in_place={turn_in_place}"),
            },
            c.allow_reverse,
            c.heading_bins
        )
    }
}

// ------------------------------------------------------------------------------------------------
// RRTStar
// ------------------------------------------------------------------------------------------------

/// RRT* (or RRT with `star=False`) over Reeds-Shepp steering with uniform or heat-map sampling.
#[pyclass(name = "RRTStar", module = "octopath", frozen)]
pub struct PyRrtStar {
    inner: Rrt,
    threshold: f64,
    uniform_ratio: f64,
    table: Mutex<Option<Arc<FootprintTable>>>,
    last: Mutex<Option<Summary>>,
}

#[pymethods]
impl PyRrtStar {
    #[new]
    #[pyo3(signature = (robot_or_radius = None, *, footprint = None, center_offset = None,
        safety_margin = 0.05, step_size = 2.0, clearance = 0.0, goal_bias = 0.05,
        connect_radius = 5.0, rewire_radius = 4.0, star = true, max_iterations = 5000,
        time_budget = 1.0, seed = 0, output_step = 0.1, uniform_ratio = 0.5,
        unknown_is_occupied = true, outside_is_occupied = true, occupied_threshold = 0.5))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        robot_or_radius: Option<&Bound<'_, PyAny>>,
        footprint: Option<(f64, f64)>,
        center_offset: Option<&Bound<'_, PyAny>>,
        safety_margin: f64,
        step_size: f64,
        clearance: f64,
        goal_bias: f64,
        connect_radius: f64,
        rewire_radius: f64,
        star: bool,
        max_iterations: usize,
        time_budget: f64,
        seed: u64,
        output_step: f64,
        uniform_ratio: f64,
        unknown_is_occupied: bool,
        outside_is_occupied: bool,
        occupied_threshold: f64,
    ) -> PyResult<Self> {
        let turning_radius = match robot_or_radius {
            None => 1.0,
            Some(o) if o.cast::<PySkidSteer>().is_ok() => 1.0,
            Some(o) if o.cast::<PyFloat>().is_ok() || o.cast::<PyInt>().is_ok() => o.extract()?,
            Some(o) => {
                return Err(PyValueError::new_err(format!(
                    "`robot_or_radius` must be a SkidSteer or a turning radius (m), got {}",
                    o.get_type().name()?
                )))
            }
        };
        let zero = PyFloat::new(py, 0.0).into_any();
        let fp = self::footprint(footprint, center_offset.unwrap_or(&zero))?;
        if !(0.0..=1.0).contains(&uniform_ratio) {
            return Err(PyValueError::new_err(format!(
                "`uniform_ratio` must be in [0, 1], got {uniform_ratio}"
            )));
        }
        let config = RrtConfig {
            collision: CollisionConfig {
                footprint: fp,
                safety_margin,
                unknown_is_occupied,
                outside_is_occupied,
                ..CollisionConfig::default()
            },
            turning_radius,
            step_size,
            clearance,
            goal_bias,
            connect_radius,
            rewire_radius,
            star,
            max_iterations,
            time_budget: duration(time_budget, "time_budget")?,
            seed,
            output_step,
        };
        Ok(Self {
            inner: Rrt::new(config).map_err(config_error)?,
            threshold: check_threshold(occupied_threshold)?,
            uniform_ratio,
            table: Mutex::new(None),
            last: Mutex::new(None),
        })
    }

    /// Plans from `start` to `goal`; returns the `(M, 3)` poses or None (`last_result` says
    /// why). `heatmap` (float, the grid's shape, non-negative) draws `1 − uniform_ratio` of
    /// the samples from its cells (the Neural RRT* sampler); None samples uniformly.
    #[pyo3(signature = (grid, origin, resolution, start, goal, heatmap = None))]
    #[allow(clippy::too_many_arguments)]
    fn plan<'py>(
        &self,
        py: Python<'py>,
        grid: &Bound<'py, PyAny>,
        origin: &Bound<'py, PyAny>,
        resolution: f64,
        start: &Bound<'py, PyAny>,
        goal: &Bound<'py, PyAny>,
        heatmap: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Option<Bound<'py, PyArrayDyn<f64>>>> {
        let t0 = Instant::now();
        let input = GridInput::new(grid, origin, resolution)?;
        let (start, goal) = (pose3(start, "start")?, pose3(goal, "goal")?);
        let (rows_n, cols_n) = (input.geometry.rows, input.geometry.cols);
        let heat: Option<Vec<f32>> = match heatmap {
            None => None,
            Some(h) => {
                let np = py.import("numpy")?;
                let arr = if h
                    .cast::<PyUntypedArray>()
                    .is_ok_and(|a| a.dtype().kind() == b'f')
                {
                    h.clone()
                } else {
                    return Err(PyValueError::new_err(
                        "`heatmap` must be a float32 or float64 NumPy array",
                    ));
                };
                let a64 = np.call_method1("asarray", (arr, "float64"))?;
                let a = f64_array(&a64, "heatmap")?;
                let v = a.as_array();
                check_shape(&v, "heatmap", &[Some(rows_n), Some(cols_n)])?;
                Some(v.iter().map(|&x| x as f32).collect())
            }
        };
        let res = input.geometry.resolution;
        let cached = self.table.lock().unwrap_or_else(|e| e.into_inner()).clone();
        let table = match cached {
            Some(t) if t.resolution() == res => t,
            _ => {
                let t = Arc::new(
                    FootprintTable::new(self.inner.config().collision, res).map_err(value_error)?,
                );
                *self.table.lock().unwrap_or_else(|e| e.into_inner()) = Some(t.clone());
                t
            }
        };
        let view = input.array.view()?;
        let (geometry, threshold, planner) = (input.geometry, self.threshold, &self.inner);
        let ratio = self.uniform_ratio;
        let result = py
            .detach(|| -> Result<PlanResult, String> {
                let g = view.grid(geometry, threshold)?;
                // the budget covers the checker's set-up too
                let r: Result<PlanResult, PlannerError> = match heat {
                    None => planner.plan_grid_since(g, table, start, goal, &mut UniformSampler, t0),
                    Some(w) => {
                        let mut s = HeatmapSampler::new(&w, rows_n, cols_n, ratio)
                            .map_err(|e| e.to_string())?;
                        planner.plan_grid_since(g, table, start, goal, &mut s, t0)
                    }
                };
                r.map_err(|e| e.to_string())
            })
            .map_err(PyValueError::new_err)?;
        let (poses, summary) = split(result, Some(goal));
        store(&self.last, &summary);
        poses.map(|p| poses_array(py, p)).transpose()
    }

    /// The summary dict of the last `plan` call (keys as `HybridAStar.plan_ex` without
    /// `poses`; `expansions` counts iterations), or None before the first.
    #[getter]
    fn last_result(&self, py: Python<'_>) -> PyResult<Option<Py<PyDict>>> {
        last(py, &self.last)
    }

    /// Turning radius of the Reeds-Shepp steering (m).
    #[getter]
    fn turning_radius(&self) -> f64 {
        self.inner.config().turning_radius
    }

    fn __repr__(&self) -> String {
        let c = self.inner.config();
        format!(
            "RRTStar(turning_radius={}, step_size={}, star={}, seed={})",
            c.turning_radius, c.step_size, c.star, c.seed
        )
    }
}

// ------------------------------------------------------------------------------------------------
// CollisionChecker
// ------------------------------------------------------------------------------------------------

/// The one collision checker every planner and the evaluation share: the footprint rectangle
/// (`footprint = (length, width)` in m, its centre `center_offset` ahead of the rotation centre)
/// grown by `safety_margin` on every side, against the grid's blocked cells (occupied, unknown
/// when `unknown_is_occupied`, the outside when `outside_is_occupied`).
#[pyclass(name = "CollisionChecker", module = "octopath", frozen)]
pub struct PyCollisionChecker {
    inner: CollisionChecker,
}

#[pymethods]
impl PyCollisionChecker {
    #[new]
    #[pyo3(signature = (grid, origin, resolution, footprint = None, *, center_offset = None,
        safety_margin = 0.05, unknown_is_occupied = true, outside_is_occupied = true,
        occupied_threshold = 0.5))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        grid: &Bound<'_, PyAny>,
        origin: &Bound<'_, PyAny>,
        resolution: f64,
        footprint: Option<(f64, f64)>,
        center_offset: Option<&Bound<'_, PyAny>>,
        safety_margin: f64,
        unknown_is_occupied: bool,
        outside_is_occupied: bool,
        occupied_threshold: f64,
    ) -> PyResult<Self> {
        let input = GridInput::new(grid, origin, resolution)?;
        let zero = PyFloat::new(py, 0.0).into_any();
        let fp = self::footprint(footprint, center_offset.unwrap_or(&zero))?;
        let threshold = check_threshold(occupied_threshold)?;
        let config = CollisionConfig {
            footprint: fp,
            safety_margin,
            unknown_is_occupied,
            outside_is_occupied,
            ..CollisionConfig::default()
        };
        let view = input.array.view()?;
        let geometry = input.geometry;
        let inner = py.detach(|| {
            let g = view
                .grid(geometry, threshold)
                .map_err(PyValueError::new_err)?;
            CollisionChecker::new(g, config).map_err(config_error)
        })?;
        Ok(Self { inner })
    }

    /// Whether each pose of `poses` (`(N, 3)` or one `(3,)`, `(x, y, θ)` of the rotation
    /// centre) is **collision-free** (True = free); shape `(N,)` (or `()` for one pose).
    fn check<'py>(
        &self,
        py: Python<'py>,
        poses: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
        let one = f64_array(poses, "poses")?.as_array().ndim() == 1;
        let p = rows::<3>(poses, "poses")?;
        let ch = &self.inner;
        let out: Vec<bool> =
            py.detach(|| p.iter().map(|q| ch.check_pose(q[0], q[1], q[2])).collect());
        let shape = if one { vec![] } else { vec![out.len()] };
        into_numpy(py, out, shape)
    }

    /// Whether the path `poses` (`(N, 3)`) is collision-free: every pose and the straight
    /// interpolation between neighbours, sampled every `step` m (default a quarter cell) and
    /// every 2° of heading.
    #[pyo3(signature = (poses, step = None))]
    fn check_path(
        &self,
        py: Python<'_>,
        poses: &Bound<'_, PyAny>,
        step: Option<f64>,
    ) -> PyResult<bool> {
        Ok(self.first_collision(py, poses, step)?.is_none())
    }

    /// Index of the first pose of `poses` whose lead-in (see `check_path`) collides, or None.
    #[pyo3(signature = (poses, step = None))]
    fn first_collision(
        &self,
        py: Python<'_>,
        poses: &Bound<'_, PyAny>,
        step: Option<f64>,
    ) -> PyResult<Option<usize>> {
        let p = rows::<3>(poses, "poses")?;
        if let Some(s) = step {
            if !(s.is_finite() && s > 0.0) {
                return Err(PyValueError::new_err(format!(
                    "`step` must be finite and > 0, got {s}"
                )));
            }
        }
        let step = step.unwrap_or(0.25 * self.inner.geometry().resolution);
        // the interpolated poses, counted as `check_path` makes them, before any is checked
        let samples: f64 = p
            .windows(2)
            .map(|w| {
                let d = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
                let turn = (w[1][2] - w[0][2]).abs().min(std::f64::consts::TAU);
                (d / step).ceil().max((turn / 2f64.to_radians()).ceil())
            })
            .sum();
        if samples.is_nan() || samples > MAX_PATH_CHECKS {
            return Err(PyValueError::new_err(format!(
                "`poses` checked every `step` = {step} m need {samples:.3e} poses, more than \
                 the limit of {MAX_PATH_CHECKS:e}; give a coarser `step` or closer poses"
            )));
        }
        let ch = &self.inner;
        Ok(py.detach(|| ch.check_path(&p, step)))
    }

    /// Distance (m) from each point (`(N, 2)` or `(N, 3)`, θ ignored) to the nearest blocked
    /// cell, measured between cell centres (the distance transform at the point's cell; 0
    /// outside the grid, inf when nothing blocks); shape `(N,)`.
    fn clearance<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let a = f64_array(points, "points")?;
        let v = a.as_array();
        let w = match v.shape() {
            [_, w @ (2 | 3)] => *w,
            s => {
                return Err(PyValueError::new_err(format!(
                    "`points` must have shape (N, 2) or (N, 3), got {s:?}"
                )))
            }
        };
        check_finite(&v, "points")?;
        let flat: Vec<f64> = v.iter().copied().collect();
        let ch = &self.inner;
        let out: Vec<f64> = py.detach(|| {
            flat.chunks_exact(w)
                .map(|c| ch.clearance(c[0], c[1]))
                .collect()
        });
        let n = out.len();
        into_numpy(py, out, vec![n])
    }

    /// The nearest free pose to `pose`'s position within `max_distance` m (its heading first,
    /// then 15 others), or None.
    fn nearest_free_pose<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        max_distance: f64,
    ) -> PyResult<Option<Bound<'py, PyArrayDyn<f64>>>> {
        let p = pose3(pose, "pose")?;
        if !(max_distance.is_finite() && max_distance >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "`max_distance` must be finite and >= 0, got {max_distance}"
            )));
        }
        let ch = &self.inner;
        py.detach(|| ch.nearest_free_pose(p[0], p[1], p[2], max_distance))
            .map(|q| into_numpy(py, q.to_vec(), vec![3]))
            .transpose()
    }

    /// The obstacle distance transform (m) as a `(rows, cols)` float32 array (a copy).
    #[getter]
    fn distance_field<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let g = self.inner.geometry();
        into_numpy(
            py,
            self.inner.distance_field().to_vec(),
            vec![g.rows, g.cols],
        )
    }

    /// `(rows, cols)` of the grid.
    #[getter]
    fn shape(&self) -> (usize, usize) {
        let g = self.inner.geometry();
        (g.rows, g.cols)
    }

    /// World `(x, y)` of the outer corner of cell (0, 0) (m).
    #[getter]
    fn origin(&self) -> (f64, f64) {
        let o = self.inner.geometry().origin;
        (o[0], o[1])
    }

    /// Cell size (m).
    #[getter]
    fn resolution(&self) -> f64 {
        self.inner.geometry().resolution
    }

    /// `(length, width)` of the footprint (m), without the margin.
    #[getter]
    fn footprint(&self) -> (f64, f64) {
        let f = self.inner.config().footprint;
        (f.length, f.width)
    }

    /// Offset `(x, y)` of the footprint centre from the rotation centre (m).
    #[getter]
    fn center_offset(&self) -> (f64, f64) {
        let o = self.inner.config().footprint.center_offset;
        (o[0], o[1])
    }

    /// Margin on every side (m).
    #[getter]
    fn safety_margin(&self) -> f64 {
        self.inner.config().safety_margin
    }

    fn __repr__(&self) -> String {
        let g = self.inner.geometry();
        let f = self.inner.config().footprint;
        format!(
            "CollisionChecker(shape=({}, {}), resolution={}, footprint=({}, {}), safety_margin={})",
            g.rows,
            g.cols,
            g.resolution,
            f.length,
            f.width,
            self.inner.config().safety_margin
        )
    }
}

// ------------------------------------------------------------------------------------------------
// ReedsShepp, Dubins
// ------------------------------------------------------------------------------------------------

/// A curve query's error naming the Python arguments (`q0`, `q1`) rather than the core's.
fn curve_error(e: PlannerError) -> PyErr {
    match e {
        PlannerError::InvalidParameter {
            name: "goal",
            reason,
        } => PyValueError::new_err(format!("`q1` {reason}")),
        e => value_error(e),
    }
}

/// Batched distances over `(N, 3)` (or `(3,)`) pose arrays broadcast against each other.
fn batched_distance<'py>(
    py: Python<'py>,
    q0: &Bound<'py, PyAny>,
    q1: &Bound<'py, PyAny>,
    f: impl Fn([f64; 3], [f64; 3]) -> f64 + Send + Sync,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let (a, b) = (rows::<3>(q0, "q0")?, rows::<3>(q1, "q1")?);
    let n = broadcast_shape(&[a.len()], &[b.len()], ("q0", "q1"))?[0];
    let out: Vec<f64> = py.detach(|| {
        (0..n)
            .map(|i| {
                f(
                    a[if a.len() == 1 { 0 } else { i }],
                    b[if b.len() == 1 { 0 } else { i }],
                )
            })
            .collect()
    });
    into_numpy(py, out, vec![n])
}

fn word_and_lengths<'py>(
    py: Python<'py>,
    path: &CurvePath,
) -> PyResult<(String, Bound<'py, PyArrayDyn<f64>>)> {
    let lengths: Vec<f64> = path
        .segments
        .iter()
        .filter(|s| s.length.abs() > 1e-9)
        .map(|s| s.length)
        .collect();
    let n = lengths.len();
    Ok((path.word(), into_numpy(py, lengths, vec![n])?))
}

fn samples_array<'py>(
    py: Python<'py>,
    samples: Vec<octopath_planner::PathSample>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    poses_array(py, samples.into_iter().map(|s| s.pose).collect())
}

/// A Python class over a shortest-path curve family (`ReedsShepp`, `Dubins`): the two share
/// every method and differ only in the core type, the name and the docs.
macro_rules! curve_class {
    ($py:ident, $name:literal, $core:ty, $doc:literal, $distance_doc:literal, $path_doc:literal,
     $sample_doc:literal) => {
        #[doc = $doc]
        #[pyclass(name = $name, module = "octopath", frozen)]
        pub struct $py {
            inner: $core,
        }

        #[pymethods]
        impl $py {
            #[new]
            fn new(radius: f64) -> PyResult<Self> {
                Ok(Self {
                    inner: <$core>::new(radius).map_err(value_error)?,
                })
            }

            /// Turning radius (m).
            #[getter]
            fn radius(&self) -> f64 {
                self.inner.radius()
            }

            #[doc = $distance_doc]
            fn distance(&self, q0: &Bound<'_, PyAny>, q1: &Bound<'_, PyAny>) -> PyResult<f64> {
                self.inner
                    .distance(pose3(q0, "q0")?, pose3(q1, "q1")?)
                    .map_err(curve_error)
            }

            /// Lengths (m) for `(N, 3)` start and goal arrays (either may be one `(3,)` pose);
            /// `(N,)`, NaN for a pair more than 1e9 turning radii apart.
            fn distances<'py>(
                &self,
                py: Python<'py>,
                q0: &Bound<'py, PyAny>,
                q1: &Bound<'py, PyAny>,
            ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
                let curve = self.inner;
                batched_distance(py, q0, q1, move |a, b| {
                    curve.distance(a, b).unwrap_or(f64::NAN)
                })
            }

            #[doc = $path_doc]
            fn path<'py>(
                &self,
                py: Python<'py>,
                q0: &Bound<'py, PyAny>,
                q1: &Bound<'py, PyAny>,
            ) -> PyResult<(String, Bound<'py, PyArrayDyn<f64>>)> {
                let p = self
                    .inner
                    .shortest(pose3(q0, "q0")?, pose3(q1, "q1")?)
                    .map_err(curve_error)?;
                word_and_lengths(py, &p)
            }

            #[doc = $sample_doc]
            fn sample<'py>(
                &self,
                py: Python<'py>,
                q0: &Bound<'py, PyAny>,
                q1: &Bound<'py, PyAny>,
                step: f64,
            ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
                let s = self
                    .inner
                    .sample(pose3(q0, "q0")?, pose3(q1, "q1")?, step)
                    .map_err(curve_error)?;
                samples_array(py, s)
            }

            fn __repr__(&self) -> String {
                format!(concat!($name, "(radius={})"), self.inner.radius())
            }
        }
    };
}

curve_class!(
    PyReedsShepp,
    "ReedsShepp",
    ReedsShepp,
    "Shortest Reeds-Shepp paths (forward and reverse) with turning radius `radius` (m).",
    "Length (m) of the shortest path from pose `q0` to pose `q1` (`(x, y, θ)`), exact.",
    "The shortest path as `(word, lengths)`: e.g. `\"L+S+R-\"` and the signed segment \
     lengths in metres (negative = reverse), zero-length pieces left out.",
    "The shortest path sampled at most `step` m apart, both ends and every cusp included: \
     `(K, 3)` poses, θ continuous."
);

curve_class!(
    PyDubins,
    "Dubins",
    Dubins,
    "Shortest forward-only Dubins paths with turning radius `radius` (m).",
    "Length (m) of the shortest forward path from `q0` to `q1` (`(x, y, θ)`), exact.",
    "The shortest path as `(word, lengths)`, e.g. `\"L+S+R+\"` and the segment lengths (m).",
    "The shortest path sampled at most `step` m apart, both ends included: `(K, 3)` poses."
);

// ------------------------------------------------------------------------------------------------
// Smoothing and time parameterisation
// ------------------------------------------------------------------------------------------------

/// Gradient-based smoothing of `poses` (`(N, 3)`) that keeps the path collision-free for
/// `checker`: each piece of constant driving direction is smoothed with its ends fixed, and a
/// piece that would collide or exceed `kappa_max` (1/m) by more than 10 % keeps its original
/// poses. `directions` (`(N,)`: 1, −1, 0) default to those read off the poses;
/// `w_voronoi > 0` adds the paper's Voronoi-field term. Returns the `(N, 3)` smoothed poses.
#[pyfunction(name = "smooth_path")]
#[pyo3(signature = (checker, poses, directions = None, *, iterations = 100, step = 0.1,
    w_smooth = 1.0, w_obstacle = 0.5, w_curvature = 0.5, w_voronoi = 0.0, d_max = 1.0,
    voronoi_alpha = 1.0, kappa_max = None))]
#[allow(clippy::too_many_arguments)]
fn py_smooth_path<'py>(
    py: Python<'py>,
    checker: &PyCollisionChecker,
    poses: &Bound<'py, PyAny>,
    directions: Option<&Bound<'py, PyAny>>,
    iterations: usize,
    step: f64,
    w_smooth: f64,
    w_obstacle: f64,
    w_curvature: f64,
    w_voronoi: f64,
    d_max: f64,
    voronoi_alpha: f64,
    kappa_max: Option<f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let p = rows::<3>(poses, "poses")?;
    let d = directions_arg(directions, &p)?;
    let kappa_max = kappa_max.unwrap_or(f64::INFINITY);
    if kappa_max.is_nan() || kappa_max <= 0.0 {
        return Err(PyValueError::new_err(format!(
            "`kappa_max` must be > 0, got {kappa_max}"
        )));
    }
    let cfg = SmoothConfig {
        iterations,
        step,
        w_smooth,
        w_obstacle,
        w_curvature,
        w_voronoi,
        d_max,
        voronoi_alpha,
        kappa_max,
    };
    let ch = &checker.inner;
    let out = py
        .detach(|| smooth_path(ch, &p, &d, &cfg))
        .map_err(value_error)?;
    poses_array(py, out.poses)
}

/// Time-parameterises the path `poses` (`(N, 3)`) under speed, yaw-rate and acceleration
/// limits and returns the poses at `times` (s, from 0 at the first pose): `(len(times), 3)`,
/// holding the last pose after the end. The robot is at rest at both ends and at every change
/// of driving direction. Limits come from `robot` (a SkidSteer; may be None) and are
/// overridden by `v_max`, `v_reverse` (m/s), `omega_max` (rad/s), `accel_max` (m/s²) and
/// `alpha_max` (rad/s²); the speed limits must end up finite. `directions` default to those
/// read off the poses.
#[pyfunction(name = "time_parameterise")]
#[pyo3(signature = (poses, robot, times, *, directions = None, v_max = None, v_reverse = None,
    omega_max = None, accel_max = None, alpha_max = None))]
#[allow(clippy::too_many_arguments)]
fn py_time_parameterise<'py>(
    py: Python<'py>,
    poses: &Bound<'py, PyAny>,
    robot: Option<&PySkidSteer>,
    times: &Bound<'py, PyAny>,
    directions: Option<&Bound<'py, PyAny>>,
    v_max: Option<f64>,
    v_reverse: Option<f64>,
    omega_max: Option<f64>,
    accel_max: Option<f64>,
    alpha_max: Option<f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let p = rows::<3>(poses, "poses")?;
    let d = directions_arg(directions, &p)?;
    let t_arr = f64_array(times, "times")?;
    let tv = t_arr.as_array();
    if tv.ndim() > 1 {
        check_shape(&tv, "times", &[None])?;
    }
    check_finite(&tv, "times")?;
    let t: Vec<f64> = tv.iter().copied().collect();
    let mut lim = match robot {
        Some(r) => VelocityLimits::from_limits(&r.inner.limits()),
        None => VelocityLimits {
            v_forward: f64::INFINITY,
            v_reverse: f64::INFINITY,
            omega_max: f64::INFINITY,
            accel_max: f64::INFINITY,
            alpha_max: f64::INFINITY,
        },
    };
    lim.v_forward = v_max.unwrap_or(lim.v_forward);
    lim.v_reverse = v_reverse.unwrap_or(lim.v_reverse);
    lim.omega_max = omega_max.unwrap_or(lim.omega_max);
    lim.accel_max = accel_max.unwrap_or(lim.accel_max);
    lim.alpha_max = alpha_max.unwrap_or(lim.alpha_max);
    let out = py
        .detach(|| time_parameterise(&p, &d, &lim).map(|tr| tr.sample(&t)))
        .map_err(|e| match e {
            PlannerError::InvalidParameter { name, reason } if name.starts_with('v') => {
                PyValueError::new_err(format!(
                    "invalid limit `{name}`: {reason} (give `v_max` / `v_reverse` or a robot \
                     with finite speed limits)"
                ))
            }
            e => value_error(e),
        })?;
    poses_array(py, out)
}
