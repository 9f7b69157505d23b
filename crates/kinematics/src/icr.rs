use nalgebra::Matrix3x2;

use crate::error::KinematicsError;

/// A body twist in the robot frame: forward speed, lateral speed (m/s) and yaw rate (rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BodyTwist {
    /// Forward speed `v_x` (m/s).
    pub v_x: f64,
    /// Lateral speed `v_y` (m/s); non-zero only when the ICRs sit off the y-axis.
    pub v_y: f64,
    /// Yaw rate `ω_z` (rad/s), counter-clockwise positive.
    pub omega_z: f64,
}

/// The instantaneous centres of rotation of a skid-steer base, in the body frame (m).
///
/// The left-side, right-side and body ICRs lie on one line parallel to the x-axis, at
/// `x = x_ICR` (paper eq. `eq:icr_1`); `y_left` and `y_right` are the side ICRs' y coordinates
/// (eq. `eq:icr_1`–`eq:icr_4`). For a real skid-steer base `y_left − y_right` exceeds the track
/// by the expansion factor χ. The symmetric model has `x_ICR = 0` and
/// `y_left = −y_right = y_ICR0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Icr {
    /// Common x coordinate of the ICRs (m).
    pub x: f64,
    /// y coordinate of the left side's ICR (m), `> y_right`.
    pub y_left: f64,
    /// y coordinate of the right side's ICR (m).
    pub y_right: f64,
}

impl Icr {
    /// General ICR geometry; `y_left` must exceed `y_right`, else `J_ω` is singular.
    pub fn new(x: f64, y_left: f64, y_right: f64) -> Result<Self, KinematicsError> {
        for (name, v) in [("x_icr", x), ("y_icr_l", y_left), ("y_icr_r", y_right)] {
            if !v.is_finite() {
                return Err(KinematicsError::InvalidParameter {
                    name,
                    reason: format!("must be finite, got {v}"),
                });
            }
        }
        if y_left <= y_right {
            return Err(KinematicsError::InvalidParameter {
                name: "y_icr_l",
                reason: format!("must exceed y_icr_r ({y_right}), got {y_left}"),
            });
        }
        Ok(Self { x, y_left, y_right })
    }

    /// Symmetric geometry (`x_ICR = 0`, `y_left = −y_right = y_icr0`), paper eq. `eq:ctrl_signals`.
    pub fn symmetric(y_icr0: f64) -> Result<Self, KinematicsError> {
        crate::error::check_positive("y_icr0", y_icr0)?;
        Ok(Self {
            x: 0.0,
            y_left: y_icr0,
            y_right: -y_icr0,
        })
    }

    /// Whether this geometry is the symmetric one.
    pub fn is_symmetric(&self) -> bool {
        self.x == 0.0 && self.y_left == -self.y_right
    }

    /// The general `J_ω` (3 × 2), mapping rim speeds `(v_l, v_r)` to `(v_x, v_y, ω_z)`.
    pub fn jacobian(&self) -> Matrix3x2<f64> {
        let d = self.y_left - self.y_right;
        Matrix3x2::new(-self.y_right, self.y_left, self.x, -self.x, -1.0, 1.0) / d
    }

    /// Direct kinematics from the sides' rim speeds `v_l = ω_l r`, `v_r = ω_r r` (m/s).
    ///
    /// Written out from `J_ω` rather than as a matrix product so that it vectorises well.
    #[inline]
    pub fn body_twist(&self, v_l: f64, v_r: f64) -> BodyTwist {
        let inv_d = 1.0 / (self.y_left - self.y_right);
        BodyTwist {
            v_x: (self.y_left * v_r - self.y_right * v_l) * inv_d,
            // `+ 0.0` turns the −0.0 of a symmetric model into 0.0.
            v_y: self.x * (v_l - v_r) * inv_d + 0.0,
            omega_z: (v_r - v_l) * inv_d,
        }
    }

    /// Inverse kinematics: the rim speeds `(v_l, v_r)` that give forward speed `v_x` and yaw rate
    /// `omega_z`, from `y_ICRl = (v_x − v_l)/ω_z` and `y_ICRr = (v_x − v_r)/ω_z`.
    #[inline]
    pub fn rim_speeds(&self, v_x: f64, omega_z: f64) -> (f64, f64) {
        (v_x - self.y_left * omega_z, v_x - self.y_right * omega_z)
    }

    /// The lateral speed that the ICR model implies for a yaw rate: `v_y = −x_ICR ω_z`.
    #[inline]
    pub fn lateral_speed(&self, omega_z: f64) -> f64 {
        -self.x * omega_z
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Vector2;

    #[test]
    fn matrix_and_closed_form_agree() {
        let icr = Icr::new(0.05, 0.4, -0.3).unwrap();
        let t = icr.body_twist(0.7, 1.1);
        let m = icr.jacobian() * Vector2::new(0.7, 1.1);
        assert_relative_eq!(t.v_x, m[0], epsilon = 1e-12);
        assert_relative_eq!(t.v_y, m[1], epsilon = 1e-12);
        assert_relative_eq!(t.omega_z, m[2], epsilon = 1e-12);
    }

    #[test]
    fn symmetric_matrix_is_the_papers() {
        let y0 = 0.45;
        let j = Icr::symmetric(y0).unwrap().jacobian();
        let paper = Matrix3x2::new(y0, y0, 0.0, 0.0, -1.0, 1.0) / (2.0 * y0);
        assert_relative_eq!(j, paper, epsilon = 1e-15);
    }

    #[test]
    fn rejects_singular_geometry() {
        assert!(Icr::new(0.0, -0.2, 0.3).is_err());
        assert!(Icr::symmetric(0.0).is_err());
        assert!(Icr::new(f64::NAN, 0.3, -0.3).is_err());
    }
}
