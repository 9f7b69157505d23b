use crate::error::KinematicsError;

/// Velocity, wheel-speed and acceleration limits of a vehicle (SI units).
///
/// Infinite values switch a limit off. [`crate::SkidSteer::saturate`] enforces them while
/// keeping the commanded curvature `ω_z / v_x` wherever that is possible.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lowest forward speed (m/s), `≤ 0`; negative values allow reversing.
    pub v_min: f64,
    /// Highest forward speed (m/s), `≥ 0`.
    pub v_max: f64,
    /// Largest yaw rate magnitude (rad/s).
    pub omega_max: f64,
    /// Largest wheel angular speed magnitude (rad/s).
    pub wheel_omega_max: f64,
    /// Largest forward acceleration magnitude (m/s²).
    pub accel_max: f64,
    /// Largest yaw acceleration magnitude (rad/s²).
    pub alpha_max: f64,
}

impl Default for Limits {
    /// No limits at all.
    fn default() -> Self {
        Self {
            v_min: f64::NEG_INFINITY,
            v_max: f64::INFINITY,
            omega_max: f64::INFINITY,
            wheel_omega_max: f64::INFINITY,
            accel_max: f64::INFINITY,
            alpha_max: f64::INFINITY,
        }
    }
}

impl Limits {
    /// Checks signs and NaNs.
    pub fn validate(&self) -> Result<(), KinematicsError> {
        let bad = |name: &'static str, reason: String| {
            Err(KinematicsError::InvalidParameter { name, reason })
        };
        if self.v_min.is_nan() || self.v_min > 0.0 {
            return bad("v_min", format!("must be <= 0, got {}", self.v_min));
        }
        for (name, v) in [
            ("v_max", self.v_max),
            ("omega_max", self.omega_max),
            ("wheel_omega_max", self.wheel_omega_max),
            ("accel_max", self.accel_max),
            ("alpha_max", self.alpha_max),
        ] {
            if v.is_nan() || v < 0.0 {
                return bad(name, format!("must be >= 0, got {v}"));
            }
        }
        Ok(())
    }
}
