//! Kinematics of a skid-steer wheeled mobile robot (SSWMR), after §3.3 of the OctoPath paper.
//!
//! The robot's two sides each drive at one wheel speed. Because a skid-steer base skids when it
//! turns, its motion is described by the instantaneous centres of rotation (ICR) of the left side,
//! the right side and the body, which lie on a line parallel to the body's x-axis
//! ([`Icr`]). The matrix `J_ω` of the paper maps the wheels' rim speeds `(ω_l r, ω_r r)` to the
//! body twist `(v_x, v_y, ω_z)`; its inverse gives wheel speeds for a wanted `(v_x, ω_z)`.
//!
//! * [`Icr`] — ICR geometry, the general and the symmetric `J_ω`.
//! * [`SkidSteer`] — a vehicle: wheel radius, track, ICR, [`Limits`]; direct and inverse
//!   kinematics, saturation, exact integration and rollouts.
//! * [`integrate`] — exact integration of a constant body twist over a step (closed-form arc).
//! * [`fit`] — least-squares fit of `y_ICR0` (the expansion factor χ) from logged data.
//! * [`ekf`] — an EKF over `(x, y, θ, v, ω)` fusing wheel odometry with a gyro.
//!
//! Frames follow ROS REP-103: x forward, y left, yaw counter-clockwise; SI units throughout.

#![deny(missing_docs)]

pub mod ekf;
mod error;
pub mod fit;
mod icr;
pub mod integrate;
mod limits;
mod vehicle;

pub use ekf::{EkfConfig, OdometryEkf};
pub use error::KinematicsError;
pub use fit::{fit_icr, IcrFit};
pub use icr::{BodyTwist, Icr};
pub use integrate::{integrate_twist, Pose2};
pub use limits::Limits;
pub use vehicle::SkidSteer;
