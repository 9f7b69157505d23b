use thiserror::Error;

/// Errors of the simulator. Every variant names what was wrong so that a caller (or the Python
/// binding, which maps them to `ValueError`) can report it before anything is simulated.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// A parameter is out of its valid range (negative size, impossible density, ...).
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// The parameter's name as the user wrote it.
        name: &'static str,
        /// Why it was rejected.
        reason: String,
    },
    /// A scene family name that the simulator does not know.
    #[error("unknown scene family {0:?} (expected one of: streets, indoor, outdoor)")]
    UnknownFamily(String),
    /// A route shape name that the simulator does not know.
    #[error("unknown route shape {0:?} (expected one of: default, straight, s-curve, circle, loop, city, highway)")]
    UnknownRouteShape(String),
    /// A route shape that the chosen family cannot build.
    #[error(
        "route shape `{shape}` is not available for family `{family}` (available: {available})"
    )]
    ShapeNotInFamily {
        /// The family.
        family: &'static str,
        /// The requested shape.
        shape: &'static str,
        /// The shapes the family offers.
        available: &'static str,
    },
    /// Scene generation could not place what was asked within its attempt budget.
    #[error("scene generation failed: {0}")]
    Generation(String),
    /// A call that the episode's mode does not allow (e.g. an outside control in record mode).
    #[error("wrong mode: {0}")]
    WrongMode(String),
    /// An input value is NaN or infinite.
    #[error("`{0}` must be finite")]
    NonFinite(&'static str),
    /// An error from the kinematics crate (robot model or EKF parameters).
    #[error(transparent)]
    Kinematics(#[from] octopath_kinematics::KinematicsError),
}

/// Returns an error unless `value` is finite and strictly positive.
pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<(), SimError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SimError::InvalidParameter {
            name,
            reason: format!("must be finite and > 0, got {value}"),
        })
    }
}

/// Returns an error unless `value` is finite and within `[lo, hi]`.
pub(crate) fn check_range(
    name: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
) -> Result<(), SimError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(SimError::InvalidParameter {
            name,
            reason: format!("must be finite and within [{lo}, {hi}], got {value}"),
        })
    }
}
