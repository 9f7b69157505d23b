//! Outdoor: a ~500 m loop around a building, parked cars, trees, pedestrians on the sidewalk
//! and crossing, moving cars on a ring road outside the route.

use std::f64::consts::FRAC_PI_2;

use super::placement::Maker;
use super::Gen;
use crate::actors::{ActorKind, PathMode};
use crate::error::SimError;
use crate::geometry::{OrientedBox, Shape};
use crate::route::{Piece, Route};
use crate::scene::ObstacleKind;

impl Gen {
    pub(super) fn outdoor(&mut self) -> Result<(), SimError> {
        let k = self.params.size;
        let (a, b, r) = (120.0 * k, 100.0 * k, 10.0);
        self.route = Some(Route::from_pieces(
            [0.0, 0.0, 0.0],
            &[
                Piece::Straight(a),
                Piece::Arc(r, FRAC_PI_2),
                Piece::Straight(b),
                Piece::Arc(r, FRAC_PI_2),
                Piece::Straight(a),
                Piece::Arc(r, FRAC_PI_2),
                Piece::Straight(b),
                Piece::Arc(r, FRAC_PI_2),
            ],
            true,
            1.5,
        ));
        self.corridor = [-1.6, 2.0];
        self.pick_start();
        let centre = [0.5 * a, r + 0.5 * b];
        self.push(
            Shape::Box(OrientedBox {
                center: centre,
                half_extents: [0.5 * a + r - 8.0, 0.5 * b + r - 8.0],
                yaw: 0.0,
                z_min: 0.0,
                z_max: 15.0,
            }),
            ObstacleKind::Building,
        );
        // Outer buildings along the straights, beyond the ring road.
        let len = self.route().length();
        let mut s = 0.0;
        while s < len {
            let w = self.uniform(15.0, 35.0);
            let (p, h) = self.route().at(s + 0.5 * w);
            let (_, h0) = self.route().at(s);
            let (_, h1) = self.route().at(s + w);
            if (h1 - h0).abs() < 1e-6 {
                let d = -16.0 - 5.0;
                let top = self.uniform(6.0, 18.0);
                self.push(
                    Shape::Box(OrientedBox {
                        center: [p[0] - d * h.sin(), p[1] + d * h.cos()],
                        half_extents: [0.5 * w, 5.0],
                        yaw: h,
                        z_min: 0.0,
                        z_max: top,
                    }),
                    ObstacleKind::Building,
                );
            }
            s += w + self.uniform(3.0, 8.0);
        }
        // Trees on the inner side.
        let mut s = self.uniform(0.0, 10.0);
        while s < len {
            let (shape, kind) = self.make(Maker::Tree, s, 5.5);
            self.push(shape, kind);
            s += self.uniform(8.0, 20.0);
        }
        let n = self.params.actor_count;
        let n_cars = n / 3;
        for i in 0..n_cars {
            let v = self.uniform(4.0, 8.0) * self.speed();
            let (d, rev) = if i % 2 == 0 {
                (-6.5, false)
            } else {
                (-10.0, true)
            };
            let mut path = self.route().offset_polyline(0.0, len, d, 1.0);
            path.pop();
            if rev {
                path.reverse();
            }
            self.actor_on(ActorKind::Car, path, PathMode::Loop, v);
        }
        for i in 0..(n - n_cars) {
            if i % 2 == 0 {
                self.walker(2.7, [20.0, 60.0]);
            } else {
                self.crosser(-4.5, 7.5);
            }
        }
        // Trees that block a walker's path are removed.
        let mut keep = Vec::new();
        let obstacles = std::mem::take(&mut self.obstacles);
        for o in obstacles {
            if o.kind != ObstacleKind::Tree || self.path_gap(&o.shape) >= 0.6 {
                keep.push(o);
            }
        }
        self.obstacles = keep;
        let count = self.obstacle_count();
        self.route_obstacles(
            count,
            &[Maker::ParkedCar, Maker::Debris],
            &[Maker::ParkedCar, Maker::Debris, Maker::Tree],
            0.35,
            &[[-3.2, -2.8], [1.3, 2.0]],
            1.2,
        )
    }
}
