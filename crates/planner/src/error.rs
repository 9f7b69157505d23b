use thiserror::Error;

/// Errors of the planner crate for invalid inputs; every one names the offending quantity so
/// that the bindings can turn it into a `ValueError` that says which argument was wrong.
///
/// A search that runs but finds nothing is *not* an error: it returns a
/// [`crate::NoPathReason`] instead.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlannerError {
    /// A parameter is out of its valid range (for example a non-positive resolution).
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// The parameter's name as the user wrote it.
        name: &'static str,
        /// Why it was rejected.
        reason: String,
    },
    /// An input value is NaN or infinite.
    #[error("`{name}` has a non-finite value at index {index}")]
    NonFinite {
        /// The input's name.
        name: &'static str,
        /// Flat index of the first bad value.
        index: usize,
    },
    /// An array does not have the length its stated shape implies.
    #[error("`{name}` has {got} values but its shape needs {expected}")]
    ShapeMismatch {
        /// The input's name.
        name: &'static str,
        /// Values the shape needs.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A pose that must lie on the grid (start, goal) lies outside it.
    #[error("`{name}` ({x}, {y}) lies outside the grid")]
    OutsideGrid {
        /// Which pose ("start" or "goal").
        name: &'static str,
        /// Its x (m).
        x: f64,
        /// Its y (m).
        y: f64,
    },
    /// A pose that must be free (start, goal) collides with the grid.
    #[error("`{name}` ({x}, {y}, {theta}) is in collision")]
    InCollision {
        /// Which pose ("start" or "goal").
        name: &'static str,
        /// Its x (m).
        x: f64,
        /// Its y (m).
        y: f64,
        /// Its heading (rad).
        theta: f64,
    },
}

/// Returns an error naming the first non-finite value of `values`.
pub(crate) fn check_finite(name: &'static str, values: &[f64]) -> Result<(), PlannerError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(PlannerError::NonFinite { name, index }),
        None => Ok(()),
    }
}

/// Returns an error unless `value` is finite and strictly positive.
pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<(), PlannerError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(PlannerError::InvalidParameter {
            name,
            reason: format!("must be finite and > 0, got {value}"),
        })
    }
}

/// Returns an error unless `value` is finite and `>= 0`.
pub(crate) fn check_non_negative(name: &'static str, value: f64) -> Result<(), PlannerError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(PlannerError::InvalidParameter {
            name,
            reason: format!("must be finite and >= 0, got {value}"),
        })
    }
}
