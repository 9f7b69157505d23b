//! Reference routes: polylines sampled densely along arc length, open or closed, with the
//! projection queries the expert and the route-deviation statistics need.

use octopath_kinematics::integrate::wrap_angle;

/// Spacing of route samples (m).
pub const ROUTE_DS: f64 = 0.1;

/// One piece of a route description, driven "turtle" style from the previous piece's end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Piece {
    /// A straight line of this length (m).
    Straight(f64),
    /// A circular arc of this radius (m) turning by this angle (rad; positive = left).
    Arc(f64, f64),
}

/// A reference route: points every [`ROUTE_DS`] metres with their arc length and heading.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// Sample positions (world x, y in m).
    pub points: Vec<[f64; 2]>,
    /// Heading of the route at each sample (rad).
    pub headings: Vec<f64>,
    /// Arc length at each sample (m), starting at 0.
    pub s: Vec<f64>,
    /// Whether the route is a loop (its end joins its start).
    pub closed: bool,
    /// The speed the expert is asked to keep along the route (m/s).
    pub desired_speed: f64,
}

/// Where a point lies relative to a route: arc length, signed lateral offset (left positive),
/// heading of the route there, and the sample index found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Arc length (m).
    pub s: f64,
    /// Lateral offset (m), positive to the left of the route's direction.
    pub d: f64,
    /// Route heading at `s` (rad).
    pub heading: f64,
    /// Index of the sample at or before `s`.
    pub index: usize,
    /// Curvature of the route there (1/m, positive turning left).
    pub curvature: f64,
}

impl Route {
    /// Builds a route from a start pose and pieces.
    pub fn from_pieces(
        start: [f64; 3],
        pieces: &[Piece],
        closed: bool,
        desired_speed: f64,
    ) -> Self {
        let mut points = vec![[start[0], start[1]]];
        let mut headings = vec![start[2]];
        let (mut x, mut y, mut h) = (start[0], start[1], start[2]);
        for piece in pieces {
            match *piece {
                Piece::Straight(len) => {
                    let n = (len / ROUTE_DS).round().max(1.0) as usize;
                    let (x0, y0) = (x, y);
                    for i in 1..=n {
                        let u = len * i as f64 / n as f64;
                        x = x0 + u * h.cos();
                        y = y0 + u * h.sin();
                        points.push([x, y]);
                        headings.push(h);
                    }
                }
                Piece::Arc(r, angle) => {
                    let len = r * angle.abs();
                    let n = (len / ROUTE_DS).round().max(1.0) as usize;
                    let side = angle.signum();
                    let (cx, cy) = (x - side * r * h.sin(), y + side * r * h.cos());
                    let h0 = h;
                    for i in 1..=n {
                        let hh = h0 + angle * i as f64 / n as f64;
                        x = cx + side * r * hh.sin();
                        y = cy - side * r * hh.cos();
                        points.push([x, y]);
                        headings.push(hh);
                    }
                    h = h0 + angle;
                }
            }
        }
        if closed && points.len() > 1 {
            // The last sample duplicates the first: drop it so the loop has no zero-length step.
            let (f, l) = (points[0], points[points.len() - 1]);
            if (f[0] - l[0]).hypot(f[1] - l[1]) < 0.5 * ROUTE_DS {
                points.pop();
                headings.pop();
            }
        }
        let mut s = Vec::with_capacity(points.len());
        let mut acc = 0.0;
        for i in 0..points.len() {
            if i > 0 {
                acc += (points[i][0] - points[i - 1][0]).hypot(points[i][1] - points[i - 1][1]);
            }
            s.push(acc);
        }
        Self {
            points,
            headings,
            s,
            closed,
            desired_speed,
        }
    }

    /// Total length (m); for a loop it includes the closing step.
    pub fn length(&self) -> f64 {
        let last = *self.s.last().unwrap_or(&0.0);
        if self.closed && self.points.len() > 1 {
            let (f, l) = (self.points[0], self.points[self.points.len() - 1]);
            last + (f[0] - l[0]).hypot(f[1] - l[1])
        } else {
            last
        }
    }

    /// Arc length wrapped into `[0, length)` for loops, clamped for open routes.
    pub fn normalize_s(&self, s: f64) -> f64 {
        let len = self.length();
        if self.closed && len > 0.0 {
            s.rem_euclid(len)
        } else {
            s.clamp(0.0, len)
        }
    }

    /// Position and heading at arc length `s` (wrapped or clamped as [`Self::normalize_s`]).
    pub fn at(&self, s: f64) -> ([f64; 2], f64) {
        let s = self.normalize_s(s);
        let n = self.points.len();
        if n == 1 {
            return (self.points[0], self.headings[0]);
        }
        let i = match self.s.binary_search_by(|v| v.total_cmp(&s)) {
            Ok(i) => i,
            Err(i) => i.saturating_sub(1),
        }
        .min(n - 1);
        let (j, seg_len) = if i + 1 < n {
            (i + 1, self.s[i + 1] - self.s[i])
        } else if self.closed {
            (0, self.length() - self.s[i])
        } else {
            return (self.points[n - 1], self.headings[n - 1]);
        };
        let u = if seg_len > 0.0 {
            ((s - self.s[i]) / seg_len).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (a, b) = (self.points[i], self.points[j]);
        let dh = wrap_angle(self.headings[j] - self.headings[i]);
        (
            [a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])],
            self.headings[i] + u * dh,
        )
    }

    /// Signed curvature (1/m, positive turning left) of the route at arc length `s`, from the
    /// heading change over the sample step containing it.
    pub fn curvature_at(&self, s: f64) -> f64 {
        let s = self.normalize_s(s);
        let n = self.points.len();
        if n < 2 {
            return 0.0;
        }
        let i = self
            .s
            .partition_point(|&v| v <= s)
            .saturating_sub(1)
            .min(n - 1);
        let (j, seg) = if i + 1 < n {
            (i + 1, self.s[i + 1] - self.s[i])
        } else if self.closed {
            (0, self.length() - self.s[i])
        } else {
            (i, self.s[i] - self.s[i - 1])
        };
        let dh = if j == i {
            wrap_angle(self.headings[i] - self.headings[i - 1])
        } else {
            wrap_angle(self.headings[j] - self.headings[i])
        };
        if seg > 0.0 {
            dh / seg
        } else {
            0.0
        }
    }

    /// The point at arc length `s` moved `d` metres to the left of the route.
    pub fn offset_point(&self, s: f64, d: f64) -> [f64; 2] {
        let (p, h) = self.at(s);
        [p[0] - d * h.sin(), p[1] + d * h.cos()]
    }

    /// The route offset laterally by `d` between arc lengths `s0` and `s1`, every `step` metres.
    pub fn offset_polyline(&self, s0: f64, s1: f64, d: f64, step: f64) -> Vec<[f64; 2]> {
        let n = ((s1 - s0).abs() / step).ceil().max(1.0) as usize;
        (0..=n)
            .map(|i| self.offset_point(s0 + (s1 - s0) * i as f64 / n as f64, d))
            .collect()
    }

    /// Projects `p` onto the route, searching samples within `window` metres of arc length
    /// around `hint` (an arc length), or the whole route when `hint` is `None`.
    pub fn project(&self, p: [f64; 2], hint: Option<f64>, window: f64) -> Projection {
        let n = self.points.len();
        let dist2 = |i: usize| {
            let q = self.points[i];
            (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1])
        };
        let wrap = |k: isize| -> Option<usize> {
            if self.closed {
                Some(k.rem_euclid(n as isize) as usize)
            } else if k < 0 || k >= n as isize {
                None
            } else {
                Some(k as usize)
            }
        };
        let i = match hint {
            Some(h) => {
                // Descend from the hint's sample towards the nearest one, at most `window` away.
                let max_steps = (window / ROUTE_DS).ceil() as isize;
                let c = ((self.normalize_s(h) / ROUTE_DS).round() as isize).min(n as isize - 1);
                let mut best_k = c;
                let mut best = wrap(c).map_or(f64::INFINITY, dist2);
                for dir in [1isize, -1] {
                    let mut k = best_k;
                    while (k + dir - c).abs() <= max_steps {
                        match wrap(k + dir) {
                            Some(j) if dist2(j) < best => {
                                best = dist2(j);
                                k += dir;
                            }
                            _ => break,
                        }
                    }
                    best_k = k;
                }
                wrap(best_k).unwrap_or(0)
            }
            None => (0..n)
                .min_by(|&a, &b| dist2(a).total_cmp(&dist2(b)))
                .unwrap_or(0),
        };
        // Refine on the segment after (or before) the nearest sample.
        let mut out = self.refine(p, i);
        if i > 0 || self.closed {
            let prev = if i == 0 { n - 1 } else { i - 1 };
            let alt = self.refine(p, prev);
            if alt.1 < out.1 {
                out = alt;
            }
        }
        out.0
    }

    fn refine(&self, p: [f64; 2], i: usize) -> (Projection, f64) {
        let n = self.points.len();
        let j = if i + 1 < n {
            i + 1
        } else if self.closed {
            0
        } else {
            i
        };
        let (a, b) = (self.points[i], self.points[j]);
        let e = [b[0] - a[0], b[1] - a[1]];
        let len2 = e[0] * e[0] + e[1] * e[1];
        let w = [p[0] - a[0], p[1] - a[1]];
        let u = if len2 > 0.0 {
            ((w[0] * e[0] + w[1] * e[1]) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = [a[0] + u * e[0], a[1] + u * e[1]];
        let dh = wrap_angle(self.headings[j] - self.headings[i]);
        let h = self.headings[i] + u * dh;
        let curvature = if len2 > 0.0 { dh / len2.sqrt() } else { 0.0 };
        let (sh, ch) = h.sin_cos();
        let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
        let d = -sh * dx + ch * dy;
        let dist2 = dx * dx + dy * dy;
        (
            Projection {
                s: self.s[i] + u * len2.sqrt(),
                d,
                heading: h,
                index: i,
                curvature,
            },
            dist2,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    #[test]
    fn stadium_closes() {
        let r = Route::from_pieces(
            [0.0, 0.0, 0.0],
            &[
                Piece::Straight(20.0),
                Piece::Arc(5.0, PI),
                Piece::Straight(20.0),
                Piece::Arc(5.0, PI),
            ],
            true,
            1.0,
        );
        assert_relative_eq!(r.length(), 40.0 + 10.0 * PI, epsilon = 0.01);
        let pr = r.project([10.0, 0.3], None, 0.0);
        assert_relative_eq!(pr.s, 10.0, epsilon = 1e-9);
        assert_relative_eq!(pr.d, 0.3, epsilon = 1e-9);
        let (p, h) = r.at(20.0 + 5.0 * PI);
        assert_relative_eq!(p[0], 20.0, epsilon = 1e-3);
        assert_relative_eq!(p[1], 10.0, epsilon = 1e-3);
        assert_relative_eq!(wrap_angle(h), PI, epsilon = 1e-3);
    }
}
