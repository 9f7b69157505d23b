//! Exact integration of a constant body twist (paper eq. `eq:robot_vel`).
//!
//! With a constant twist `(v_x, v_y, ω_z)` over a step `dt` the heading turns by `Δ = ω_z dt`
//! and the body moves along a circular arc. Integrating `eq:robot_vel` in closed form gives
//!
//! ```text
//! Δx = dt · sinc(Δ/2) · (v_x cos θ_m − v_y sin θ_m)
//! Δy = dt · sinc(Δ/2) · (v_x sin θ_m + v_y cos θ_m),   θ_m = θ + Δ/2,  sinc(h) = sin(h)/h
//! ```
//!
//! which is the chord of the arc; `sinc` is evaluated by its Taylor series near zero, so the
//! straight-line limit (`ω_z → 0`) is exact and smooth.

use crate::icr::BodyTwist;

/// A planar pose in the world frame: position (m) and yaw (rad, counter-clockwise from +x).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose2 {
    /// World x (m).
    pub x: f64,
    /// World y (m).
    pub y: f64,
    /// Yaw θ (rad); integration keeps it continuous (not wrapped).
    pub theta: f64,
}

impl Pose2 {
    /// A pose from its three coordinates.
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }
}

/// `sin(h)/h`, accurate near zero.
#[inline]
pub fn sinc(h: f64) -> f64 {
    if h.abs() < 1e-4 {
        let h2 = h * h;
        1.0 - h2 / 6.0 * (1.0 - h2 / 20.0)
    } else {
        h.sin() / h
    }
}

/// The pose after moving with a constant body `twist` for `dt` seconds from `pose`.
#[inline]
pub fn integrate_twist(pose: Pose2, twist: BodyTwist, dt: f64) -> Pose2 {
    let delta = twist.omega_z * dt;
    let half = 0.5 * delta;
    let theta_m = pose.theta + half;
    let (s, c) = theta_m.sin_cos();
    let k = dt * sinc(half);
    Pose2 {
        x: pose.x + k * (twist.v_x * c - twist.v_y * s),
        y: pose.y + k * (twist.v_x * s + twist.v_y * c),
        theta: pose.theta + delta,
    }
}

/// Wraps an angle to `(−π, π]`.
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let r = a - t * (a / t).round();
    if r <= -std::f64::consts::PI {
        r + t
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    fn twist(v_x: f64, v_y: f64, omega_z: f64) -> BodyTwist {
        BodyTwist { v_x, v_y, omega_z }
    }

    #[test]
    fn straight_line() {
        let p = integrate_twist(Pose2::new(1.0, 2.0, PI / 6.0), twist(2.0, 0.0, 0.0), 3.0);
        assert_relative_eq!(p.x, 1.0 + 6.0 * (PI / 6.0).cos(), epsilon = 1e-12);
        assert_relative_eq!(p.y, 2.0 + 6.0 * (PI / 6.0).sin(), epsilon = 1e-12);
        assert_relative_eq!(p.theta, PI / 6.0);
    }

    #[test]
    fn pure_rotation_stays_in_place() {
        let p = integrate_twist(Pose2::new(0.5, -0.5, 0.1), twist(0.0, 0.0, 0.8), 2.0);
        assert_relative_eq!(p.x, 0.5, epsilon = 1e-15);
        assert_relative_eq!(p.y, -0.5, epsilon = 1e-15);
        assert_relative_eq!(p.theta, 1.7, epsilon = 1e-15);
    }

    #[test]
    fn arc_lands_on_its_circle() {
        // Radius R = v/ω, centre at (0, R) for a start at the origin facing +x.
        let (v, w, dt) = (1.2, 0.4, 1.7);
        let p = integrate_twist(Pose2::default(), twist(v, 0.0, w), dt);
        let r = v / w;
        assert_relative_eq!(p.x, r * (w * dt).sin(), epsilon = 1e-12);
        assert_relative_eq!(p.y, r * (1.0 - (w * dt).cos()), epsilon = 1e-12);
    }

    #[test]
    fn tiny_turn_rates_are_continuous() {
        let a = integrate_twist(Pose2::default(), twist(1.0, 0.3, 1e-9), 1.0);
        let b = integrate_twist(Pose2::default(), twist(1.0, 0.3, 0.0), 1.0);
        assert_relative_eq!(a.x, b.x, epsilon = 1e-9);
        assert_relative_eq!(a.y, b.y, epsilon = 1e-9);
        for h in [0.99e-4, 1.01e-4] {
            assert_relative_eq!(sinc(h), h.sin() / h, epsilon = 1e-15);
        }
    }

    #[test]
    fn wraps() {
        assert_relative_eq!(wrap_angle(3.0 * PI), PI, epsilon = 1e-12);
        assert_relative_eq!(wrap_angle(-PI), PI, epsilon = 1e-12);
        assert_relative_eq!(wrap_angle(0.5), 0.5);
    }
}
