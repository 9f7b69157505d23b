//! Scene primitives with exact analytic ray intersections and 2-D footprint queries.
//!
//! Every obstacle stands on the ground and is vertical: a [`Wall`] (a vertical quad over a
//! segment), an [`OrientedBox`] (a box rotated about z) or a [`Cylinder`] (axis along z). The
//! ground is the plane `z = 0` of the world frame (REP-103: x, y horizontal, z up) and is handled
//! by [`crate::Scene`] directly. Rays are `o + t d` with `t` in metres when `d` is a unit vector.
//!
//! Footprint queries (signed distance from a point, overlap with the robot's rectangle) serve the
//! expert driver and the collision report; they ignore height: every obstacle is taller than the
//! robot's body except low barriers, which the robot must not drive over either.

/// Rays that start this close to a surface (m along the ray) do not hit it again.
pub const RAY_EPS: f64 = 1e-9;

/// A vertical wall: the quad over the segment `a → b`, from `z_min` to `z_max` (zero thickness).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    /// One end of the wall's base segment (world x, y in m).
    pub a: [f64; 2],
    /// The other end.
    pub b: [f64; 2],
    /// Bottom height (m), usually 0.
    pub z_min: f64,
    /// Top height (m).
    pub z_max: f64,
}

/// A box rotated about the vertical axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientedBox {
    /// Centre of the footprint (world x, y in m).
    pub center: [f64; 2],
    /// Half length along the box's own x-axis and half width along its y-axis (m).
    pub half_extents: [f64; 2],
    /// Rotation of the box's x-axis from world +x (rad, counter-clockwise).
    pub yaw: f64,
    /// Bottom height (m).
    pub z_min: f64,
    /// Top height (m).
    pub z_max: f64,
}

/// A cylinder with a vertical axis (pillars, trees, pedestrians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Axis position (world x, y in m).
    pub center: [f64; 2],
    /// Radius (m).
    pub radius: f64,
    /// Bottom height (m).
    pub z_min: f64,
    /// Top height (m).
    pub z_max: f64,
}

/// One primitive of a scene, static or the current shape of a moving actor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A vertical quad.
    Wall(Wall),
    /// An oriented box.
    Box(OrientedBox),
    /// A vertical cylinder.
    Cylinder(Cylinder),
}

#[inline]
fn cross2(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

#[inline]
fn dot2(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// `sqrt(x² + y²)` without `hypot`'s overflow care (slow, and not needed at scene scales).
#[inline]
pub(crate) fn norm2(x: f64, y: f64) -> f64 {
    (x * x + y * y).sqrt()
}

/// Distance from `p` to the segment `a → b`.
#[inline]
pub fn point_segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let e = [b[0] - a[0], b[1] - a[1]];
    let w = [p[0] - a[0], p[1] - a[1]];
    let len2 = dot2(e, e);
    let u = if len2 > 0.0 {
        (dot2(w, e) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    norm2(w[0] - u * e[0], w[1] - u * e[1])
}

/// Signed distance from `p` to an axis-aligned rectangle `[-h, h]` centred at the origin.
#[inline]
fn rect_signed_distance(p: [f64; 2], h: [f64; 2]) -> f64 {
    let qx = p[0].abs() - h[0];
    let qy = p[1].abs() - h[1];
    let outside = norm2(qx.max(0.0), qy.max(0.0));
    outside + qx.max(qy).min(0.0)
}

/// A rectangle in the plane, rotated by `yaw`: the robot's footprint in collision checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect2 {
    /// Centre (m).
    pub center: [f64; 2],
    /// Half length and half width (m).
    pub half_extents: [f64; 2],
    /// Rotation (rad).
    pub yaw: f64,
}

impl Rect2 {
    /// `p` in the rectangle's own frame.
    #[inline]
    fn local(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.yaw.sin_cos();
        let dx = p[0] - self.center[0];
        let dy = p[1] - self.center[1];
        [c * dx + s * dy, -s * dx + c * dy]
    }

    /// The four corners, counter-clockwise.
    pub fn corners(&self) -> [[f64; 2]; 4] {
        let (s, c) = self.yaw.sin_cos();
        let [hx, hy] = self.half_extents;
        let mut out = [[0.0; 2]; 4];
        for (k, (sx, sy)) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)]
            .iter()
            .enumerate()
        {
            let (lx, ly) = (sx * hx, sy * hy);
            out[k] = [
                self.center[0] + c * lx - s * ly,
                self.center[1] + s * lx + c * ly,
            ];
        }
        out
    }

    /// Whether the segment `a → b` touches the rectangle (Liang–Barsky clip in its frame).
    fn hits_segment(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        let p = self.local(a);
        let q = self.local(b);
        let d = [q[0] - p[0], q[1] - p[1]];
        let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
        for i in 0..2 {
            let h = self.half_extents[i];
            if d[i].abs() < 1e-15 {
                if p[i].abs() > h {
                    return false;
                }
            } else {
                let (ta, tb) = ((-h - p[i]) / d[i], (h - p[i]) / d[i]);
                t0 = t0.max(ta.min(tb));
                t1 = t1.min(ta.max(tb));
                if t0 > t1 {
                    return false;
                }
            }
        }
        true
    }

    /// Whether two rectangles overlap (separating-axis test).
    fn hits_rect(&self, other: &Rect2) -> bool {
        let ca = self.corners();
        let cb = other.corners();
        for yaw in [self.yaw, other.yaw] {
            let (s, c) = yaw.sin_cos();
            for axis in [[c, s], [-s, c]] {
                let proj = |cs: &[[f64; 2]; 4]| {
                    cs.iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                            let v = dot2(*p, axis);
                            (lo.min(v), hi.max(v))
                        })
                };
                let (alo, ahi) = proj(&ca);
                let (blo, bhi) = proj(&cb);
                if ahi < blo || bhi < alo {
                    return false;
                }
            }
        }
        true
    }
}

impl Shape {
    /// The footprint's bounding rectangle `[x_min, y_min, x_max, y_max]`.
    pub fn aabb(&self) -> [f64; 4] {
        match self {
            Shape::Wall(w) => [
                w.a[0].min(w.b[0]),
                w.a[1].min(w.b[1]),
                w.a[0].max(w.b[0]),
                w.a[1].max(w.b[1]),
            ],
            Shape::Box(b) => {
                let (s, c) = b.yaw.sin_cos();
                let ex = c.abs() * b.half_extents[0] + s.abs() * b.half_extents[1];
                let ey = s.abs() * b.half_extents[0] + c.abs() * b.half_extents[1];
                [
                    b.center[0] - ex,
                    b.center[1] - ey,
                    b.center[0] + ex,
                    b.center[1] + ey,
                ]
            }
            Shape::Cylinder(c) => [
                c.center[0] - c.radius,
                c.center[1] - c.radius,
                c.center[0] + c.radius,
                c.center[1] + c.radius,
            ],
        }
    }

    /// Bottom height (m).
    pub fn z_min(&self) -> f64 {
        match self {
            Shape::Wall(w) => w.z_min,
            Shape::Box(b) => b.z_min,
            Shape::Cylinder(c) => c.z_min,
        }
    }

    /// Top height (m).
    pub fn z_max(&self) -> f64 {
        match self {
            Shape::Wall(w) => w.z_max,
            Shape::Box(b) => b.z_max,
            Shape::Cylinder(c) => c.z_max,
        }
    }

    /// Centre of the footprint and the radius of a circle around it that holds the footprint.
    pub fn bounding_circle(&self) -> ([f64; 2], f64) {
        match self {
            Shape::Wall(w) => {
                let c = [0.5 * (w.a[0] + w.b[0]), 0.5 * (w.a[1] + w.b[1])];
                (c, 0.5 * (w.b[0] - w.a[0]).hypot(w.b[1] - w.a[1]))
            }
            Shape::Box(b) => (b.center, b.half_extents[0].hypot(b.half_extents[1])),
            Shape::Cylinder(c) => (c.center, c.radius),
        }
    }

    /// Signed distance from `p` to the footprint (negative inside boxes and cylinders).
    #[inline]
    pub fn signed_distance(&self, p: [f64; 2]) -> f64 {
        match self {
            Shape::Wall(w) => point_segment_distance(p, w.a, w.b),
            Shape::Box(b) => {
                let r = Rect2 {
                    center: b.center,
                    half_extents: b.half_extents,
                    yaw: b.yaw,
                };
                rect_signed_distance(r.local(p), b.half_extents)
            }
            Shape::Cylinder(c) => norm2(p[0] - c.center[0], p[1] - c.center[1]) - c.radius,
        }
    }

    /// Whether the footprint overlaps the rectangle `rect` (exact; touching counts).
    pub fn overlaps_rect(&self, rect: &Rect2) -> bool {
        match self {
            Shape::Wall(w) => rect.hits_segment(w.a, w.b),
            Shape::Box(b) => rect.hits_rect(&Rect2 {
                center: b.center,
                half_extents: b.half_extents,
                yaw: b.yaw,
            }),
            Shape::Cylinder(c) => {
                rect_signed_distance(rect.local(c.center), rect.half_extents) <= c.radius
            }
        }
    }

    /// Nearest ray parameter `t ∈ (RAY_EPS, t_max)` where `o + t d` meets the surface, if any.
    ///
    /// A ray starting inside a box or cylinder reports no hit (a sensor inside an obstacle sees
    /// nothing of it).
    #[inline]
    pub fn ray(&self, o: [f64; 3], d: [f64; 3], t_max: f64) -> Option<f64> {
        self.from_origin(o).ray(d, t_max)
    }
}

/// A shape seen from one ray origin: the part of a ray test that depends on the origin alone
/// (a box's rotation and the origin in its frame, a cylinder's offset, a wall's cross product),
/// computed once for all the rays of a LiDAR column group. [`ShapeFrom::ray`] does the very
/// same arithmetic as [`Shape::ray`] (which is built on it), so hits agree to the bit.
#[derive(Debug, Clone, Copy)]
pub enum ShapeFrom<'a> {
    /// A wall: the origin, the wall's edge `b − a`, `a − o` and `(a − o) × e`.
    Wall {
        /// The wall.
        wall: &'a Wall,
        /// Ray origin.
        o: [f64; 3],
        /// `b − a`.
        e: [f64; 2],
        /// `a − o`.
        wv: [f64; 2],
        /// `(a − o) × e`.
        cross: f64,
    },
    /// A box: `sin, cos` of its yaw and the origin in its frame.
    Box {
        /// The box.
        b: &'a OrientedBox,
        /// `sin yaw`.
        s: f64,
        /// `cos yaw`.
        c: f64,
        /// The origin in the box's frame.
        lo: [f64; 3],
    },
    /// A cylinder: the origin relative to its axis.
    Cylinder {
        /// The cylinder.
        cy: &'a Cylinder,
        /// Ray origin.
        o: [f64; 3],
        /// Origin minus axis, x.
        px: f64,
        /// Origin minus axis, y.
        py: f64,
        /// `px² + py² − r²`.
        c: f64,
    },
}

impl Shape {
    /// This shape as seen from the ray origin `o`.
    #[inline]
    pub fn from_origin(&self, o: [f64; 3]) -> ShapeFrom<'_> {
        self.from_origin_with(o, self.yaw_sin_cos())
    }

    /// `(sin, cos)` of a box's yaw (what [`Self::from_origin`] needs of it; `(0, 1)` for the
    /// other shapes), to be computed once for a static shape.
    #[inline]
    pub fn yaw_sin_cos(&self) -> (f64, f64) {
        match self {
            Shape::Box(b) => b.yaw.sin_cos(),
            _ => (0.0, 1.0),
        }
    }

    /// [`Self::from_origin`] given the shape's [`Self::yaw_sin_cos`].
    #[inline]
    pub fn from_origin_with(&self, o: [f64; 3], (s, c): (f64, f64)) -> ShapeFrom<'_> {
        match self {
            Shape::Wall(w) => {
                let e = [w.b[0] - w.a[0], w.b[1] - w.a[1]];
                let wv = [w.a[0] - o[0], w.a[1] - o[1]];
                ShapeFrom::Wall {
                    wall: w,
                    o,
                    e,
                    wv,
                    cross: cross2(wv, e),
                }
            }
            Shape::Box(b) => {
                let px = o[0] - b.center[0];
                let py = o[1] - b.center[1];
                ShapeFrom::Box {
                    b,
                    s,
                    c,
                    lo: [c * px + s * py, -s * px + c * py, o[2]],
                }
            }
            Shape::Cylinder(cy) => {
                let px = o[0] - cy.center[0];
                let py = o[1] - cy.center[1];
                let r2 = cy.radius * cy.radius;
                ShapeFrom::Cylinder {
                    cy,
                    o,
                    px,
                    py,
                    c: px * px + py * py - r2,
                }
            }
        }
    }
}

impl ShapeFrom<'_> {
    /// [`Shape::ray`] for a ray from the origin this view was made for.
    #[inline]
    pub fn ray(&self, d: [f64; 3], t_max: f64) -> Option<f64> {
        match *self {
            ShapeFrom::Wall {
                wall,
                o,
                e,
                wv,
                cross,
            } => ray_wall(wall, o, e, wv, cross, d, t_max),
            ShapeFrom::Box { b, s, c, lo } => ray_box(b, s, c, lo, d, t_max),
            ShapeFrom::Cylinder { cy, o, px, py, c } => ray_cylinder(cy, o, px, py, c, d, t_max),
        }
    }
}

#[inline]
fn ray_wall(
    w: &Wall,
    o: [f64; 3],
    e: [f64; 2],
    wv: [f64; 2],
    cross: f64,
    d: [f64; 3],
    t_max: f64,
) -> Option<f64> {
    let dh = [d[0], d[1]];
    let denom = cross2(dh, e);
    if denom.abs() < 1e-15 {
        return None;
    }
    let t = cross / denom;
    if !(t > RAY_EPS && t < t_max) {
        return None;
    }
    let u = cross2(wv, dh) / denom;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let z = o[2] + t * d[2];
    (z >= w.z_min && z <= w.z_max).then_some(t)
}

#[inline]
fn ray_box(b: &OrientedBox, s: f64, c: f64, lo: [f64; 3], d: [f64; 3], t_max: f64) -> Option<f64> {
    let ld = [c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]];
    let lower = [-b.half_extents[0], -b.half_extents[1], b.z_min];
    let upper = [b.half_extents[0], b.half_extents[1], b.z_max];
    let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
    for i in 0..3 {
        if ld[i].abs() < 1e-15 {
            if lo[i] < lower[i] || lo[i] > upper[i] {
                return None;
            }
        } else {
            let inv = 1.0 / ld[i];
            let ta = (lower[i] - lo[i]) * inv;
            let tb = (upper[i] - lo[i]) * inv;
            t0 = t0.max(ta.min(tb));
            t1 = t1.min(ta.max(tb));
        }
    }
    (t0 <= t1 && t0 > RAY_EPS && t0 < t_max).then_some(t0)
}

#[inline]
fn ray_cylinder(
    cy: &Cylinder,
    o: [f64; 3],
    px: f64,
    py: f64,
    c: f64,
    d: [f64; 3],
    t_max: f64,
) -> Option<f64> {
    let r2 = cy.radius * cy.radius;
    let mut best = t_max;
    let mut hit = false;
    let a = d[0] * d[0] + d[1] * d[1];
    if a > 1e-30 && c > 0.0 {
        let bh = px * d[0] + py * d[1];
        let disc = bh * bh - a * c;
        if disc >= 0.0 && bh < 0.0 {
            let t = (-bh - disc.sqrt()) / a;
            let z = o[2] + t * d[2];
            if t > RAY_EPS && t < best && z >= cy.z_min && z <= cy.z_max {
                best = t;
                hit = true;
            }
        }
    }
    for (zc, from_above) in [(cy.z_max, true), (cy.z_min, false)] {
        let outside = if from_above { o[2] > zc } else { o[2] < zc };
        let towards = if from_above { d[2] < 0.0 } else { d[2] > 0.0 };
        if outside && towards {
            let t = (zc - o[2]) / d[2];
            if t > RAY_EPS && t < best {
                let x = px + t * d[0];
                let y = py + t * d[1];
                if x * x + y * y <= r2 {
                    best = t;
                    hit = true;
                }
            }
        }
    }
    hit.then_some(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn box_hit_from_front_and_rotated() {
        let b = Shape::Box(OrientedBox {
            center: [5.0, 0.0],
            half_extents: [1.0, 1.0],
            yaw: 0.0,
            z_min: 0.0,
            z_max: 2.0,
        });
        let t = b.ray([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], 100.0).unwrap();
        assert_relative_eq!(t, 4.0, epsilon = 1e-12);
        let r = Shape::Box(OrientedBox {
            yaw: std::f64::consts::FRAC_PI_4,
            ..match b {
                Shape::Box(b) => b,
                _ => unreachable!(),
            }
        });
        let t = r.ray([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], 100.0).unwrap();
        assert_relative_eq!(t, 5.0 - 2f64.sqrt(), epsilon = 1e-12);
        assert!(b.ray([0.0, 0.0, 2.5], [1.0, 0.0, 0.0], 100.0).is_none());
        assert!(b.ray([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], 3.9).is_none());
    }

    #[test]
    fn cylinder_side_and_cap() {
        let c = Shape::Cylinder(Cylinder {
            center: [3.0, 0.0],
            radius: 0.5,
            z_min: 0.0,
            z_max: 1.0,
        });
        let t = c.ray([0.0, 0.0, 0.5], [1.0, 0.0, 0.0], 100.0).unwrap();
        assert_relative_eq!(t, 2.5, epsilon = 1e-12);
        let t = c.ray([3.0, 0.0, 3.0], [0.0, 0.0, -1.0], 100.0).unwrap();
        assert_relative_eq!(t, 2.0, epsilon = 1e-12);
    }

    #[test]
    fn wall_hit_and_miss() {
        let w = Shape::Wall(Wall {
            a: [2.0, -1.0],
            b: [2.0, 1.0],
            z_min: 0.0,
            z_max: 1.0,
        });
        let t = w.ray([0.0, 0.0, 0.5], [1.0, 0.0, 0.0], 100.0).unwrap();
        assert_relative_eq!(t, 2.0, epsilon = 1e-12);
        assert!(w.ray([0.0, 2.0, 0.5], [1.0, 0.0, 0.0], 100.0).is_none());
    }

    #[test]
    fn footprints() {
        let rect = Rect2 {
            center: [0.0, 0.0],
            half_extents: [0.5, 0.3],
            yaw: 0.3,
        };
        let b = Shape::Box(OrientedBox {
            center: [2.0, 0.0],
            half_extents: [0.5, 0.5],
            yaw: 0.0,
            z_min: 0.0,
            z_max: 1.0,
        });
        assert!(!b.overlaps_rect(&rect));
        assert!(b.overlaps_rect(&Rect2 {
            center: [1.2, 0.0],
            ..rect
        }));
        assert_relative_eq!(b.signed_distance([0.0, 0.0]), 1.5, epsilon = 1e-12);
        assert_relative_eq!(b.signed_distance([2.0, 0.0]), -0.5, epsilon = 1e-12);
        let w = Shape::Wall(Wall {
            a: [-1.0, 0.2],
            b: [1.0, 0.2],
            z_min: 0.0,
            z_max: 1.0,
        });
        assert!(w.overlaps_rect(&rect));
    }
}
