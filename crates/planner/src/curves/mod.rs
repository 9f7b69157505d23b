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

use std::f64::consts::{PI, TAU};

use crate::error::{check_finite, check_positive, PlannerError};

mod dubins;
mod reeds_shepp;

pub(crate) use dubins::unit_dubins_length;
pub use dubins::Dubins;
pub(crate) use reeds_shepp::unit_rs_length;
pub use reeds_shepp::ReedsShepp;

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
    advance_sc(p, p[2].sin_cos(), steer, signed_len, r).0
}

/// [`advance`] with `(sin, cos)` of `p`'s heading already known; also returns `(sin, cos)` of
/// the end pose's heading. Bit for bit what [`advance`] and `end[2].sin_cos()` give: an arc's
/// end heading is the argument its sine and cosine are taken of, a straight's is `p`'s.
#[inline]
pub(crate) fn advance_sc(
    p: [f64; 3],
    (s0, c0): (f64, f64),
    steer: Steer,
    signed_len: f64,
    r: f64,
) -> ([f64; 3], (f64, f64)) {
    let [x, y, th] = p;
    match steer {
        Steer::Straight => ([x + signed_len * c0, y + signed_len * s0, th], (s0, c0)),
        Steer::Left => {
            let d = signed_len / r;
            let (s1, c1) = (th + d).sin_cos();
            ([x + r * (s1 - s0), y + r * (c0 - c1), th + d], (s1, c1))
        }
        Steer::Right => {
            let d = signed_len / r;
            let (s1, c1) = (th - d).sin_cos();
            ([x + r * (s0 - s1), y + r * (c1 - c0), th - d], (s1, c1))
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

#[cfg(test)]
mod advance_tests {
    use super::*;

    #[test]
    fn advance_sc_is_advance_and_its_sin_cos_bit_for_bit() {
        let mut rng = crate::rng::Rng::new(3);
        for _ in 0..20_000 {
            let p = [
                rng.range(-50.0, 50.0),
                rng.range(-50.0, 50.0),
                rng.range(-7.0, 7.0),
            ];
            let steer = [Steer::Left, Steer::Straight, Steer::Right][rng.below(3)];
            let (len, r) = (rng.range(-12.0, 12.0), rng.range(0.5, 10.0));
            let (q, (s, c)) = advance_sc(p, p[2].sin_cos(), steer, len, r);
            let want = advance(p, steer, len, r);
            let (ws, wc) = want[2].sin_cos();
            assert_eq!(q.map(f64::to_bits), want.map(f64::to_bits));
            assert_eq!((s.to_bits(), c.to_bits()), (ws.to_bits(), wc.to_bits()));
        }
    }
}
