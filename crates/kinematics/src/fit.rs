//! Least-squares fit of the ICR model's parameters from logged data.
//!
//! The paper notes that `r` and `y_ICR0` "can be calculated experimentally". With logged wheel
//! speeds `ω_l, ω_r` and a measured yaw rate `ω_z` (a gyro, or differentiated ground truth),
//! eq. `eq:ctrl_signals_2` reads `ω_z = k · r (ω_r − ω_l)` with `k = 1 / (2 y_ICR0)`, which is
//! linear in `k`: its least-squares solution is `k = Σ d ω_z / Σ d²` with `d = r (ω_r − ω_l)`.
//! When forward speeds are logged too, `v_x = r (ω_l + ω_r) / 2` first gives `r` the same way.

use crate::error::{check_finite, check_positive, KinematicsError};

/// The result of [`fit_icr`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IcrFit {
    /// Fitted `y_ICR0` (m).
    pub y_icr0: f64,
    /// Expansion factor `χ = 2 y_ICR0 / track`.
    pub chi: f64,
    /// Wheel radius used (m): fitted when forward speeds were given, else the one passed in.
    pub wheel_radius: f64,
    /// Root-mean-square yaw-rate residual of the fit (rad/s).
    pub rms_yaw_rate: f64,
    /// Number of samples used.
    pub samples: usize,
}

/// Fits `y_ICR0` (and `r` when `v_x` is given) from logged wheel speeds (rad/s), measured yaw
/// rates (rad/s) and optionally measured forward speeds (m/s).
pub fn fit_icr(
    wheel_radius: f64,
    track: f64,
    omega_l: &[f64],
    omega_r: &[f64],
    yaw_rate: &[f64],
    v_x: Option<&[f64]>,
) -> Result<IcrFit, KinematicsError> {
    check_positive("wheel_radius", wheel_radius)?;
    check_positive("track", track)?;
    let n = omega_l.len();
    for (name, len) in [("omega_r", omega_r.len()), ("yaw_rate", yaw_rate.len())] {
        if len != n {
            return Err(KinematicsError::LengthMismatch {
                a: "omega_l",
                len_a: n,
                b: name,
                len_b: len,
            });
        }
    }
    check_finite("omega_l", omega_l)?;
    check_finite("omega_r", omega_r)?;
    check_finite("yaw_rate", yaw_rate)?;
    if n < 2 {
        return Err(KinematicsError::Degenerate(format!(
            "need at least 2 samples, got {n}"
        )));
    }

    let radius = match v_x {
        None => wheel_radius,
        Some(v) => {
            if v.len() != n {
                return Err(KinematicsError::LengthMismatch {
                    a: "omega_l",
                    len_a: n,
                    b: "v_x",
                    len_b: v.len(),
                });
            }
            check_finite("v_x", v)?;
            let mean_wheel = omega_l.iter().zip(omega_r).map(|(l, r)| 0.5 * (l + r));
            let (num, den) = mean_wheel
                .zip(v)
                .fold((0.0, 0.0), |(a, b), (s, v)| (a + s * v, b + s * s));
            let r = num / den;
            if !(den > 0.0 && r.is_finite() && r > 0.0) {
                return Err(KinematicsError::Degenerate(
                    "the wheels never turned forward consistently; cannot fit the radius".into(),
                ));
            }
            r
        }
    };

    let diff: Vec<f64> = omega_l
        .iter()
        .zip(omega_r)
        .map(|(l, r)| radius * (r - l))
        .collect();
    let (num, den) = diff
        .iter()
        .zip(yaw_rate)
        .fold((0.0, 0.0), |(a, b), (d, w)| (a + d * w, b + d * d));
    let k = num / den;
    if !(den > 0.0 && k.is_finite() && k > 0.0) {
        return Err(KinematicsError::Degenerate(
            "the logged yaw rates do not follow the wheel-speed difference (did the robot turn?)"
                .into(),
        ));
    }
    let rss: f64 = diff
        .iter()
        .zip(yaw_rate)
        .map(|(d, w)| (w - k * d).powi(2))
        .sum();
    let y_icr0 = 0.5 / k;
    Ok(IcrFit {
        y_icr0,
        chi: 2.0 * y_icr0 / track,
        wheel_radius: radius,
        rms_yaw_rate: (rss / n as f64).sqrt(),
        samples: n,
    })
}
