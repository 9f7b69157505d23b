use crate::error::{check_positive, KinematicsError};
use crate::icr::{BodyTwist, Icr};
use crate::integrate::{integrate_twist, Pose2};
use crate::limits::Limits;

/// A skid-steer vehicle: wheel radius, track, ICR geometry and limits (paper §3.3).
///
/// Wheel speeds are angular (rad/s, positive drives forward); their rim speeds are `ω r`.
/// A control is the paper's `u = (v_x, ω_z)` (eq. `eq:ctrl_signals_2`); the lateral speed
/// follows from the ICR model (`v_y = −x_ICR ω_z`, zero for the symmetric model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkidSteer {
    wheel_radius: f64,
    track: f64,
    icr: Icr,
    limits: Limits,
}

/// One linear constraint `lo ≤ g · (v_x, ω_z) ≤ hi` used by saturation.
type Constraint = ([f64; 2], f64, f64);

impl SkidSteer {
    /// Expansion factor χ assumed for the Scout 2.0 when nothing was fitted: the middle of the
    /// range 1.1–1.9 reported for skid-steer bases. Refit it with [`crate::fit_icr`].
    pub const SCOUT2_CHI: f64 = 1.5;

    /// A vehicle with general ICR geometry.
    pub fn new(
        wheel_radius: f64,
        track: f64,
        icr: Icr,
        limits: Limits,
    ) -> Result<Self, KinematicsError> {
        check_positive("wheel_radius", wheel_radius)?;
        check_positive("track", track)?;
        Icr::new(icr.x, icr.y_left, icr.y_right)?;
        limits.validate()?;
        Ok(Self {
            wheel_radius,
            track,
            icr,
            limits,
        })
    }

    /// A vehicle with the symmetric ICR model, `y_ICR0 = y_ICRl = −y_ICRr`.
    pub fn symmetric(
        wheel_radius: f64,
        track: f64,
        y_icr0: f64,
        limits: Limits,
    ) -> Result<Self, KinematicsError> {
        Self::new(wheel_radius, track, Icr::symmetric(y_icr0)?, limits)
    }

    /// The paper's robot class, an AgileX Scout 2.0: track 0.583 m, wheel radius 0.165 m,
    /// 1.5 m/s, 0.785 rad/s (westonrobot `scout_params.hpp`), χ = [`Self::SCOUT2_CHI`].
    pub fn scout2() -> Self {
        let (radius, track, v_max) = (0.165, 0.583, 1.5);
        let limits = Limits {
            v_min: -v_max,
            v_max,
            omega_max: 0.785,
            wheel_omega_max: v_max / radius,
            ..Limits::default()
        };
        Self {
            wheel_radius: radius,
            track,
            icr: Icr {
                x: 0.0,
                y_left: 0.5 * Self::SCOUT2_CHI * track,
                y_right: -0.5 * Self::SCOUT2_CHI * track,
            },
            limits,
        }
    }

    /// Wheel radius `r` (m).
    pub fn wheel_radius(&self) -> f64 {
        self.wheel_radius
    }

    /// Distance between the left and right wheels' contact lines (m).
    pub fn track(&self) -> f64 {
        self.track
    }

    /// The ICR geometry.
    pub fn icr(&self) -> Icr {
        self.icr
    }

    /// The limits.
    pub fn limits(&self) -> Limits {
        self.limits
    }

    /// Half the distance between the side ICRs, `(y_ICRl − y_ICRr) / 2`; `y_ICR0` when symmetric.
    pub fn y_icr0(&self) -> f64 {
        0.5 * (self.icr.y_left - self.icr.y_right)
    }

    /// Expansion factor `χ = (y_ICRl − y_ICRr) / track`; 1 for an ideal differential drive.
    pub fn expansion_factor(&self) -> f64 {
        (self.icr.y_left - self.icr.y_right) / self.track
    }

    /// Direct kinematics from wheel angular speeds (rad/s): `J_ω (ω_l r, ω_r r)`.
    #[inline]
    pub fn body_twist(&self, omega_l: f64, omega_r: f64) -> BodyTwist {
        self.icr
            .body_twist(omega_l * self.wheel_radius, omega_r * self.wheel_radius)
    }

    /// Inverse kinematics: wheel angular speeds `(ω_l, ω_r)` (rad/s) for a control `(v_x, ω_z)`.
    #[inline]
    pub fn wheel_speeds(&self, v_x: f64, omega_z: f64) -> (f64, f64) {
        let (v_l, v_r) = self.icr.rim_speeds(v_x, omega_z);
        (v_l / self.wheel_radius, v_r / self.wheel_radius)
    }

    /// The body twist a control `(v_x, ω_z)` produces under the ICR model.
    #[inline]
    pub fn twist(&self, v_x: f64, omega_z: f64) -> BodyTwist {
        BodyTwist {
            v_x,
            v_y: self.icr.lateral_speed(omega_z),
            omega_z,
        }
    }

    /// One exact integration step of a control held for `dt` seconds.
    #[inline]
    pub fn step(&self, pose: Pose2, v_x: f64, omega_z: f64, dt: f64) -> Pose2 {
        integrate_twist(pose, self.twist(v_x, omega_z), dt)
    }

    /// Integrates a control sequence exactly, each control held for `dt`; returns the `T + 1`
    /// poses `[x, y, θ]`, the start included. Controls are used as given (see [`Self::saturate`]).
    pub fn rollout(
        &self,
        start: Pose2,
        controls: impl IntoIterator<Item = (f64, f64)>,
        dt: f64,
    ) -> Result<Vec<[f64; 3]>, KinematicsError> {
        check_positive("dt", dt)?;
        let controls = controls.into_iter();
        let mut out = Vec::with_capacity(controls.size_hint().0 + 1);
        let mut pose = start;
        out.push([pose.x, pose.y, pose.theta]);
        for (index, (v_x, omega_z)) in controls.enumerate() {
            if !(v_x.is_finite() && omega_z.is_finite()) {
                return Err(KinematicsError::NonFinite {
                    name: "controls",
                    index,
                });
            }
            pose = self.step(pose, v_x, omega_z, dt);
            out.push([pose.x, pose.y, pose.theta]);
        }
        Ok(out)
    }

    fn velocity_constraints(&self) -> [Constraint; 4] {
        let (l, r) = (self.limits, self.wheel_radius);
        let w = l.wheel_omega_max;
        [
            ([1.0, 0.0], l.v_min, l.v_max),
            ([0.0, 1.0], -l.omega_max, l.omega_max),
            ([1.0 / r, -self.icr.y_left / r], -w, w),
            ([1.0 / r, -self.icr.y_right / r], -w, w),
        ]
    }

    /// Enforces the speed, yaw-rate and wheel-speed limits by scaling the control, which keeps
    /// its curvature `ω_z / v_x` exactly (the zero control is always feasible).
    pub fn saturate(&self, v_x: f64, omega_z: f64) -> (f64, f64) {
        let cmd = [v_x, omega_z];
        let s = max_step([0.0; 2], cmd, &self.velocity_constraints()).unwrap_or(0.0);
        (s * v_x, s * omega_z)
    }

    /// Saturation with acceleration limits too, given the previous control and the step `dt`.
    ///
    /// First it looks for the largest scaling of the command that meets every limit (curvature
    /// kept). When the acceleration limits forbid all of those (for example a hard stop), it moves
    /// from the previous control towards the command as far as the limits allow instead.
    pub fn saturate_step(&self, previous: (f64, f64), command: (f64, f64), dt: f64) -> (f64, f64) {
        let (l, prev, cmd) = (
            self.limits,
            [previous.0, previous.1],
            [command.0, command.1],
        );
        let (a, b) = (l.accel_max * dt, l.alpha_max * dt);
        let vel = self.velocity_constraints();
        let all = [
            vel[0],
            vel[1],
            vel[2],
            vel[3],
            ([1.0, 0.0], prev[0] - a, prev[0] + a),
            ([0.0, 1.0], prev[1] - b, prev[1] + b),
        ];
        if let Some(s) = max_step([0.0; 2], cmd, &all) {
            return (s * cmd[0], s * cmd[1]);
        }
        let towards = [cmd[0] - prev[0], cmd[1] - prev[1]];
        match max_step(prev, towards, &all) {
            Some(t) => (prev[0] + t * towards[0], prev[1] + t * towards[1]),
            None => self.saturate(command.0, command.1),
        }
    }

    /// Saturates a whole control sequence, starting from `initial`, with [`Self::saturate_step`].
    pub fn saturate_sequence(
        &self,
        controls: impl IntoIterator<Item = (f64, f64)>,
        initial: (f64, f64),
        dt: f64,
    ) -> Result<Vec<[f64; 2]>, KinematicsError> {
        check_positive("dt", dt)?;
        let mut prev = initial;
        let mut out = Vec::new();
        for (index, cmd) in controls.into_iter().enumerate() {
            if !(cmd.0.is_finite() && cmd.1.is_finite()) {
                return Err(KinematicsError::NonFinite {
                    name: "controls",
                    index,
                });
            }
            prev = self.saturate_step(prev, cmd, dt);
            out.push([prev.0, prev.1]);
        }
        Ok(out)
    }
}

/// The largest `t ∈ [0, 1]` with every constraint met at `base + t · dir`, if any.
///
/// A base that sits on a limit up to rounding (as a saturated control does) counts as feasible.
fn max_step(base: [f64; 2], dir: [f64; 2], constraints: &[Constraint]) -> Option<f64> {
    const SLACK: f64 = 1e-9;
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    for &(g, c_lo, c_hi) in constraints {
        let at_base = g[0] * base[0] + g[1] * base[1];
        let rate = g[0] * dir[0] + g[1] * dir[1];
        if rate == 0.0 {
            if at_base < c_lo - SLACK || at_base > c_hi + SLACK {
                return None;
            }
            continue;
        }
        let (t1, t2) = ((c_lo - at_base) / rate, (c_hi - at_base) / rate);
        lo = lo.max(t1.min(t2));
        hi = hi.min(t1.max(t2));
    }
    (lo <= hi + SLACK).then_some(hi.max(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    fn limited() -> SkidSteer {
        let mut robot = SkidSteer::scout2();
        robot.limits.accel_max = 1.0;
        robot.limits.alpha_max = 2.0;
        robot
    }

    #[test]
    fn scout2_defaults() {
        let r = SkidSteer::scout2();
        assert_eq!(r.wheel_radius(), 0.165);
        assert_eq!(r.track(), 0.583);
        assert_relative_eq!(r.expansion_factor(), SkidSteer::SCOUT2_CHI);
        assert!(r.icr().is_symmetric());
    }

    #[test]
    fn straight_line_from_equal_wheels() {
        let r = SkidSteer::scout2();
        let t = r.body_twist(4.0, 4.0);
        assert_relative_eq!(t.v_x, 4.0 * 0.165);
        assert_eq!(t.omega_z, 0.0);
        let path = r.rollout(Pose2::default(), [(1.0, 0.0); 10], 0.5).unwrap();
        assert_relative_eq!(path[10][0], 5.0, epsilon = 1e-12);
        assert_relative_eq!(path[10][1], 0.0);
    }

    #[test]
    fn pure_rotation_from_opposite_wheels() {
        let r = SkidSteer::scout2();
        let t = r.body_twist(-2.0, 2.0);
        assert_eq!(t.v_x, 0.0);
        assert_relative_eq!(t.omega_z, 2.0 * 0.165 / r.y_icr0(), epsilon = 1e-12);
        let end = *r
            .rollout(Pose2::default(), [(0.0, 0.5); 8], 0.25)
            .unwrap()
            .last()
            .unwrap();
        assert_relative_eq!(end[0], 0.0);
        assert_relative_eq!(end[2], 1.0, epsilon = 1e-12);
    }

    #[test]
    fn constant_arc_closes_after_one_turn() {
        let r = SkidSteer::scout2();
        let (v, w, n) = (0.8, 0.4, 400);
        let dt = 2.0 * PI / w / n as f64;
        let path = r
            .rollout(Pose2::new(1.0, -2.0, 0.3), vec![(v, w); n], dt)
            .unwrap();
        let end = path[n];
        assert_relative_eq!(end[0], 1.0, epsilon = 1e-9);
        assert_relative_eq!(end[1], -2.0, epsilon = 1e-9);
        assert_relative_eq!(end[2], 0.3 + 2.0 * PI, epsilon = 1e-9);
        // Every pose sits on the circle of radius v/w.
        let (cx, cy) = (
            1.0 - (v / w) * 0.3_f64.sin(),
            -2.0 + (v / w) * 0.3_f64.cos(),
        );
        for p in &path {
            assert_relative_eq!((p[0] - cx).hypot(p[1] - cy), v / w, epsilon = 1e-9);
        }
    }

    #[test]
    fn symmetric_equals_general_for_symmetric_icrs() {
        let lim = Limits::default();
        let sym = SkidSteer::symmetric(0.2, 0.6, 0.45, lim).unwrap();
        let gen = SkidSteer::new(0.2, 0.6, Icr::new(0.0, 0.45, -0.45).unwrap(), lim).unwrap();
        for (l, r) in [(1.0, 2.0), (-3.0, 0.5), (0.0, 0.0)] {
            let (a, b) = (sym.body_twist(l, r), gen.body_twist(l, r));
            assert_relative_eq!(a.v_x, b.v_x, epsilon = 1e-15);
            assert_relative_eq!(a.omega_z, b.omega_z, epsilon = 1e-15);
            // eq:ctrl_signals_2
            assert_relative_eq!(a.v_x, 0.2 * (l + r) / 2.0, epsilon = 1e-15);
            assert_relative_eq!(a.omega_z, 0.2 * (r - l) / (2.0 * 0.45), epsilon = 1e-15);
        }
    }

    #[test]
    fn hard_stop_under_acceleration_limits_slows_down_gradually() {
        let r = limited();
        let (v, w) = r.saturate_step((1.0, 0.5), (0.0, 0.0), 0.1);
        assert_relative_eq!(v, 0.9, epsilon = 1e-12);
        assert!((w - 0.5).abs() <= 0.2 + 1e-12);
    }

    #[test]
    fn rejects_bad_parameters() {
        assert!(SkidSteer::symmetric(-0.1, 0.5, 0.3, Limits::default()).is_err());
        assert!(SkidSteer::symmetric(0.1, f64::NAN, 0.3, Limits::default()).is_err());
        let bad = Limits {
            v_min: 1.0,
            ..Limits::default()
        };
        assert!(SkidSteer::symmetric(0.1, 0.5, 0.3, bad).is_err());
        let r = SkidSteer::scout2();
        assert!(r.rollout(Pose2::default(), [(f64::NAN, 0.0)], 0.1).is_err());
        assert!(r.rollout(Pose2::default(), [(1.0, 0.0)], 0.0).is_err());
    }

    fn within_limits(r: &SkidSteer, v: f64, w: f64) -> bool {
        let l = r.limits();
        let (wl, wr) = r.wheel_speeds(v, w);
        let eps = 1e-9;
        v <= l.v_max + eps
            && v >= l.v_min - eps
            && w.abs() <= l.omega_max + eps
            && wl.abs() <= l.wheel_omega_max + eps
            && wr.abs() <= l.wheel_omega_max + eps
    }

    proptest! {
        #[test]
        fn inverse_after_direct_is_identity(l in -20.0..20.0f64, r in -20.0..20.0f64,
                                            x in -0.3..0.3f64, yl in 0.1..1.0f64, yr in -1.0..-0.1f64) {
            let robot = SkidSteer::new(0.17, 0.6, Icr::new(x, yl, yr).unwrap(), Limits::default()).unwrap();
            let t = robot.body_twist(l, r);
            let (l2, r2) = robot.wheel_speeds(t.v_x, t.omega_z);
            prop_assert!((l - l2).abs() < 1e-9 && (r - r2).abs() < 1e-9);
            prop_assert!((t.v_y - robot.twist(t.v_x, t.omega_z).v_y).abs() < 1e-12);
        }

        #[test]
        fn saturation_keeps_curvature_and_limits(v in -5.0..5.0f64, w in -3.0..3.0f64) {
            let robot = SkidSteer::scout2();
            let (sv, sw) = robot.saturate(v, w);
            prop_assert!(within_limits(&robot, sv, sw));
            // Same direction in (v, ω): the curvature w/v is kept.
            prop_assert!((sv * w - sw * v).abs() < 1e-9);
            prop_assert!(sv * v >= 0.0 && sw * w >= 0.0);
            if within_limits(&robot, v, w) {
                prop_assert!((sv - v).abs() < 1e-12 && (sw - w).abs() < 1e-12);
            }
        }

        #[test]
        fn step_saturation_meets_every_limit(pv in -1.5..1.5f64, pw in -0.78..0.78f64,
                                             v in -5.0..5.0f64, w in -3.0..3.0f64) {
            let robot = limited();
            let prev = robot.saturate(pv, pw);
            let (sv, sw) = robot.saturate_step(prev, (v, w), 0.1);
            prop_assert!(within_limits(&robot, sv, sw));
            prop_assert!((sv - prev.0).abs() <= 0.1 + 1e-9);
            prop_assert!((sw - prev.1).abs() <= 0.2 + 1e-9);
        }
    }
}
