//! Shortest paths for car-like robots without obstacles: Reeds-Shepp (forward and reverse) and
//! Dubins (forward only).
//!
//! Both are computed in the start frame with unit turning radius and scaled back: a query from
//! `(x0, y0, θ0)` to `(x1, y1, θ1)` with radius `r` is the unit-radius query to
//! `(R(−θ0)(x1 − x0, y1 − y0)/r, θ1 − θ0)`. A path is a list of at most five [`Segment`]s, each
//! an arc to the left, an arc to the right or a straight piece, with a *signed* length in metres:
//! negative lengths are driven in reverse. Lengths are exact (closed form); sampling integrates
//! the arcs in closed form too, so the sampled end equals the goal to rounding.
//!
//! Reeds-Shepp follows Reeds & Shepp (1990), §8, with the corrections used by OMPL's
//! `ReedsSheppStateSpace` (formulas 8.1–8.11 under the time-flip, reflection and backwards
//! symmetries), which together realise the 48 words of the paper's table. Dubins follows
//! Shkel & Lumelsky (2001): the six words LSL, RSR, LSR, RSL, RLR, LRL.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use crate::error::{check_finite, check_positive, PlannerError};

/// How a path segment steers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Steer {
    /// Arc turning counter-clockwise when driven forward.
    Left,
    /// Straight line.
    Straight,
    /// Arc turning clockwise when driven forward.
    Right,
}

impl Steer {
    /// The letter used in word names: `L`, `S` or `R`.
    pub fn letter(self) -> char {
        match self {
            Steer::Left => 'L',
            Steer::Straight => 'S',
            Steer::Right => 'R',
        }
    }

    /// Signed curvature of the unit-radius segment driven forward (+1, 0, −1).
    pub fn unit_curvature(self) -> f64 {
        match self {
            Steer::Left => 1.0,
            Steer::Straight => 0.0,
            Steer::Right => -1.0,
        }
    }

    fn mirrored(self) -> Self {
        match self {
            Steer::Left => Steer::Right,
            Steer::Straight => Steer::Straight,
            Steer::Right => Steer::Left,
        }
    }
}

/// One piece of a [`CurvePath`]: a steer and a signed length (m); negative means reverse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// How it steers.
    pub steer: Steer,
    /// Signed length in metres; the sign is the driving direction.
    pub length: f64,
}

/// A point sampled along a path: the pose and the driving direction of the piece it lies on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathSample {
    /// Pose `[x, y, θ]` (m, m, rad); θ is continuous (not wrapped).
    pub pose: [f64; 3],
    /// +1 forward, −1 reverse.
    pub direction: i8,
    /// Arc length from the path's start (m).
    pub s: f64,
}

/// A Reeds-Shepp or Dubins path: segments with signed lengths and the turning radius.
#[derive(Debug, Clone, PartialEq)]
pub struct CurvePath {
    /// The pieces in driving order; zero-length pieces are kept (the word's shape stays visible).
    pub segments: Vec<Segment>,
    /// Turning radius of the arcs (m).
    pub radius: f64,
}

impl CurvePath {
    /// Total length (m): the sum of the absolute segment lengths.
    pub fn length(&self) -> f64 {
        self.segments.iter().map(|s| s.length.abs()).sum()
    }

    /// The word, e.g. `"L+R-L+"` or `"L+S+R+"`, skipping pieces shorter than `1e-9` m.
    ///
    /// Used to name which of the 48 Reeds-Shepp (or 6 Dubins) words a path realises.
    pub fn word(&self) -> String {
        let mut w = String::new();
        for s in &self.segments {
            if s.length.abs() > 1e-9 {
                w.push(s.steer.letter());
                w.push(if s.length > 0.0 { '+' } else { '-' });
            }
        }
        w
    }

    /// Number of direction switches (cusps) along the path.
    pub fn cusps(&self) -> usize {
        let signs: Vec<bool> = self
            .segments
            .iter()
            .filter(|s| s.length.abs() > 1e-9)
            .map(|s| s.length > 0.0)
            .collect();
        signs.windows(2).filter(|w| w[0] != w[1]).count()
    }

    /// The pose after driving the path from `start` (closed form).
    pub fn end_pose(&self, start: [f64; 3]) -> [f64; 3] {
        let mut p = start;
        for s in &self.segments {
            p = advance(p, s.steer, s.length, self.radius);
        }
        p
    }

    /// The pose at arc length `s` (clamped to `[0, length]`) from `start`.
    pub fn pose_at(&self, start: [f64; 3], s: f64) -> [f64; 3] {
        let mut rest = s.max(0.0);
        let mut p = start;
        for seg in &self.segments {
            let l = seg.length.abs();
            if rest <= l {
                return advance(p, seg.steer, rest * seg.length.signum(), self.radius);
            }
            p = advance(p, seg.steer, seg.length, self.radius);
            rest -= l;
        }
        p
    }

    /// Samples the path from `start` at spacing at most `step` metres, both ends included.
    ///
    /// Every segment's end is sampled as well, so cusps appear exactly and each sample's
    /// `direction` is that of the segment it ends; the last sample is the closed-form end pose.
    pub fn sample(&self, start: [f64; 3], step: f64) -> Vec<PathSample> {
        let step = if step.is_finite() && step > 0.0 {
            step
        } else {
            self.length().max(1e-9)
        };
        let first_dir = self
            .segments
            .iter()
            .find(|s| s.length.abs() > 1e-12)
            .map_or(1, |s| if s.length < 0.0 { -1 } else { 1 });
        let mut out = vec![PathSample {
            pose: start,
            direction: first_dir,
            s: 0.0,
        }];
        let mut p = start;
        let mut s0 = 0.0;
        for seg in &self.segments {
            let l = seg.length.abs();
            if l <= 1e-12 {
                continue;
            }
            let dir = if seg.length < 0.0 { -1 } else { 1 };
            let n = (l / step).ceil().max(1.0) as usize;
            for k in 1..=n {
                let d = l * k as f64 / n as f64;
                out.push(PathSample {
                    pose: advance(p, seg.steer, d * dir as f64, self.radius),
                    direction: dir,
                    s: s0 + d,
                });
            }
            p = advance(p, seg.steer, seg.length, self.radius);
            s0 += l;
        }
        out
    }

    /// The path cut after arc length `s` (the prefix), used for steering with a step size.
    pub fn truncated(&self, s: f64) -> CurvePath {
        let mut rest = s.max(0.0);
        let mut segments = Vec::new();
        for seg in &self.segments {
            let l = seg.length.abs();
            if rest >= l {
                segments.push(*seg);
                rest -= l;
            } else {
                segments.push(Segment {
                    steer: seg.steer,
                    length: rest * seg.length.signum(),
                });
                break;
            }
        }
        CurvePath {
            segments,
            radius: self.radius,
        }
    }
}

/// Drives `signed_len` metres of one steer from pose `p` with turning radius `r` (closed form).
#[inline]
pub(crate) fn advance(p: [f64; 3], steer: Steer, signed_len: f64, r: f64) -> [f64; 3] {
    let [x, y, th] = p;
    match steer {
        Steer::Straight => {
            let (s, c) = th.sin_cos();
            [x + signed_len * c, y + signed_len * s, th]
        }
        Steer::Left => {
            let d = signed_len / r;
            let (s0, c0) = th.sin_cos();
            let (s1, c1) = (th + d).sin_cos();
            [x + r * (s1 - s0), y + r * (c0 - c1), th + d]
        }
        Steer::Right => {
            let d = signed_len / r;
            let (s0, c0) = th.sin_cos();
            let (s1, c1) = (th - d).sin_cos();
            [x + r * (s0 - s1), y + r * (c1 - c0), th - d]
        }
    }
}

/// `x` wrapped to `(−π, π]`-ish as OMPL's `mod2pi` (a remainder, then one correction).
#[inline]
fn wrap_pi(x: f64) -> f64 {
    let mut v = x % TAU;
    if v < -PI {
        v += TAU;
    } else if v > PI {
        v -= TAU;
    }
    v
}

/// The unit-radius query `(x, y, φ)`: the goal in the start frame divided by the radius.
fn unit_query(start: [f64; 3], goal: [f64; 3], r: f64) -> (f64, f64, f64) {
    let (dx, dy) = (goal[0] - start[0], goal[1] - start[1]);
    let (s, c) = start[2].sin_cos();
    (
        (c * dx + s * dy) / r,
        (-s * dx + c * dy) / r,
        goal[2] - start[2],
    )
}

/// Largest start–goal separation, in turning radii, that a curve query accepts. Beyond it the
/// squared unit coordinates lose the precision the formulas' angles need (and past about 1e154
/// they overflow to infinity, which turned lengths into NaN or −0).
pub const MAX_SEPARATION_RADII: f64 = 1e9;

/// Most samples [`ReedsShepp::sample`] and [`Dubins::sample`] return (16 Mi poses, 400 MiB);
/// a step that would need more is refused instead of exhausting memory.
pub const MAX_CURVE_SAMPLES: usize = 1 << 24;

fn check_query(start: [f64; 3], goal: [f64; 3], r: f64) -> Result<(), PlannerError> {
    check_positive("radius", r)?;
    check_finite("start", &start)?;
    check_finite("goal", &goal)?;
    let d = (goal[0] - start[0]).hypot(goal[1] - start[1]);
    let radii = d / r;
    if radii.is_nan() || radii > MAX_SEPARATION_RADII {
        return Err(PlannerError::InvalidParameter {
            name: "goal",
            reason: format!(
                "lies {d:e} m from the start pose, more than {MAX_SEPARATION_RADII:e} turning \
                 radii ({r} m)"
            ),
        });
    }
    Ok(())
}

/// Refuses a `step` that would sample `path` into more than [`MAX_CURVE_SAMPLES`] poses.
fn check_samples(path: &CurvePath, step: f64) -> Result<(), PlannerError> {
    check_positive("step", step)?;
    // one sample per `step` of every segment plus each segment's end (and the start)
    let n: f64 = path
        .segments
        .iter()
        .map(|s| (s.length.abs() / step).ceil() + 1.0)
        .sum::<f64>()
        + 1.0;
    if n > MAX_CURVE_SAMPLES as f64 {
        return Err(PlannerError::InvalidParameter {
            name: "step",
            reason: format!(
                "{step} m would sample the {:.6} m path into {n:.3e} poses, more than the \
                 limit of {MAX_CURVE_SAMPLES}",
                path.length()
            ),
        });
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Reeds-Shepp
// ---------------------------------------------------------------------------------------------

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

// ---------------------------------------------------------------------------------------------
// Dubins
// ---------------------------------------------------------------------------------------------

fn mod2pi(x: f64) -> f64 {
    let v = x - TAU * (x / TAU).floor();
    if v >= TAU {
        0.0
    } else {
        v
    }
}

/// All solvable Dubins words for the unit query with normalised distance `d` and the start and
/// goal headings `a`, `b` relative to the line between them.
fn dubins_candidates(d: f64, a: f64, b: f64) -> Vec<([Steer; 3], [f64; 3])> {
    let (sa, ca) = a.sin_cos();
    let (sb, cb) = b.sin_cos();
    let cab = (a - b).cos();
    let mut out = Vec::with_capacity(6);
    // LSL
    let p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sa - sb);
    if p2 >= 0.0 {
        let tmp = (cb - ca).atan2(d + sa - sb);
        out.push(([L, S, L], [mod2pi(tmp - a), p2.sqrt(), mod2pi(b - tmp)]));
    }
    // RSR
    let p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sb - sa);
    if p2 >= 0.0 {
        let tmp = (ca - cb).atan2(d - sa + sb);
        out.push(([R, S, R], [mod2pi(a - tmp), p2.sqrt(), mod2pi(tmp - b)]));
    }
    // LSR
    let p2 = -2.0 + d * d + 2.0 * cab + 2.0 * d * (sa + sb);
    if p2 >= 0.0 {
        let p = p2.sqrt();
        let tmp = (-ca - cb).atan2(d + sa + sb) - (-2.0f64).atan2(p);
        out.push(([L, S, R], [mod2pi(tmp - a), p, mod2pi(tmp - b)]));
    }
    // RSL
    let p2 = -2.0 + d * d + 2.0 * cab - 2.0 * d * (sa + sb);
    if p2 >= 0.0 {
        let p = p2.sqrt();
        let tmp = (ca + cb).atan2(d - sa - sb) - 2.0f64.atan2(p);
        out.push(([R, S, L], [mod2pi(a - tmp), p, mod2pi(b - tmp)]));
    }
    // RLR
    let c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0;
    if c.abs() <= 1.0 {
        let p = mod2pi(TAU - c.acos());
        let t = mod2pi(a - (ca - cb).atan2(d - sa + sb) + 0.5 * p);
        out.push(([R, L, R], [t, p, mod2pi(a - b - t + p)]));
    }
    // LRL
    let c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0;
    if c.abs() <= 1.0 {
        let p = mod2pi(TAU - c.acos());
        let t = mod2pi(-a - (ca - cb).atan2(d + sa - sb) + 0.5 * p);
        out.push(([L, R, L], [t, p, mod2pi(b - a - t + p)]));
    }
    out
}

fn dubins_unit(x: f64, y: f64, phi: f64) -> Vec<([Steer; 3], [f64; 3])> {
    let d = (x * x + y * y).sqrt();
    let th = if d > 0.0 { y.atan2(x) } else { 0.0 };
    dubins_candidates(d, mod2pi(-th), mod2pi(phi - th))
}

/// Length of the shortest unit-radius Dubins path to `(x, y, φ)`.
pub(crate) fn unit_dubins_length(x: f64, y: f64, phi: f64) -> f64 {
    dubins_unit(x, y, phi)
        .iter()
        .map(|(_, l)| l[0] + l[1] + l[2])
        .fold(f64::INFINITY, f64::min)
}

/// Dubins paths for a forward-only robot with turning radius `radius` (m): the
/// non-holonomic heuristic and analytic expansion when reversing is not allowed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dubins {
    radius: f64,
}

impl Dubins {
    /// A solver for turning radius `radius` (m, finite and > 0).
    pub fn new(radius: f64) -> Result<Self, PlannerError> {
        check_positive("radius", radius)?;
        Ok(Self { radius })
    }

    /// The turning radius (m).
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// All solvable words for this query (up to six), each reaching the goal.
    pub fn all_paths(
        &self,
        start: [f64; 3],
        goal: [f64; 3],
    ) -> Result<Vec<CurvePath>, PlannerError> {
        check_query(start, goal, self.radius)?;
        let (x, y, phi) = unit_query(start, goal, self.radius);
        Ok(dubins_unit(x, y, phi)
            .into_iter()
            .map(|(st, l)| CurvePath {
                segments: (0..3)
                    .map(|i| Segment {
                        steer: st[i],
                        length: l[i] * self.radius,
                    })
                    .collect(),
                radius: self.radius,
            })
            .collect())
    }

    /// The shortest forward-only path from `start` to `goal`.
    pub fn shortest(&self, start: [f64; 3], goal: [f64; 3]) -> Result<CurvePath, PlannerError> {
        let all = self.all_paths(start, goal)?;
        let mut best: Option<CurvePath> = None;
        for p in all {
            if best.as_ref().is_none_or(|b| p.length() < b.length()) {
                best = Some(p);
            }
        }
        // LSL and RSR always have a solution (p² ≥ 0 by the triangle inequality), so `best`
        // is set; the fallback keeps this total even for rounding corner cases.
        Ok(best.unwrap_or(CurvePath {
            segments: Vec::new(),
            radius: self.radius,
        }))
    }

    pub(crate) fn shortest_unchecked(&self, start: [f64; 3], goal: [f64; 3]) -> CurvePath {
        self.shortest(start, goal).unwrap_or(CurvePath {
            segments: Vec::new(),
            radius: self.radius,
        })
    }

    /// The length (m) of the shortest forward-only path, exact.
    pub fn distance(&self, start: [f64; 3], goal: [f64; 3]) -> Result<f64, PlannerError> {
        check_query(start, goal, self.radius)?;
        let (x, y, phi) = unit_query(start, goal, self.radius);
        Ok(self.radius * unit_dubins_length(x, y, phi))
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
