//! `bench_map`: the planner crate's seeded test and benchmark maps, so that the Python tests
//! and benchmarks plan on the very maps the Rust tests do.

use numpy::PyArrayDyn;
use octopath_planner::maps::{self, BenchMap};
use octopath_planner::CellState;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::into_numpy;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(py_bench_map, m)?)?;
    Ok(())
}

/// The map families `bench_map` knows.
const KINDS: &str = "random_obstacles, random_boxes, narrow_corridor, s_wall, dead_end_box, \
                     dead_end_corridor, local_window";

/// One of the planner crate's seeded maps (`octopath_planner::maps`) with its query, as a dict
/// `name`, `grid` (uint8, 1 occupied, 0 free, rows along y), `origin`, `resolution`, `start`
/// and `goal`. `kind` is one of `random_obstacles` / `random_boxes` (`fraction` of the area,
/// `seed`), `narrow_corridor` (`width` m), `s_wall`, `dead_end_box`, `dead_end_corridor`,
/// `local_window` (`count` boxes, `seed`). The same arguments give the same map.
#[pyfunction(name = "bench_map")]
#[pyo3(signature = (kind, *, fraction = 0.2, seed = 0, width = 4.0, count = 25))]
fn py_bench_map<'py>(
    py: Python<'py>,
    kind: &str,
    fraction: f64,
    seed: u64,
    width: f64,
    count: usize,
) -> PyResult<Bound<'py, PyDict>> {
    if !(0.0..=0.6).contains(&fraction) {
        return Err(PyValueError::new_err(format!(
            "`fraction` must be within [0, 0.6], got {fraction}"
        )));
    }
    if !(width.is_finite() && width > 0.0 && width <= 100.0) {
        return Err(PyValueError::new_err(format!(
            "`width` must be within (0, 100] m, got {width}"
        )));
    }
    if count > 1000 {
        return Err(PyValueError::new_err(format!(
            "`count` must be at most 1000, got {count}"
        )));
    }
    let m: BenchMap = match kind {
        "random_obstacles" => maps::random_obstacles(fraction, seed),
        "random_boxes" => maps::random_boxes(fraction, seed),
        "narrow_corridor" => maps::narrow_corridor(width),
        "s_wall" => maps::s_wall(),
        "dead_end_box" => maps::dead_end_box(),
        "dead_end_corridor" => maps::dead_end_corridor(),
        "local_window" => maps::local_window(count, seed),
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown `kind` {other:?} (expected one of: {KINDS})"
            )))
        }
    };
    let g = *m.grid.geometry();
    let cells: Vec<u8> = m
        .grid
        .cells()
        .iter()
        .map(|&c| u8::from(c == CellState::Occupied))
        .collect();
    let grid: Bound<'py, PyArrayDyn<u8>> = into_numpy(py, cells, vec![g.rows, g.cols])?;
    let d = PyDict::new(py);
    d.set_item("name", m.name)?;
    d.set_item("grid", grid)?;
    d.set_item("origin", (g.origin[0], g.origin[1]))?;
    d.set_item("resolution", g.resolution)?;
    d.set_item("start", (m.start[0], m.start[1], m.start[2]))?;
    d.set_item("goal", (m.goal[0], m.goal[1], m.goal[2]))?;
    Ok(d)
}
