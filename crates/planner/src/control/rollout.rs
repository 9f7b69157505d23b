//! Rolling a control sequence forward with the skid-steer ICR model.
//!
//! Each step holds one control for the control period `dt`. Before it is applied, a wanted
//! control is limited relative to the previous applied one ([`Model::limit`]): each component
//! is clamped to its acceleration window over one period and to its velocity range, and when
//! the result still asks too much of a wheel, [`SkidSteer::saturate_step`] settles it. The
//! applied control thus always meets the speed, yaw-rate, wheel-speed and acceleration limits.
//! (Clamping per component first, as Nav2's MPPI does, matters: `saturate_step` alone keeps the
//! curvature by scaling, so a yaw-rate request beyond its window would brake the robot.)
//!
//! The pose then moves along the exact arc of the ICR body twist ([`SkidSteer::twist`],
//! lateral slip included), the closed form of [`octopath_kinematics::integrate_twist`]. The
//! step keeps the heading's sine and cosine by angle addition, with short Taylor series for the
//! small half-step angle, so rollouts and the cost need no trigonometric calls.

use octopath_kinematics::integrate::sinc;
use octopath_kinematics::SkidSteer;

/// `(sin h, cos h, sin h / h)`: Taylor series up to `|h| = 0.1` (errors below 1e-11), libm
/// beyond.
#[inline]
fn sin_cos_small(h: f64) -> (f64, f64, f64) {
    if h.abs() > 0.1 {
        let (s, c) = h.sin_cos();
        return (s, c, sinc(h));
    }
    // multiplications by the reciprocals: divisions would dominate the step
    let h2 = h * h;
    let sinc = 1.0 - h2 * (1.0 / 6.0) * (1.0 - h2 * (1.0 / 20.0) * (1.0 - h2 * (1.0 / 42.0)));
    let c = 1.0 - h2 * 0.5 * (1.0 - h2 * (1.0 / 12.0) * (1.0 - h2 * (1.0 / 30.0)));
    (h * sinc, c, sinc)
}

/// A robot state during a rollout: the pose and the sine and cosine of its heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// `[x, y, θ]` (θ continuous, not wrapped).
    pub pose: [f64; 3],
    /// `sin θ`.
    pub sin: f64,
    /// `cos θ`.
    pub cos: f64,
}

impl State {
    /// The state at `pose`.
    pub fn new(pose: [f64; 3]) -> Self {
        let (sin, cos) = pose[2].sin_cos();
        Self { pose, sin, cos }
    }
}

/// The robot (with the controller's acceleration limits) and the control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    robot: SkidSteer,
    dt: f64,
    /// Acceleration windows over one period: speed, yaw rate.
    window: [f64; 2],
    /// Largest rim speed `wheel_omega_max · r` (m/s).
    rim_max: f64,
}

impl Model {
    /// The model of `robot` stepped every `dt` seconds.
    pub fn new(robot: SkidSteer, dt: f64) -> Self {
        let l = robot.limits();
        Self {
            robot,
            dt,
            window: [l.accel_max * dt, l.alpha_max * dt],
            rim_max: l.wheel_omega_max * robot.wheel_radius(),
        }
    }

    /// The robot; its limits bound every applied control.
    pub fn robot(&self) -> &SkidSteer {
        &self.robot
    }

    /// The control period (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The control actually applied after `previous` when `wanted` is asked for.
    #[inline]
    pub fn limit(&self, previous: [f64; 2], wanted: [f64; 2]) -> [f64; 2] {
        let l = self.robot.limits();
        let window = |x: f64, p: f64, d: f64, lo: f64, hi: f64| {
            let (lo, hi) = ((p - d).max(lo), (p + d).min(hi));
            if lo <= hi {
                x.max(lo).min(hi)
            } else {
                // the previous control is outside the range: no in-window choice
                f64::NAN
            }
        };
        let v = window(wanted[0], previous[0], self.window[0], l.v_min, l.v_max);
        let w = window(
            wanted[1],
            previous[1],
            self.window[1],
            -l.omega_max,
            l.omega_max,
        );
        if v.is_finite() && w.is_finite() {
            let (rl, rr) = self.robot.icr().rim_speeds(v, w);
            if rl.abs().max(rr.abs()) <= self.rim_max {
                return [v, w];
            }
        }
        let cmd = if v.is_finite() && w.is_finite() {
            (v, w)
        } else {
            (wanted[0], wanted[1])
        };
        let (v, w) = self
            .robot
            .saturate_step((previous[0], previous[1]), cmd, self.dt);
        [v, w]
    }

    /// One period of the applied control `u` from `s`.
    #[inline]
    pub fn step(&self, s: State, u: [f64; 2]) -> State {
        let tw = self.robot.twist(u[0], u[1]);
        let half = 0.5 * tw.omega_z * self.dt;
        let (sh, ch, sinc_h) = sin_cos_small(half);
        // heading at mid-step and at the end by angle addition
        let (sm, cm) = (s.sin * ch + s.cos * sh, s.cos * ch - s.sin * sh);
        let (se, ce) = (sm * ch + cm * sh, cm * ch - sm * sh);
        let k = self.dt * sinc_h;
        State {
            pose: [
                s.pose[0] + k * (tw.v_x * cm - tw.v_y * sm),
                s.pose[1] + k * (tw.v_x * sm + tw.v_y * cm),
                s.pose[2] + 2.0 * half,
            ],
            sin: se,
            cos: ce,
        }
    }

    /// Rolls the wanted `controls` forward from `pose` at velocity `velocity`; returns the
    /// applied controls and the `controls.len() + 1` poses.
    pub fn rollout(
        &self,
        pose: [f64; 3],
        velocity: [f64; 2],
        controls: &[[f64; 2]],
    ) -> (Vec<[f64; 2]>, Vec<[f64; 3]>) {
        let mut s = State::new(pose);
        let mut prev = velocity;
        let mut applied = Vec::with_capacity(controls.len());
        let mut poses = Vec::with_capacity(controls.len() + 1);
        poses.push(pose);
        for &u in controls {
            prev = self.limit(prev, u);
            s = self.step(s, prev);
            applied.push(prev);
            poses.push(s.pose);
        }
        (applied, poses)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use octopath_kinematics::{Icr, Limits, Pose2};

    #[test]
    fn step_matches_the_kinematics_crate() {
        let robot = SkidSteer::new(
            0.165,
            0.583,
            Icr::new(0.1, 0.45, -0.4).unwrap(),
            Limits::default(),
        )
        .unwrap();
        let m = Model::new(robot, 0.05);
        let mut s = State::new([0.3, -0.2, 0.7]);
        let mut p = Pose2::new(0.3, -0.2, 0.7);
        for k in 0..200 {
            let u = [1.2 * (k as f64 * 0.1).cos(), 0.8 * (k as f64 * 0.07).sin()];
            s = m.step(s, u);
            p = robot.step(p, u[0], u[1], 0.05);
            assert!((s.pose[0] - p.x).abs() < 1e-9 && (s.pose[1] - p.y).abs() < 1e-9);
            assert!((s.pose[2] - p.theta).abs() < 1e-12);
            assert!((s.sin - p.theta.sin()).abs() < 1e-9 && (s.cos - p.theta.cos()).abs() < 1e-9);
        }
    }

    #[test]
    fn rollout_respects_limits() {
        let mut robot = SkidSteer::scout2();
        let l = Limits {
            accel_max: 1.0,
            alpha_max: 2.0,
            ..robot.limits()
        };
        robot = SkidSteer::new(robot.wheel_radius(), robot.track(), robot.icr(), l).unwrap();
        let m = Model::new(robot, 0.1);
        let wanted: Vec<[f64; 2]> = (0..40)
            .map(|k| [if k < 20 { 5.0 } else { -5.0 }, 3.0])
            .collect();
        let (applied, poses) = m.rollout([0.0; 3], [0.0, 0.0], &wanted);
        assert_eq!(poses.len(), 41);
        let mut prev = [0.0, 0.0];
        for u in applied {
            assert!(u[0] <= l.v_max + 1e-9 && u[0] >= l.v_min - 1e-9);
            assert!(u[1].abs() <= l.omega_max + 1e-9);
            assert!((u[0] - prev[0]).abs() <= 0.1 + 1e-9);
            assert!((u[1] - prev[1]).abs() <= 0.2 + 1e-9);
            let (wl, wr) = robot.wheel_speeds(u[0], u[1]);
            assert!(wl.abs().max(wr.abs()) <= l.wheel_omega_max + 1e-9);
            prev = u;
        }
    }
}
