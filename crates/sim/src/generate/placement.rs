//! Static obstacles along the route: each family's makers, and the rules a candidate must
//! pass to be kept — clear of other obstacles and of every actor's path, with the corridor still
//! passable for the robot.

use std::f64::consts::{PI, TAU};

use rand::Rng;

use super::Gen;
use crate::actors::{ActorKind, PathMode};
use crate::error::SimError;
use crate::geometry::{Cylinder, OrientedBox, Rect2, Shape};
use crate::scene::{ObstacleKind, StaticObstacle};

/// Robot clearance radius used by passability checks (m): the Scout 2.0 footprint's half
/// diagonal plus a margin.
const PASS_RADIUS: f64 = 0.62;

/// How a family makes one route obstacle.
#[derive(Clone, Copy)]
pub(super) enum Maker {
    IndoorBox,
    IndoorPillar,
    ParkedCar,
    Debris,
    Tree,
}

impl Gen {
    pub(super) fn make(&mut self, maker: Maker, s: f64, d: f64) -> (Shape, ObstacleKind) {
        let (p, h) = self.route().at(s);
        let c = [p[0] - d * h.sin(), p[1] + d * h.cos()];
        match maker {
            Maker::IndoorBox => {
                let hx = self.uniform(0.2, 0.6);
                let hy = self.uniform(0.2, 0.6);
                let yaw = h + self.uniform(-0.5, 0.5);
                let top = self.uniform(0.5, 1.3);
                (
                    Shape::Box(OrientedBox {
                        center: c,
                        half_extents: [hx, hy],
                        yaw,
                        z_min: 0.0,
                        z_max: top,
                    }),
                    ObstacleKind::Box,
                )
            }
            Maker::IndoorPillar => {
                let r = self.uniform(0.15, 0.3);
                let top = self.ceiling.unwrap_or(3.0);
                (
                    Shape::Cylinder(Cylinder {
                        center: c,
                        radius: r,
                        z_min: 0.0,
                        z_max: top,
                    }),
                    ObstacleKind::Pillar,
                )
            }
            Maker::ParkedCar => {
                let l = self.uniform(4.0, 4.8);
                let w = self.uniform(1.7, 1.9);
                let yaw = h + self.uniform(-0.08, 0.08);
                let top = self.uniform(1.4, 1.7);
                (
                    Shape::Box(OrientedBox {
                        center: c,
                        half_extents: [0.5 * l, 0.5 * w],
                        yaw,
                        z_min: 0.0,
                        z_max: top,
                    }),
                    ObstacleKind::ParkedCar,
                )
            }
            Maker::Debris => {
                let hx = self.uniform(0.2, 0.5);
                let hy = self.uniform(0.2, 0.5);
                let yaw = self.uniform(0.0, PI);
                let top = self.uniform(0.3, 1.0);
                (
                    Shape::Box(OrientedBox {
                        center: c,
                        half_extents: [hx, hy],
                        yaw,
                        z_min: 0.0,
                        z_max: top,
                    }),
                    ObstacleKind::Box,
                )
            }
            Maker::Tree => {
                let r = self.uniform(0.15, 0.35);
                let top = self.uniform(3.0, 7.0);
                (
                    Shape::Cylinder(Cylinder {
                        center: c,
                        radius: r,
                        z_min: 0.0,
                        z_max: top,
                    }),
                    ObstacleKind::Tree,
                )
            }
        }
    }

    /// Distance between two footprints, from samples of `a`'s boundary against `b`'s exact
    /// signed distance (and the other way round): good to a few centimetres, enough to keep
    /// placements apart.
    fn footprint_gap(a: &Shape, b: &Shape) -> f64 {
        let boundary = |s: &Shape| -> Vec<[f64; 2]> {
            match s {
                Shape::Wall(w) => {
                    let n = ((w.b[0] - w.a[0]).hypot(w.b[1] - w.a[1]) / 0.1)
                        .ceil()
                        .max(1.0) as usize;
                    (0..=n)
                        .map(|i| {
                            let u = i as f64 / n as f64;
                            [
                                w.a[0] + u * (w.b[0] - w.a[0]),
                                w.a[1] + u * (w.b[1] - w.a[1]),
                            ]
                        })
                        .collect()
                }
                Shape::Box(bx) => {
                    let r = Rect2 {
                        center: bx.center,
                        half_extents: bx.half_extents,
                        yaw: bx.yaw,
                    };
                    let c = r.corners();
                    let mut out = vec![bx.center];
                    for i in 0..4 {
                        let (p, q) = (c[i], c[(i + 1) % 4]);
                        let n = ((q[0] - p[0]).hypot(q[1] - p[1]) / 0.1).ceil().max(1.0) as usize;
                        for k in 0..n {
                            let u = k as f64 / n as f64;
                            out.push([p[0] + u * (q[0] - p[0]), p[1] + u * (q[1] - p[1])]);
                        }
                    }
                    out
                }
                Shape::Cylinder(cy) => {
                    let mut out = vec![cy.center];
                    for k in 0..24 {
                        let a = TAU * k as f64 / 24.0;
                        out.push([
                            cy.center[0] + cy.radius * a.cos(),
                            cy.center[1] + cy.radius * a.sin(),
                        ]);
                    }
                    out
                }
            }
        };
        let ab = boundary(a)
            .iter()
            .map(|p| b.signed_distance(*p))
            .fold(f64::INFINITY, f64::min);
        let ba = boundary(b)
            .iter()
            .map(|p| a.signed_distance(*p))
            .fold(f64::INFINITY, f64::min);
        ab.min(ba)
    }

    /// Clearance from a candidate to the actors' paths (path vertices every ≤ 1 m).
    pub(super) fn path_gap(&self, shape: &Shape) -> f64 {
        let (c, r) = shape.bounding_circle();
        let mut best = f64::INFINITY;
        for a in &self.actors {
            let half = 0.5
                * a.size[1].max(if a.kind == ActorKind::Car {
                    a.size[0]
                } else {
                    0.0
                });
            let n = a.path.len();
            let segs = if a.mode == PathMode::Loop { n } else { n - 1 };
            for i in 0..segs {
                let (p, q) = (a.path[i], a.path[(i + 1) % n]);
                if crate::geometry::point_segment_distance(c, p, q) > r + half + 2.0 {
                    continue;
                }
                // Sample the segment densely for an exact-enough footprint distance.
                let len = (q[0] - p[0]).hypot(q[1] - p[1]);
                let m = (len / 0.2).ceil().max(1.0) as usize;
                for k in 0..=m {
                    let u = k as f64 / m as f64;
                    let x = [p[0] + u * (q[0] - p[0]), p[1] + u * (q[1] - p[1])];
                    best = best.min(shape.signed_distance(x) - half);
                }
            }
        }
        best
    }

    /// Whether the corridor stays passable around arc length `s` with `extra` added: at every
    /// station a free lateral interval wide enough for the robot, overlapping the previous one.
    fn passable(&self, near: &[Shape], extra: &Shape, s: f64) -> bool {
        let route = self.route();
        let [d_lo, d_hi] = self.corridor;
        let nd = ((d_hi - d_lo) / 0.1).round() as usize;
        let mut prev: Option<Vec<bool>> = None;
        let mut k = -16;
        while k <= 16 {
            let ss = s + 0.25 * k as f64;
            k += 1;
            if !route.closed && (ss < 0.0 || ss > route.length()) {
                continue;
            }
            let free: Vec<bool> = (0..=nd)
                .map(|i| {
                    let d = d_lo + (d_hi - d_lo) * i as f64 / nd as f64;
                    let p = route.offset_point(ss, d);
                    let c = near
                        .iter()
                        .map(|o| o.signed_distance(p))
                        .fold(extra.signed_distance(p), f64::min);
                    c >= PASS_RADIUS
                })
                .collect();
            if !free.iter().any(|&f| f) {
                return false;
            }
            if let Some(pv) = &prev {
                if !pv.iter().zip(&free).any(|(a, b)| *a && *b) {
                    return false;
                }
            }
            prev = Some(free);
        }
        true
    }

    /// Places `count` obstacles from `makers` along the route: a share `on_route_fraction` with
    /// `|d| ≤ on_d`, the rest with `d` drawn from `beside` (a list of `[lo, hi]` bands).
    pub(super) fn route_obstacles(
        &mut self,
        count: usize,
        on_makers: &[Maker],
        beside_makers: &[Maker],
        on_d: f64,
        beside: &[[f64; 2]],
        min_gap: f64,
    ) -> Result<(), SimError> {
        let len = self.route().length();
        let closed = self.route().closed;
        let mut placed = 0usize;
        let mut attempts = 0usize;
        while placed < count {
            attempts += 1;
            if attempts > 200 * count.max(1) + 200 {
                return Err(SimError::Generation(format!(
                    "could place only {placed} of {count} obstacles along a {len:.0} m route; lower obstacle_density"
                )));
            }
            let on = self.rng.random_bool(self.params.on_route_fraction);
            let (lo, hi) = if closed {
                (self.start_s + 8.0, self.start_s + len - 4.0)
            } else {
                (8.0, len - 2.0)
            };
            let s = self.uniform(lo, hi);
            let (maker, d) = if on {
                let m = on_makers[self.rng.random_range(0..on_makers.len())];
                (m, self.uniform(-on_d, on_d))
            } else {
                let m = beside_makers[self.rng.random_range(0..beside_makers.len())];
                let band = beside[self.rng.random_range(0..beside.len())];
                (m, self.uniform(band[0], band[1]))
            };
            let (shape, kind) = self.make(maker, s, d);
            let (cc, cr) = shape.bounding_circle();
            let near: Vec<Shape> = self
                .obstacles
                .iter()
                .filter(|o| {
                    let (oc, or) = o.shape.bounding_circle();
                    (oc[0] - cc[0]).hypot(oc[1] - cc[1]) - or - cr < 8.0
                })
                .map(|o| o.shape)
                .collect();
            let crowded = self
                .obstacles
                .iter()
                .filter(|o| near.contains(&o.shape))
                .any(|o| {
                    let gap = Self::footprint_gap(&o.shape, &shape);
                    let wall_like = matches!(
                        o.kind,
                        ObstacleKind::Wall | ObstacleKind::Building | ObstacleKind::Barrier
                    );
                    // Touching a wall is fine (nothing passes there); a narrow slit is not.
                    gap < if wall_like { 0.3 } else { min_gap }
                });
            if crowded || self.path_gap(&shape) < 0.6 || !self.passable(&near, &shape, s) {
                continue;
            }
            self.obstacles.push(StaticObstacle {
                shape,
                kind,
                on_route: on,
            });
            placed += 1;
        }
        Ok(())
    }
}
