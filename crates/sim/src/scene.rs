//! Scenes: static geometry, moving actors and a reference route, in three families that mirror
//! the paper's experiments (streets, indoor, outdoor). This module is the scene model — its
//! parameters ([`SceneParams`]), obstacles, actors and route — and its queries: ray casts,
//! clearance and collisions, answered from uniform acceleration grids. How a scene is made from
//! a seed ([`Scene::generate`]) is the `generate` module's (one file per family).
//!
//! Positions are often given in route coordinates `(s, d)`: arc length along the route and
//! lateral offset, positive to the left.

use std::str::FromStr;

use crate::actors::Actor;
use crate::error::{check_positive, check_range, SimError};
use crate::geometry::{Rect2, Shape};
use crate::grid::Grid;
use crate::route::Route;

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

/// What generation (or a hand-built test) makes of a scene: everything [`Scene`] holds besides
/// its acceleration structures.
pub(crate) struct Parts {
    /// Static obstacles, in generation order.
    pub obstacles: Vec<StaticObstacle>,
    /// Moving actors.
    pub actors: Vec<Actor>,
    /// The reference route.
    pub route: Route,
    /// Height of a ceiling plane (m), indoors.
    pub ceiling: Option<f64>,
    /// Lateral offsets the expert may use around the route (m).
    pub corridor: [f64; 2],
    /// Arc length where episodes start (m).
    pub start_s: f64,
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
        let parts = Parts {
            obstacles,
            actors,
            route,
            ceiling,
            corridor,
            start_s: 0.0,
        };
        Ok(Self::assemble(
            RouteShape::Default,
            0,
            SceneParams::new(Family::Indoor),
            parts,
        ))
    }

    /// A scene of `params` (the family is theirs) from its parts, with its acceleration grids.
    pub(crate) fn assemble(
        route_shape: RouteShape,
        seed: u64,
        params: SceneParams,
        parts: Parts,
    ) -> Self {
        let Parts {
            obstacles,
            actors,
            route,
            ceiling,
            corridor,
            start_s,
        } = parts;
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
            family: params.family,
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
        }
        // Actors one by one, each seen once from the common origin; every ray still meets them
        // in the same order, so its nearest hit is the one a ray-by-ray loop finds.
        for a in actors {
            let a = a.from_origin(o);
            for i in 0..n {
                let (c, s) = slopes[i];
                let d = [c * u[0], c * u[1], s];
                if let Some(t) = a.ray(d, limit[i]) {
                    limit[i] = t;
                    hits[i] = Some(t);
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
