//! Dubins: the shortest forward-only paths, Shkel & Lumelsky (2001) (see the parent module).

use std::f64::consts::TAU;

use super::{check_query, check_samples, unit_query, CurvePath, PathSample, Segment, Steer};
use crate::error::{check_positive, PlannerError};
use Steer::{Left as L, Right as R, Straight as S};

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
