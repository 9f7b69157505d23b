//! Arguments the planner classes share: poses, pose arrays, the footprint, durations and the
//! configuration errors named after the Python keywords.

use std::time::Duration;

use numpy::PyArrayDyn;
use octopath_planner::{Footprint, PlannerError};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::arrays::{check_finite, check_shape, f64_array, into_numpy, vector};
use crate::errors::CoreError;

/// A pose `(x, y, θ)`.
pub(crate) fn pose3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; 3]> {
    vector::<3>(obj, name)
}

/// An `(N, W)` float64 array (a single `(W,)` row counts as `N = 1`) as rows.
pub(crate) fn rows<const W: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[f64; W]>> {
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

/// Poses as an `(N, 3)` array that owns their memory.
pub(crate) fn poses_array<'py>(
    py: Python<'py>,
    poses: Vec<[f64; 3]>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let n = poses.len();
    into_numpy(py, poses.into_flattened(), vec![n, 3])
}

/// `footprint=(length, width)` and `center_offset` (a float along x, or `(x, y)`).
pub(crate) fn footprint(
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

/// A configuration error, its field renamed to the Python keyword (`costs.reverse` →
/// `reverse_cost`, ...), mapped like every planner error.
pub(crate) fn config_error(e: PlannerError) -> PyErr {
    let e = match e {
        PlannerError::InvalidParameter { name, reason } => PlannerError::InvalidParameter {
            name: match name {
                "costs.reverse" => "reverse_cost",
                "costs.direction_switch" => "direction_switch_cost",
                "costs.steering" => "steering_cost",
                "costs.steering_change" => "steering_change_cost",
                "costs.turn_in_place" => "turn_in_place_cost",
                "footprint.length" | "footprint.width" => "footprint",
                other => other,
            },
            reason,
        },
        PlannerError::NonFinite {
            name: "footprint.center_offset",
            index,
        } => PlannerError::NonFinite {
            name: "center_offset",
            index,
        },
        e => e,
    };
    CoreError::from(e).into()
}

/// `seconds` as a duration (`>= 0`; too large is unlimited).
pub(crate) fn duration(seconds: f64, name: &str) -> PyResult<Duration> {
    if seconds.is_nan() || seconds < 0.0 {
        return Err(PyValueError::new_err(format!(
            "`{name}` must be >= 0 seconds, got {seconds}"
        )));
    }
    Ok(Duration::try_from_secs_f64(seconds).unwrap_or(Duration::MAX))
}
