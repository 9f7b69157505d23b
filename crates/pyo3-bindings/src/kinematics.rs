//! Bindings of `octopath-kinematics`: `SkidSteer`, `IcrFit`, `OdometryEKF`.

use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use octopath_kinematics::{fit_icr, EkfConfig, Icr, IcrFit, Limits, OdometryEkf, Pose2, SkidSteer};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::arrays::{broadcast_shape, check_finite, check_shape, f64_array, into_numpy};
use crate::errors::CoreError;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySkidSteer>()?;
    m.add_class::<PyIcrFit>()?;
    m.add_class::<PyOdometryEkf>()?;
    Ok(())
}

/// Applies `f` elementwise over two broadcast arrays; the result has shape `(..., W)`.
fn map_pair<'py, const W: usize>(
    a: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
    names: (&str, &str),
    f: impl Fn(f64, f64) -> [f64; W] + Send + Sync,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let py = a.py();
    let (a, b) = (f64_array(a, names.0)?, f64_array(b, names.1)?);
    let (va, vb) = (a.as_array(), b.as_array());
    check_finite(&va, names.0)?;
    check_finite(&vb, names.1)?;
    let shape = broadcast_shape(va.shape(), vb.shape(), names)?;
    let bad = || PyValueError::new_err("internal broadcast error");
    let (ba, bb) = (
        va.broadcast(shape.clone()).ok_or_else(bad)?,
        vb.broadcast(shape.clone()).ok_or_else(bad)?,
    );
    let data = py.detach(|| {
        let mut out = Vec::with_capacity(ba.len() * W);
        for (&x, &y) in ba.iter().zip(bb.iter()) {
            out.extend_from_slice(&f(x, y));
        }
        out
    });
    let mut out_shape = shape;
    out_shape.push(W);
    into_numpy(py, data, out_shape)
}

/// Reads an (N, 2) float64 array as pairs.
fn pairs(array: &PyReadonlyArrayDyn<'_, f64>, name: &str) -> PyResult<Vec<(f64, f64)>> {
    let view = array.as_array();
    check_shape(&view, name, &[None, Some(2)])?;
    check_finite(&view, name)?;
    Ok(view.rows().into_iter().map(|r| (r[0], r[1])).collect())
}

fn pose(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Pose2> {
    let a = f64_array(obj, name)?;
    let v = a.as_array();
    check_shape(&v, name, &[Some(3)])?;
    check_finite(&v, name)?;
    Ok(Pose2::new(v[0], v[1], v[2]))
}

fn pair(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(f64, f64)> {
    let a = f64_array(obj, name)?;
    let v = a.as_array();
    check_shape(&v, name, &[Some(2)])?;
    check_finite(&v, name)?;
    Ok((v[0], v[1]))
}

fn flat(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let a = f64_array(obj, name)?;
    let v = a.as_array();
    check_shape(&v, name, &[None])?;
    check_finite(&v, name)?;
    Ok(v.iter().copied().collect())
}

/// A skid-steer robot with the ICR kinematic model of the paper (§3.3).
///
/// Give the symmetric model's `y_icr0` (m), or the expansion factor `chi`
/// (`y_icr0 = chi * track / 2`), or the general ICR geometry `x_icr`, `y_icr_l`, `y_icr_r`;
/// with none of them the robot is an ideal differential drive (`chi = 1`). Limits are in m/s,
/// rad/s, m/s² and rad/s²; infinite means unlimited.
#[pyclass(
    name = "SkidSteer",
    module = "octopath",
    frozen,
    eq,
    skip_from_py_object
)]
#[derive(Clone, PartialEq)]
pub struct PySkidSteer {
    pub inner: SkidSteer,
}

#[pymethods]
impl PySkidSteer {
    #[new]
    #[pyo3(signature = (wheel_radius, track, y_icr0 = None, *, chi = None, x_icr = 0.0,
        y_icr_l = None, y_icr_r = None, v_min = f64::NEG_INFINITY, v_max = f64::INFINITY,
        omega_max = f64::INFINITY, wheel_omega_max = f64::INFINITY,
        accel_max = f64::INFINITY, alpha_max = f64::INFINITY))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        wheel_radius: f64,
        track: f64,
        y_icr0: Option<f64>,
        chi: Option<f64>,
        x_icr: f64,
        y_icr_l: Option<f64>,
        y_icr_r: Option<f64>,
        v_min: f64,
        v_max: f64,
        omega_max: f64,
        wheel_omega_max: f64,
        accel_max: f64,
        alpha_max: f64,
    ) -> PyResult<Self> {
        let icr = match (y_icr0, chi, y_icr_l, y_icr_r) {
            (Some(y0), None, None, None) => Icr::symmetric(y0),
            (None, Some(c), None, None) => Icr::symmetric(0.5 * c * track),
            (None, None, None, None) => Icr::symmetric(0.5 * track),
            (None, None, Some(l), Some(r)) => Icr::new(x_icr, l, r),
            _ => {
                return Err(PyValueError::new_err(
                    "give one of `y_icr0`, `chi`, or both `y_icr_l` and `y_icr_r`",
                ))
            }
        }
        .map_err(CoreError::from)?;
        if x_icr != 0.0 && y_icr_l.is_none() {
            return Err(PyValueError::new_err(
                "`x_icr` needs `y_icr_l` and `y_icr_r`",
            ));
        }
        let limits = Limits {
            v_min,
            v_max,
            omega_max,
            wheel_omega_max,
            accel_max,
            alpha_max,
        };
        let inner = SkidSteer::new(wheel_radius, track, icr, limits).map_err(CoreError::from)?;
        Ok(Self { inner })
    }

    /// The paper's robot: an AgileX Scout 2.0 (track 0.583 m, wheel radius 0.165 m) with the
    /// default expansion factor.
    #[staticmethod]
    fn scout2() -> Self {
        Self {
            inner: SkidSteer::scout2(),
        }
    }

    /// Wheel radius (m).
    #[getter]
    fn wheel_radius(&self) -> f64 {
        self.inner.wheel_radius()
    }
    /// Distance between the left and right wheels (m).
    #[getter]
    fn track(&self) -> f64 {
        self.inner.track()
    }
    /// Lateral ICR offset of the symmetric model (m).
    #[getter]
    fn y_icr0(&self) -> f64 {
        self.inner.y_icr0()
    }
    /// Longitudinal ICR offset (m).
    #[getter]
    fn x_icr(&self) -> f64 {
        self.inner.icr().x
    }
    /// Lateral position of the left wheels' ICR (m).
    #[getter]
    fn y_icr_l(&self) -> f64 {
        self.inner.icr().y_left
    }
    /// Lateral position of the right wheels' ICR (m).
    #[getter]
    fn y_icr_r(&self) -> f64 {
        self.inner.icr().y_right
    }
    /// ICR expansion factor `(y_icr_l − y_icr_r) / track` (≥ 1).
    #[getter]
    fn chi(&self) -> f64 {
        self.inner.expansion_factor()
    }
    /// Lowest forward speed (m/s; negative allows reverse).
    #[getter]
    fn v_min(&self) -> f64 {
        self.inner.limits().v_min
    }
    /// Highest forward speed (m/s).
    #[getter]
    fn v_max(&self) -> f64 {
        self.inner.limits().v_max
    }
    /// Highest yaw rate (rad/s).
    #[getter]
    fn omega_max(&self) -> f64 {
        self.inner.limits().omega_max
    }
    /// Highest wheel angular speed (rad/s).
    #[getter]
    fn wheel_omega_max(&self) -> f64 {
        self.inner.limits().wheel_omega_max
    }
    /// Largest acceleration (m/s²).
    #[getter]
    fn accel_max(&self) -> f64 {
        self.inner.limits().accel_max
    }
    /// Largest angular acceleration (rad/s²).
    #[getter]
    fn alpha_max(&self) -> f64 {
        self.inner.limits().alpha_max
    }

    /// Body velocities `(v_x, v_y, ω_z)` from wheel angular speeds, shape `(..., 3)`.
    fn body_velocity<'py>(
        &self,
        omega_l: &Bound<'py, PyAny>,
        omega_r: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let robot = self.inner;
        map_pair(omega_l, omega_r, ("omega_l", "omega_r"), move |l, r| {
            let t = robot.body_twist(l, r);
            [t.v_x, t.v_y, t.omega_z]
        })
    }

    /// Wheel angular speeds `(ω_l, ω_r)` for controls `(v_x, ω_z)`, shape `(..., 2)`.
    fn wheel_speeds<'py>(
        &self,
        v_x: &Bound<'py, PyAny>,
        omega_z: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let robot = self.inner;
        map_pair(v_x, omega_z, ("v_x", "omega_z"), move |v, w| {
            let (l, r) = robot.wheel_speeds(v, w);
            [l, r]
        })
    }

    /// Controls scaled into the velocity and wheel-speed limits, curvature kept; `(..., 2)`.
    fn saturate<'py>(
        &self,
        v_x: &Bound<'py, PyAny>,
        omega_z: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let robot = self.inner;
        map_pair(v_x, omega_z, ("v_x", "omega_z"), move |v, w| {
            let (v, w) = robot.saturate(v, w);
            [v, w]
        })
    }

    /// A control sequence `(T, 2)` saturated step by step, acceleration limits included.
    #[pyo3(signature = (controls, dt, initial = None))]
    fn saturate_sequence<'py>(
        &self,
        py: Python<'py>,
        controls: &Bound<'py, PyAny>,
        dt: f64,
        initial: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let controls = pairs(&f64_array(controls, "controls")?, "controls")?;
        let initial = initial
            .map(|i| pair(i, "initial"))
            .transpose()?
            .unwrap_or((0.0, 0.0));
        let robot = self.inner;
        let out = py
            .detach(|| robot.saturate_sequence(controls, initial, dt))
            .map_err(CoreError::from)?;
        let n = out.len();
        into_numpy(py, out.into_flattened(), vec![n, 2])
    }

    /// Exact integration of controls `(T, 2)` of `(v_x, ω_z)`, each held `dt` seconds, from
    /// `state0 = (x, y, θ)`; returns the `(T + 1, 3)` poses, `state0` first. With `saturate`,
    /// the controls first go through `saturate_sequence` starting from rest.
    #[pyo3(signature = (state0, controls, dt, saturate = false))]
    fn rollout<'py>(
        &self,
        py: Python<'py>,
        state0: &Bound<'py, PyAny>,
        controls: &Bound<'py, PyAny>,
        dt: f64,
        saturate: bool,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let start = pose(state0, "state0")?;
        let mut controls = pairs(&f64_array(controls, "controls")?, "controls")?;
        let robot = self.inner;
        let out = py
            .detach(|| {
                if saturate {
                    controls = robot
                        .saturate_sequence(controls.iter().copied(), (0.0, 0.0), dt)?
                        .into_iter()
                        .map(|c| (c[0], c[1]))
                        .collect();
                }
                robot.rollout(start, controls, dt)
            })
            .map_err(CoreError::from)?;
        let n = out.len();
        into_numpy(py, out.into_flattened(), vec![n, 3])
    }

    /// Least-squares fit of `y_ICR0` (and the wheel radius, when `v_x` is given) from logged
    /// wheel speeds (rad/s) and yaw rates (rad/s), using this robot's radius and track.
    #[pyo3(signature = (omega_l, omega_r, yaw_rate, v_x = None))]
    fn fit_icr(
        &self,
        omega_l: &Bound<'_, PyAny>,
        omega_r: &Bound<'_, PyAny>,
        yaw_rate: &Bound<'_, PyAny>,
        v_x: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyIcrFit> {
        let (l, r, w) = (
            flat(omega_l, "omega_l")?,
            flat(omega_r, "omega_r")?,
            flat(yaw_rate, "yaw_rate")?,
        );
        let v = v_x.map(|v| flat(v, "v_x")).transpose()?;
        let fit = fit_icr(
            self.inner.wheel_radius(),
            self.inner.track(),
            &l,
            &r,
            &w,
            v.as_deref(),
        )
        .map_err(CoreError::from)?;
        Ok(PyIcrFit { inner: fit })
    }

    fn __repr__(&self) -> String {
        let r = &self.inner;
        format!(
            "SkidSteer(wheel_radius={}, track={}, y_icr0={:.6}, chi={:.4})",
            r.wheel_radius(),
            r.track(),
            r.y_icr0(),
            r.expansion_factor()
        )
    }
}

/// The result of `SkidSteer.fit_icr`.
#[pyclass(name = "IcrFit", module = "octopath", frozen)]
pub struct PyIcrFit {
    inner: IcrFit,
}

#[pymethods]
impl PyIcrFit {
    /// The fitted lateral ICR offset (m).
    #[getter]
    fn y_icr0(&self) -> f64 {
        self.inner.y_icr0
    }
    /// The fitted expansion factor.
    #[getter]
    fn chi(&self) -> f64 {
        self.inner.chi
    }
    /// The fitted (or given) wheel radius (m).
    #[getter]
    fn wheel_radius(&self) -> f64 {
        self.inner.wheel_radius
    }
    /// RMS yaw-rate residual of the fit (rad/s).
    #[getter]
    fn rms_yaw_rate(&self) -> f64 {
        self.inner.rms_yaw_rate
    }
    /// Samples used.
    #[getter]
    fn samples(&self) -> usize {
        self.inner.samples
    }
    fn __repr__(&self) -> String {
        let f = &self.inner;
        format!(
            "IcrFit(y_icr0={:.6}, chi={:.4}, wheel_radius={:.6}, rms_yaw_rate={:.4e}, samples={})",
            f.y_icr0, f.chi, f.wheel_radius, f.rms_yaw_rate, f.samples
        )
    }
}

/// EKF over `(x, y, θ, v, ω)` fusing wheel odometry with a gyro's yaw rate.
#[pyclass(name = "OdometryEKF", module = "octopath")]
pub struct PyOdometryEkf {
    inner: OdometryEkf,
}

#[pymethods]
impl PyOdometryEkf {
    #[new]
    #[pyo3(signature = (robot, *, sigma_wheel = 0.5, sigma_gyro = 0.01, gyro_bias = 0.0,
        sigma_accel = 1.0, sigma_alpha = 1.0, start = None))]
    fn new(
        robot: &PySkidSteer,
        sigma_wheel: f64,
        sigma_gyro: f64,
        gyro_bias: f64,
        sigma_accel: f64,
        sigma_alpha: f64,
        start: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let start = start
            .map(|s| pose(s, "start"))
            .transpose()?
            .unwrap_or_default();
        let config = EkfConfig {
            sigma_wheel,
            sigma_gyro,
            gyro_bias,
            sigma_accel,
            sigma_alpha,
        };
        let inner = OdometryEkf::new(robot.inner, config, start).map_err(CoreError::from)?;
        Ok(Self { inner })
    }

    /// The state `[x, y, θ, v, ω]`.
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        into_numpy(py, self.inner.state().to_vec(), vec![5])
    }

    /// The 5 × 5 state covariance.
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        into_numpy(
            py,
            self.inner.covariance().as_flattened().to_vec(),
            vec![5, 5],
        )
    }

    /// Propagates the state by `dt` seconds.
    fn predict(&mut self, dt: f64) -> PyResult<()> {
        Ok(self.inner.predict(dt).map_err(CoreError::from)?)
    }

    /// Fuses a wheel-encoder reading (rad/s).
    fn update_wheels(&mut self, omega_l: f64, omega_r: f64) -> PyResult<()> {
        Ok(self
            .inner
            .update_wheels(omega_l, omega_r)
            .map_err(CoreError::from)?)
    }

    /// Fuses a gyro reading (rad/s).
    fn update_gyro(&mut self, yaw_rate: f64) -> PyResult<()> {
        Ok(self.inner.update_gyro(yaw_rate).map_err(CoreError::from)?)
    }

    /// Runs predict / wheel update / gyro update over a whole log; returns the `(T, 5)` states.
    #[pyo3(signature = (wheel_speeds, yaw_rates, dt))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        wheel_speeds: &Bound<'py, PyAny>,
        yaw_rates: Option<&Bound<'py, PyAny>>,
        dt: f64,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let wheels: Vec<[f64; 2]> =
            pairs(&f64_array(wheel_speeds, "wheel_speeds")?, "wheel_speeds")?
                .into_iter()
                .map(|(l, r)| [l, r])
                .collect();
        let gyro = yaw_rates.map(|g| flat(g, "yaw_rates")).transpose()?;
        let ekf = &mut self.inner;
        let out = py
            .detach(|| ekf.run(&wheels, gyro.as_deref(), dt))
            .map_err(CoreError::from)?;
        let n = out.len();
        into_numpy(py, out.into_flattened(), vec![n, 5])
    }

    fn __repr__(&self) -> String {
        let s = self.inner.state();
        format!(
            "OdometryEKF(x={:.3}, y={:.3}, theta={:.3}, v={:.3}, omega={:.3})",
            s[0], s[1], s[2], s[3], s[4]
        )
    }
}
