//! Scenes: static geometry, moving actors and a reference route, generated from a seed and a
//! few parameters ([`SceneParams`]) in three families that mirror the paper's experiments.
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
//! Positions are often given in route coordinates `(s, d)`: arc length along the route and
//! lateral offset, positive to the left.

use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::str::FromStr;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::actors::{Actor, ActorKind, PathMode};
use crate::error::{check_positive, check_range, SimError};
use crate::geometry::{Cylinder, OrientedBox, Rect2, Shape, Wall};
use crate::grid::Grid;
use crate::route::{Piece, Route};

/// The scene families of the paper's experiments.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// Streets with lanes, parked and moving cars (GridSim's city and highway).
    Streets,
    /// A room or a long hallway with boxes, pillars and walking people.
    Indoor,
    /// A ~500 m loop around a building with parked cars, pedestrians and moving cars.
    Outdoor,
}

impl Family {
    /// The family's name as used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Family::Streets => "streets",
            Family::Indoor => "indoor",
            Family::Outdoor => "outdoor",
        }
    }

    /// The route shapes this family can build, the first being its default.
    pub fn shapes(self) -> &'static [RouteShape] {
        match self {
            Family::Streets => &[RouteShape::City, RouteShape::Highway],
            Family::Indoor => &[
                RouteShape::Straight,
                RouteShape::SCurve,
                RouteShape::Circle,
                RouteShape::Loop,
            ],
            Family::Outdoor => &[RouteShape::Loop],
        }
    }

    fn shape_list(self) -> &'static str {
        match self {
            Family::Streets => "city, highway",
            Family::Indoor => "straight, s-curve, circle, loop",
            Family::Outdoor => "loop",
        }
    }
}

impl FromStr for Family {
    type Err = SimError;

    /// `streets`, `indoor` or `outdoor` (case-insensitive).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "streets" | "street" => Ok(Family::Streets),
            "indoor" => Ok(Family::Indoor),
            "outdoor" => Ok(Family::Outdoor),
            _ => Err(SimError::UnknownFamily(s.to_string())),
        }
    }
}

/// The shape of the reference route (and with it the layout of the scene).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RouteShape {
    /// The family's default: `city`, `straight` or `loop`.
    Default,
    /// Indoor: a straight line down a long hallway.
    Straight,
    /// Indoor: a double S-curve through a room.
    SCurve,
    /// Indoor: a circle in a room.
    Circle,
    /// Indoor: a ~75 m stadium track around a central block; outdoor: the ~500 m loop.
    Loop,
    /// Streets: the city street.
    City,
    /// Streets: the highway shoulder.
    Highway,
}

impl RouteShape {
    /// The shape's name as used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            RouteShape::Default => "default",
            RouteShape::Straight => "straight",
            RouteShape::SCurve => "s-curve",
            RouteShape::Circle => "circle",
            RouteShape::Loop => "loop",
            RouteShape::City => "city",
            RouteShape::Highway => "highway",
        }
    }
}

impl FromStr for RouteShape {
    type Err = SimError;

    /// `default`, `straight`, `s-curve`, `circle`, `loop`, `city` or `highway`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().replace('_', "-").as_str() {
            "default" | "" => Ok(RouteShape::Default),
            "straight" | "line" => Ok(RouteShape::Straight),
            "s-curve" | "scurve" => Ok(RouteShape::SCurve),
            "circle" => Ok(RouteShape::Circle),
            "loop" => Ok(RouteShape::Loop),
            "city" => Ok(RouteShape::City),
            "highway" => Ok(RouteShape::Highway),
            _ => Err(SimError::UnknownRouteShape(s.to_string())),
        }
    }
}

/// Most static obstacles per 100 m of route that generation accepts: obstacles on the route
/// need about 5 m of route each to stay passable.
pub const MAX_OBSTACLE_DENSITY: f64 = 20.0;
/// Most moving actors a scene accepts.
pub const MAX_ACTORS: usize = 200;

/// The few parameters a scene is generated from (besides the seed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneParams {
    /// Scene family.
    pub family: Family,
    /// Route shape; [`RouteShape::Default`] picks the family's first.
    pub route_shape: RouteShape,
    /// Static obstacles on and beside the route, per 100 m of route, in `[0, 20]`.
    pub obstacle_density: f64,
    /// Share of those obstacles placed on the route itself, in `[0, 1]`.
    pub on_route_fraction: f64,
    /// Number of moving actors (pedestrians and cars, by family), at most [`MAX_ACTORS`].
    pub actor_count: usize,
    /// Multiplier of the family's nominal actor speeds, in `(0, 3]`.
    pub actor_speed_scale: f64,
    /// Multiplier of the scene's dimensions (route length, room size), in `[0.25, 4]`.
    pub size: f64,
}

impl SceneParams {
    /// Defaults for a family: 6 obstacles per 100 m (40 % on the route), 6 actors, nominal
    /// speeds, nominal size.
    pub fn new(family: Family) -> Self {
        Self {
            family,
            route_shape: RouteShape::Default,
            obstacle_density: 6.0,
            on_route_fraction: 0.4,
            actor_count: 6,
            actor_speed_scale: 1.0,
            size: 1.0,
        }
    }

    /// Checks every parameter; returns the resolved route shape.
    pub fn validate(&self) -> Result<RouteShape, SimError> {
        check_range(
            "obstacle_density",
            self.obstacle_density,
            0.0,
            MAX_OBSTACLE_DENSITY,
        )?;
        check_range("on_route_fraction", self.on_route_fraction, 0.0, 1.0)?;
        if self.actor_count > MAX_ACTORS {
            return Err(SimError::InvalidParameter {
                name: "actor_count",
                reason: format!("must be at most {MAX_ACTORS}, got {}", self.actor_count),
            });
        }
        check_positive("actor_speed_scale", self.actor_speed_scale)?;
        check_range("actor_speed_scale", self.actor_speed_scale, 0.0, 3.0)?;
        check_positive("size", self.size)?;
        check_range("size", self.size, 0.25, 4.0)?;
        let shapes = self.family.shapes();
        let shape = match self.route_shape {
            RouteShape::Default => shapes[0],
            s if shapes.contains(&s) => s,
            s => {
                return Err(SimError::ShapeNotInFamily {
                    family: self.family.name(),
                    shape: s.name(),
                    available: self.family.shape_list(),
                })
            }
        };
        Ok(shape)
    }
}

/// What a static obstacle represents (for drawing and statistics; geometry is in the shape).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObstacleKind {
    /// A wall of a room, hallway or façade.
    Wall,
    /// A building.
    Building,
    /// A low barrier (guard rail).
    Barrier,
    /// A box, crate or piece of debris.
    Box,
    /// A pillar.
    Pillar,
    /// A parked car.
    ParkedCar,
    /// A tree or post.
    Tree,
}

/// A static obstacle: its shape, what it is, and whether it was placed on the route.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticObstacle {
    /// Geometry.
    pub shape: Shape,
    /// What it represents.
    pub kind: ObstacleKind,
    /// Whether it was placed on the reference route (avoiding it means leaving the route).
    pub on_route: bool,
}

/// A generated (or hand-built) scene with its acceleration structures.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The family it was generated in.
    pub family: Family,
    /// The resolved route shape.
    pub route_shape: RouteShape,
    /// The seed it was generated from.
    pub seed: u64,
    /// The parameters it was generated from.
    pub params: SceneParams,
    /// Static obstacles, in generation order.
    pub obstacles: Vec<StaticObstacle>,
    /// Moving actors.
    pub actors: Vec<Actor>,
    /// The reference route.
    pub route: Route,
    /// Height of a ceiling plane (m), indoors.
    pub ceiling: Option<f64>,
    /// Footprint bounds `[x_min, y_min, x_max, y_max]` (m).
    pub bounds: [f64; 4],
    /// Lateral offsets `[d_min, d_max]` (m) the expert may use around the route.
    pub corridor: [f64; 2],
    /// Arc length where episodes start (m).
    pub start_s: f64,
    /// Whether the ground plane `z = 0` exists (always, except in hand-built test scenes).
    pub ground: bool,
    shapes: Vec<Shape>,
    ray_grid: Grid,
    dist_grid: Grid,
    z_top: f64,
    max_actor_speed: f64,
}

/// Largest clearance the static distance queries resolve (m); larger distances read as this.
pub const CLEARANCE_CAP: f64 = 3.0;
const RAY_CELL: f64 = 2.0;
const DIST_CELL: f64 = 1.0;

impl Scene {
    /// Builds a scene from its parts (for hand-made and analytic test scenes).
    pub fn from_parts(
        obstacles: Vec<StaticObstacle>,
        actors: Vec<Actor>,
        route: Route,
        ceiling: Option<f64>,
        corridor: [f64; 2],
    ) -> Result<Self, SimError> {
        if route.points.len() < 2 {
            return Err(SimError::InvalidParameter {
                name: "route",
                reason: "needs at least two points".into(),
            });
        }
        for o in &obstacles {
            let b = o.shape.aabb();
            if b.iter().any(|v| !v.is_finite()) || !o.shape.z_max().is_finite() {
                return Err(SimError::NonFinite("obstacle"));
            }
        }
        if let Some(c) = ceiling {
            check_positive("ceiling", c)?;
        }
        Ok(Self::assemble(
            Family::Indoor,
            RouteShape::Default,
            0,
            SceneParams::new(Family::Indoor),
            obstacles,
            actors,
            route,
            ceiling,
            corridor,
            0.0,
        ))
    }

    #[allow(clippy::too_many_arguments)]
    fn assemble(
        family: Family,
        route_shape: RouteShape,
        seed: u64,
        params: SceneParams,
        obstacles: Vec<StaticObstacle>,
        actors: Vec<Actor>,
        route: Route,
        ceiling: Option<f64>,
        corridor: [f64; 2],
        start_s: f64,
    ) -> Self {
        let shapes: Vec<Shape> = obstacles.iter().map(|o| o.shape).collect();
        let mut bounds = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut grow = |b: [f64; 4]| {
            bounds[0] = bounds[0].min(b[0]);
            bounds[1] = bounds[1].min(b[1]);
            bounds[2] = bounds[2].max(b[2]);
            bounds[3] = bounds[3].max(b[3]);
        };
        for s in &shapes {
            grow(s.aabb());
        }
        for p in &route.points {
            grow([p[0], p[1], p[0], p[1]]);
        }
        for a in &actors {
            for p in &a.path {
                grow([p[0], p[1], p[0], p[1]]);
            }
        }
        let bounds = [
            bounds[0] - 5.0,
            bounds[1] - 5.0,
            bounds[2] + 5.0,
            bounds[3] + 5.0,
        ];
        let ray_grid = Grid::build(&shapes, bounds, RAY_CELL, 0.0);
        let dist_grid = Grid::build(&shapes, bounds, DIST_CELL, CLEARANCE_CAP + DIST_CELL);
        let z_top = shapes.iter().map(Shape::z_max).fold(0.0, f64::max);
        let max_actor_speed = actors.iter().map(Actor::max_speed).fold(0.0, f64::max);
        Self {
            family,
            route_shape,
            seed,
            params,
            obstacles,
            actors,
            route,
            ceiling,
            bounds,
            corridor,
            start_s,
            ground: true,
            shapes,
            ray_grid,
            dist_grid,
            z_top,
            max_actor_speed,
        }
    }

    /// Generates a scene of `params.family` from `seed`. Parameters are validated first.
    pub fn generate(params: &SceneParams, seed: u64) -> Result<Self, SimError> {
        let shape = params.validate()?;
        let mut g = Gen::new(params, seed);
        match (params.family, shape) {
            (Family::Indoor, s) => g.indoor(s)?,
            (Family::Streets, s) => g.streets(s)?,
            (Family::Outdoor, _) => g.outdoor()?,
        }
        let Gen {
            obstacles,
            actors,
            route,
            ceiling,
            corridor,
            start_s,
            ..
        } = g;
        let route = route.ok_or_else(|| SimError::Generation("no route built".into()))?;
        Ok(Self::assemble(
            params.family,
            shape,
            seed,
            *params,
            obstacles,
            actors,
            route,
            ceiling,
            corridor,
            start_s,
        ))
    }

    /// The static shapes (same order as [`Self::obstacles`]).
    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }

    /// Highest top of any static shape (m).
    pub fn z_top(&self) -> f64 {
        self.z_top
    }

    /// Highest speed any actor reaches (m/s).
    pub fn max_actor_speed(&self) -> f64 {
        self.max_actor_speed
    }

    /// Every actor's shape at time `t`.
    pub fn actor_shapes_at(&self, t: f64) -> Vec<Shape> {
        self.actors.iter().map(|a| a.shape_at(t)).collect()
    }

    /// Nearest hit of the ray `o + t d` (`d` a unit vector, world frame) before `t_max` against
    /// the ground, the ceiling, the static shapes and the given actor shapes.
    #[inline]
    pub fn cast_ray(&self, o: [f64; 3], d: [f64; 3], t_max: f64, actors: &[Shape]) -> Option<f64> {
        let mut limit = t_max;
        let mut hit = false;
        if self.ground && d[2] < 0.0 && o[2] > 0.0 {
            let t = -o[2] / d[2];
            if t < limit {
                limit = t;
                hit = true;
            }
        }
        if let Some(c) = self.ceiling {
            if d[2] > 0.0 && o[2] < c {
                let t = (c - o[2]) / d[2];
                if t < limit {
                    limit = t;
                    hit = true;
                }
            }
        }
        // Above every static top nothing static can be hit.
        let mut grid_limit = limit;
        if d[2] > 0.0 {
            if o[2] >= self.z_top {
                grid_limit = 0.0;
            } else {
                grid_limit = grid_limit.min((self.z_top - o[2]) / d[2]);
            }
        }
        if grid_limit > 0.0 {
            if let Some((t, _)) = self.ray_grid.cast(&self.shapes, o, d, grid_limit) {
                limit = t;
                hit = true;
            }
        }
        for a in actors {
            if let Some(t) = a.ray(o, d, limit) {
                limit = t;
                hit = true;
            }
        }
        hit.then_some(limit)
    }

    /// [`Self::cast_ray`] for a group of rays from `o` sharing the unit horizontal direction
    /// `u`: ray `i` has direction `(c_i u, s_i)` (`slopes[i] = (c_i, s_i)`, `c_i > 0`). Writes
    /// each ray's hit parameter into `hits`. One grid traversal serves the whole group.
    pub fn cast_group(
        &self,
        o: [f64; 3],
        u: [f64; 2],
        slopes: &[(f64, f64)],
        t_max: f64,
        actors: &[Shape],
        hits: &mut [Option<f64>],
    ) {
        let n = slopes.len().min(64).min(hits.len());
        let mut limit = [t_max; 64];
        let mut grid_limit = [0.0f64; 64];
        for i in 0..n {
            let s = slopes[i].1;
            hits[i] = None;
            if self.ground && s < 0.0 && o[2] > 0.0 {
                let t = -o[2] / s;
                if t < limit[i] {
                    limit[i] = t;
                    hits[i] = Some(t);
                }
            }
            if let Some(c) = self.ceiling {
                if s > 0.0 && o[2] < c {
                    let t = (c - o[2]) / s;
                    if t < limit[i] {
                        limit[i] = t;
                        hits[i] = Some(t);
                    }
                }
            }
            grid_limit[i] = limit[i];
            if s > 0.0 {
                grid_limit[i] = if o[2] >= self.z_top {
                    0.0
                } else {
                    grid_limit[i].min((self.z_top - o[2]) / s)
                };
            }
        }
        let mut grid_hits = [None; 64];
        self.ray_grid.cast_group(
            &self.shapes,
            o,
            u,
            &slopes[..n],
            &mut grid_limit[..n],
            &mut grid_hits[..n],
        );
        for i in 0..n {
            if let Some(t) = grid_hits[i] {
                limit[i] = t;
                hits[i] = Some(t);
            }
            if !actors.is_empty() {
                let (c, s) = slopes[i];
                let d = [c * u[0], c * u[1], s];
                for a in actors {
                    if let Some(t) = a.ray(o, d, limit[i]) {
                        limit[i] = t;
                        hits[i] = Some(t);
                    }
                }
            }
        }
    }

    /// Signed distance from `p` to the nearest static footprint, capped at [`CLEARANCE_CAP`].
    #[inline]
    pub fn static_clearance(&self, p: [f64; 2]) -> f64 {
        let mut best = CLEARANCE_CAP;
        for &k in self.dist_grid.items_at(p) {
            best = best.min(self.shapes[k as usize].signed_distance(p));
        }
        best
    }

    /// Whether a robot footprint overlaps static geometry; returns the obstacle's index.
    pub fn static_collision(&self, rect: &Rect2) -> Option<usize> {
        let mut cand: Vec<u32> = self.dist_grid.items_at(rect.center).to_vec();
        cand.sort_unstable();
        cand.dedup();
        cand.into_iter()
            .map(|k| k as usize)
            .find(|&k| self.shapes[k].overlaps_rect(rect))
    }

    /// Whether a robot footprint overlaps an actor at time `t`; returns the actor's index.
    pub fn actor_collision(&self, rect: &Rect2, t: f64) -> Option<usize> {
        let reach = rect.half_extents[0].hypot(rect.half_extents[1]);
        self.actors.iter().position(|a| {
            let p = a.pose_at(t);
            let far =
                (p.x - rect.center[0]).hypot(p.y - rect.center[1]) > reach + a.bounding_radius();
            !far && a.shape_from_pose(&p).overlaps_rect(rect)
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Generation
// ---------------------------------------------------------------------------------------------

/// Robot clearance radius used by passability checks (m): the Scout 2.0 footprint's half
/// diagonal plus a margin.
const PASS_RADIUS: f64 = 0.62;
const PED_WIDTH: f64 = 0.55;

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

/// How a family makes one route obstacle.
#[derive(Clone, Copy)]
enum Maker {
    IndoorBox,
    IndoorPillar,
    ParkedCar,
    Debris,
    Tree,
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

    fn actor_on(&mut self, kind: ActorKind, path: Vec<[f64; 2]>, mode: PathMode, speed: f64) {
        let variation = self.uniform(0.05, 0.3);
        let period = self.uniform(4.0, 12.0);
        let phase = self.uniform(0.0, TAU);
        let len: f64 = path
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum();
        let s0 = self.uniform(
            0.0,
            len.max(1e-3) * if mode == PathMode::PingPong { 2.0 } else { 1.0 },
        );
        let size = match kind {
            ActorKind::Pedestrian => [PED_WIDTH, PED_WIDTH, self.uniform(1.55, 1.9)],
            ActorKind::Car => [
                self.uniform(4.0, 4.8),
                self.uniform(1.7, 1.9),
                self.uniform(1.4, 1.7),
            ],
        };
        self.actors.push(Actor::new(
            kind, path, mode, speed, variation, period, phase, s0, size,
        ));
    }

    /// A pedestrian walking back and forth along the route at offset `d`, over a stretch.
    fn walker(&mut self, d: f64, stretch: [f64; 2]) {
        let len = self.route().length();
        let closed = self.route().closed;
        let span = self.uniform(stretch[0], stretch[1]).min(len * 0.9);
        let s0 = self.uniform(0.0, (len - span).max(0.0));
        let s0 = if closed { self.uniform(0.0, len) } else { s0 };
        let path = self.route().offset_polyline(s0, s0 + span, d, 1.0);
        let v = self.uniform(0.8, 1.4) * self.speed();
        self.actor_on(ActorKind::Pedestrian, path, PathMode::PingPong, v);
    }

    /// A pedestrian crossing the route back and forth between offsets `d0` and `d1`, away from
    /// the start.
    fn crosser(&mut self, d0: f64, d1: f64) {
        let len = self.route().length();
        let closed = self.route().closed;
        let (lo, hi) = if closed {
            (self.start_s + 12.0, self.start_s + len - 6.0)
        } else {
            (12.0, (len - 5.0).max(12.5))
        };
        // Crossings at least 6 m apart, so the robot can always wait between two of them.
        let mut s = f64::NAN;
        for _ in 0..30 {
            let c = self.uniform(lo, hi);
            let far = self.crossings.iter().all(|&o| {
                let mut gap = (c - o).abs();
                if closed {
                    gap = gap.min(len - gap);
                }
                gap >= 6.0
            });
            if far {
                s = c;
                break;
            }
        }
        if s.is_nan() {
            // No room for another crossing: walk along the route instead.
            return self.walker(if d1 > 0.0 { 0.8 * d1 } else { 0.8 * d0 }, [8.0, 30.0]);
        }
        self.crossings.push(s);
        let a = self.route().offset_point(s, d0);
        let b = self.route().offset_point(s, d1);
        let v = self.uniform(0.8, 1.4) * self.speed();
        self.actor_on(ActorKind::Pedestrian, vec![a, b], PathMode::PingPong, v);
    }

    fn make(&mut self, maker: Maker, s: f64, d: f64) -> (Shape, ObstacleKind) {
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
    fn path_gap(&self, shape: &Shape) -> f64 {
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
    fn route_obstacles(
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

    // ----- indoor -----------------------------------------------------------------------

    fn indoor(&mut self, shape: RouteShape) -> Result<(), SimError> {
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

    // ----- streets ----------------------------------------------------------------------

    fn streets(&mut self, shape: RouteShape) -> Result<(), SimError> {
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

    // ----- outdoor ----------------------------------------------------------------------

    fn outdoor(&mut self) -> Result<(), SimError> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn families_generate() {
        for fam in [Family::Streets, Family::Indoor, Family::Outdoor] {
            for &shape in fam.shapes() {
                let mut p = SceneParams::new(fam);
                p.route_shape = shape;
                let s = Scene::generate(&p, 7).unwrap();
                assert!(!s.obstacles.is_empty());
                assert_eq!(s.actors.len(), p.actor_count);
            }
        }
        let outdoor = Scene::generate(&SceneParams::new(Family::Outdoor), 1).unwrap();
        assert!((outdoor.route.length() - 503.0).abs() < 2.0);
        let mut p = SceneParams::new(Family::Indoor);
        p.route_shape = RouteShape::Loop;
        let track = Scene::generate(&p, 1).unwrap();
        assert!((track.route.length() - 75.0).abs() < 1.0);
    }
}
