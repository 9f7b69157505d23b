//! `PlanResult`: what one planner call returns.

use std::sync::Mutex;

use numpy::{PyArrayDyn, PyUntypedArrayMethods};
use octopath_planner::local::{LocalFailure, LocalPlan};
use octopath_planner::{NoPathReason, PlanResult, SearchStats};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::args::poses_array;
use crate::arrays::into_numpy;
use crate::errors::deprecated;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPlanResult>()?;
    Ok(())
}

/// The result of one planner call (`HybridAStar.plan` / `plan_local`, `RRTStar.plan`).
///
/// True when a path was found, False otherwise (then `reason` says why and `poses` is None):
/// test it with `if result:`. `poses` are the `(M, 3)` poses `(x, y, θ)` from start to goal,
/// `directions` the `(M,)` int8 driving direction into each pose (1 forward, −1 reverse, 0 on
/// the spot), `length` the path length (m, translations only), `cost` the search cost,
/// `expansions` the nodes expanded (RRT*: iterations) and `elapsed` the call's wall time (s).
/// `plan_local` also fills `points`: the `(horizon, 3)` poses of the time-parameterised plan
/// at `dt, 2 dt, …` (all zeros when none was found).
///
/// For one release a result also stands in for the array `plan` / `plan_local` used to return
/// (`numpy.asarray(result)`, `len`, indexing, `shape`), with a `DeprecationWarning`; a failed
/// `plan` result then raises `ValueError`, as it has no poses.
#[pyclass(name = "PlanResult", module = "octopath", frozen)]
pub struct PyPlanResult {
    found: bool,
    reason: Option<&'static str>,
    message: Option<String>,
    poses: Option<Py<PyArrayDyn<f64>>>,
    directions: Option<Py<PyArrayDyn<i8>>>,
    length: f64,
    cost: f64,
    stats: SearchStats,
    goal: Option<[f64; 3]>,
    points: Option<Py<PyArrayDyn<f64>>>,
}

/// The Python name of a search's no-path reason.
fn reason_name(r: NoPathReason) -> &'static str {
    match r {
        NoPathReason::Disconnected => "disconnected",
        NoPathReason::SearchExhausted => "search_exhausted",
        NoPathReason::ExpansionLimit => "expansion_limit",
        NoPathReason::TimeLimit => "time_limit",
    }
}

impl PyPlanResult {
    /// The result of a search towards `goal`.
    pub fn from_search(py: Python<'_>, result: PlanResult, goal: [f64; 3]) -> PyResult<Self> {
        Ok(match result {
            Ok(plan) => {
                let n = plan.directions.len();
                Self {
                    found: true,
                    reason: None,
                    message: None,
                    poses: Some(poses_array(py, plan.poses)?.unbind()),
                    directions: Some(into_numpy(py, plan.directions, vec![n])?.unbind()),
                    length: plan.length,
                    cost: plan.cost,
                    stats: plan.stats,
                    goal: Some(goal),
                    points: None,
                }
            }
            Err(no) => Self::failed(
                reason_name(no.reason),
                no.reason.to_string(),
                no.stats,
                Some(goal),
                None,
            ),
        })
    }

    /// The result of a local plan (its sampled points always, the plan when found).
    pub fn from_local(py: Python<'_>, local: LocalPlan) -> PyResult<Self> {
        let points = Some(poses_array(py, local.points)?.unbind());
        let mut out = match local.plan {
            Some(plan) => Self::from_search(py, Ok(plan), [0.0; 3])?,
            None => Self::failed(
                "no_path",
                "no plan".to_string(),
                SearchStats::default(),
                None,
                None,
            ),
        };
        out.goal = local.goal;
        out.points = points;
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
            out.reason = Some(reason);
            out.message = Some(message);
        }
        Ok(out)
    }

    fn failed(
        reason: &'static str,
        message: String,
        stats: SearchStats,
        goal: Option<[f64; 3]>,
        points: Option<Py<PyArrayDyn<f64>>>,
    ) -> Self {
        Self {
            found: false,
            reason: Some(reason),
            message: Some(message),
            poses: None,
            directions: None,
            length: 0.0,
            cost: 0.0,
            stats,
            goal,
            points,
        }
    }

    /// The array the old `plan` (poses) or `plan_local` (points) returned, with the warning.
    fn legacy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        deprecated(
            py,
            c"planners return a PlanResult now: use `result.poses` (`result.points` for \
              plan_local) instead of the result as an array",
        )?;
        match self.points.as_ref().or(self.poses.as_ref()) {
            Some(a) => Ok(a.bind(py).clone()),
            None => Err(PyValueError::new_err(format!(
                "no path was found ({}): the PlanResult is falsy and has no poses; test \
                 `if result:` rather than `is None`",
                self.reason.unwrap_or("no_path")
            ))),
        }
    }
}

#[pymethods]
impl PyPlanResult {
    /// Whether a path was found.
    fn __bool__(&self) -> bool {
        self.found
    }

    /// Whether a path was found (as `bool(result)`).
    #[getter]
    fn found(&self) -> bool {
        self.found
    }

    /// The `(M, 3)` poses `(x, y, θ)`, start first, θ continuous; None when none was found.
    #[getter]
    fn poses(&self, py: Python<'_>) -> Option<Py<PyArrayDyn<f64>>> {
        self.poses.as_ref().map(|a| a.clone_ref(py))
    }

    /// Why no path was found (`"disconnected"`, `"search_exhausted"`, `"expansion_limit"`,
    /// `"time_limit"`; `plan_local` also `"route_outside_window"`, `"no_free_goal"`); None
    /// when one was.
    #[getter]
    fn reason(&self) -> Option<&'static str> {
        self.reason
    }

    /// The reason in words; None when a path was found.
    #[getter]
    fn message(&self) -> Option<&str> {
        self.message.as_deref()
    }

    /// The `(M,)` int8 driving direction into each pose: 1 forward, −1 reverse, 0 on the spot
    /// (`directions[0]` repeats `directions[1]`); None when no path was found.
    #[getter]
    fn directions(&self, py: Python<'_>) -> Option<Py<PyArrayDyn<i8>>> {
        self.directions.as_ref().map(|a| a.clone_ref(py))
    }

    /// Path length (m, translations only); 0 when no path was found.
    #[getter]
    fn length(&self) -> f64 {
        self.length
    }

    /// Search cost of the path (metre-equivalents); 0 when no path was found.
    #[getter]
    fn cost(&self) -> f64 {
        self.cost
    }

    /// Nodes expanded (RRT*: iterations).
    #[getter]
    fn expansions(&self) -> usize {
        self.stats.expansions
    }

    /// Nodes created.
    #[getter]
    fn nodes(&self) -> usize {
        self.stats.nodes
    }

    /// Analytic (Reeds-Shepp) shots tried.
    #[getter]
    fn analytic_attempts(&self) -> usize {
        self.stats.analytic_attempts
    }

    /// Whether an analytic shot reached the goal.
    #[getter]
    fn analytic_success(&self) -> bool {
        self.stats.analytic_success
    }

    /// Wall time of the call (s).
    #[getter]
    fn elapsed(&self) -> f64 {
        self.stats.elapsed.as_secs_f64()
    }

    /// Of `elapsed`, the set-up before the first expansion (s).
    #[getter]
    fn setup(&self) -> f64 {
        self.stats.setup.as_secs_f64()
    }

    /// Refinement level of the last search run (0: the configured heading bins).
    #[getter]
    fn refinements(&self) -> usize {
        self.stats.refinements
    }

    /// The goal planned towards `(x, y, θ)` (`plan_local`: the route goal, moved to a free
    /// pose); None when `plan_local` found none.
    #[getter]
    fn goal(&self) -> Option<(f64, f64, f64)> {
        self.goal.map(|g| (g[0], g[1], g[2]))
    }

    /// `plan_local`'s `(horizon, 3)` poses at `dt, 2 dt, …` (zeros when no plan); None for
    /// `plan`.
    #[getter]
    fn points(&self, py: Python<'_>) -> Option<Py<PyArrayDyn<f64>>> {
        self.points.as_ref().map(|a| a.clone_ref(py))
    }

    /// Every field as a dict (the keys the deprecated `plan_ex` / `last_result` had).
    pub(crate) fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("found", self.found)?;
        d.set_item("reason", self.reason)?;
        d.set_item("message", self.message.as_deref())?;
        let directions = match &self.directions {
            Some(a) => a.bind(py).clone(),
            None => into_numpy(py, Vec::<i8>::new(), vec![0])?,
        };
        d.set_item("directions", directions)?;
        d.set_item("length", self.length)?;
        d.set_item("cost", self.cost)?;
        d.set_item("expansions", self.stats.expansions)?;
        d.set_item("nodes", self.stats.nodes)?;
        d.set_item("analytic_attempts", self.stats.analytic_attempts)?;
        d.set_item("analytic_success", self.stats.analytic_success)?;
        d.set_item("elapsed", self.elapsed())?;
        d.set_item("setup", self.setup())?;
        d.set_item("refinements", self.stats.refinements)?;
        d.set_item("goal", self.goal())?;
        d.set_item("poses", self.poses(py))?;
        if let Some(p) = &self.points {
            d.set_item("points", p.clone_ref(py))?;
        }
        Ok(d)
    }

    /// Deprecated: the result as the array `plan` / `plan_local` used to return.
    #[pyo3(signature = (dtype = None, copy = None))]
    fn __array__<'py>(
        &self,
        py: Python<'py>,
        dtype: Option<&Bound<'py, PyAny>>,
        copy: Option<bool>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let a = self.legacy(py)?.into_any();
        let a = match dtype {
            Some(d) => a.call_method1("astype", (d,))?,
            None => a,
        };
        match copy {
            Some(true) => a.call_method0("copy"),
            _ => Ok(a),
        }
    }

    /// Deprecated: the number of poses (points for `plan_local`).
    fn __len__(&self, py: Python<'_>) -> PyResult<usize> {
        Ok(self.legacy(py)?.shape()[0])
    }

    /// Deprecated: indexes the poses (points for `plan_local`).
    fn __getitem__<'py>(
        &self,
        py: Python<'py>,
        index: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.legacy(py)?.get_item(index)
    }

    /// Deprecated: the shape of the poses (points for `plan_local`).
    #[getter]
    fn shape<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.legacy(py)?.getattr("shape")
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        match self.reason {
            None => format!(
                "PlanResult(found=True, poses={}, length={:.3}, cost={:.3}, expansions={})",
                self.poses.as_ref().map_or(0, |a| a.bind(py).len()),
                self.length,
                self.cost,
                self.stats.expansions
            ),
            Some(r) => format!(
                "PlanResult(found=False, reason={r:?}, expansions={})",
                self.stats.expansions
            ),
        }
    }
}

/// The result of a planner's last call, kept for the deprecated `last_result`.
#[derive(Default)]
pub(crate) struct LastResult(Mutex<Option<Py<PyPlanResult>>>);

impl LastResult {
    /// Keeps `result` and returns it as a Python object.
    pub(crate) fn store(&self, py: Python<'_>, result: PyPlanResult) -> PyResult<Py<PyPlanResult>> {
        let obj = Py::new(py, result)?;
        *self.0.lock().unwrap_or_else(|e| e.into_inner()) = Some(obj.clone_ref(py));
        Ok(obj)
    }

    /// The last result as a dict (None before the first call), with a `DeprecationWarning`.
    pub(crate) fn dict<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        deprecated(
            py,
            c"`last_result` is deprecated: use the PlanResult the planning call returned",
        )?;
        let last = self
            .0
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .as_ref()
            .map(|r| r.clone_ref(py));
        last.map(|r| r.get().to_dict(py)).transpose()
    }
}
