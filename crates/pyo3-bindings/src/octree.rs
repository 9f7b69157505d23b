//! Bindings of `octopath-octree`: the `Octree` class.

use std::path::PathBuf;
use std::sync::{RwLock, RwLockReadGuard, RwLockWriteGuard};

use numpy::PyArrayDyn;
use octopath_octree::{Octree, SensorModel};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::arrays::{as_points, into_numpy, points_f32, vector};
use crate::errors::{deprecated, CoreError};

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyOctree>()?;
    Ok(())
}

fn point3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f32; 3]> {
    let v = vector::<3>(obj, name)?;
    Ok([v[0] as f32, v[1] as f32, v[2] as f32])
}

/// Flags a caller still passes positionally (at most `max`), after a `DeprecationWarning`:
/// the octree methods take them keyword-only, in OctoMap's order.
fn positional_flags(
    legacy: &Bound<'_, PyTuple>,
    max: usize,
    warning: &std::ffi::CStr,
) -> PyResult<Vec<bool>> {
    if legacy.is_empty() {
        return Ok(Vec::new());
    }
    if legacy.len() > max {
        return Err(PyTypeError::new_err(format!(
            "takes at most {max} flags after `max_range`, got {}; give them by keyword",
            legacy.len()
        )));
    }
    deprecated(legacy.py(), warning)?;
    legacy.iter().map(|f| f.extract::<bool>()).collect()
}

/// `lazy_eval`, or the deprecated keyword `lazy` when given (with a `DeprecationWarning`).
fn renamed_lazy(py: Python<'_>, lazy: Option<bool>, lazy_eval: bool) -> PyResult<bool> {
    match lazy {
        None => Ok(lazy_eval),
        Some(v) => {
            deprecated(
                py,
                c"the keyword `lazy` is deprecated: it is `lazy_eval` (OctoMap's name)",
            )?;
            Ok(v)
        }
    }
}

type Leaves<'py> = (
    Bound<'py, PyArrayDyn<f32>>,
    Bound<'py, PyArrayDyn<f32>>,
    Bound<'py, PyArrayDyn<f32>>,
);

/// A 2-D grid and the world `(x, y)` of its minimum corner.
type Projection<'py> = (Bound<'py, PyArrayDyn<i8>>, (f64, f64));

/// A sparse probabilistic octree with OctoMap 1.10's semantics (world frame, metres).
///
/// Keys, sensor model (log-odds with clamping), ray casting, pruning and the `.bt` / `.ot`
/// files are OctoMap's, so maps are interchangeable with OctoMap and its tools. `threads`
/// defaults to every CPU; results never depend on it. The sensor model needs
/// `clamp_min <= occupancy_threshold <= clamp_max`.
///
/// Thread-safe: one tree may be shared by a mapping thread that inserts and planning threads
/// that query. Calls are serialised by a readers–writer lock (queries run side by side, an
/// insert waits for them and they for it), which is taken with the GIL released.
#[pyclass(name = "Octree", module = "octopath", frozen)]
pub struct PyOctree {
    inner: RwLock<Octree>,
}

impl PyOctree {
    fn wrap(tree: Octree) -> Self {
        Self {
            inner: RwLock::new(tree),
        }
    }

    /// Runs `f` on the tree under the shared lock, the GIL released while waiting and working.
    fn read<R: Send>(&self, py: Python<'_>, f: impl FnOnce(&Octree) -> R + Send) -> R {
        py.detach(|| f(&self.shared()))
    }

    /// Runs `f` on the tree under the exclusive lock, the GIL released while waiting and
    /// working.
    fn write<R: Send>(&self, py: Python<'_>, f: impl FnOnce(&mut Octree) -> R + Send) -> R {
        py.detach(|| f(&mut self.exclusive()))
    }

    // Every operation that fails returns before changing the tree and no Rust code panics on
    // user data, so a poisoned lock (a panic elsewhere) holds a consistent tree and is reused.
    fn shared(&self) -> RwLockReadGuard<'_, Octree> {
        self.inner.read().unwrap_or_else(|e| e.into_inner())
    }

    fn exclusive(&self) -> RwLockWriteGuard<'_, Octree> {
        self.inner.write().unwrap_or_else(|e| e.into_inner())
    }
}

#[pymethods]
impl PyOctree {
    #[new]
    #[pyo3(signature = (resolution = 0.1, *, prob_hit = 0.7, prob_miss = 0.4,
        clamp_min = 0.1192, clamp_max = 0.971, occupancy_threshold = 0.5, threads = None))]
    fn new(
        resolution: f64,
        prob_hit: f64,
        prob_miss: f64,
        clamp_min: f64,
        clamp_max: f64,
        occupancy_threshold: f64,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        let mut inner = Octree::new(resolution).map_err(CoreError::from)?;
        let model = SensorModel::from_probabilities(
            prob_hit,
            prob_miss,
            clamp_min,
            clamp_max,
            occupancy_threshold,
        )
        .map_err(CoreError::from)?;
        inner.set_sensor_model(model);
        let threads =
            threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
        if threads == 0 {
            return Err(PyValueError::new_err("`threads` must be at least 1"));
        }
        inner.set_threads(threads).map_err(CoreError::from)?;
        Ok(Self::wrap(inner))
    }

    /// Edge length of the finest cells (m).
    #[getter]
    fn resolution(&self, py: Python<'_>) -> f64 {
        self.read(py, |t| t.resolution())
    }

    /// Worker threads for inserts and batched queries; results never depend on it.
    #[getter]
    fn threads(&self, py: Python<'_>) -> usize {
        self.read(py, |t| t.threads())
    }

    #[setter]
    fn set_threads(&self, py: Python<'_>, threads: usize) -> PyResult<()> {
        if threads == 0 {
            return Err(PyValueError::new_err("`threads` must be at least 1"));
        }
        Ok(self
            .write(py, |t| t.set_threads(threads))
            .map_err(CoreError::from)?)
    }

    /// The sensor model as probabilities: hit, miss, clamp_min, clamp_max, threshold.
    #[getter]
    fn sensor_model<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = self.read(py, |t| *t.sensor_model());
        let p = |l: f32| octopath_octree::probability(l as f64);
        let d = PyDict::new(py);
        d.set_item("prob_hit", p(m.hit))?;
        d.set_item("prob_miss", p(m.miss))?;
        d.set_item("clamp_min", p(m.clamp_min))?;
        d.set_item("clamp_max", p(m.clamp_max))?;
        d.set_item("occupancy_threshold", p(m.occ_threshold))?;
        Ok(d)
    }

    /// Inserts a scan: free cells along every ray from `origin`, the end points occupied,
    /// each cell updated at most once — OctoMap's `insertPointCloud(scan, origin, maxrange,
    /// lazy_eval, discretize)`, its flags keyword-only here. `points` is a C-contiguous
    /// float32 `(N, 3)` array in the world frame; `max_range < 0` means none; `lazy_eval`
    /// leaves the inner nodes to `update_inner_occupancy`; `discretize` casts one ray per end
    /// cell, to its centre. Returns counts of what was updated. The tree is unchanged if any
    /// input is invalid. Deprecated for one release: the flags given positionally (in this
    /// binding's old order `discretize, lazy`) and the keyword `lazy`.
    #[pyo3(signature = (points, origin, max_range = -1.0, *legacy, lazy_eval = false,
        discretize = false, lazy = None),
        text_signature = "(self, /, points, origin, max_range=-1.0, *, lazy_eval=False, discretize=False)")]
    #[allow(clippy::too_many_arguments)]
    fn insert_point_cloud<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
        origin: &Bound<'py, PyAny>,
        max_range: f64,
        legacy: &Bound<'py, PyTuple>,
        lazy_eval: bool,
        discretize: bool,
        lazy: Option<bool>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let old = positional_flags(
            legacy,
            2,
            c"insert_point_cloud's flags are keyword-only in OctoMap's order: pass \
              lazy_eval=... and discretize=... by keyword",
        )?;
        let discretize = old.first().copied().unwrap_or(discretize);
        let lazy_eval = old.get(1).copied().unwrap_or(lazy_eval);
        let lazy_eval = renamed_lazy(py, lazy, lazy_eval)?;
        let array = points_f32(points, "points")?;
        let pts = as_points(&array)?;
        if pts.is_empty() {
            return Err(PyValueError::new_err(
                "`points` is empty: a scan needs at least one point",
            ));
        }
        let origin = point3(origin, "origin")?;
        if max_range.is_nan() {
            return Err(PyValueError::new_err("`max_range` is NaN"));
        }
        let stats = self
            .write(py, |t| {
                t.insert_point_cloud(pts, origin, max_range, discretize, lazy_eval)
            })
            .map_err(CoreError::from)?;
        let d = PyDict::new(py);
        d.set_item("points", stats.points)?;
        d.set_item("rays", stats.rays)?;
        d.set_item("free_cells", stats.free_cells)?;
        d.set_item("occupied_cells", stats.occupied_cells)?;
        d.set_item("num_nodes", stats.num_nodes)?;
        Ok(d)
    }

    /// Inserts one ray (free cells, end occupied unless cut at `max_range`): OctoMap's
    /// `insertRay(origin, end, maxrange, lazy_eval)`, `lazy_eval` keyword-only (given
    /// positionally, or as `lazy`, it is deprecated for one release).
    #[pyo3(signature = (origin, end, max_range = -1.0, *legacy, lazy_eval = false, lazy = None),
        text_signature = "(self, /, origin, end, max_range=-1.0, *, lazy_eval=False)")]
    #[allow(clippy::too_many_arguments)]
    fn insert_ray(
        &self,
        py: Python<'_>,
        origin: &Bound<'_, PyAny>,
        end: &Bound<'_, PyAny>,
        max_range: f64,
        legacy: &Bound<'_, PyTuple>,
        lazy_eval: bool,
        lazy: Option<bool>,
    ) -> PyResult<()> {
        let old = positional_flags(
            legacy,
            1,
            c"insert_ray's `lazy_eval` is keyword-only: pass lazy_eval=... by keyword",
        )?;
        let lazy_eval = renamed_lazy(py, lazy, old.first().copied().unwrap_or(lazy_eval))?;
        let (o, e) = (point3(origin, "origin")?, point3(end, "end")?);
        self.write(py, |t| t.insert_ray(o, e, max_range, lazy_eval))
            .map_err(CoreError::from)?;
        Ok(())
    }

    /// Recomputes inner nodes after `lazy_eval` inserts.
    fn update_inner_occupancy(&self, py: Python<'_>) {
        self.write(py, |t| t.update_inner_occupancy());
    }

    /// Collapses every node whose 8 children are equal leaves.
    fn prune(&self, py: Python<'_>) {
        self.write(py, |t| t.prune());
    }

    /// Undoes all pruning (every leaf at the finest depth).
    fn expand(&self, py: Python<'_>) -> PyResult<()> {
        Ok(self.write(py, |t| t.expand()).map_err(CoreError::from)?)
    }

    /// Removes every node.
    fn clear(&self, py: Python<'_>) {
        self.write(py, |t| t.clear());
    }

    /// Forgets the map outside the box `[bbx_min, bbx_max]` (world, metres): every cell not
    /// intersecting it becomes unknown, cells inside keep their exact log-odds, inner nodes
    /// hold the max of their children again, and freed memory is returned. Returns the number
    /// of leaves removed (a pruned leaf crossing the boundary is split first).
    fn clear_outside(
        &self,
        py: Python<'_>,
        bbx_min: &Bound<'_, PyAny>,
        bbx_max: &Bound<'_, PyAny>,
    ) -> PyResult<usize> {
        let (lo, hi) = (point3(bbx_min, "bbx_min")?, point3(bbx_max, "bbx_max")?);
        if (0..3).any(|a| lo[a] > hi[a]) {
            return Err(PyValueError::new_err(
                "`bbx_min` must not exceed `bbx_max` on any axis",
            ));
        }
        Ok(self
            .write(py, |t| t.clear_outside(lo, hi))
            .map_err(CoreError::from)?)
    }

    /// Occupancy probability at each point, NaN where unknown; `depth < 16` reads the coarser
    /// map of the tree cut at that depth (inner nodes hold the max of their children).
    #[pyo3(signature = (points, depth = 16))]
    fn occupancy<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
        depth: u32,
    ) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let array = points_f32(points, "points")?;
        let pts = as_points(&array)?;
        let out = self
            .read(py, |t| t.occupancy_batch(pts, depth))
            .map_err(CoreError::from)?;
        into_numpy(py, out, vec![pts.len()])
    }

    /// Log-odds at each point (finest depth), NaN where unknown.
    fn log_odds<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let array = points_f32(points, "points")?;
        let pts = as_points(&array)?;
        let out = self.read(py, |t| t.log_odds_batch(pts));
        into_numpy(py, out, vec![pts.len()])
    }

    /// Class of each point like OctoMap's `getLabels`: 1 occupied, 0 free, -1 unknown.
    fn classify<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<i8>>> {
        let array = points_f32(points, "points")?;
        let pts = as_points(&array)?;
        let out = self.read(py, |tree| {
            let model = tree.sensor_model();
            tree.log_odds_batch(pts)
                .into_iter()
                .map(|l| match l {
                    l if l.is_nan() => -1,
                    l if model.is_occupied(l) => 1,
                    _ => 0,
                })
                .collect::<Vec<i8>>()
        });
        into_numpy(py, out, vec![pts.len()])
    }

    /// Centre of the first occupied cell along a ray, or None (free space up to
    /// `max_range`, unknown space unless `ignore_unknown`, or the map's edge): OctoMap's
    /// `castRay(origin, direction, end, ignoreUnknownCells, maxRange)`, both keyword-only
    /// here. Deprecated for one release: `max_range, ignore_unknown` given positionally.
    #[pyo3(signature = (origin, direction, *legacy, ignore_unknown = false, max_range = -1.0),
        text_signature = "(self, /, origin, direction, *, ignore_unknown=False, max_range=-1.0)")]
    fn cast_ray<'py>(
        &self,
        py: Python<'py>,
        origin: &Bound<'py, PyAny>,
        direction: &Bound<'py, PyAny>,
        legacy: &Bound<'py, PyTuple>,
        ignore_unknown: bool,
        max_range: f64,
    ) -> PyResult<Option<Bound<'py, PyArrayDyn<f32>>>> {
        let (max_range, ignore_unknown) = match legacy.len() {
            0 => (max_range, ignore_unknown),
            1 | 2 => {
                deprecated(
                    py,
                    c"cast_ray's `ignore_unknown` and `max_range` are keyword-only (OctoMap \
                      orders them the other way): pass them by keyword",
                )?;
                let m = legacy.get_item(0)?.extract::<f64>()?;
                let u = match legacy.len() {
                    2 => legacy.get_item(1)?.extract::<bool>()?,
                    _ => ignore_unknown,
                };
                (m, u)
            }
            n => {
                return Err(PyTypeError::new_err(format!(
                    "cast_ray() takes 2 positional arguments but {} were given",
                    n + 2
                )))
            }
        };
        let (o, d) = (point3(origin, "origin")?, point3(direction, "direction")?);
        let hit = self
            .read(py, |t| t.cast_ray(o, d, max_range, ignore_unknown))
            .map_err(CoreError::from)?;
        hit.map(|p| into_numpy(py, p.to_vec(), vec![3])).transpose()
    }

    /// Leaves intersecting the box `[min, max]`: centres `(N, 3)`, edge lengths `(N,)` and
    /// log-odds `(N,)`, depth-first.
    fn leaves_in_bbox<'py>(
        &self,
        py: Python<'py>,
        min: &Bound<'py, PyAny>,
        max: &Bound<'py, PyAny>,
    ) -> PyResult<Leaves<'py>> {
        let (lo, hi) = (point3(min, "min")?, point3(max, "max")?);
        let leaves = self
            .read(py, |t| t.leaves_in_bbx(lo, hi))
            .map_err(CoreError::from)?;
        let n = leaves.sizes.len();
        Ok((
            into_numpy(py, leaves.centers.into_flattened(), vec![n, 3])?,
            into_numpy(py, leaves.sizes, vec![n])?,
            into_numpy(py, leaves.log_odds, vec![n])?,
        ))
    }

    /// An ego-centred window for the network and the planners, rotated by `yaw` (rad).
    ///
    /// `shape` is `(rows, cols)` (the max over the height band `z_range`) or
    /// `(rows, cols, slices)` (equal height slices). Row 0 is the front, column 0 the left;
    /// cell `(r, c)` sits at ego `x = (rows/2 − r − 0.5)·cell`, `y = (cols/2 − c − 0.5)·cell`
    /// around `center_xy` (world). Values are the clamped log-odds scaled into [−1, 1]
    /// (`l / clamp_max` above 0, `l / |clamp_min|` below) of the most occupied sample in the
    /// cell (a sub-grid at the tree resolution when the cell is wider); unknown is exactly 0.
    /// Raises `ValueError` past 2²⁷ point look-ups (cells × sub-samples × heights).
    fn dense_window<'py>(
        &self,
        py: Python<'py>,
        center_xy: &Bound<'py, PyAny>,
        yaw: f64,
        shape: Vec<usize>,
        cell: f64,
        z_range: (f64, f64),
    ) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let c = vector::<2>(center_xy, "center_xy")?;
        for (name, v) in [
            ("yaw", yaw),
            ("cell", cell),
            ("z_range", z_range.0),
            ("z_range", z_range.1),
        ] {
            if !v.is_finite() {
                return Err(PyValueError::new_err(format!("`{name}` must be finite")));
            }
        }
        let shape_c = shape.clone();
        let out = self
            .read(py, |tree| {
                tree.dense_window(
                    [c[0] as f32, c[1] as f32],
                    yaw as f32,
                    &shape_c,
                    cell as f32,
                    (z_range.0 as f32, z_range.1 as f32),
                )
            })
            .map_err(CoreError::from)?;
        into_numpy(py, out, shape)
    }

    /// 2-D occupancy of the height band `[z_min, z_max]` at the tree's resolution:
    /// returns `(grid, origin)` with `grid[iy, ix]` 1 occupied, 0 free, −1 unknown (int8) and
    /// `origin` the world `(x, y)` of the grid's minimum corner.
    fn projection_2d<'py>(
        &self,
        py: Python<'py>,
        z_min: f64,
        z_max: f64,
    ) -> PyResult<Projection<'py>> {
        let p = self
            .read(py, |t| t.projection_2d(z_min as f32, z_max as f32))
            .map_err(CoreError::from)?;
        let grid = into_numpy(py, p.cells, vec![p.height, p.width])?;
        Ok((grid, (p.x0, p.y0)))
    }

    /// Lowers every occupied leaf by `amount` log-odds (never below "just free"): faster
    /// clearing of moving obstacles. Not in OctoMap; off unless called.
    fn decay_occupied(&self, py: Python<'_>, amount: f64) -> PyResult<()> {
        Ok(self
            .write(py, |t| t.decay_occupied(amount as f32))
            .map_err(CoreError::from)?)
    }

    /// Decay applied automatically before every insert (None: off, the default).
    #[pyo3(signature = (amount))]
    fn set_decay_per_insert(&self, py: Python<'_>, amount: Option<f64>) -> PyResult<()> {
        Ok(self
            .write(py, |t| t.set_decay_per_insert(amount.map(|a| a as f32)))
            .map_err(CoreError::from)?)
    }

    /// Number of nodes, the root included (OctoMap's `size()`).
    fn num_nodes(&self, py: Python<'_>) -> usize {
        self.read(py, |t| t.num_nodes())
    }

    /// Number of leaves (OctoMap's `getNumLeafNodes()`).
    fn num_leaves(&self, py: Python<'_>) -> usize {
        self.read(py, |t| t.num_leaves())
    }

    /// Bytes the tree's node storage really allocates.
    fn memory_bytes(&self, py: Python<'_>) -> usize {
        self.read(py, |t| t.memory_bytes())
    }

    /// Writes OctoMap's compact `.bt` (max-likelihood, pruned), atomically; the tree itself
    /// is not changed.
    fn write_bt(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        Ok(self
            .read(py, |t| t.write_bt_path(&path))
            .map_err(CoreError::from)?)
    }

    /// Writes OctoMap's full `.ot` (every node with its log-odds), atomically.
    fn write_ot(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        Ok(self
            .read(py, |t| t.write_ot_path(&path))
            .map_err(CoreError::from)?)
    }

    /// Reads an OctoMap `.bt` file.
    #[staticmethod]
    fn read_bt(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let inner = py
            .detach(|| Octree::read_bt_path(&path))
            .map_err(CoreError::from)?;
        Ok(Self::wrap(inner))
    }

    /// Reads an OctoMap `.ot` file.
    #[staticmethod]
    fn read_ot(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let inner = py
            .detach(|| Octree::read_ot_path(&path))
            .map_err(CoreError::from)?;
        Ok(Self::wrap(inner))
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        self.read(py, |t| {
            format!(
                "Octree(resolution={}, nodes={}, threads={})",
                t.resolution(),
                t.num_nodes(),
                t.threads()
            )
        })
    }
}
