//! Bindings of `octopath_planner::control`: the local controllers `DWA` and `MPPI` and their
//! result, `ControlCommand`.
//!
//! Grids follow the planner bindings' conventions (`grid[row, col]`, rows along y, `origin` the
//! outer corner of cell (0, 0); int8 1 / 0 / −1 for occupied / free / unknown, or any dtype
//! `HybridAStar.plan` takes). The pose, the route and the rollout are in the grid's frame.

use std::time::Instant;

use numpy::PyArrayDyn;
use octopath_planner::control::{Command, CostWeights, Dwa, DwaConfig, Mppi, MppiConfig};
use octopath_planner::{CollisionConfig, Footprint, OccupancyGrid, PlannerError};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::arrays::{check_finite, check_shape, f64_array, into_numpy, vector};
use crate::errors::CoreError;
use crate::kinematics::PySkidSteer;
use crate::planner::read_grid;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyDwa>()?;
    m.add_class::<PyMppi>()?;
    m.add_class::<PyControlCommand>()?;
    Ok(())
}

/// A configuration error, its field renamed to the Python keyword, mapped like every planner
/// error.
fn config_error(e: PlannerError) -> PyErr {
    let e = match e {
        PlannerError::InvalidParameter { name, reason } => PlannerError::InvalidParameter {
            name: match name {
                "footprint.length" | "footprint.width" => "footprint",
                other => other,
            },
            reason,
        },
        PlannerError::NonFinite { name, index } if name.starts_with("footprint") => {
            PlannerError::NonFinite {
                name: "center_offset",
                index,
            }
        }
        e => e,
    };
    CoreError::from(e).into()
}

fn collision(
    footprint: Option<(f64, f64)>,
    center_offset: (f64, f64),
    safety_margin: f64,
    unknown_is_occupied: bool,
) -> CollisionConfig {
    let s = Footprint::scout2();
    let (length, width) = footprint.unwrap_or((s.length, s.width));
    CollisionConfig {
        footprint: Footprint {
            length,
            width,
            center_offset: [center_offset.0, center_offset.1],
        },
        safety_margin,
        unknown_is_occupied,
        outside_is_occupied: false,
        ..CollisionConfig::default()
    }
}

/// The inputs of one cycle, read and checked with the GIL held.
struct Cycle {
    grid: OccupancyGrid,
    pose: [f64; 3],
    velocity: [f64; 2],
    route: Vec<[f64; 2]>,
}

impl Cycle {
    fn read(
        grid: &Bound<'_, PyAny>,
        origin: &Bound<'_, PyAny>,
        resolution: f64,
        pose: &Bound<'_, PyAny>,
        velocity: &Bound<'_, PyAny>,
        route: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let origin = vector::<2>(origin, "origin")?;
        let grid = read_grid(grid, origin, resolution, 0.5)?;
        let pose = vector::<3>(pose, "pose")?;
        let velocity = vector::<2>(velocity, "velocity")?;
        let a = f64_array(route, "route")?;
        let v = a.as_array();
        check_shape(&v, "route", &[None, Some(2)])?;
        check_finite(&v, "route")?;
        if v.shape()[0] == 0 {
            return Err(PyValueError::new_err(
                "`route` must have at least one point",
            ));
        }
        let route = v.rows().into_iter().map(|r| [r[0], r[1]]).collect();
        Ok(Self {
            grid,
            pose,
            velocity,
            route,
        })
    }
}

/// One controller cycle's result.
///
/// The command, the rollout of its sequence and what it cost.
#[pyclass(name = "ControlCommand", module = "octopath", frozen)]
pub struct PyControlCommand {
    /// Forward speed (m/s), within the limits and one period's acceleration.
    #[pyo3(get)]
    v: f64,
    /// Yaw rate (rad/s), within the same limits.
    #[pyo3(get)]
    omega: f64,
    /// `(horizon + 1, 3)` poses `(x, y, yaw)` of the chosen sequence, grid frame.
    #[pyo3(get)]
    rollout: Py<PyArrayDyn<f64>>,
    /// Cost of the rollout; inf when DWA found no admissible command and brakes.
    #[pyo3(get)]
    cost: f64,
    /// MPPI: the nominal sequence's cost before and after each iteration; DWA: `[cost]`.
    #[pyo3(get)]
    costs: Vec<f64>,
    /// Wall time of the call (s).
    #[pyo3(get)]
    elapsed: f64,
    /// Whether the rollout is free over the whole horizon.
    #[pyo3(get)]
    collision_free: bool,
}

impl PyControlCommand {
    fn new(py: Python<'_>, c: Command, elapsed: f64) -> PyResult<Self> {
        let n = c.rollout.len();
        let flat: Vec<f64> = c.rollout.into_iter().flatten().collect();
        Ok(Self {
            v: c.v,
            omega: c.omega,
            rollout: into_numpy(py, flat, vec![n, 3])?.unbind(),
            cost: c.cost,
            costs: c.costs,
            elapsed,
            collision_free: c.collision_free,
        })
    }
}

#[pymethods]
impl PyControlCommand {
    fn __repr__(&self) -> String {
        format!(
            "ControlCommand(v={:.3}, omega={:.3}, cost={:.3}, collision_free={}, elapsed={:.2e})",
            self.v,
            self.omega,
            self.cost,
            if self.collision_free { "True" } else { "False" },
            self.elapsed
        )
    }
}

fn weights(w: [f64; 8]) -> CostWeights {
    CostWeights {
        route: w[0],
        heading: w[1],
        progress: w[2],
        clearance: w[3],
        inflation: w[4],
        speed: w[5],
        goal: w[6],
        collision: w[7],
    }
}

/// The Dynamic Window Approach (Fox, Burgard & Thrun 1997; Nav2's DWB).
///
/// Samples `v_samples × omega_samples` commands in the window reachable within `dt`, holds
/// each over `horizon` steps through the ICR model and commands the best admissible one.
/// Accelerations: the robot's when finite, else `accel_max` / `alpha_max`.
#[pyclass(name = "DWA", module = "octopath")]
pub struct PyDwa {
    inner: Dwa,
}

#[pymethods]
impl PyDwa {
    #[new]
    #[pyo3(signature = (robot, *, dt = 0.1, horizon = 17, v_samples = 20, omega_samples = 20,
        allow_reverse = false, accel_max = 2.5, alpha_max = 3.2, footprint = None,
        center_offset = (0.0, 0.0), safety_margin = 0.05, unknown_is_occupied = false,
        route_weight = 20.0, heading_weight = 10.0, progress_weight = 30.0,
        clearance_weight = 10.0, inflation = 0.5, speed_weight = 5.0, goal_weight = 20.0,
        collision_weight = 1000.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        robot: &PySkidSteer,
        dt: f64,
        horizon: usize,
        v_samples: usize,
        omega_samples: usize,
        allow_reverse: bool,
        accel_max: f64,
        alpha_max: f64,
        footprint: Option<(f64, f64)>,
        center_offset: (f64, f64),
        safety_margin: f64,
        unknown_is_occupied: bool,
        route_weight: f64,
        heading_weight: f64,
        progress_weight: f64,
        clearance_weight: f64,
        inflation: f64,
        speed_weight: f64,
        goal_weight: f64,
        collision_weight: f64,
    ) -> PyResult<Self> {
        let config = DwaConfig {
            dt,
            horizon,
            v_samples,
            omega_samples,
            allow_reverse,
            accel_max,
            alpha_max,
            weights: weights([
                route_weight,
                heading_weight,
                progress_weight,
                clearance_weight,
                inflation,
                speed_weight,
                goal_weight,
                collision_weight,
            ]),
        };
        let col = collision(footprint, center_offset, safety_margin, unknown_is_occupied);
        let inner = Dwa::new(&robot.inner, col, config).map_err(config_error)?;
        Ok(Self { inner })
    }

    /// One cycle: the best admissible `(v, ω)` from `pose` at `velocity` along `route`.
    #[allow(clippy::too_many_arguments)]
    fn command(
        &mut self,
        py: Python<'_>,
        grid: &Bound<'_, PyAny>,
        origin: &Bound<'_, PyAny>,
        resolution: f64,
        pose: &Bound<'_, PyAny>,
        velocity: &Bound<'_, PyAny>,
        route: &Bound<'_, PyAny>,
    ) -> PyResult<PyControlCommand> {
        let t0 = Instant::now();
        let c = Cycle::read(grid, origin, resolution, pose, velocity, route)?;
        let inner = &mut self.inner;
        let cmd = py
            .detach(move || inner.command(c.grid, c.pose, c.velocity, &c.route))
            .map_err(CoreError::from)?;
        PyControlCommand::new(py, cmd, t0.elapsed().as_secs_f64())
    }

    /// Nothing to forget (DWA keeps no state between cycles); for symmetry with `MPPI`.
    fn reset(&mut self) {}

    /// Control period (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.config().dt
    }
    /// Steps of each rollout.
    #[getter]
    fn horizon(&self) -> usize {
        self.inner.config().horizon
    }
    /// Largest acceleration used (m/s²).
    #[getter]
    fn accel_max(&self) -> f64 {
        self.inner.model().robot().limits().accel_max
    }
    /// Largest angular acceleration used (rad/s²).
    #[getter]
    fn alpha_max(&self) -> f64 {
        self.inner.model().robot().limits().alpha_max
    }

    fn __repr__(&self) -> String {
        let c = self.inner.config();
        format!(
            "DWA(dt={}, horizon={}, v_samples={}, omega_samples={})",
            c.dt, c.horizon, c.v_samples, c.omega_samples
        )
    }
}

/// Model Predictive Path Integral control (Williams et al. 2017; Nav2's MPPI controller).
///
/// Defaults after Nav2's MPPI documentation: 2000 samples, 56 steps of 0.05 s, temperature
/// 0.3, noise 0.2 m/s and 0.4 rad/s. Warm-started: call once per `dt`; `reset` forgets.
#[pyclass(name = "MPPI", module = "octopath")]
pub struct PyMppi {
    inner: Mppi,
}

#[pymethods]
impl PyMppi {
    #[new]
    #[pyo3(signature = (robot, seed = 0, *, dt = 0.05, horizon = 56, samples = 2000,
        iterations = 1, threads = 1, temperature = 0.3, gamma = 0.005, v_std = 0.2, omega_std = 0.4,
        allow_reverse = false, accel_max = 2.5, alpha_max = 3.2, footprint = None,
        center_offset = (0.0, 0.0), safety_margin = 0.05, unknown_is_occupied = false,
        route_weight = 20.0, heading_weight = 10.0, progress_weight = 30.0,
        clearance_weight = 10.0, inflation = 0.5, speed_weight = 5.0, goal_weight = 20.0,
        collision_weight = 1000.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        robot: &PySkidSteer,
        seed: u64,
        dt: f64,
        horizon: usize,
        samples: usize,
        iterations: usize,
        threads: usize,
        temperature: f64,
        gamma: f64,
        v_std: f64,
        omega_std: f64,
        allow_reverse: bool,
        accel_max: f64,
        alpha_max: f64,
        footprint: Option<(f64, f64)>,
        center_offset: (f64, f64),
        safety_margin: f64,
        unknown_is_occupied: bool,
        route_weight: f64,
        heading_weight: f64,
        progress_weight: f64,
        clearance_weight: f64,
        inflation: f64,
        speed_weight: f64,
        goal_weight: f64,
        collision_weight: f64,
    ) -> PyResult<Self> {
        let config = MppiConfig {
            dt,
            horizon,
            samples,
            iterations,
            threads,
            temperature,
            gamma,
            v_std,
            omega_std,
            allow_reverse,
            accel_max,
            alpha_max,
            seed,
            weights: weights([
                route_weight,
                heading_weight,
                progress_weight,
                clearance_weight,
                inflation,
                speed_weight,
                goal_weight,
                collision_weight,
            ]),
        };
        let col = collision(footprint, center_offset, safety_margin, unknown_is_occupied);
        let inner = Mppi::new(&robot.inner, col, config).map_err(config_error)?;
        Ok(Self { inner })
    }

    /// One cycle: optimise the (warm-started) sequence and return its first control.
    #[allow(clippy::too_many_arguments)]
    fn command(
        &mut self,
        py: Python<'_>,
        grid: &Bound<'_, PyAny>,
        origin: &Bound<'_, PyAny>,
        resolution: f64,
        pose: &Bound<'_, PyAny>,
        velocity: &Bound<'_, PyAny>,
        route: &Bound<'_, PyAny>,
    ) -> PyResult<PyControlCommand> {
        let t0 = Instant::now();
        let c = Cycle::read(grid, origin, resolution, pose, velocity, route)?;
        let inner = &mut self.inner;
        let cmd = py
            .detach(move || inner.command(c.grid, c.pose, c.velocity, &c.route))
            .map_err(CoreError::from)?;
        PyControlCommand::new(py, cmd, t0.elapsed().as_secs_f64())
    }

    /// Drops the warm start and reseeds the noise; with `hold` `(v, omega)`, the next cycle
    /// starts from that motion held over the horizon instead of from rest.
    #[pyo3(signature = (hold = None))]
    fn reset(&mut self, hold: Option<(f64, f64)>) -> PyResult<()> {
        match hold {
            None => {
                self.inner.reset();
                Ok(())
            }
            Some((v, w)) => Ok(self.inner.reset_holding([v, w]).map_err(CoreError::from)?),
        }
    }

    /// Control period (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.config().dt
    }
    /// Steps of each rollout.
    #[getter]
    fn horizon(&self) -> usize {
        self.inner.config().horizon
    }
    /// Sampled control sequences per iteration.
    #[getter]
    fn samples(&self) -> usize {
        self.inner.config().samples
    }
    /// Seed of the sampling noise.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.config().seed
    }
    /// Optimisation iterations per cycle.
    #[getter]
    fn iterations(&self) -> usize {
        self.inner.config().iterations
    }
    /// Worker threads for the rollouts.
    #[getter]
    fn threads(&self) -> usize {
        self.inner.config().threads
    }
    /// Largest acceleration used (m/s²).
    #[getter]
    fn accel_max(&self) -> f64 {
        self.inner.model().robot().limits().accel_max
    }
    /// Largest angular acceleration used (rad/s²).
    #[getter]
    fn alpha_max(&self) -> f64 {
        self.inner.model().robot().limits().alpha_max
    }

    fn __repr__(&self) -> String {
        let c = self.inner.config();
        format!(
            "MPPI(seed={}, dt={}, horizon={}, samples={}, temperature={})",
            c.seed, c.dt, c.horizon, c.samples, c.temperature
        )
    }
}
