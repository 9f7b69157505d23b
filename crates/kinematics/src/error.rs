use thiserror::Error;

/// Errors of the kinematics crate: every one names the offending quantity.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum KinematicsError {
    /// A parameter is out of its valid range (for example a non-positive wheel radius).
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
    /// Inputs whose lengths must agree do not.
    #[error("length mismatch: `{a}` has {len_a} values, `{b}` has {len_b}")]
    LengthMismatch {
        /// First input's name.
        a: &'static str,
        /// First input's length.
        len_a: usize,
        /// Second input's name.
        b: &'static str,
        /// Second input's length.
        len_b: usize,
    },
    /// A fit had too little or degenerate data (for example the robot never turned).
    #[error("cannot fit: {0}")]
    Degenerate(String),
}

/// Returns an error naming the first non-finite value of `values`.
pub(crate) fn check_finite(name: &'static str, values: &[f64]) -> Result<(), KinematicsError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(KinematicsError::NonFinite { name, index }),
        None => Ok(()),
    }
}

/// Returns an error unless `value` is finite and strictly positive.
pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<(), KinematicsError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(KinematicsError::InvalidParameter {
            name,
            reason: format!("must be finite and > 0, got {value}"),
        })
    }
}
