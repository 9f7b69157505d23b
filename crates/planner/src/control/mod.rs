//! Local controllers that turn a map, a pose and a reference route straight into a velocity
//! command: the Dynamic Window Approach ([`Dwa`], after Fox, Burgard & Thrun 1997, as in Nav2's
//! DWB) and Model Predictive Path Integral control ([`Mppi`], after Williams et al. 2017, as in
//! Nav2's MPPI controller). They are the baselines a robot would run today in place of a learned
//! local planner.
//!
//! Both share one mechanism, in three parts:
//! * [`rollout`] — the skid-steer ICR model of `octopath-kinematics` rolled forward under the
//!   robot's velocity limits ([`SkidSteer::saturate_step`]) and the controller's acceleration
//!   limits, one control period per step;
//! * [`cost`] — one trajectory cost: collision and clearance through the shared
//!   [`CollisionChecker`] and its distance field, tracking of and progress along the route, the
//!   heading to the route, speed and nearness of the route's end;
//! * the search over controls: DWA scores a lattice of constant commands inside the dynamic
//!   window, MPPI perturbs a control sequence with Gaussian noise and averages it with
//!   exponential weights.
//!
//! Inputs follow the planners' conventions ([`crate::grid`]): the grid, the pose `(x, y, θ)`
//! and the route `(x, y)` points are all in the grid's frame. Unknown cells count as free by
//! default and the outside of the grid never blocks (a local window's edge is not a wall).
//! Everything is deterministic: DWA has no randomness, MPPI draws from a seeded
//! [`crate::rng::Rng`].
//!
//! [`SkidSteer::saturate_step`]: octopath_kinematics::SkidSteer::saturate_step

pub mod cost;
pub mod dwa;
pub mod mppi;
pub mod rollout;

use std::sync::Arc;

use octopath_kinematics::{Limits, SkidSteer};

use crate::collision::{CollisionChecker, CollisionConfig, FootprintTable};
use crate::error::{check_finite, PlannerError};
use crate::grid::OccupancyGrid;

pub use cost::{CostWeights, Scene};
pub use dwa::{Dwa, DwaConfig};
pub use mppi::{Mppi, MppiConfig};
pub use rollout::Model;

/// What a controller returns for one cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    /// Forward speed to command (m/s), within the robot's limits and one period's acceleration.
    pub v: f64,
    /// Yaw rate to command (rad/s), within the same limits.
    pub omega: f64,
    /// The `horizon + 1` poses `[x, y, θ]` of the chosen (DWA) or optimised (MPPI) control
    /// sequence, starting at the current pose.
    pub rollout: Vec<[f64; 3]>,
    /// The cost of that rollout ([`cost`]); infinite when DWA found no admissible command and
    /// brakes.
    pub cost: f64,
    /// Cost of the nominal sequence before the first and after each optimisation iteration
    /// (MPPI), or the one chosen cost (DWA).
    pub costs: Vec<f64>,
    /// Whether the rollout stays collision-free over the whole horizon.
    pub collision_free: bool,
}

/// The collision settings a controller uses, and its cached footprint table.
#[derive(Debug, Clone)]
pub(crate) struct Footprints {
    config: CollisionConfig,
    table: Option<Arc<FootprintTable>>,
}

impl Footprints {
    pub(crate) fn new(config: CollisionConfig) -> Result<Self, PlannerError> {
        config.validate()?;
        Ok(Self {
            config,
            table: None,
        })
    }

    pub(crate) fn config(&self) -> &CollisionConfig {
        &self.config
    }

    /// A checker for `grid`, rebuilding the footprint table only when the resolution changes.
    pub(crate) fn checker(
        &mut self,
        grid: OccupancyGrid,
    ) -> Result<CollisionChecker, PlannerError> {
        let res = grid.geometry().resolution;
        let table = match &self.table {
            Some(t) if (t.resolution() - res).abs() <= 1e-12 * res => t.clone(),
            _ => {
                let t = Arc::new(FootprintTable::new(self.config, res)?);
                self.table = Some(t.clone());
                t
            }
        };
        CollisionChecker::with_table(grid, table)
    }
}

/// The robot with the controller's acceleration limits: the robot's own where they are finite,
/// `accel_max` / `alpha_max` otherwise (the Scout 2.0 model has none, but a controller needs a
/// dynamic window). Both controllers default to Nav2 DWB's `acc_lim_x` 2.5 m/s² and
/// `acc_lim_theta` 3.2 rad/s², so they drive the same robot.
pub(crate) fn with_accelerations(
    robot: &SkidSteer,
    accel_max: f64,
    alpha_max: f64,
) -> Result<SkidSteer, PlannerError> {
    let bad = |name: &'static str, v: f64| PlannerError::InvalidParameter {
        name,
        reason: format!("must be finite and > 0, got {v}"),
    };
    let l = robot.limits();
    let pick = |own: f64, given: f64, name| {
        let a = if own.is_finite() && own > 0.0 {
            own
        } else {
            given
        };
        if a.is_finite() && a > 0.0 {
            Ok(a)
        } else {
            Err(bad(name, given))
        }
    };
    let limits = Limits {
        accel_max: pick(l.accel_max, accel_max, "accel_max")?,
        alpha_max: pick(l.alpha_max, alpha_max, "alpha_max")?,
        ..l
    };
    for (name, v) in [("v_max", l.v_max), ("omega_max", l.omega_max)] {
        if !v.is_finite() {
            return Err(PlannerError::InvalidParameter {
                name,
                reason: "the controllers need a finite robot limit".into(),
            });
        }
    }
    SkidSteer::new(robot.wheel_radius(), robot.track(), robot.icr(), limits).map_err(|e| {
        PlannerError::InvalidParameter {
            name: "robot",
            reason: e.to_string(),
        }
    })
}

/// Checks a cycle's pose, velocity and route.
pub(crate) fn check_inputs(
    pose: [f64; 3],
    velocity: [f64; 2],
    route: &[[f64; 2]],
) -> Result<(), PlannerError> {
    check_finite("pose", &pose)?;
    check_finite("velocity", &velocity)?;
    if route.is_empty() {
        return Err(PlannerError::InvalidParameter {
            name: "route",
            reason: "must have at least one point".into(),
        });
    }
    for (i, p) in route.iter().enumerate() {
        check_finite("route", p).map_err(|_| PlannerError::NonFinite {
            name: "route",
            index: 2 * i,
        })?;
    }
    Ok(())
}
