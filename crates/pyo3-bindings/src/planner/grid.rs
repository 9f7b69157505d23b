//! The grid reader: a 2-D NumPy array of any accepted dtype, borrowed and read into the
//! planner crate's `OccupancyGrid` (used by every planner binding and by `grid_astar`).
//!
//! Grids are `grid[row, col]` with rows along y and columns along x; `origin` is the world
//! `(x, y)` of the outer (minimum) corner of cell `(0, 0)` and `resolution` the cell size in
//! metres — the layout `Octree.projection_2d` returns. Accepted dtypes and their values:
//! float32 / float64 (`< 0` unknown, `>= occupied_threshold` occupied, else free; NaN or ±inf
//! refused), int8 (`> 0` occupied, `0` free, `< 0` unknown: the projection's 1 / 0 / −1), uint8
//! (`0` free, `255` unknown, anything else occupied) and bool (`True` occupied).

use numpy::ndarray::{s, ArrayView2, ArrayViewD, Ix2};
use numpy::{
    PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArray, PyUntypedArrayMethods,
};
use octopath_planner::{CellState, GridGeometry, OccupancyGrid};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::time::Instant;

use crate::arrays::vector;
use crate::errors::CoreError;

/// A borrowed 2-D grid of one of the accepted dtypes.
pub(crate) enum GridArray<'py> {
    F32(PyReadonlyArrayDyn<'py, f32>),
    F64(PyReadonlyArrayDyn<'py, f64>),
    I8(PyReadonlyArrayDyn<'py, i8>),
    U8(PyReadonlyArrayDyn<'py, u8>),
    Bool(PyReadonlyArrayDyn<'py, bool>),
}

/// A grid view that can cross `py.detach` (views of `Sync` data are `Send`).
pub(crate) enum GridView<'a> {
    F32(ArrayView2<'a, f32>),
    F64(ArrayView2<'a, f64>),
    I8(ArrayView2<'a, i8>),
    U8(ArrayView2<'a, u8>),
    Bool(ArrayView2<'a, bool>),
}

const GRID_DTYPES: &str = "float32, float64, int8, uint8 or bool";

fn borrow<'py, T: numpy::Element>(
    array: &Bound<'py, PyUntypedArray>,
    name: &str,
) -> PyResult<Option<PyReadonlyArrayDyn<'py, T>>> {
    match array.cast::<PyArrayDyn<T>>() {
        Ok(typed) => typed
            .try_readonly()
            .map(Some)
            .map_err(|e| PyValueError::new_err(format!("`{name}` cannot be borrowed: {e}"))),
        Err(_) => Ok(None),
    }
}

impl<'py> GridArray<'py> {
    fn new(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Self> {
        let array = obj.cast::<PyUntypedArray>().map_err(|_| {
            PyValueError::new_err(format!(
                "`{name}` must be a 2-D NumPy array ({GRID_DTYPES}), got {}",
                obj.get_type()
                    .name()
                    .map_or_else(|_| "an object".into(), |n| n.to_string())
            ))
        })?;
        if array.ndim() != 2 || array.shape().contains(&0) {
            return Err(PyValueError::new_err(format!(
                "`{name}` must be a non-empty 2-D array (rows = y, cols = x), got shape {:?}",
                array.shape()
            )));
        }
        if let Some(a) = borrow::<f32>(array, name)? {
            return Ok(Self::F32(a));
        }
        if let Some(a) = borrow::<f64>(array, name)? {
            return Ok(Self::F64(a));
        }
        if let Some(a) = borrow::<i8>(array, name)? {
            return Ok(Self::I8(a));
        }
        if let Some(a) = borrow::<u8>(array, name)? {
            return Ok(Self::U8(a));
        }
        if let Some(a) = borrow::<bool>(array, name)? {
            return Ok(Self::Bool(a));
        }
        Err(PyValueError::new_err(format!(
            "`{name}` must have dtype {GRID_DTYPES}, got {}",
            array.dtype()
        )))
    }

    fn shape(&self) -> (usize, usize) {
        let s = match self {
            Self::F32(a) => a.shape().to_vec(),
            Self::F64(a) => a.shape().to_vec(),
            Self::I8(a) => a.shape().to_vec(),
            Self::U8(a) => a.shape().to_vec(),
            Self::Bool(a) => a.shape().to_vec(),
        };
        (s[0], s[1])
    }

    pub(crate) fn view(&self) -> PyResult<GridView<'_>> {
        fn two<T>(v: ArrayViewD<'_, T>) -> PyResult<ArrayView2<'_, T>> {
            v.into_dimensionality::<Ix2>()
                .map_err(|e| PyValueError::new_err(format!("`grid` is not 2-D: {e}")))
        }
        Ok(match self {
            Self::F32(a) => GridView::F32(two(a.as_array())?),
            Self::F64(a) => GridView::F64(two(a.as_array())?),
            Self::I8(a) => GridView::I8(two(a.as_array())?),
            Self::U8(a) => GridView::U8(two(a.as_array())?),
            Self::Bool(a) => GridView::Bool(two(a.as_array())?),
        })
    }
}

/// `v`'s cell states; `row0` is `v`'s first row in the whole grid (for the error's index).
fn float_cells<T: Copy + Into<f64>>(
    v: &ArrayView2<'_, T>,
    threshold: f64,
    row0: usize,
) -> Result<Vec<CellState>, String> {
    let mut cells = Vec::with_capacity(v.len());
    for ((r, c), &x) in v.indexed_iter() {
        let x: f64 = x.into();
        if !x.is_finite() {
            let r = r + row0;
            return Err(format!("`grid` has a non-finite value at index [{r}, {c}]"));
        }
        cells.push(if x < 0.0 {
            CellState::Unknown
        } else if x >= threshold {
            CellState::Occupied
        } else {
            CellState::Free
        });
    }
    Ok(cells)
}

impl GridView<'_> {
    /// Cell states in row-major order (any strides).
    fn cells(&self, threshold: f64) -> Result<Vec<CellState>, String> {
        Ok(match self {
            Self::F32(v) => float_cells(v, threshold, 0)?,
            Self::F64(v) => float_cells(v, threshold, 0)?,
            Self::I8(v) => v
                .iter()
                .map(|&x| match x {
                    0 => CellState::Free,
                    x if x < 0 => CellState::Unknown,
                    _ => CellState::Occupied,
                })
                .collect(),
            Self::U8(v) => v
                .iter()
                .map(|&x| match x {
                    0 => CellState::Free,
                    255 => CellState::Unknown,
                    _ => CellState::Occupied,
                })
                .collect(),
            Self::Bool(v) => v
                .iter()
                .map(|&x| {
                    if x {
                        CellState::Occupied
                    } else {
                        CellState::Free
                    }
                })
                .collect(),
        })
    }

    /// The occupancy grid (converted without the GIL where the caller detaches).
    pub(crate) fn grid(&self, geometry: GridGeometry, threshold: f64) -> PyResult<OccupancyGrid> {
        let cells = self.cells(threshold).map_err(PyValueError::new_err)?;
        Ok(OccupancyGrid::new(geometry, cells).map_err(CoreError::from)?)
    }

    /// [`Self::grid`] converted a band of rows at a time, `None` once `deadline` has passed:
    /// on a big grid the conversion is part of a time-budgeted call's set-up.
    pub(crate) fn grid_until(
        &self,
        geometry: GridGeometry,
        threshold: f64,
        deadline: Option<Instant>,
    ) -> PyResult<Option<OccupancyGrid>> {
        let rows = geometry.rows;
        let mut cells = Vec::with_capacity(geometry.rows * geometry.cols);
        for r0 in (0..rows).step_by(GRID_BAND) {
            if deadline.is_some_and(|d| Instant::now() > d) {
                return Ok(None);
            }
            let band = r0..(r0 + GRID_BAND).min(rows);
            let part = match self {
                Self::F32(v) => float_cells(&v.slice(s![band, ..]), threshold, r0),
                Self::F64(v) => float_cells(&v.slice(s![band, ..]), threshold, r0),
                Self::I8(v) => GridView::I8(v.slice(s![band, ..])).cells(threshold),
                Self::U8(v) => GridView::U8(v.slice(s![band, ..])).cells(threshold),
                Self::Bool(v) => GridView::Bool(v.slice(s![band, ..])).cells(threshold),
            }
            .map_err(PyValueError::new_err)?;
            cells.extend(part);
        }
        Ok(Some(
            OccupancyGrid::new(geometry, cells).map_err(CoreError::from)?,
        ))
    }
}

/// Rows converted between two deadline checks in [`GridView::grid_until`].
const GRID_BAND: usize = 64;

/// A checked grid input: the borrowed array and its geometry.
pub(crate) struct GridInput<'py> {
    pub(crate) array: GridArray<'py>,
    pub(crate) geometry: GridGeometry,
}

impl<'py> GridInput<'py> {
    pub(crate) fn new(
        grid: &Bound<'py, PyAny>,
        origin: &Bound<'py, PyAny>,
        resolution: f64,
    ) -> PyResult<Self> {
        let array = GridArray::new(grid, "grid")?;
        let origin = vector::<2>(origin, "origin")?;
        let (rows, cols) = array.shape();
        let geometry =
            GridGeometry::new(rows, cols, origin, resolution).map_err(CoreError::from)?;
        Ok(Self { array, geometry })
    }
}

/// The grid `obj` (any accepted dtype) as an `OccupancyGrid` with corner `origin` and cell
/// `resolution`, for bindings outside this module (the grid search).
pub(crate) fn read_grid(
    obj: &Bound<'_, PyAny>,
    origin: [f64; 2],
    resolution: f64,
    threshold: f64,
) -> PyResult<OccupancyGrid> {
    let array = GridArray::new(obj, "grid")?;
    let (rows, cols) = array.shape();
    let geometry = GridGeometry::new(rows, cols, origin, resolution).map_err(CoreError::from)?;
    let view = array.view()?;
    view.grid(geometry, check_threshold(threshold)?)
}

/// `occupied_threshold`, checked.
pub(crate) fn check_threshold(t: f64) -> PyResult<f64> {
    if t.is_finite() && t >= 0.0 {
        Ok(t)
    } else {
        Err(PyValueError::new_err(format!(
            "`occupied_threshold` must be finite and >= 0, got {t}"
        )))
    }
}
