//! The simulated robot: the skid-steer ICR model integrated at a fixed physics step, with wheel
//! slip, noisy wheel encoders, a biased noisy gyro, and the odometry EKF that turns them into the
//! estimated pose. The ground-truth pose is kept apart from the estimate.
//!
//! Each physics step:
//! 1. the command `(v, ω)` is saturated by the model's limits (speed, yaw rate, wheel speed,
//!    acceleration) — [`SkidSteer::saturate_step`];
//! 2. the wheels turn at the inverse-kinematics speeds `(ω_l, ω_r)`;
//! 3. slip: each side's effective rim speed is scaled by `1 + ε`, `ε` a first-order Gauss–Markov
//!    process (std `slip_noise`, correlation time `slip_time`); the true body twist is the ICR
//!    model's for the slipping rim speeds, integrated exactly over the step;
//! 4. the encoders read the wheels' (not the ground's) speeds plus white noise, the gyro reads
//!    the true yaw rate plus a per-episode constant bias plus white noise;
//! 5. the EKF predicts by the step and fuses both readings. It is told no bias (the bias is
//!    unknown to it, as on the real robot before calibration).

use octopath_kinematics::{integrate_twist, EkfConfig, OdometryEkf, Pose2, SkidSteer};
use rand::Rng;
use rand_distr::StandardNormal;

use crate::error::{check_positive, check_range, SimError};
use crate::geometry::Rect2;

/// Settings of the simulated robot and its sensors (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotConfig {
    /// The kinematic model and limits.
    pub model: SkidSteer,
    /// Forward acceleration limit applied on top of the model's (m/s²).
    pub accel_max: f64,
    /// Yaw acceleration limit applied on top of the model's (rad/s²).
    pub alpha_max: f64,
    /// Physics steps per second (Hz); must be a whole multiple of the LiDAR rate.
    pub physics_hz: f64,
    /// Standard deviation of the relative slip of each side's rim speed.
    pub slip_noise: f64,
    /// Correlation time of the slip (s).
    pub slip_time: f64,
    /// Wheel-encoder white noise (rad/s).
    pub encoder_noise: f64,
    /// Gyro white noise (rad/s).
    pub gyro_noise: f64,
    /// Standard deviation of the per-episode gyro bias (rad/s).
    pub gyro_bias_sigma: f64,
    /// The EKF's settings.
    pub ekf: EkfConfig,
    /// Footprint length and width (m), centred on the base frame.
    pub footprint: [f64; 2],
}

impl Default for RobotConfig {
    /// A Scout 2.0 (0.93 × 0.70 m) at 100 Hz, 1.5 m/s², 3 rad/s², 3 % slip, 0.05 rad/s encoder
    /// and 0.005 rad/s gyro noise, gyro bias σ 0.002 rad/s.
    fn default() -> Self {
        Self {
            model: SkidSteer::scout2(),
            accel_max: 1.5,
            alpha_max: 3.0,
            physics_hz: 100.0,
            slip_noise: 0.03,
            slip_time: 0.5,
            encoder_noise: 0.05,
            gyro_noise: 0.005,
            gyro_bias_sigma: 0.002,
            ekf: EkfConfig {
                sigma_wheel: 0.3,
                sigma_gyro: 0.005,
                gyro_bias: 0.0,
                sigma_accel: 1.5,
                sigma_alpha: 3.0,
            },
            footprint: [0.93, 0.70],
        }
    }
}

impl RobotConfig {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), SimError> {
        check_positive("accel_max", self.accel_max)?;
        check_positive("alpha_max", self.alpha_max)?;
        check_range("physics_hz", self.physics_hz, 1.0, 10_000.0)?;
        check_range("slip_noise", self.slip_noise, 0.0, 0.5)?;
        check_positive("slip_time", self.slip_time)?;
        check_range("encoder_noise", self.encoder_noise, 0.0, 100.0)?;
        check_range("gyro_noise", self.gyro_noise, 0.0, 10.0)?;
        check_range("gyro_bias_sigma", self.gyro_bias_sigma, 0.0, 1.0)?;
        check_positive("footprint length", self.footprint[0])?;
        check_positive("footprint width", self.footprint[1])?;
        // The EKF validates its own settings.
        OdometryEkf::new(self.model, self.ekf, Pose2::default())?;
        Ok(())
    }

    /// The model with the acceleration limits applied.
    pub fn limited_model(&self) -> SkidSteer {
        let mut limits = self.model.limits();
        limits.accel_max = limits.accel_max.min(self.accel_max);
        limits.alpha_max = limits.alpha_max.min(self.alpha_max);
        // Same geometry, new limits: `new` re-validates; fall back to the model if it refuses.
        SkidSteer::new(
            self.model.wheel_radius(),
            self.model.track(),
            self.model.icr(),
            limits,
        )
        .unwrap_or(self.model)
    }

    /// The footprint rectangle at a pose.
    pub fn footprint_at(&self, pose: Pose2) -> Rect2 {
        Rect2 {
            center: [pose.x, pose.y],
            half_extents: [0.5 * self.footprint[0], 0.5 * self.footprint[1]],
            yaw: pose.theta,
        }
    }
}

/// What the robot's sensors read in one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Readings {
    /// Encoder wheel speeds `(ω_l, ω_r)` (rad/s).
    pub wheels: [f64; 2],
    /// Gyro yaw rate (rad/s).
    pub gyro: f64,
}

/// The robot's state: ground truth, the applied control, slip, sensor bias and the EKF.
#[derive(Debug, Clone)]
pub struct Robot {
    config: RobotConfig,
    model: SkidSteer,
    /// Ground-truth pose.
    pub pose: Pose2,
    /// The applied (saturated) control `(v, ω)`.
    pub control: (f64, f64),
    /// The true body speed and yaw rate of the last step.
    pub true_twist: (f64, f64),
    slip: [f64; 2],
    gyro_bias: f64,
    ekf: OdometryEkf,
    /// Last sensor readings.
    pub readings: Readings,
}

impl Robot {
    /// A robot at rest at `start`; the gyro bias is drawn from `rng`.
    pub fn new(config: RobotConfig, start: Pose2, rng: &mut impl Rng) -> Result<Self, SimError> {
        config.validate()?;
        let z: f64 = rng.sample(StandardNormal);
        Ok(Self {
            model: config.limited_model(),
            config,
            pose: start,
            control: (0.0, 0.0),
            true_twist: (0.0, 0.0),
            slip: [0.0; 2],
            gyro_bias: z * config.gyro_bias_sigma,
            ekf: OdometryEkf::new(config.model, config.ekf, start)?,
            readings: Readings::default(),
        })
    }

    /// The settings.
    pub fn config(&self) -> &RobotConfig {
        &self.config
    }

    /// The model with the simulator's acceleration limits.
    pub fn model(&self) -> &SkidSteer {
        &self.model
    }

    /// The EKF's estimate `[x, y, θ, v, ω]`.
    pub fn estimate(&self) -> [f64; 5] {
        self.ekf.state()
    }

    /// The estimated pose.
    pub fn estimated_pose(&self) -> Pose2 {
        let s = self.ekf.state();
        Pose2::new(s[0], s[1], s[2])
    }

    /// The gyro bias drawn for this episode (rad/s).
    pub fn gyro_bias(&self) -> f64 {
        self.gyro_bias
    }

    /// One physics step of `dt` seconds under the command `(v, ω)`.
    pub fn step(
        &mut self,
        command: (f64, f64),
        dt: f64,
        rng: &mut impl Rng,
    ) -> Result<(), SimError> {
        if !(command.0.is_finite() && command.1.is_finite()) {
            return Err(SimError::NonFinite("command"));
        }
        let c = &self.config;
        let u = self.model.saturate_step(self.control, command, dt);
        self.control = u;
        let (wl, wr) = self.model.wheel_speeds(u.0, u.1);
        let decay = (-dt / c.slip_time).exp();
        let drive = c.slip_noise * (1.0 - decay * decay).sqrt();
        let mut noise = || -> f64 { rng.sample(StandardNormal) };
        for e in &mut self.slip {
            *e = *e * decay + drive * noise();
        }
        let twist = self
            .model
            .body_twist(wl * (1.0 + self.slip[0]), wr * (1.0 + self.slip[1]));
        self.pose = integrate_twist(self.pose, twist, dt);
        self.true_twist = (twist.v_x, twist.omega_z);
        let readings = Readings {
            wheels: [
                wl + c.encoder_noise * noise(),
                wr + c.encoder_noise * noise(),
            ],
            gyro: twist.omega_z + self.gyro_bias + c.gyro_noise * noise(),
        };
        self.readings = readings;
        self.ekf.predict(dt)?;
        self.ekf
            .update_wheels(readings.wheels[0], readings.wheels[1])?;
        self.ekf.update_gyro(readings.gyro)?;
        Ok(())
    }
}
