//! Path utilities: `smooth_path` and `time_parameterise`.

use numpy::PyArrayDyn;
use octopath_planner::directions::infer_directions;
use octopath_planner::smooth::{smooth_path, SmoothConfig};
use octopath_planner::timing::{time_parameterise, VelocityLimits};
use octopath_planner::PlannerError;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use super::args::{poses_array, rows};
use super::checker::PyCollisionChecker;
use crate::arrays::{check_finite, check_shape, f64_array};
use crate::errors::CoreError;
use crate::kinematics::PySkidSteer;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(py_smooth_path, m)?)?;
    m.add_function(wrap_pyfunction!(py_time_parameterise, m)?)?;
    Ok(())
}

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
        .map_err(CoreError::from)?;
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
                CoreError::from(PlannerError::InvalidParameter {
                    name,
                    reason: format!(
                        "{reason} (give `v_max` / `v_reverse` or a robot with finite speed \
                         limits)"
                    ),
                })
            }
            e => CoreError::from(e),
        })?;
    poses_array(py, out)
}

/// `directions` as given (1, −1, 0 per pose), or read off the poses.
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
