//! `CollisionChecker`: the one checker every planner and the evaluation share.

use numpy::PyArrayDyn;
use octopath_planner::{CollisionChecker, CollisionConfig};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyFloat;

use super::args::{config_error, footprint, pose3, rows};
use super::grid::{check_threshold, GridInput};
use crate::arrays::{check_finite, f64_array, into_numpy};
use crate::errors::deprecated;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCollisionChecker>()?;
    Ok(())
}

/// Most interpolated poses one `CollisionChecker.check_path` call may test (2²⁶, seconds).
const MAX_PATH_CHECKS: f64 = 67_108_864.0;

/// The one collision checker every planner and the evaluation share: the footprint rectangle
/// (`footprint = (length, width)` in m, its centre `center_offset` ahead of the rotation centre)
/// grown by `safety_margin` on every side, against the grid's blocked cells (occupied, unknown
/// when `unknown_is_occupied`, the outside when `outside_is_occupied`).
#[pyclass(name = "CollisionChecker", module = "octopath", frozen)]
pub struct PyCollisionChecker {
    pub(crate) inner: CollisionChecker,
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
            let g = view.grid(geometry, threshold)?;
            CollisionChecker::new(g, config).map_err(config_error)
        })?;
        Ok(Self { inner })
    }

    /// Whether each pose of `poses` (`(N, 3)` or one `(3,)`, `(x, y, θ)` of the rotation
    /// centre) is collision-free; shape `(N,)` (or `()` for one pose).
    fn is_free<'py>(
        &self,
        py: Python<'py>,
        poses: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
        self.free_mask(py, poses, true)
    }

    /// Whether each pose of `poses` collides (the negation of `is_free`, as the core's
    /// `collides`); shape `(N,)` (or `()` for one pose).
    fn collides<'py>(
        &self,
        py: Python<'py>,
        poses: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
        self.free_mask(py, poses, false)
    }

    /// Deprecated alias of `is_free` (True where a pose is free); use `is_free` or
    /// `collides`.
    fn check<'py>(
        &self,
        py: Python<'py>,
        poses: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
        deprecated(
            py,
            c"CollisionChecker.check is deprecated: use is_free (True where free) or collides",
        )?;
        self.free_mask(py, poses, true)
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

impl PyCollisionChecker {
    /// Per pose: whether it is free (`free`) or whether it collides (`!free`).
    fn free_mask<'py>(
        &self,
        py: Python<'py>,
        poses: &Bound<'py, PyAny>,
        free: bool,
    ) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
        let one = f64_array(poses, "poses")?.as_array().ndim() == 1;
        let p = rows::<3>(poses, "poses")?;
        let ch = &self.inner;
        let out: Vec<bool> = py.detach(|| {
            p.iter()
                .map(|q| ch.collides(q[0], q[1], q[2]) != free)
                .collect()
        });
        let shape = if one { vec![] } else { vec![out.len()] };
        into_numpy(py, out, shape)
    }
}
