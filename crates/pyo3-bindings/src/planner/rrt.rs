//! `RRTStar`: RRT and RRT* over Reeds-Shepp steering, uniform or heat-map sampling.

use std::sync::{Arc, Mutex};
use std::time::Instant;

use numpy::{PyArrayDescrMethods, PyUntypedArray, PyUntypedArrayMethods};
use octopath_planner::rrt::{HeatmapSampler, Rrt, RrtConfig, UniformSampler};
use octopath_planner::{CollisionConfig, FootprintTable, PlanResult};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyInt};

use super::args::{config_error, duration, footprint, pose3};
use super::grid::{check_threshold, GridInput};
use super::result::{LastResult, PyPlanResult};
use crate::arrays::{check_shape, f64_array};
use crate::errors::CoreError;
use crate::kinematics::PySkidSteer;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRrtStar>()?;
    Ok(())
}

/// RRT* (or RRT with `star=False`) over Reeds-Shepp steering with uniform or heat-map sampling.
///
/// `robot_or_radius`: a turning radius (m), or a SkidSteer (1 m, the hybrid A* default).
#[pyclass(name = "RRTStar", module = "octopath", frozen)]
pub struct PyRrtStar {
    inner: Rrt,
    threshold: f64,
    uniform_ratio: f64,
    table: Mutex<Option<Arc<FootprintTable>>>,
    last: LastResult,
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
            last: LastResult::default(),
        })
    }

    /// Plans from `start` to `goal` (`(x, y, θ)`, world frame of the grid); returns a
    /// `PlanResult` (truthy when a path was found; `expansions` counts iterations). `heatmap` (float, the grid's shape, non-negative) draws `1 − uniform_ratio` of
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
    ) -> PyResult<Py<PyPlanResult>> {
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
                    FootprintTable::new(self.inner.config().collision, res)
                        .map_err(CoreError::from)?,
                );
                *self.table.lock().unwrap_or_else(|e| e.into_inner()) = Some(t.clone());
                t
            }
        };
        let view = input.array.view()?;
        let (geometry, threshold, planner) = (input.geometry, self.threshold, &self.inner);
        let ratio = self.uniform_ratio;
        let result = py.detach(|| -> PyResult<PlanResult> {
            let g = view.grid(geometry, threshold)?;
            // the budget covers the checker's set-up too
            let r = match heat {
                None => planner.plan_grid_since(g, table, start, goal, &mut UniformSampler, t0),
                Some(w) => {
                    let mut s =
                        HeatmapSampler::new(&w, rows_n, cols_n, ratio).map_err(CoreError::from)?;
                    planner.plan_grid_since(g, table, start, goal, &mut s, t0)
                }
            };
            Ok(r.map_err(CoreError::from)?)
        })?;
        self.last
            .store(py, PyPlanResult::from_search(py, result, goal)?)
    }

    /// Deprecated (use the `PlanResult` that `plan` returns): the last result as a dict, or
    /// None before the first call.
    #[getter]
    fn last_result<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.last.dict(py)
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
