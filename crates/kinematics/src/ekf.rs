//! An extended Kalman filter that fuses wheel odometry with a gyro's yaw rate.
//!
//! State `(x, y, θ, v, ω)`: world pose plus the control `u = (v_x, ω_z)` of the paper. The motion
//! model is the vehicle's ICR model integrated exactly over each step (see [`crate::integrate`]),
//! with `v` and `ω` as random walks driven by white acceleration noise. Wheel encoders measure
//! `(ω_l, ω_r)` through the inverse kinematics — linear in the state — and the gyro measures
//! `ω + bias`. Updates use the Joseph form so the covariance stays symmetric positive definite.

use nalgebra::{SMatrix, SVector};

use crate::error::{check_finite, check_positive, KinematicsError};
use crate::integrate::Pose2;
use crate::vehicle::SkidSteer;

type State = SVector<f64, 5>;
type Cov = SMatrix<f64, 5, 5>;

/// Noise settings of the [`OdometryEkf`] (standard deviations, SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EkfConfig {
    /// Wheel-encoder noise per wheel (rad/s); include slip here.
    pub sigma_wheel: f64,
    /// Gyro white noise (rad/s).
    pub sigma_gyro: f64,
    /// Known gyro bias (rad/s), subtracted from every gyro reading.
    pub gyro_bias: f64,
    /// Forward acceleration process noise (m/s²).
    pub sigma_accel: f64,
    /// Yaw acceleration process noise (rad/s²).
    pub sigma_alpha: f64,
}

impl Default for EkfConfig {
    fn default() -> Self {
        Self {
            sigma_wheel: 0.5,
            sigma_gyro: 0.01,
            gyro_bias: 0.0,
            sigma_accel: 1.0,
            sigma_alpha: 1.0,
        }
    }
}

impl EkfConfig {
    fn validate(&self) -> Result<(), KinematicsError> {
        check_positive("sigma_wheel", self.sigma_wheel)?;
        check_positive("sigma_gyro", self.sigma_gyro)?;
        check_positive("sigma_accel", self.sigma_accel)?;
        check_positive("sigma_alpha", self.sigma_alpha)?;
        check_finite("gyro_bias", &[self.gyro_bias])
    }
}

/// Wheel odometry + gyro EKF over `(x, y, θ, v, ω)`.
#[derive(Debug, Clone)]
pub struct OdometryEkf {
    robot: SkidSteer,
    config: EkfConfig,
    x: State,
    p: Cov,
}

impl OdometryEkf {
    /// A filter at `start` with zero velocity, small initial uncertainty.
    pub fn new(robot: SkidSteer, config: EkfConfig, start: Pose2) -> Result<Self, KinematicsError> {
        config.validate()?;
        check_finite("start", &[start.x, start.y, start.theta])?;
        let p = Cov::from_diagonal(&SVector::from([1e-6, 1e-6, 1e-6, 1e-2, 1e-2]));
        Ok(Self {
            robot,
            config,
            x: State::from([start.x, start.y, start.theta, 0.0, 0.0]),
            p,
        })
    }

    /// The state `[x, y, θ, v, ω]`.
    pub fn state(&self) -> [f64; 5] {
        self.x.into()
    }

    /// The 5 × 5 covariance, row-major.
    pub fn covariance(&self) -> [[f64; 5]; 5] {
        let mut out = [[0.0; 5]; 5];
        for (i, row) in out.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = self.p[(i, j)];
            }
        }
        out
    }

    /// The noise settings.
    pub fn config(&self) -> EkfConfig {
        self.config
    }

    fn motion(&self, s: &State, dt: f64) -> State {
        let pose = self
            .robot
            .step(Pose2::new(s[0], s[1], s[2]), s[3], s[4], dt);
        State::from([pose.x, pose.y, pose.theta, s[3], s[4]])
    }

    /// Propagates the state by `dt` seconds.
    pub fn predict(&mut self, dt: f64) -> Result<(), KinematicsError> {
        check_positive("dt", dt)?;
        let next = self.motion(&self.x, dt);
        let mut f = Cov::identity();
        // A turn of the start heading rotates the displacement with it.
        f[(0, 2)] = -(next[1] - self.x[1]);
        f[(1, 2)] = next[0] - self.x[0];
        // Speed and turn-rate columns by central differences of the exact motion.
        for j in [3, 4] {
            let h = 1e-6 * (1.0 + self.x[j].abs());
            let (mut up, mut down) = (self.x, self.x);
            up[j] += h;
            down[j] -= h;
            let col = (self.motion(&up, dt) - self.motion(&down, dt)) / (2.0 * h);
            for i in 0..3 {
                f[(i, j)] = col[i];
            }
        }
        let mut q = Cov::zeros();
        q[(3, 3)] = (self.config.sigma_accel * dt).powi(2);
        q[(4, 4)] = (self.config.sigma_alpha * dt).powi(2);
        self.x = next;
        self.p = f * self.p * f.transpose() + q;
        Ok(())
    }

    fn update<const M: usize>(
        &mut self,
        z: SVector<f64, M>,
        h: SMatrix<f64, M, 5>,
        r: SMatrix<f64, M, M>,
    ) {
        let innovation = z - h * self.x;
        let s = h * self.p * h.transpose() + r;
        let Some(s_inv) = s.try_inverse() else {
            return;
        };
        let k = self.p * h.transpose() * s_inv;
        self.x += k * innovation;
        let i_kh = Cov::identity() - k * h;
        self.p = i_kh * self.p * i_kh.transpose() + k * r * k.transpose();
    }

    /// Fuses one wheel-encoder reading `(ω_l, ω_r)` (rad/s).
    pub fn update_wheels(&mut self, omega_l: f64, omega_r: f64) -> Result<(), KinematicsError> {
        check_finite("wheel_speeds", &[omega_l, omega_r])?;
        let (r, icr) = (self.robot.wheel_radius(), self.robot.icr());
        let h = SMatrix::<f64, 2, 5>::from_row_slice(&[
            0.0,
            0.0,
            0.0,
            1.0 / r,
            -icr.y_left / r,
            0.0,
            0.0,
            0.0,
            1.0 / r,
            -icr.y_right / r,
        ]);
        let r_noise = SMatrix::<f64, 2, 2>::identity() * self.config.sigma_wheel.powi(2);
        self.update(SVector::from([omega_l, omega_r]), h, r_noise);
        Ok(())
    }

    /// Fuses one gyro yaw-rate reading (rad/s); the configured bias is removed first.
    pub fn update_gyro(&mut self, yaw_rate: f64) -> Result<(), KinematicsError> {
        check_finite("yaw_rate", &[yaw_rate])?;
        let h = SMatrix::<f64, 1, 5>::from_row_slice(&[0.0, 0.0, 0.0, 0.0, 1.0]);
        let r = SMatrix::<f64, 1, 1>::new(self.config.sigma_gyro.powi(2));
        self.update(SVector::from([yaw_rate - self.config.gyro_bias]), h, r);
        Ok(())
    }

    /// Runs the filter over a log: for each sample a prediction by `dt`, a wheel update and, when
    /// `yaw_rates` is given, a gyro update. Returns the state after each sample. All inputs are
    /// checked before the filter changes.
    pub fn run(
        &mut self,
        wheel_speeds: &[[f64; 2]],
        yaw_rates: Option<&[f64]>,
        dt: f64,
    ) -> Result<Vec<[f64; 5]>, KinematicsError> {
        check_positive("dt", dt)?;
        if let Some(index) = wheel_speeds
            .iter()
            .position(|w| !(w[0].is_finite() && w[1].is_finite()))
        {
            return Err(KinematicsError::NonFinite {
                name: "wheel_speeds",
                index,
            });
        }
        if let Some(g) = yaw_rates {
            if g.len() != wheel_speeds.len() {
                return Err(KinematicsError::LengthMismatch {
                    a: "wheel_speeds",
                    len_a: wheel_speeds.len(),
                    b: "yaw_rates",
                    len_b: g.len(),
                });
            }
            check_finite("yaw_rates", g)?;
        }
        let mut out = Vec::with_capacity(wheel_speeds.len());
        for (k, w) in wheel_speeds.iter().enumerate() {
            self.predict(dt)?;
            self.update_wheels(w[0], w[1])?;
            if let Some(g) = yaw_rates {
                self.update_gyro(g[k])?;
            }
            out.push(self.state());
        }
        Ok(out)
    }
}
