//! Time parameterisation of a path under speed, yaw-rate and acceleration limits, and sampling
//! the result at given times (e.g. the network's τo prediction times).
//!
//! The path is split where the driving direction changes (cusps and turns on the spot); the
//! robot is at rest at every split and at both ends. Along a translating piece the speed at each
//! pose is capped by the direction's speed limit and by `ω_max / κ` (κ from the neighbouring
//! intervals' heading change per metre); a forward and a backward pass then enforce
//! `accel_max` (`v² ≤ v_prev² + 2 a Δs`). Turns on the spot use the same passes on the heading
//! with `omega_max` and `alpha_max`. Each interval is taken at constant acceleration, so its
//! duration is `2 Δs / (v_a + v_b)`. Poses between samples are interpolated linearly.

use octopath_kinematics::Limits;

use crate::collision::angle_diff;
use crate::error::{check_finite, PlannerError};

/// The limits used for time parameterisation (SI units; infinite switches a limit off, but the
/// speed limits must be finite and positive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityLimits {
    /// Largest forward speed (m/s).
    pub v_forward: f64,
    /// Largest reverse speed magnitude (m/s).
    pub v_reverse: f64,
    /// Largest yaw rate (rad/s).
    pub omega_max: f64,
    /// Largest acceleration magnitude (m/s²).
    pub accel_max: f64,
    /// Largest yaw acceleration magnitude (rad/s²).
    pub alpha_max: f64,
}

impl VelocityLimits {
    /// From the kinematics crate's [`Limits`]; a robot that cannot reverse gets `v_reverse` 0
    /// (reverse pieces then make [`time_parameterise`] fail).
    pub fn from_limits(l: &Limits) -> Self {
        Self {
            v_forward: l.v_max,
            v_reverse: -l.v_min,
            omega_max: l.omega_max,
            accel_max: l.accel_max,
            alpha_max: l.alpha_max,
        }
    }
}

/// A time-parameterised path.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Times (s) of the poses, from 0, non-decreasing.
    pub t: Vec<f64>,
    /// Poses `[x, y, θ]`.
    pub poses: Vec<[f64; 3]>,
    /// Signed forward speed (m/s) at each pose.
    pub v: Vec<f64>,
    /// Yaw rate (rad/s) at each pose (average of the adjacent intervals).
    pub omega: Vec<f64>,
}

impl Trajectory {
    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        self.t.last().copied().unwrap_or(0.0)
    }

    /// The poses at `times` (s), interpolated linearly (θ along the shorter way); times before 0
    /// give the first pose, after the end the last.
    pub fn sample(&self, times: &[f64]) -> Vec<[f64; 3]> {
        times.iter().map(|&t| self.pose_at(t)).collect()
    }

    /// The pose at time `t` (s).
    pub fn pose_at(&self, t: f64) -> [f64; 3] {
        let n = self.t.len();
        if n == 0 {
            return [0.0; 3];
        }
        if t.is_nan() || t <= self.t[0] {
            return self.poses[0];
        }
        if t >= self.t[n - 1] {
            return self.poses[n - 1];
        }
        let i = self.t.partition_point(|&x| x <= t).clamp(1, n - 1);
        let (t0, t1) = (self.t[i - 1], self.t[i]);
        let a = if t1 > t0 { (t - t0) / (t1 - t0) } else { 1.0 };
        let (p, q) = (self.poses[i - 1], self.poses[i]);
        [
            p[0] + a * (q[0] - p[0]),
            p[1] + a * (q[1] - p[1]),
            p[2] + a * angle_diff(q[2], p[2]),
        ]
    }
}

fn check_limit(name: &'static str, v: f64, must_be_finite: bool) -> Result<(), PlannerError> {
    if v.is_nan() || v <= 0.0 || (must_be_finite && !v.is_finite()) {
        return Err(PlannerError::InvalidParameter {
            name,
            reason: format!(
                "must be > 0{}, got {v}",
                if must_be_finite { " and finite" } else { "" }
            ),
        });
    }
    Ok(())
}

/// Time-parameterises `poses` with `directions` (as in [`crate::Plan`]: the motion into each
/// pose, `1` forward, `-1` reverse, `0` on the spot).
pub fn time_parameterise(
    poses: &[[f64; 3]],
    directions: &[i8],
    limits: &VelocityLimits,
) -> Result<Trajectory, PlannerError> {
    if poses.is_empty() {
        return Err(PlannerError::InvalidParameter {
            name: "poses",
            reason: "is empty: a trajectory needs at least one pose".into(),
        });
    }
    if poses.len() != directions.len() {
        return Err(PlannerError::ShapeMismatch {
            name: "directions",
            expected: poses.len(),
            got: directions.len(),
        });
    }
    for (i, p) in poses.iter().enumerate() {
        check_finite("poses", p).map_err(|_| PlannerError::NonFinite {
            name: "poses",
            index: 3 * i,
        })?;
    }
    check_limit("omega_max", limits.omega_max, false)?;
    check_limit("accel_max", limits.accel_max, false)?;
    check_limit("alpha_max", limits.alpha_max, false)?;
    let n = poses.len();
    let mut t = vec![0.0; n];
    let mut v = vec![0.0; n];
    let mut omega = vec![0.0; n];
    if n < 2 {
        return Ok(Trajectory {
            t,
            poses: poses.to_vec(),
            v,
            omega,
        });
    }
    // intervals k = 1..n: from pose k-1 to k
    let mut i = 1;
    while i < n {
        let dir = directions[i];
        let mut j = i;
        while j + 1 < n && directions[j + 1] == dir {
            j += 1;
        }
        // run of intervals i..=j, poses i-1..=j
        let m = j - i + 1;
        let mut prog = Vec::with_capacity(m); // progress per interval (m or rad)
        let mut cap_int = Vec::with_capacity(m);
        let (vmax, amax) = match dir {
            0 => (limits.omega_max, limits.alpha_max),
            d => {
                let vm = if d > 0 {
                    limits.v_forward
                } else {
                    limits.v_reverse
                };
                check_limit(if d > 0 { "v_forward" } else { "v_reverse" }, vm, true)?;
                (vm, limits.accel_max)
            }
        };
        if !vmax.is_finite() {
            return Err(PlannerError::InvalidParameter {
                name: "omega_max",
                reason: "must be finite for turns on the spot".into(),
            });
        }
        for k in i..=j {
            let (a, b) = (poses[k - 1], poses[k]);
            let ds = (b[0] - a[0]).hypot(b[1] - a[1]);
            let dth = angle_diff(b[2], a[2]).abs();
            if dir == 0 {
                prog.push(dth);
                cap_int.push(vmax);
            } else {
                prog.push(ds);
                let c = if dth > 1e-12 && ds > 0.0 {
                    limits.omega_max * ds / dth
                } else {
                    f64::INFINITY
                };
                cap_int.push(vmax.min(c));
            }
        }
        // speeds at poses i-1..=j (local index 0..=m), rest at both ends
        let mut sp = vec![0.0; m + 1];
        for q in 1..m {
            sp[q] = cap_int[q - 1].min(cap_int[q]);
        }
        for q in 1..=m {
            let lim = (sp[q - 1] * sp[q - 1] + 2.0 * amax * prog[q - 1]).sqrt();
            if sp[q] > lim {
                sp[q] = lim;
            }
        }
        for q in (0..m).rev() {
            let lim = (sp[q + 1] * sp[q + 1] + 2.0 * amax * prog[q]).sqrt();
            if sp[q] > lim {
                sp[q] = lim;
            }
        }
        for q in 1..=m {
            let d = prog[q - 1];
            let vs = sp[q - 1] + sp[q];
            let dt = if d <= 0.0 {
                0.0
            } else if vs > 0.0 {
                2.0 * d / vs
            } else if amax.is_finite() {
                2.0 * (d / amax).sqrt()
            } else {
                d / cap_int[q - 1]
            };
            let k = i - 1 + q;
            t[k] = t[k - 1] + dt;
            if dir != 0 {
                v[k] = sp[q] * dir as f64;
            }
        }
        i = j + 1;
    }
    for (k, om) in omega.iter_mut().enumerate() {
        let mut w = 0.0;
        let mut c = 0.0;
        for (a, b) in [(k.wrapping_sub(1), k), (k, k + 1)] {
            if a < n && b < n && t[b] > t[a] {
                w += angle_diff(poses[b][2], poses[a][2]) / (t[b] - t[a]);
                c += 1.0;
            }
        }
        *om = if c > 0.0 { w / c } else { 0.0 };
    }
    Ok(Trajectory {
        t,
        poses: poses.to_vec(),
        v,
        omega,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lim() -> VelocityLimits {
        VelocityLimits {
            v_forward: 1.0,
            v_reverse: 0.5,
            omega_max: 0.5,
            accel_max: 0.5,
            alpha_max: 1.0,
        }
    }

    #[test]
    fn straight_line_trapezoid() {
        let poses: Vec<[f64; 3]> = (0..=100).map(|i| [0.1 * i as f64, 0.0, 0.0]).collect();
        let dirs = vec![1i8; 101];
        let tr = time_parameterise(&poses, &dirs, &lim()).unwrap();
        // 10 m: accelerate 1 m (2 s), cruise 8 m (8 s), brake 1 m (2 s)
        assert!((tr.duration() - 12.0).abs() < 0.05, "{}", tr.duration());
        assert!(tr.v.iter().all(|&v| v <= 1.0 + 1e-12));
        let mid = tr.sample(&[6.0])[0];
        assert!((mid[0] - 5.0).abs() < 0.05);
        assert_eq!(tr.sample(&[-1.0, 100.0]), vec![poses[0], poses[100]]);
    }

    #[test]
    fn yaw_rate_and_turns_on_the_spot() {
        // quarter circle of radius 0.5 at ≤ 0.5 rad/s → v ≤ 0.25 m/s
        let mut poses: Vec<[f64; 3]> = (0..=90)
            .map(|i| {
                let a = (i as f64).to_radians();
                [0.5 * a.sin(), 0.5 * (1.0 - a.cos()), a]
            })
            .collect();
        let mut dirs = vec![1i8; 91];
        for i in 1..=18 {
            poses.push([
                poses[90][0],
                poses[90][1],
                poses[90][2] + (5.0 * i as f64).to_radians(),
            ]);
            dirs.push(0);
        }
        let tr = time_parameterise(&poses, &dirs, &lim()).unwrap();
        for k in 1..tr.t.len() {
            let dt = tr.t[k] - tr.t[k - 1];
            assert!(dt > 0.0);
            let dth = angle_diff(poses[k][2], poses[k - 1][2]).abs();
            assert!(dth / dt <= 0.5 * 1.2 + 1e-9, "yaw rate {} at {k}", dth / dt);
        }
        assert_eq!(tr.v[90], 0.0);
    }
}
