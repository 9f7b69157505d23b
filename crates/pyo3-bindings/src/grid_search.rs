//! Binding of `octopath_planner::grid_search`: `grid_astar`, the cell A* behind Neural RRT*'s
//! training labels.
//!
//! Grids follow the planner bindings' conventions (a 2-D NumPy array `grid[row, col]`, rows
//! along y): float32 / float64 (`< 0` unknown, `>= occupied_threshold` occupied, else free;
//! NaN or ±inf refused), int8 (`> 0` occupied, `0` free, `< 0` unknown), uint8 (`0` free,
//! `255` unknown, anything else occupied) and bool (`True` occupied); the planner bindings'
//! reader converts them.

use numpy::PyArrayDyn;
use octopath_planner::{grid_astar, GridSearchConfig};
use pyo3::prelude::*;

use crate::arrays::into_numpy;
use crate::errors::CoreError;
use crate::planner::read_grid;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(py_grid_astar, m)?)?;
    Ok(())
}

/// Shortest 8-connected grid path from `start_cell` to `goal_cell` (`(row, col)` = `(iy, ix)`)
/// keeping `clearance` cells from obstacles (Neural RRT*'s label search).
///
/// A cell is traversable when it is not blocked (occupied; unknown too when
/// `unknown_is_occupied`) and its centre is at least `clearance` cells from every blocked
/// cell's centre; diagonal steps never cut past a non-traversable cell; the outside of the
/// grid is not entered and is no obstacle. Steps cost 1 and √2, the heuristic is the octile
/// distance, so the path is a shortest one. Without a path at `clearance` the search retries
/// with one cell less, down to 0. Returns `(cells, clearance_used)` — `cells` an `(M, 2)`
/// int64 array from start to goal — or None when no path exists at all; raises `ValueError`
/// for a bad grid or a start / goal outside the grid or blocked.
#[pyfunction]
#[pyo3(name = "grid_astar", signature = (grid, start_cell, goal_cell, clearance = 4,
    unknown_is_occupied = false, occupied_threshold = 0.5))]
fn py_grid_astar<'py>(
    py: Python<'py>,
    grid: &Bound<'py, PyAny>,
    start_cell: (i64, i64),
    goal_cell: (i64, i64),
    clearance: usize,
    unknown_is_occupied: bool,
    occupied_threshold: f64,
) -> PyResult<Option<(Bound<'py, PyArrayDyn<i64>>, usize)>> {
    // unit cells: the search works in cells
    let g = read_grid(grid, [0.0, 0.0], 1.0, occupied_threshold)?;
    let cfg = GridSearchConfig {
        clearance,
        unknown_is_occupied,
    };
    let found = py
        .detach(|| grid_astar(&g, start_cell, goal_cell, &cfg))
        .map_err(CoreError::from)?;
    found
        .map(|p| {
            let m = p.cells.len();
            let flat: Vec<i64> = p
                .cells
                .iter()
                .flat_map(|&(r, c)| [r as i64, c as i64])
                .collect();
            Ok((into_numpy(py, flat, vec![m, 2])?, p.clearance))
        })
        .transpose()
}
