//! The shortest-path curve families: `ReedsShepp` and `Dubins`.

use numpy::PyArrayDyn;
use octopath_planner::{CurvePath, Dubins, PlannerError, ReedsShepp};
use pyo3::prelude::*;

use super::args::{pose3, poses_array, rows};
use crate::arrays::{broadcast_shape, into_numpy};
use crate::errors::CoreError;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyReedsShepp>()?;
    m.add_class::<PyDubins>()?;
    Ok(())
}

/// A curve query's error naming the Python argument (`q1`) rather than the core's (`goal`).
fn curve_error(e: PlannerError) -> PyErr {
    let e = match e {
        PlannerError::InvalidParameter {
            name: "goal",
            reason,
        } => PlannerError::InvalidParameter { name: "q1", reason },
        e => e,
    };
    CoreError::from(e).into()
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
                    inner: <$core>::new(radius).map_err(CoreError::from)?,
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
