//! Procedural scene generation: a [`Scene`](crate::Scene)'s obstacles, actors and route from a
//! seed and its [`SceneParams`], in three families that mirror the paper's experiments.
//!
//! * **streets** — a straight street (GridSim's *city*: one robot lane, a parking strip, two
//!   traffic lanes, sidewalks and façades; or *highway*: a shoulder with a guard rail and three
//!   fast lanes). The route runs along the robot's lane; moving cars keep to lanes at least one
//!   lane-width away from it, pedestrians walk the sidewalks and cross the street.
//! * **indoor** — a long hallway (`straight`) or a room (`s-curve`, `circle`, `loop`, the loop a
//!   ~75 m stadium track around a central block), with boxes, pillars and walking people; walls
//!   and a ceiling bound it.
//! * **outdoor** — a ~500 m loop around a building (`loop`), parked cars, trees, pedestrians on
//!   the sidewalk and crossing, moving cars on a ring road outside the route.
//!
//! Static obstacles are placed *on* the route (so avoiding them means leaving it) and *beside*
//! it; a candidate is kept only if the corridor stays passable for the robot (a free lateral
//! interval at every station, overlapping from station to station) and it keeps clear of every
//! actor's path. Generation draws from one ChaCha8 stream in a fixed order, so a seed gives the
//! same scene on every run.
//!
//! One file per family ([`indoor`], [`streets`], [`outdoor`]); [`movers`] puts pedestrians and
//! cars on paths, [`placement`] places obstacles where the corridor stays passable.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::actors::Actor;
use crate::error::SimError;
use crate::geometry::{Shape, Wall};
use crate::route::Route;
use crate::scene::{Family, ObstacleKind, Parts, RouteShape, Scene, SceneParams, StaticObstacle};

mod indoor;
mod movers;
mod outdoor;
mod placement;
mod streets;

impl Scene {
    /// Generates a scene of `params.family` from `seed`. Parameters are validated first.
    pub fn generate(params: &SceneParams, seed: u64) -> Result<Self, SimError> {
        let shape = params.validate()?;
        let parts = parts(params, shape, seed)?;
        Ok(Self::assemble(shape, seed, *params, parts))
    }
}

/// The parts of a scene of `params.family` with route `shape` (already validated) from
/// `seed`.
fn parts(params: &SceneParams, shape: RouteShape, seed: u64) -> Result<Parts, SimError> {
    let mut g = Gen::new(params, seed);
    match (params.family, shape) {
        (Family::Indoor, s) => g.indoor(s)?,
        (Family::Streets, s) => g.streets(s)?,
        (Family::Outdoor, _) => g.outdoor()?,
    }
    let route = g
        .route
        .ok_or_else(|| SimError::Generation("no route built".into()))?;
    Ok(Parts {
        obstacles: g.obstacles,
        actors: g.actors,
        route,
        ceiling: g.ceiling,
        corridor: g.corridor,
        start_s: g.start_s,
    })
}

/// The state of one generation: one ChaCha8 stream, drawn from in a fixed order, and what has
/// been placed so far.
struct Gen {
    rng: ChaCha8Rng,
    params: SceneParams,
    obstacles: Vec<StaticObstacle>,
    actors: Vec<Actor>,
    route: Option<Route>,
    ceiling: Option<f64>,
    corridor: [f64; 2],
    start_s: f64,
    crossings: Vec<f64>,
}

impl Gen {
    fn new(params: &SceneParams, seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            params: *params,
            obstacles: Vec::new(),
            actors: Vec::new(),
            route: None,
            ceiling: None,
            corridor: [-1.5, 1.5],
            start_s: 0.0,
            crossings: Vec::new(),
        }
    }

    fn route(&self) -> &Route {
        // Every family sets the route before it places anything.
        self.route.as_ref().expect("route set before use")
    }

    fn push(&mut self, shape: Shape, kind: ObstacleKind) {
        self.obstacles.push(StaticObstacle {
            shape,
            kind,
            on_route: false,
        });
    }

    fn wall(&mut self, a: [f64; 2], b: [f64; 2], h: f64, kind: ObstacleKind) {
        self.push(
            Shape::Wall(Wall {
                a,
                b,
                z_min: 0.0,
                z_max: h,
            }),
            kind,
        );
    }

    fn room(&mut self, b: [f64; 4], h: f64) {
        let c = [[b[0], b[1]], [b[2], b[1]], [b[2], b[3]], [b[0], b[3]]];
        for i in 0..4 {
            self.wall(c[i], c[(i + 1) % 4], h, ObstacleKind::Wall);
        }
    }

    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        if hi > lo {
            self.rng.random_range(lo..hi)
        } else {
            lo
        }
    }

    fn route_bbox(&self) -> [f64; 4] {
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for p in &self.route().points {
            b = [
                b[0].min(p[0]),
                b[1].min(p[1]),
                b[2].max(p[0]),
                b[3].max(p[1]),
            ];
        }
        b
    }

    fn speed(&self) -> f64 {
        self.params.actor_speed_scale
    }

    fn obstacle_count(&self) -> usize {
        (self.params.obstacle_density * self.route().length() / 100.0).round() as usize
    }

    fn pick_start(&mut self) {
        if self.route().closed {
            let len = self.route().length();
            self.start_s = self.uniform(0.0, len);
        } else {
            self.start_s = 0.0;
        }
    }
}
