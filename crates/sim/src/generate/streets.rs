//! Streets: GridSim's *city* (one robot lane, a parking strip, two traffic lanes, sidewalks
//! and façades) or *highway* (a shoulder with a guard rail and three fast lanes).

use rand::Rng;

use super::placement::Maker;
use super::Gen;
use crate::actors::{ActorKind, PathMode};
use crate::error::SimError;
use crate::geometry::{Cylinder, OrientedBox, Shape};
use crate::route::{Piece, Route};
use crate::scene::{ObstacleKind, RouteShape};

impl Gen {
    pub(super) fn streets(&mut self, shape: RouteShape) -> Result<(), SimError> {
        let k = self.params.size;
        let highway = shape == RouteShape::Highway;
        let len = if highway { 200.0 * k } else { 150.0 * k };
        self.route = Some(Route::from_pieces(
            [0.0, 0.0, 0.0],
            &[Piece::Straight(len)],
            false,
            1.5,
        ));
        self.pick_start();
        let (x0, x1) = (-30.0, len + 30.0);
        if highway {
            self.corridor = [-1.3, 2.2];
            self.wall([x0, -2.3], [x1, -2.3], 0.8, ObstacleKind::Barrier);
            self.wall([x0, 14.0], [x1, 14.0], 0.9, ObstacleKind::Barrier);
            self.wall([x0, 19.0], [x1, 19.0], 0.8, ObstacleKind::Barrier);
            // Trees behind the guard rail.
            let mut x = x0;
            while x < x1 {
                x += self.uniform(6.0, 20.0);
                let y = self.uniform(-9.0, -4.0);
                let r = self.uniform(0.2, 0.4);
                let top = self.uniform(4.0, 9.0);
                self.push(
                    Shape::Cylinder(Cylinder {
                        center: [x, y],
                        radius: r,
                        z_min: 0.0,
                        z_max: top,
                    }),
                    ObstacleKind::Tree,
                );
            }
            for _ in 0..self.params.actor_count {
                let lane = self.rng.random_range(0..3);
                let v = self.uniform(18.0, 28.0) * self.speed();
                let path = match lane {
                    0 | 1 => {
                        let y = 5.0 + 3.5 * lane as f64;
                        vec![
                            [x0 - 200.0, y],
                            [x1 + 200.0, y],
                            [x1 + 200.0, 16.5],
                            [x0 - 200.0, 16.5],
                        ]
                    }
                    _ => vec![
                        [x1 + 200.0, 12.0],
                        [x0 - 200.0, 12.0],
                        [x0 - 200.0, 16.5],
                        [x1 + 200.0, 16.5],
                    ],
                };
                self.actor_on(ActorKind::Car, path, PathMode::Loop, v);
            }
            let count = self.obstacle_count();
            return self.route_obstacles(
                count,
                &[Maker::Debris, Maker::ParkedCar],
                &[Maker::Debris],
                0.4,
                &[[-1.8, -1.0], [1.6, 2.4]],
                1.8,
            );
        }
        // City: façades with gaps on both sides, parking strips, two traffic lanes.
        self.corridor = [-1.2, 2.2];
        for (y, sign) in [(-7.5, -1.0), (16.0, 1.0)] {
            let mut x = x0;
            while x < x1 {
                let w = self.uniform(10.0, 30.0);
                let depth = self.uniform(8.0, 15.0);
                let top = self.uniform(6.0, 20.0);
                self.push(
                    Shape::Box(OrientedBox {
                        center: [x + 0.5 * w, y + sign * 0.5 * depth],
                        half_extents: [0.5 * w, 0.5 * depth],
                        yaw: 0.0,
                        z_min: 0.0,
                        z_max: top,
                    }),
                    ObstacleKind::Building,
                );
                x += w + self.uniform(2.0, 6.0);
            }
        }
        let n = self.params.actor_count;
        let n_cars = n / 2;
        for i in 0..n_cars {
            let v = self.uniform(6.0, 12.0) * self.speed();
            let path = if i % 2 == 0 {
                vec![
                    [x0 - 60.0, 5.25],
                    [x1 + 60.0, 5.25],
                    [x1 + 60.0, 8.75],
                    [x0 - 60.0, 8.75],
                ]
            } else {
                vec![
                    [x1 + 60.0, 8.75],
                    [x0 - 60.0, 8.75],
                    [x0 - 60.0, 5.25],
                    [x1 + 60.0, 5.25],
                ]
            };
            self.actor_on(ActorKind::Car, path, PathMode::Loop, v);
        }
        for i in 0..(n - n_cars) {
            if i % 2 == 0 {
                let d = if self.rng.random_bool(0.5) {
                    -5.8
                } else {
                    13.8
                };
                self.walker(d, [15.0, 60.0]);
            } else {
                self.crosser(-6.0, 14.0);
            }
        }
        // Parked cars across the street (decor, not counted in the density).
        let mut x = x0;
        while x < x1 {
            x += self.uniform(5.5, 15.0);
            let (shape, kind) = self.make(Maker::ParkedCar, x.max(0.0), 11.5);
            if self.path_gap(&shape) >= 0.6 {
                self.push(shape, kind);
            }
        }
        let count = self.obstacle_count();
        self.route_obstacles(
            count,
            &[Maker::ParkedCar, Maker::Debris],
            &[Maker::ParkedCar, Maker::Tree],
            0.35,
            &[[-3.2, -2.9], [-3.2, -2.9], [-5.2, -4.8]],
            1.2,
        )
    }
}
