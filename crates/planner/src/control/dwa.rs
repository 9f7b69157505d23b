//! The Dynamic Window Approach (Fox, Burgard & Thrun 1997, "The Dynamic Window Approach to
//! Collision Avoidance"; Nav2's DWB controller).
//!
//! Each cycle the dynamic window is the set of `(v, ω)` reachable from the current velocity
//! within one control period under the acceleration limits, cut to the velocity limits.
//! A `v_samples × omega_samples` lattice spans it; each sample, held over the horizon through
//! the shared [`Model`] (so speed, yaw-rate, wheel-speed and acceleration limits all apply), is
//! scored by the shared [`Scene`] cost. A sample is **admissible** (Fox et al.'s `V_a`) when
//! its rollout is collision-free or the robot could still stop before its first collision:
//! braking from the sample's first applied control takes `max(|v|/a, |ω|/α)` seconds, which
//! must be shorter than the time to the last free pose. The best admissible sample is
//! commanded; without one the robot brakes as hard as its limits allow.
//!
//! Defaults after Nav2's DWB: 20 × 20 samples and a 1.7 s horizon (`sim_time`), here 17 steps of
//! 0.1 s; forward motion only (`min_vel_x` 0).

use octopath_kinematics::SkidSteer;

use crate::collision::CollisionConfig;
use crate::control::cost::{CostWeights, Scene};
use crate::control::rollout::Model;
use crate::control::{check_inputs, with_accelerations, Command, Footprints};
use crate::error::{check_positive, PlannerError};
use crate::grid::OccupancyGrid;

/// Settings of [`Dwa`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DwaConfig {
    /// Control period and rollout step (s).
    pub dt: f64,
    /// Rollout steps.
    pub horizon: usize,
    /// Speed samples across the window.
    pub v_samples: usize,
    /// Yaw-rate samples across the window.
    pub omega_samples: usize,
    /// Whether negative speeds are sampled.
    pub allow_reverse: bool,
    /// Acceleration limit (m/s²) when the robot has none.
    pub accel_max: f64,
    /// Yaw acceleration limit (rad/s²) when the robot has none.
    pub alpha_max: f64,
    /// The cost weights.
    pub weights: CostWeights,
}

impl Default for DwaConfig {
    fn default() -> Self {
        Self {
            dt: 0.1,
            horizon: 17,
            v_samples: 20,
            omega_samples: 20,
            allow_reverse: false,
            accel_max: 2.5,
            alpha_max: 3.2,
            weights: CostWeights::default(),
        }
    }
}

/// The DWA controller.
#[derive(Debug, Clone)]
pub struct Dwa {
    model: Model,
    config: DwaConfig,
    footprints: Footprints,
}

/// Checks the settings the controllers share.
pub(crate) fn check_common(dt: f64, horizon: usize) -> Result<(), PlannerError> {
    check_positive("dt", dt)?;
    if horizon == 0 || horizon > 10_000 {
        return Err(PlannerError::InvalidParameter {
            name: "horizon",
            reason: format!("must be in 1..=10000, got {horizon}"),
        });
    }
    Ok(())
}

/// `robot` with the controller's accelerations and, without reversing, `v_min = 0`.
pub(crate) fn controller_model(
    robot: &SkidSteer,
    accel_max: f64,
    alpha_max: f64,
    allow_reverse: bool,
    dt: f64,
) -> Result<Model, PlannerError> {
    let mut robot = with_accelerations(robot, accel_max, alpha_max)?;
    if !allow_reverse {
        let l = robot.limits();
        robot = SkidSteer::new(
            robot.wheel_radius(),
            robot.track(),
            robot.icr(),
            octopath_kinematics::Limits { v_min: 0.0, ..l },
        )
        .map_err(|e| PlannerError::InvalidParameter {
            name: "robot",
            reason: e.to_string(),
        })?;
    }
    Ok(Model::new(robot, dt))
}

/// `n` evenly spaced values over `[lo, hi]` (the midpoint when `n == 1`).
fn lattice(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
    (0..n).map(move |i| {
        if n == 1 {
            0.5 * (lo + hi)
        } else {
            lo + (hi - lo) * i as f64 / (n - 1) as f64
        }
    })
}

impl Dwa {
    /// A controller for `robot` checking collisions with `collision`.
    pub fn new(
        robot: &SkidSteer,
        collision: CollisionConfig,
        config: DwaConfig,
    ) -> Result<Self, PlannerError> {
        check_common(config.dt, config.horizon)?;
        for (name, n) in [
            ("v_samples", config.v_samples),
            ("omega_samples", config.omega_samples),
        ] {
            if n == 0 || n > 1000 {
                return Err(PlannerError::InvalidParameter {
                    name,
                    reason: format!("must be in 1..=1000, got {n}"),
                });
            }
        }
        config.weights.validate()?;
        let model = controller_model(
            robot,
            config.accel_max,
            config.alpha_max,
            config.allow_reverse,
            config.dt,
        )?;
        Ok(Self {
            model,
            config,
            footprints: Footprints::new(collision)?,
        })
    }

    /// The settings.
    pub fn config(&self) -> &DwaConfig {
        &self.config
    }

    /// The rollout model (the robot with the acceleration limits in use).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The collision settings.
    pub fn collision(&self) -> &CollisionConfig {
        self.footprints.config()
    }

    /// One cycle: the best admissible command from `pose` at `velocity` towards `route`.
    pub fn command(
        &mut self,
        grid: OccupancyGrid,
        pose: [f64; 3],
        velocity: [f64; 2],
        route: &[[f64; 2]],
    ) -> Result<Command, PlannerError> {
        check_inputs(pose, velocity, route)?;
        let checker = self.footprints.checker(grid)?;
        let cfg = self.config;
        let scene = Scene::new(checker, route, pose, &self.model, cfg.horizon, cfg.weights)?;
        Ok(self.search(&scene, pose, velocity))
    }

    /// The search over the window on a built scene.
    pub fn search(&self, scene: &Scene, pose: [f64; 3], velocity: [f64; 2]) -> Command {
        let (m, cfg) = (&self.model, &self.config);
        let l = m.robot().limits();
        let (a, b) = (l.accel_max * m.dt(), l.alpha_max * m.dt());
        let clamp = |x: f64, lo: f64, hi: f64| x.max(lo).min(hi);
        let v_lo = clamp(velocity[0] - a, l.v_min, l.v_max);
        let v_hi = clamp(velocity[0] + a, l.v_min, l.v_max);
        let w_lo = clamp(velocity[1] - b, -l.omega_max, l.omega_max);
        let w_hi = clamp(velocity[1] + b, -l.omega_max, l.omega_max);
        let free_time = |k: usize| (k as f64 - 1.0) * m.dt();
        let mut best: Option<(f64, [f64; 2], bool)> = None;
        let mut wanted = vec![[0.0; 2]; cfg.horizon];
        for v in lattice(v_lo, v_hi, cfg.v_samples) {
            for w in lattice(w_lo, w_hi, cfg.omega_samples) {
                wanted.fill([v, w]);
                let e = scene.evaluate(m, pose, velocity, &wanted);
                let u = e.applied[0];
                let admissible = match e.collision {
                    None => true,
                    Some(k) => {
                        (u[0].abs() / l.accel_max).max(u[1].abs() / l.alpha_max) < free_time(k)
                    }
                };
                if admissible && best.is_none_or(|(c, _, _)| e.cost < c) {
                    best = Some((e.cost, [v, w], e.collision.is_none()));
                }
            }
        }
        match best {
            Some((cost, u, free)) => {
                wanted.fill(u);
                let e = scene.evaluate(m, pose, velocity, &wanted);
                Command {
                    v: e.applied[0][0],
                    omega: e.applied[0][1],
                    rollout: e.poses,
                    cost,
                    costs: vec![cost],
                    collision_free: free,
                }
            }
            None => {
                wanted.fill([0.0, 0.0]);
                let e = scene.evaluate(m, pose, velocity, &wanted);
                Command {
                    v: e.applied[0][0],
                    omega: e.applied[0][1],
                    rollout: e.poses,
                    cost: f64::INFINITY,
                    costs: vec![f64::INFINITY],
                    collision_free: e.collision.is_none(),
                }
            }
        }
    }
}
