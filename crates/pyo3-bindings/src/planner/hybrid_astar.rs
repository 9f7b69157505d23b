//! `HybridAStar`: the hybrid A* search and its local (ego-window) entry point.

use std::time::Instant;

use octopath_kinematics::SkidSteer;
use octopath_planner::local::{plan_local, LocalConfig};
use octopath_planner::timing::VelocityLimits;
use octopath_planner::{
    CollisionConfig, CostWeights, HybridAStar, HybridAStarConfig, MotionModel, NoPath,
    NoPathReason, PlannerError, SearchStats,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat};

use super::args::{config_error, duration, footprint, pose3, rows};
use super::checker::PyCollisionChecker;
use super::grid::{check_threshold, GridInput};
use super::result::{LastResult, PyPlanResult};
use crate::errors::{deprecated, CoreError};
use crate::kinematics::PySkidSteer;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyHybridAStar>()?;
    Ok(())
}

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
/// `min_reverse_length` (m, default the footprint length) is the shortest reversing run a
/// path holds unless none keeps it; after an exhausted search the bins are refined up to
/// `refinements` times before "search_exhausted" is reported.
#[pyclass(name = "HybridAStar", module = "octopath", frozen)]
pub struct PyHybridAStar {
    inner: HybridAStar,
    robot: Option<SkidSteer>,
    threshold: f64,
    last: LastResult,
}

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
    /// The body of `plan` / `plan_ex`.
    fn run_plan(
        &self,
        py: Python<'_>,
        grid: &Bound<'_, PyAny>,
        origin: &Bound<'_, PyAny>,
        resolution: f64,
        start: &Bound<'_, PyAny>,
        goal: &Bound<'_, PyAny>,
    ) -> PyResult<Py<PyPlanResult>> {
        let started = Instant::now();
        let input = GridInput::new(grid, origin, resolution)?;
        check_primitive_sizes(self.inner.config(), resolution)?;
        let (start, goal) = (pose3(start, "start")?, pose3(goal, "goal")?);
        let view = input.array.view()?;
        let (geometry, threshold, planner) = (input.geometry, self.threshold, &self.inner);
        // a pose off the grid is refused whatever the budget, before the budgeted conversion
        for (name, p) in [("start", start), ("goal", goal)] {
            if p.iter().all(|v| v.is_finite()) && !geometry.contains(p[0], p[1]) {
                let e = PlannerError::OutsideGrid {
                    name,
                    x: p[0],
                    y: p[1],
                };
                return Err(CoreError::from(e).into());
            }
        }
        let deadline = started.checked_add(planner.config().time_budget);
        let result = py.detach(|| -> PyResult<_> {
            // the conversion is part of the budgeted set-up
            let Some(g) = view.grid_until(geometry, threshold, deadline)? else {
                return Ok(Err(NoPath {
                    reason: NoPathReason::TimeLimit,
                    stats: SearchStats {
                        elapsed: started.elapsed(),
                        setup: started.elapsed(),
                        ..SearchStats::default()
                    },
                }));
            };
            Ok(planner
                .plan_since(g, start, goal, started)
                .map_err(CoreError::from)?)
        })?;
        self.last
            .store(py, PyPlanResult::from_search(py, result, goal)?)
    }

    /// The body of `plan_local` / `plan_local_ex`.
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
    ) -> PyResult<Py<PyPlanResult>> {
        let input = GridInput::new(grid, origin, resolution)?;
        check_primitive_sizes(self.inner.config(), resolution)?;
        let route = rows::<2>(route, "route")?;
        let cfg = self.local_config(speed, goal_search_radius)?;
        let view = input.array.view()?;
        let (geometry, threshold, planner) = (input.geometry, self.threshold, &self.inner);
        let local = py.detach(|| -> PyResult<_> {
            let g = view.grid(geometry, threshold)?;
            Ok(plan_local(planner, g, &route, horizon, dt, &cfg).map_err(CoreError::from)?)
        })?;
        self.last.store(py, PyPlanResult::from_local(py, local)?)
    }

    /// The local planner's speed and limits: the robot's (`speed` defaults to its `v_max`),
    /// or without a robot `speed` (which must then be given) in both directions.
    fn local_config(&self, speed: Option<f64>, goal_search_radius: f64) -> PyResult<LocalConfig> {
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
        Ok(LocalConfig {
            speed,
            goal_search_radius,
            limits,
        })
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
        max_expansions = 1_000_000, time_budget = 2.0, goal_tolerance_xy = 0.1,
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
            last: LastResult::default(),
        })
    }

    /// Plans from `start` to `goal` (`(x, y, θ)`, world frame of the grid).
    ///
    /// Returns a `PlanResult`: truthy with the `(M, 3)` poses (start first, goal last, at most
    /// `output_step` apart, θ continuous) when a path is found, falsy with the `reason`
    /// otherwise. Raises `StartOutsideMap` / `GoalOutsideMap` for a pose off the grid,
    /// `StartOccupied` / `GoalOccupied` for one in collision (all `ValueError`s), and
    /// `ValueError` for a bad grid or pose.
    fn plan(
        &self,
        py: Python<'_>,
        grid: &Bound<'_, PyAny>,
        origin: &Bound<'_, PyAny>,
        resolution: f64,
        start: &Bound<'_, PyAny>,
        goal: &Bound<'_, PyAny>,
    ) -> PyResult<Py<PyPlanResult>> {
        self.run_plan(py, grid, origin, resolution, start, goal)
    }

    /// Deprecated (use `plan`, which returns a `PlanResult`): `plan`'s result as a dict.
    fn plan_ex<'py>(
        &self,
        py: Python<'py>,
        grid: &Bound<'py, PyAny>,
        origin: &Bound<'py, PyAny>,
        resolution: f64,
        start: &Bound<'py, PyAny>,
        goal: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        deprecated(
            py,
            c"HybridAStar.plan_ex is deprecated: plan returns a PlanResult",
        )?;
        let r = self.run_plan(py, grid, origin, resolution, start, goal)?;
        r.get().to_dict(py)
    }

    /// The evaluation's local entry point, in the **ego frame** (robot at `(0, 0, 0)`).
    ///
    /// `route` is the `(K, 2)` reference route; the goal is the route point `speed · horizon ·
    /// dt` metres ahead (pulled into the window, moved to the nearest free pose within
    /// `goal_search_radius` m if occupied). Returns a `PlanResult` whose `points` are the
    /// `(horizon, 3)` poses at `t = dt, 2 dt, …, horizon · dt` of the time-parameterised plan
    /// (all zeros when none is found) and whose `poses` are the whole plan. Speed limits come
    /// from the robot (`speed` defaults to its `v_max`); without a robot the plan is driven at
    /// `speed` (which must then be given). Raises `StartOutsideMap` / `StartOccupied` when the
    /// robot's own pose is off the window or in collision.
    #[pyo3(signature = (grid, origin, resolution, route, horizon = 10, dt = 0.5, speed = None,
        *, goal_search_radius = 2.0))]
    #[allow(clippy::too_many_arguments)]
    fn plan_local(
        &self,
        py: Python<'_>,
        grid: &Bound<'_, PyAny>,
        origin: &Bound<'_, PyAny>,
        resolution: f64,
        route: &Bound<'_, PyAny>,
        horizon: usize,
        dt: f64,
        speed: Option<f64>,
        goal_search_radius: f64,
    ) -> PyResult<Py<PyPlanResult>> {
        self.run_local(
            py,
            grid,
            origin,
            resolution,
            route,
            horizon,
            dt,
            speed,
            goal_search_radius,
        )
    }

    /// Deprecated (use `plan_local`, which returns a `PlanResult`): its result as a dict.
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
        deprecated(
            py,
            c"HybridAStar.plan_local_ex is deprecated: plan_local returns a PlanResult",
        )?;
        let r = self.run_local(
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
        r.get().to_dict(py)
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
        let inner = py.detach(|| -> PyResult<_> {
            let g = view.grid(geometry, threshold)?;
            Ok(planner.checker(g).map_err(CoreError::from)?)
        })?;
        Ok(PyCollisionChecker { inner })
    }

    /// Drops the cached 2-D Dijkstra field (computed once per grid and goal cell).
    fn clear_cache(&self) {
        self.inner.clear_heuristic_cache();
    }

    /// Deprecated (use the `PlanResult` each call returns): the last `plan` / `plan_local`
    /// result as a dict, or None before the first call.
    #[getter]
    fn last_result<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.last.dict(py)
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
