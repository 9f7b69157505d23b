//! Reeds-Shepp: the shortest forward-and-reverse paths, Reeds & Shepp (1990) §8 as OMPL's
//! `ReedsSheppStateSpace` realises them (see the parent module).

use std::f64::consts::{FRAC_PI_2, PI};

use super::{
    check_query, check_samples, unit_query, wrap_pi, CurvePath, PathSample, Segment, Steer,
};
use crate::error::{check_positive, PlannerError};

/// Threshold below which a negative length counts as zero (as OMPL's `ZERO`).
const RS_ZERO: f64 = 10.0 * f64::EPSILON;

use Steer::{Left as L, Right as R, Straight as S};

/// A unit-radius candidate: steers and signed lengths (radians or unit distances).
#[derive(Clone, Copy)]
struct Cand {
    steers: [Steer; 5],
    len: [f64; 5],
    n: usize,
}

impl Cand {
    fn total(&self) -> f64 {
        self.len[..self.n].iter().map(|l| l.abs()).sum()
    }
}

fn polar(x: f64, y: f64) -> (f64, f64) {
    ((x * x + y * y).sqrt(), y.atan2(x))
}

fn tau_omega(u: f64, v: f64, xi: f64, eta: f64, phi: f64) -> (f64, f64) {
    let delta = wrap_pi(u - v);
    let a = u.sin() - delta.sin();
    let b = u.cos() - delta.cos() - 1.0;
    let t1 = (eta * a - xi * b).atan2(xi * a + eta * b);
    let t2 = 2.0 * (delta.cos() - v.cos() - u.cos()) + 3.0;
    let tau = if t2 < 0.0 {
        wrap_pi(t1 + PI)
    } else {
        wrap_pi(t1)
    };
    (tau, wrap_pi(tau - u + v - phi))
}

// Each base formula solves one word for the unit query (x, y, φ) and returns (t, u, v).

/// 8.1: L+ S+ L+.
fn lp_sp_lp(x: f64, y: f64, phi: f64) -> Option<(f64, f64, f64)> {
    let (u, t) = polar(x - phi.sin(), y - 1.0 + phi.cos());
    if t >= -RS_ZERO {
        let v = wrap_pi(phi - t);
        if v >= -RS_ZERO {
            return Some((t, u, v));
        }
    }
    None
}

/// 8.2: L+ S+ R+.
fn lp_sp_rp(x: f64, y: f64, phi: f64) -> Option<(f64, f64, f64)> {
    let (u1, t1) = polar(x + phi.sin(), y - 1.0 - phi.cos());
    let u1 = u1 * u1;
    if u1 >= 4.0 {
        let u = (u1 - 4.0).sqrt();
        let theta = 2.0f64.atan2(u);
        let t = wrap_pi(t1 + theta);
        let v = wrap_pi(t - phi);
        if t >= -RS_ZERO && v >= -RS_ZERO {
            return Some((t, u, v));
        }
    }
    None
}

/// 8.3/8.4: L+ R- L (the third arc of either sign).
fn lp_rm_l(x: f64, y: f64, phi: f64) -> Option<(f64, f64, f64)> {
    let (u1, theta) = polar(x - phi.sin(), y - 1.0 + phi.cos());
    if u1 <= 4.0 {
        let u = -2.0 * (0.25 * u1).asin();
        let t = wrap_pi(theta + 0.5 * u + PI);
        let v = wrap_pi(phi - t + u);
        if t >= -RS_ZERO && u <= RS_ZERO {
            return Some((t, u, v));
        }
    }
    None
}

/// 8.7: L+ R+ L- R-.
fn lp_rup_lum_rm(x: f64, y: f64, phi: f64) -> Option<(f64, f64, f64)> {
    let xi = x + phi.sin();
    let eta = y - 1.0 - phi.cos();
    let rho = 0.25 * (2.0 + (xi * xi + eta * eta).sqrt());
    if rho <= 1.0 {
        let u = rho.acos();
        let (t, v) = tau_omega(u, -u, xi, eta, phi);
        if t >= -RS_ZERO && v <= RS_ZERO {
            return Some((t, u, v));
        }
    }
    None
}

/// 8.8: L+ R- L- R+.
fn lp_rum_lum_rp(x: f64, y: f64, phi: f64) -> Option<(f64, f64, f64)> {
    let xi = x + phi.sin();
    let eta = y - 1.0 - phi.cos();
    let rho = (20.0 - xi * xi - eta * eta) / 16.0;
    if (0.0..=1.0).contains(&rho) {
        let u = -rho.acos();
        if u >= -FRAC_PI_2 {
            let (t, v) = tau_omega(u, u, xi, eta, phi);
            if t >= -RS_ZERO && v >= -RS_ZERO {
                return Some((t, u, v));
            }
        }
    }
    None
}

/// 8.9: L+ R-(π/2) S- L-.
fn lp_rm_sm_lm(x: f64, y: f64, phi: f64) -> Option<(f64, f64, f64)> {
    let (rho, theta) = polar(x - phi.sin(), y - 1.0 + phi.cos());
    if rho >= 2.0 {
        let r = (rho * rho - 4.0).sqrt();
        let u = 2.0 - r;
        let t = wrap_pi(theta + r.atan2(-2.0));
        let v = wrap_pi(phi - FRAC_PI_2 - t);
        if t >= -RS_ZERO && u <= RS_ZERO && v <= RS_ZERO {
            return Some((t, u, v));
        }
    }
    None
}

/// 8.10: L+ R-(π/2) S- R-.
fn lp_rm_sm_rm(x: f64, y: f64, phi: f64) -> Option<(f64, f64, f64)> {
    let xi = x + phi.sin();
    let eta = y - 1.0 - phi.cos();
    let (rho, theta) = polar(-eta, xi);
    if rho >= 2.0 {
        let t = theta;
        let u = 2.0 - rho;
        let v = wrap_pi(t + FRAC_PI_2 - phi);
        if t >= -RS_ZERO && u <= RS_ZERO && v <= RS_ZERO {
            return Some((t, u, v));
        }
    }
    None
}

/// 8.11: L+ R-(π/2) S- L-(π/2) R+.
fn lp_rm_s_lm_rp(x: f64, y: f64, phi: f64) -> Option<(f64, f64, f64)> {
    let xi = x + phi.sin();
    let eta = y - 1.0 - phi.cos();
    let (rho, _) = polar(xi, eta);
    if rho >= 2.0 {
        let u = 4.0 - (rho * rho - 4.0).sqrt();
        if u <= RS_ZERO {
            let t = wrap_pi(((4.0 - u) * xi - 2.0 * eta).atan2(-2.0 * xi + (u - 4.0) * eta));
            let v = wrap_pi(t - phi);
            if t >= -RS_ZERO && v >= -RS_ZERO {
                return Some((t, u, v));
            }
        }
    }
    None
}

type BaseFormula = fn(f64, f64, f64) -> Option<(f64, f64, f64)>;

/// Pushes the four symmetric variants (identity, time-flip, reflection, both) of one word.
///
/// `make(t, u, v)` turns the base solution into steers and lengths for the unreflected word.
fn push_variants(
    out: &mut Vec<Cand>,
    f: BaseFormula,
    (x, y, phi): (f64, f64, f64),
    make: &dyn Fn(f64, f64, f64) -> ([Steer; 5], [f64; 5], usize),
) {
    for (flip, reflect) in [(false, false), (true, false), (false, true), (true, true)] {
        let qx = if flip { -x } else { x };
        let qy = if reflect { -y } else { y };
        let qphi = if flip ^ reflect { -phi } else { phi };
        if let Some((t, u, v)) = f(qx, qy, qphi) {
            let (mut steers, mut len, n) = make(t, u, v);
            if flip {
                for l in &mut len[..n] {
                    *l = -*l;
                }
            }
            if reflect {
                for s in &mut steers[..n] {
                    *s = s.mirrored();
                }
            }
            out.push(Cand { steers, len, n });
        }
    }
}

fn rs_candidates(x: f64, y: f64, phi: f64) -> Vec<Cand> {
    let mut out = Vec::with_capacity(48);
    let q = (x, y, phi);
    let h = FRAC_PI_2;
    // The "backwards" query: the same path driven from the goal to the start, reversed.
    let (sp, cp) = phi.sin_cos();
    let qb = (x * cp + y * sp, x * sp - y * cp, phi);
    // CSC
    push_variants(&mut out, lp_sp_lp, q, &|t, u, v| {
        ([L, S, L, S, S], [t, u, v, 0.0, 0.0], 3)
    });
    push_variants(&mut out, lp_sp_rp, q, &|t, u, v| {
        ([L, S, R, S, S], [t, u, v, 0.0, 0.0], 3)
    });
    // CCC (C|C|C and C|CC), and backwards (CC|C)
    push_variants(&mut out, lp_rm_l, q, &|t, u, v| {
        ([L, R, L, S, S], [t, u, v, 0.0, 0.0], 3)
    });
    push_variants(&mut out, lp_rm_l, qb, &|t, u, v| {
        ([L, R, L, S, S], [v, u, t, 0.0, 0.0], 3)
    });
    // CCCC
    push_variants(&mut out, lp_rup_lum_rm, q, &|t, u, v| {
        ([L, R, L, R, S], [t, u, -u, v, 0.0], 4)
    });
    push_variants(&mut out, lp_rum_lum_rp, q, &|t, u, v| {
        ([L, R, L, R, S], [t, u, u, v, 0.0], 4)
    });
    // C|C(π/2)SC and backwards CSC(π/2)|C
    push_variants(&mut out, lp_rm_sm_lm, q, &|t, u, v| {
        ([L, R, S, L, S], [t, -h, u, v, 0.0], 4)
    });
    push_variants(&mut out, lp_rm_sm_rm, q, &|t, u, v| {
        ([L, R, S, R, S], [t, -h, u, v, 0.0], 4)
    });
    push_variants(&mut out, lp_rm_sm_lm, qb, &|t, u, v| {
        ([L, S, R, L, S], [v, u, -h, t, 0.0], 4)
    });
    push_variants(&mut out, lp_rm_sm_rm, qb, &|t, u, v| {
        ([R, S, R, L, S], [v, u, -h, t, 0.0], 4)
    });
    // C|C(π/2)SC(π/2)|C
    push_variants(&mut out, lp_rm_s_lm_rp, q, &|t, u, v| {
        ([L, R, S, L, R], [t, -h, u, -h, v], 5)
    });
    out
}

fn to_path(c: &Cand, r: f64) -> CurvePath {
    CurvePath {
        segments: (0..c.n)
            .map(|i| Segment {
                steer: c.steers[i],
                length: c.len[i] * r,
            })
            .collect(),
        radius: r,
    }
}

/// Reeds-Shepp paths for a robot that drives forward and in reverse with turning radius
/// `radius` (m), the non-holonomic-without-obstacles distance of hybrid A*.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReedsShepp {
    radius: f64,
}

impl ReedsShepp {
    /// A solver for turning radius `radius` (m, finite and > 0).
    pub fn new(radius: f64) -> Result<Self, PlannerError> {
        check_positive("radius", radius)?;
        Ok(Self { radius })
    }

    /// The turning radius (m).
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The shortest path from `start` to `goal` (poses `[x, y, θ]`); always exists.
    pub fn shortest(&self, start: [f64; 3], goal: [f64; 3]) -> Result<CurvePath, PlannerError> {
        check_query(start, goal, self.radius)?;
        Ok(self.shortest_unchecked(start, goal))
    }

    pub(crate) fn shortest_unchecked(&self, start: [f64; 3], goal: [f64; 3]) -> CurvePath {
        let (x, y, phi) = unit_query(start, goal, self.radius);
        let best = shortest_unit(x, y, phi);
        to_path(&best, self.radius)
    }

    /// The length (m) of the shortest path, exact.
    pub fn distance(&self, start: [f64; 3], goal: [f64; 3]) -> Result<f64, PlannerError> {
        check_query(start, goal, self.radius)?;
        Ok(self.distance_unchecked(start, goal))
    }

    pub(crate) fn distance_unchecked(&self, start: [f64; 3], goal: [f64; 3]) -> f64 {
        let (x, y, phi) = unit_query(start, goal, self.radius);
        self.radius * unit_rs_length(x, y, phi)
    }

    /// Every candidate path of every word whose formula has a solution for this query, not only
    /// the shortest; each reaches the goal. Useful to test formulas and to try alternatives
    /// when the shortest path collides.
    pub fn all_paths(
        &self,
        start: [f64; 3],
        goal: [f64; 3],
    ) -> Result<Vec<CurvePath>, PlannerError> {
        check_query(start, goal, self.radius)?;
        let (x, y, phi) = unit_query(start, goal, self.radius);
        Ok(rs_candidates(x, y, phi)
            .iter()
            .map(|c| to_path(c, self.radius))
            .collect())
    }

    /// The shortest path sampled from `start` at spacing at most `step` (m).
    pub fn sample(
        &self,
        start: [f64; 3],
        goal: [f64; 3],
        step: f64,
    ) -> Result<Vec<PathSample>, PlannerError> {
        let path = self.shortest(start, goal)?;
        check_samples(&path, step)?;
        Ok(path.sample(start, step))
    }
}

fn shortest_unit(x: f64, y: f64, phi: f64) -> Cand {
    let cands = rs_candidates(x, y, phi);
    let mut best = Cand {
        steers: [S; 5],
        len: [0.0; 5],
        n: 0,
    };
    let mut best_len = f64::INFINITY;
    for c in &cands {
        let l = c.total();
        if l < best_len {
            best_len = l;
            best = *c;
        }
    }
    best
}

/// Length of the shortest unit-radius Reeds-Shepp path to `(x, y, φ)`.
pub(crate) fn unit_rs_length(x: f64, y: f64, phi: f64) -> f64 {
    shortest_unit(x, y, phi).total()
}
