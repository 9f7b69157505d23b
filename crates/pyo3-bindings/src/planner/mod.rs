//! Bindings of `octopath-planner`, one file per class family:
//!
//! * [`grid`] — the grid reader (every planner binding and `grid_astar`);
//! * [`result`] — `PlanResult`, what every planner call returns;
//! * [`hybrid_astar`] — `HybridAStar`; [`rrt`] — `RRTStar`;
//! * [`checker`] — `CollisionChecker`; [`curves`] — `ReedsShepp`, `Dubins`;
//! * [`path`] — `smooth_path`, `time_parameterise`; [`maps`] — the crate's seeded maps;
//! * [`args`] — arguments they share.
//!
//! Grids are 2-D NumPy arrays `grid[row, col]` with rows along y (see [`grid`] for the dtypes);
//! poses are `(x, y, θ)` of the robot's rotation centre in the grid's world frame.

mod args;
mod checker;
mod curves;
mod grid;
mod hybrid_astar;
mod maps;
mod path;
mod result;
mod rrt;

use pyo3::prelude::*;

pub(crate) use grid::read_grid;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    result::register(m)?;
    hybrid_astar::register(m)?;
    rrt::register(m)?;
    checker::register(m)?;
    curves::register(m)?;
    path::register(m)?;
    maps::register(m)?;
    Ok(())
}
