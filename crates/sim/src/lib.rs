//! The OctoPath simulator: it plays the part of the paper's GridSim (§5.2 — synthetic sensor
//! data from kinematic models, record / replay / drive modes, configurable scenarios) with the
//! real robot's sensor, a Hesai Pandar40P, and its skid-steer base. Pure Rust; the Python
//! binding and the recording format live elsewhere.
//!
//! * [`scene`] — the scene model: static obstacles on and beside a reference [`Route`], moving
//!   actors, a ground plane, walls, oriented boxes and cylinders ([`geometry`]) in a uniform
//!   2-D grid ([`grid`]), and its ray, clearance and collision queries.
//! * `generate` (private) — the scene families (streets, indoor, outdoor) generated from a
//!   seed and a few [`SceneParams`], one file per family.
//! * [`actors`] — pedestrians and cars on paths, their pose a pure function of time.
//! * [`lidar`] — the Pandar40P beam model from a [`octopath_lidar::Calibration`], parallel ray
//!   casting identical to serial, points in the REP-103 sensor frame.
//! * [`robot`] — the skid-steer model at a fixed physics step with slip, encoders, a biased
//!   gyro and the odometry EKF.
//! * [`expert`] — the expert driver: sampled lateral-offset/speed plans scored with exact
//!   knowledge of the actors' future (not hybrid A*, no shared costs).
//! * [`sim`] — [`Simulator`] and [`Episode`]: record and drive modes step by step, frames,
//!   the high-rate log, collision statistics, and [`Simulator::scan_at`] for replay.
//!
//! Frames: world is REP-103 (x, y on the ground, z up; yaw counter-clockwise from +x), the
//! robot's base frame is at ground level under its centre, the LiDAR's points are in its own
//! REP-103 sensor frame (x = the sensor's azimuth 0). SI units throughout.
//!
//! ```no_run
//! use octopath_sim::{Family, LidarConfig, Mode, SceneParams, SimConfig, Simulator};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let cal = octopath_lidar::Calibration::from_csv(&std::fs::read_to_string("Pandar40P.csv")?)?;
//! let sim = Simulator::new(SimConfig::new(
//!     SceneParams::new(Family::Indoor),
//!     Some(LidarConfig::pandar40p(cal)),
//! ))?;
//! let mut episode = sim.episode(42, Mode::Record)?;
//! while let Some(frame) = episode.next_frame()? {
//!     let n = frame.scan.as_ref().map_or(0, |s| s.len());
//!     println!("t = {:.1} s: {n} points", frame.time);
//! }
//! println!("collisions: {}", episode.stats().collisions.len());
//! # Ok(())
//! # }
//! ```

#![deny(missing_docs)]

pub mod actors;
mod error;
pub mod expert;
mod generate;
pub mod geometry;
pub mod grid;
pub mod lidar;
pub mod occupancy;
pub mod perturb;
pub mod robot;
pub mod route;
pub mod scene;
pub mod sim;

pub use actors::{Actor, ActorKind, ActorPose, PathMode};
pub use error::SimError;
pub use expert::{footprint_clearance, Expert, ExpertConfig, ExpertStyle, Plan};
pub use geometry::{Cylinder, OrientedBox, Rect2, Shape, Wall};
pub use lidar::{Lidar, LidarConfig, Mount, PoseAt, PoseTrack, Scan, SweepMotion};
pub use occupancy::GridWindow;
pub use octopath_kinematics::Pose2;
pub use perturb::Perturbation;
pub use robot::{Readings, Robot, RobotConfig};
pub use route::{Piece, Projection, Route};
pub use scene::{Family, ObstacleKind, RouteShape, Scene, SceneParams, StaticObstacle};
pub use sim::{
    scan_seed, Collider, Collision, Episode, EpisodeStats, Frame, Mode, SimConfig, Simulator,
    StateSample,
};
