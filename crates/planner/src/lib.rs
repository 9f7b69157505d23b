//! Planning core of OctoPath: Reeds-Shepp and Dubins paths, the one shared collision checker,
//! hybrid A* (Dolgov, Thrun, Montemerlo & Diebel 2008), RRT/RRT* with a pluggable sampler, path
//! smoothing and time parameterisation, and the local entry point used by the evaluation.
//!
//! * [`grid`] — the occupancy-grid view (row-major, rows = y, origin = outer corner of cell
//!   (0, 0); see its documentation for the value conventions).
//! * [`CollisionChecker`] — footprint rectangle + margin against the grid, used by every planner.
//! * [`ReedsShepp`], [`Dubins`] — exact shortest paths, lengths and sampling; [`lut`] — their
//!   precomputed length tables for the heuristic.
//! * [`HybridAStar`] — the search; [`ObstacleHeuristic`] — its 2-D Dijkstra term.
//! * [`smooth`] — gradient-based smoothing that keeps the path collision-free.
//! * [`directions`] — driving directions read off a path's poses.
//! * [`timing`] — time parameterisation under velocity and acceleration limits and sampling.
//! * [`local`] — plan in an ego-centred window towards a goal on a reference route.
//! * [`rrt`] — RRT and RRT* with uniform or heat-map sampling.
//! * [`grid_search`] — 8-connected A* over cells with a clearance (Neural RRT*'s labels).
//! * [`control`] — the DWA and MPPI local controllers (velocity commands from map and route).
//!
//! Frames follow ROS REP-103 (x forward, y left, yaw counter-clockwise), SI units; poses are
//! `[x, y, θ]` of the robot's rotation centre. Nothing here panics on user data: invalid
//! inputs give a [`PlannerError`], searches that find nothing give a [`NoPathReason`].

#![deny(missing_docs)]

mod collision;
pub mod control;
pub mod curves;
pub mod directions;
mod error;
pub mod grid;
pub mod grid_search;
mod heuristic;
mod hybrid_astar;
pub mod local;
pub mod lut;
pub mod maps;
mod num;
pub mod rng;
pub mod rrt;
pub mod smooth;
pub mod timing;

pub use collision::{CollisionChecker, CollisionConfig, Footprint, FootprintTable};
pub use curves::{CurvePath, Dubins, PathSample, ReedsShepp, Segment, Steer};
pub use error::PlannerError;
pub use grid::{CellState, GridGeometry, OccupancyGrid};
pub use grid_search::{grid_astar, GridPath, GridSearchConfig, GridSearchError};
pub use heuristic::ObstacleHeuristic;
pub use hybrid_astar::{
    CostWeights, HybridAStar, HybridAStarConfig, MotionModel, NoPath, NoPathReason, Plan,
    PlanResult, SearchStats,
};
