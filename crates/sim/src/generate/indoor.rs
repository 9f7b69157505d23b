//! Indoor scenes: a long hallway (`straight`) or a room (`s-curve`, `circle`, `loop`, a ~75 m
//! stadium track around a central block), boxes, pillars and walking people under a ceiling.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use rand::Rng;

use super::placement::Maker;
use super::Gen;
use crate::error::SimError;
use crate::geometry::{OrientedBox, Shape};
use crate::route::{Piece, Route};
use crate::scene::{ObstacleKind, RouteShape};

impl Gen {
    pub(super) fn indoor(&mut self, shape: RouteShape) -> Result<(), SimError> {
        let k = self.params.size;
        let height = 3.0;
        self.ceiling = Some(height);
        let speed = 1.2;
        let mut island = None;
        let route = match shape {
            RouteShape::Straight => {
                Route::from_pieces([0.0, 0.0, 0.0], &[Piece::Straight(60.0 * k)], false, speed)
            }
            RouteShape::SCurve => {
                let r = 5.0 * k;
                Route::from_pieces(
                    [0.0, 0.0, 0.0],
                    &[
                        Piece::Straight(4.0 * k),
                        Piece::Arc(r, FRAC_PI_2),
                        Piece::Arc(r, -FRAC_PI_2),
                        Piece::Straight(4.0 * k),
                        Piece::Arc(r, -FRAC_PI_2),
                        Piece::Arc(r, FRAC_PI_2),
                        Piece::Straight(4.0 * k),
                    ],
                    false,
                    speed,
                )
            }
            RouteShape::Circle => {
                Route::from_pieces([0.0, 0.0, 0.0], &[Piece::Arc(6.0 * k, TAU)], true, speed)
            }
            _ => {
                // A stadium track of ~75 m (at size 1) around a central block.
                let r = 5.0 * k;
                let a = (75.0 * k - TAU * r) / 2.0;
                island = Some(Shape::Box(OrientedBox {
                    center: [0.5 * a, r],
                    half_extents: [0.5 * a, (r - 2.5).max(0.3)],
                    yaw: 0.0,
                    z_min: 0.0,
                    z_max: height,
                }));
                Route::from_pieces(
                    [0.0, 0.0, 0.0],
                    &[
                        Piece::Straight(a),
                        Piece::Arc(r, PI),
                        Piece::Straight(a),
                        Piece::Arc(r, PI),
                    ],
                    true,
                    speed,
                )
            }
        };
        self.route = Some(route);
        let b = self.route_bbox();
        let (half_w, margin) = if shape == RouteShape::Straight {
            (2.5, 3.0)
        } else {
            (2.5, 3.5)
        };
        if shape == RouteShape::Straight {
            self.room([b[0] - margin, -half_w, b[2] + margin, half_w], height);
        } else {
            self.room(
                [b[0] - margin, b[1] - margin, b[2] + margin, b[3] + margin],
                height,
            );
        }
        if let Some(isl) = island {
            self.push(isl, ObstacleKind::Wall);
        }
        self.corridor = [-1.9, 1.9];
        self.pick_start();
        // People: half walk along the route beside it, half cross it.
        let n = self.params.actor_count;
        for i in 0..n {
            if i % 2 == 0 {
                let side = if self.rng.random_bool(0.5) { 1.0 } else { -1.0 };
                self.walker(side * 1.75, [8.0, 30.0]);
            } else {
                self.crosser(-2.2, 2.2);
            }
        }
        let count = self.obstacle_count();
        self.route_obstacles(
            count,
            &[Maker::IndoorBox, Maker::IndoorPillar],
            &[Maker::IndoorBox, Maker::IndoorPillar],
            0.45,
            &[[-2.2, -1.1], [1.1, 2.2]],
            1.5,
        )
    }
}
