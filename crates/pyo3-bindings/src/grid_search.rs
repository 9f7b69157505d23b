//! Binding of `octopath_planner::grid_search`: `grid_astar`, the cell A* behind Neural RRT*'s
//! training labels.
//!
//! Grids follow the planner bindings' conventions (a 2-D NumPy array `grid[row, col]`, rows
//! along y): float32 / float64 (`< 0` unknown, `>= occupied_threshold` occupied, else free;
//! NaN or ±inf refused), int8 (`> 0` occupied, `0` free, `< 0` unknown), uint8 (`0` free,
//! `255` unknown, anything else occupied) and bool (`True` occupied). The conversion is
//! written out here because the planner module's grid reader is private to it.

use numpy::ndarray::{ArrayViewD, Ix2};
use numpy::{
    PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArray, PyUntypedArrayMethods,
};
use octopath_planner::{
    grid_astar, CellState, GridGeometry, GridSearchConfig, GridSearchError, OccupancyGrid,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::arrays::into_numpy;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(py_grid_astar, m)?)?;
    Ok(())
}

const GRID_DTYPES: &str = "float32, float64, int8, uint8 or bool";

/// Cell states of a borrowed typed array (row-major, any strides), or None for another dtype.
fn typed_cells<'py, T: numpy::Element + Copy>(
    array: &Bound<'py, PyUntypedArray>,
    state: impl Fn(T) -> Option<CellState>,
) -> PyResult<Option<Vec<CellState>>> {
    let Ok(typed) = array.cast::<PyArrayDyn<T>>() else {
        return Ok(None);
    };
    let ro: PyReadonlyArrayDyn<'py, T> = typed
        .try_readonly()
        .map_err(|e| PyValueError::new_err(format!("`grid` cannot be borrowed: {e}")))?;
    let view: ArrayViewD<'_, T> = ro.as_array();
    let view = view
        .into_dimensionality::<Ix2>()
        .map_err(|e| PyValueError::new_err(format!("`grid` is not 2-D: {e}")))?;
    let mut cells = Vec::with_capacity(view.len());
    for ((r, c), &x) in view.indexed_iter() {
        cells.push(state(x).ok_or_else(|| {
            PyValueError::new_err(format!("`grid` has a non-finite value at index [{r}, {c}]"))
        })?);
    }
    Ok(Some(cells))
}

fn float_state(x: f64, threshold: f64) -> Option<CellState> {
    if !x.is_finite() {
        None
    } else if x < 0.0 {
        Some(CellState::Unknown)
    } else if x >= threshold {
        Some(CellState::Occupied)
    } else {
        Some(CellState::Free)
    }
}

/// The grid as an `OccupancyGrid` with unit cells (the search works in cells).
fn occupancy(obj: &Bound<'_, PyAny>, threshold: f64) -> PyResult<OccupancyGrid> {
    let array = obj.cast::<PyUntypedArray>().map_err(|_| {
        PyValueError::new_err(format!(
            "`grid` must be a 2-D NumPy array ({GRID_DTYPES}), got {}",
            obj.get_type()
                .name()
                .map_or_else(|_| "an object".into(), |n| n.to_string())
        ))
    })?;
    if array.ndim() != 2 || array.shape().contains(&0) {
        return Err(PyValueError::new_err(format!(
            "`grid` must be a non-empty 2-D array, got shape {:?}",
            array.shape()
        )));
    }
    let (rows, cols) = (array.shape()[0], array.shape()[1]);
    let cells = if let Some(c) = typed_cells::<f32>(array, |x| float_state(x.into(), threshold))? {
        c
    } else if let Some(c) = typed_cells::<f64>(array, |x| float_state(x, threshold))? {
        c
    } else if let Some(c) = typed_cells::<i8>(array, |x| {
        Some(match x {
            0 => CellState::Free,
            x if x < 0 => CellState::Unknown,
            _ => CellState::Occupied,
        })
    })? {
        c
    } else if let Some(c) = typed_cells::<u8>(array, |x| {
        Some(match x {
            0 => CellState::Free,
            255 => CellState::Unknown,
            _ => CellState::Occupied,
        })
    })? {
        c
    } else if let Some(c) = typed_cells::<bool>(array, |x| {
        Some(if x {
            CellState::Occupied
        } else {
            CellState::Free
        })
    })? {
        c
    } else {
        return Err(PyValueError::new_err(format!(
            "`grid` must have dtype {GRID_DTYPES}, got {}",
            array.dtype()
        )));
    };
    let geometry = GridGeometry::new(rows, cols, [0.0, 0.0], 1.0)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    OccupancyGrid::new(geometry, cells).map_err(|e| PyValueError::new_err(e.to_string()))
}

fn search_error(e: GridSearchError) -> PyErr {
    PyValueError::new_err(e.to_string())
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
    if !(occupied_threshold.is_finite() && occupied_threshold >= 0.0) {
        return Err(PyValueError::new_err(format!(
            "`occupied_threshold` must be finite and >= 0, got {occupied_threshold}"
        )));
    }
    let g = occupancy(grid, occupied_threshold)?;
    let cfg = GridSearchConfig {
        clearance,
        unknown_is_occupied,
    };
    let found = py
        .detach(|| grid_astar(&g, start_cell, goal_cell, &cfg))
        .map_err(search_error)?;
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
