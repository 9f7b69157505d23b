//! The occupancy-grid view every planner consumes, and its obstacle distance transform.
//!
//! # Convention
//!
//! A grid is a row-major array of `rows × cols` cells: `values[row * cols + col]`. **Rows run
//! along y and columns along x** (the layout of a NumPy array `grid[row, col]` with `row ↔ y`),
//! so cell `(row, col)` covers the square
//! `x ∈ [ox + col·res, ox + (col+1)·res)`, `y ∈ [oy + row·res, oy + (row+1)·res)`, where
//! `origin = (ox, oy)` is the world position of the **outer corner of cell (0, 0)** (its
//! minimum-x, minimum-y corner) and `res` the cell size in metres. Cell centres are at
//! `origin + (col + ½, row + ½)·res`.
//!
//! Cell values:
//! * `f32` grids ([`OccupancyGrid::from_f32`]): a value `< 0` is *unknown* (ROS's −1), a value
//!   `≥ occupied_threshold` (0.5 by default, so occupancy probabilities and 0/1 grids both
//!   work) is *occupied*, anything else is *free*. NaN and ±∞ are rejected with
//!   [`PlannerError::NonFinite`].
//! * `u8` grids ([`OccupancyGrid::from_u8`]): `0` free, `255` unknown, any other value occupied.
//!
//! Whether unknown cells (and the outside of the grid) block the robot is a setting of the
//! [`crate::CollisionChecker`], not of the grid.

use crate::error::{check_positive, PlannerError};
use crate::num::floor_i64;

/// The 8-connected neighbourhood as `(d_row, d_col)` steps: the four sides, then the diagonals.
pub(crate) const NEIGHBOURS_8: [(i64, i64); 8] = [
    (-1, 0),
    (1, 0),
    (0, -1),
    (0, 1),
    (-1, -1),
    (-1, 1),
    (1, -1),
    (1, 1),
];

/// What a cell holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum CellState {
    /// Known to be free.
    Free = 0,
    /// Known to be occupied.
    Occupied = 1,
    /// Never observed.
    Unknown = 2,
}

/// Size and placement of a grid; see the [module documentation](self) for the convention.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridGeometry {
    /// Number of rows (cells along y).
    pub rows: usize,
    /// Number of columns (cells along x).
    pub cols: usize,
    /// World `(x, y)` of the outer (minimum) corner of cell (0, 0), in metres.
    pub origin: [f64; 2],
    /// Cell edge length (m).
    pub resolution: f64,
}

impl GridGeometry {
    /// A geometry after checking that the grid is non-empty, the origin finite and the
    /// resolution positive.
    pub fn new(
        rows: usize,
        cols: usize,
        origin: [f64; 2],
        resolution: f64,
    ) -> Result<Self, PlannerError> {
        if rows == 0 || cols == 0 {
            return Err(PlannerError::InvalidParameter {
                name: "grid",
                reason: format!("must have at least one cell, got {rows} x {cols}"),
            });
        }
        crate::error::check_finite("origin", &origin)?;
        check_positive("resolution", resolution)?;
        Ok(Self {
            rows,
            cols,
            origin,
            resolution,
        })
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.rows * self.cols
    }

    /// Whether the grid has no cells (never true for a validated geometry).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The signed cell indices `(row, col)` containing world point `(x, y)`; may be outside.
    #[inline]
    pub fn cell_signed(&self, x: f64, y: f64) -> (i64, i64) {
        (
            floor_i64((y - self.origin[1]) / self.resolution),
            floor_i64((x - self.origin[0]) / self.resolution),
        )
    }

    /// The cell `(row, col)` containing `(x, y)`, or `None` outside the grid.
    #[inline]
    pub fn cell_of(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let r = (y - self.origin[1]) / self.resolution;
        let c = (x - self.origin[0]) / self.resolution;
        // `⌊v⌋ ∈ [0, n)` iff `v ∈ [0, n)`, and there truncation is the floor (the search's
        // collision checks call this several times per pose: no rounding call); NaN is off the
        // grid. Conversions go through `i64` (every count and index fits): between it and a
        // float they are one instruction each on x86-64, unsigned ones a branchy sequence.
        let (rows, cols) = (self.rows as i64 as f64, self.cols as i64 as f64);
        if r >= 0.0 && c >= 0.0 && r < rows && c < cols {
            Some((r as i64 as usize, c as i64 as usize))
        } else {
            None
        }
    }

    /// Whether signed indices lie on the grid.
    #[inline]
    pub fn in_bounds(&self, r: i64, c: i64) -> bool {
        r >= 0 && c >= 0 && (r as usize) < self.rows && (c as usize) < self.cols
    }

    /// World position of a cell's centre.
    #[inline]
    pub fn cell_center(&self, row: usize, col: usize) -> [f64; 2] {
        [
            self.origin[0] + (col as f64 + 0.5) * self.resolution,
            self.origin[1] + (row as f64 + 0.5) * self.resolution,
        ]
    }

    /// Refuses a planning query's start or goal that is not finite or lies off the grid
    /// (start first), before any work is done for it.
    pub(crate) fn check_endpoints(
        &self,
        start: [f64; 3],
        goal: [f64; 3],
    ) -> Result<(), PlannerError> {
        crate::error::check_finite("start", &start)?;
        crate::error::check_finite("goal", &goal)?;
        for (name, p) in [("start", start), ("goal", goal)] {
            if !self.contains(p[0], p[1]) {
                return Err(PlannerError::OutsideGrid {
                    name,
                    x: p[0],
                    y: p[1],
                });
            }
        }
        Ok(())
    }

    /// Whether world point `(x, y)` lies on the grid.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        self.cell_of(x, y).is_some()
    }

    /// World extent `[x_min, y_min, x_max, y_max]`.
    pub fn bounds(&self) -> [f64; 4] {
        [
            self.origin[0],
            self.origin[1],
            self.origin[0] + self.cols as f64 * self.resolution,
            self.origin[1] + self.rows as f64 * self.resolution,
        ]
    }
}

/// An occupancy grid: geometry plus one [`CellState`] per cell (row-major, rows = y).
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyGrid {
    geometry: GridGeometry,
    cells: Vec<CellState>,
}

fn check_len(name: &'static str, got: usize, rows: usize, cols: usize) -> Result<(), PlannerError> {
    let expected = rows
        .checked_mul(cols)
        .ok_or(PlannerError::InvalidParameter {
            name,
            reason: "rows * cols overflows".into(),
        })?;
    if got != expected {
        return Err(PlannerError::ShapeMismatch {
            name,
            expected,
            got,
        });
    }
    Ok(())
}

impl OccupancyGrid {
    /// A grid from cell states (row-major, `rows × cols`).
    pub fn new(geometry: GridGeometry, cells: Vec<CellState>) -> Result<Self, PlannerError> {
        check_len("grid", cells.len(), geometry.rows, geometry.cols)?;
        Ok(Self { geometry, cells })
    }

    /// A grid from `f32` values (`< 0` unknown, `≥ occupied_threshold` occupied, else free;
    /// NaN/∞ rejected), e.g. an occupancy-probability map or a 0/1 array.
    pub fn from_f32(
        values: &[f32],
        geometry: GridGeometry,
        occupied_threshold: f32,
    ) -> Result<Self, PlannerError> {
        check_len("grid", values.len(), geometry.rows, geometry.cols)?;
        if !occupied_threshold.is_finite() || occupied_threshold < 0.0 {
            return Err(PlannerError::InvalidParameter {
                name: "occupied_threshold",
                reason: format!("must be finite and >= 0, got {occupied_threshold}"),
            });
        }
        let mut cells = Vec::with_capacity(values.len());
        for (index, &v) in values.iter().enumerate() {
            if !v.is_finite() {
                return Err(PlannerError::NonFinite {
                    name: "grid",
                    index,
                });
            }
            cells.push(if v < 0.0 {
                CellState::Unknown
            } else if v >= occupied_threshold {
                CellState::Occupied
            } else {
                CellState::Free
            });
        }
        Ok(Self { geometry, cells })
    }

    /// A grid from `u8` values: `0` free, `255` unknown, anything else occupied.
    pub fn from_u8(values: &[u8], geometry: GridGeometry) -> Result<Self, PlannerError> {
        check_len("grid", values.len(), geometry.rows, geometry.cols)?;
        let cells = values
            .iter()
            .map(|&v| match v {
                0 => CellState::Free,
                255 => CellState::Unknown,
                _ => CellState::Occupied,
            })
            .collect();
        Ok(Self { geometry, cells })
    }

    /// The geometry.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// All cells, row-major.
    pub fn cells(&self) -> &[CellState] {
        &self.cells
    }

    /// One cell (`row`, `col` must be in bounds, else `Unknown`).
    pub fn get(&self, row: usize, col: usize) -> CellState {
        if row < self.geometry.rows && col < self.geometry.cols {
            self.cells[row * self.geometry.cols + col]
        } else {
            CellState::Unknown
        }
    }

    /// Sets one cell (ignored out of bounds); for building test maps.
    pub fn set(&mut self, row: usize, col: usize, state: CellState) {
        if row < self.geometry.rows && col < self.geometry.cols {
            self.cells[row * self.geometry.cols + col] = state;
        }
    }

    /// A stable 64-bit fingerprint of geometry and contents (FNV-1a), used to cache per-grid
    /// data such as the heuristic's Dijkstra field between calls with the same grid.
    pub fn fingerprint(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |b: u64| {
            h ^= b;
            h = h.wrapping_mul(0x0100_0000_01b3);
        };
        eat(self.geometry.rows as u64);
        eat(self.geometry.cols as u64);
        eat(self.geometry.origin[0].to_bits());
        eat(self.geometry.origin[1].to_bits());
        eat(self.geometry.resolution.to_bits());
        for chunk in self.cells.chunks(8) {
            let mut w = 0u64;
            for (i, c) in chunk.iter().enumerate() {
                w |= (*c as u64) << (8 * i);
            }
            eat(w);
        }
        h
    }
}

/// "Infinite" squared distance that keeps the envelope arithmetic finite.
const EDT_BIG: f64 = 1e30;

/// Squared 1-D distance transform (Felzenszwalb & Huttenlocher 2012) of `f` into `d`.
fn edt_1d(f: &[f64], d: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
        let fq = f[q] + (q * q) as f64;
        loop {
            let p = v[k];
            let s = (fq - (f[p] + (p * p) as f64)) / (2.0 * (q as f64 - p as f64));
            if s <= z[k] && k > 0 {
                k -= 1;
                continue;
            }
            if s <= z[k] {
                v[0] = q;
                z[1] = f64::INFINITY;
            } else {
                k += 1;
                v[k] = q;
                z[k] = s;
                z[k + 1] = f64::INFINITY;
            }
            break;
        }
    }
    k = 0;
    for (q, dq) in d.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        let dx = q as f64 - p as f64;
        *dq = dx * dx + f[p];
    }
}

/// Exact Euclidean distance transform: for each cell, the distance (in cells) from its centre to
/// the nearest `blocked` cell's centre; `pad_blocked` adds a ring of blocked cells just outside
/// the grid (the outside counts as an obstacle). Infinite where nothing is blocked.
pub(crate) fn distance_transform(
    blocked: &[bool],
    rows: usize,
    cols: usize,
    pad_blocked: bool,
) -> Vec<f32> {
    distance_transform_until(blocked, rows, cols, pad_blocked, &mut || true).unwrap_or_default()
}

/// Columns transformed together: their cells are read and written a short row segment at a
/// time, which keeps the column pass cache-friendly on wide grids.
const EDT_BLOCK: usize = 16;

/// Rows of a row-wise pass (the buffer's fill, the row transforms, the output) between two
/// questions to `keep_going`.
const EDT_ROWS: usize = 64;

/// [`distance_transform`] that asks `keep_going` before it writes each block of columns or
/// rows, in every pass including the buffer's fill and the output, and gives up (`None`) when
/// it answers `false`: the time-budgeted planners build their checker inside their budget this
/// way, and no stretch of more than [`EDT_ROWS`] rows (or [`EDT_BLOCK`] columns) runs unasked.
pub(crate) fn distance_transform_until(
    blocked: &[bool],
    rows: usize,
    cols: usize,
    pad_blocked: bool,
    keep_going: &mut dyn FnMut() -> bool,
) -> Option<Vec<f32>> {
    let p = usize::from(pad_blocked);
    let (pr, pc) = (rows + 2 * p, cols + 2 * p);
    // filled row by row (not `vec![EDT_BIG; …]` at once): on a big grid writing this buffer
    // is itself a large part of the work, and a budget must be able to stop it
    let mut g = Vec::with_capacity(pr * pc);
    for r in 0..pr {
        if r % EDT_ROWS == 0 && !keep_going() {
            return None;
        }
        let inside_row = r >= p && r < rows + p;
        g.extend((0..pc).map(|c| {
            let b = !inside_row || c < p || c >= cols + p || blocked[(r - p) * cols + (c - p)];
            if b {
                0.0
            } else {
                EDT_BIG
            }
        }));
    }
    let n = pr.max(pc);
    let (mut f, mut d, mut v, mut z) = (
        vec![0f64; EDT_BLOCK * n],
        vec![0f64; n],
        vec![0usize; n],
        vec![0f64; n + 1],
    );
    // columns, EDT_BLOCK at a time through a transposed buffer
    for c0 in (0..pc).step_by(EDT_BLOCK) {
        if !keep_going() {
            return None;
        }
        let w = EDT_BLOCK.min(pc - c0);
        for r in 0..pr {
            for (j, &x) in g[r * pc + c0..r * pc + c0 + w].iter().enumerate() {
                f[j * pr + r] = x;
            }
        }
        for j in 0..w {
            let col = &mut f[j * pr..(j + 1) * pr];
            edt_1d(col, &mut d[..pr], &mut v, &mut z);
            col.copy_from_slice(&d[..pr]);
        }
        for r in 0..pr {
            for (j, x) in g[r * pc + c0..r * pc + c0 + w].iter_mut().enumerate() {
                *x = f[j * pr + r];
            }
        }
    }
    // rows
    for r in 0..pr {
        if r % EDT_ROWS == 0 && !keep_going() {
            return None;
        }
        let row = &mut f[..pc];
        row.copy_from_slice(&g[r * pc..(r + 1) * pc]);
        edt_1d(row, &mut d[..pc], &mut v, &mut z);
        g[r * pc..(r + 1) * pc].copy_from_slice(&d[..pc]);
    }
    let mut out = Vec::with_capacity(rows * cols);
    for r in 0..rows {
        if r % EDT_ROWS == 0 && !keep_going() {
            return None;
        }
        for c in 0..cols {
            let v = g[(r + p) * pc + (c + p)];
            out.push(if v >= 0.5 * EDT_BIG {
                f32::INFINITY
            } else {
                v.sqrt() as f32
            });
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edt_matches_brute_force() {
        let (rows, cols) = (13, 17);
        let mut blocked = vec![false; rows * cols];
        for (i, b) in blocked.iter_mut().enumerate() {
            *b = (i * 7919) % 23 == 0;
        }
        for pad in [false, true] {
            let d = distance_transform(&blocked, rows, cols, pad);
            for r in 0..rows {
                for c in 0..cols {
                    let mut best = f32::INFINITY;
                    for r2 in -1..=rows as i64 {
                        for c2 in -1..=cols as i64 {
                            let inside = r2 >= 0 && c2 >= 0 && r2 < rows as i64 && c2 < cols as i64;
                            let b = if inside {
                                blocked[r2 as usize * cols + c2 as usize]
                            } else {
                                pad
                            };
                            if b {
                                let dr = (r as i64 - r2) as f32;
                                let dc = (c as i64 - c2) as f32;
                                best = best.min((dr * dr + dc * dc).sqrt());
                            }
                        }
                    }
                    assert!((d[r * cols + c] - best).abs() < 1e-4, "{r} {c}");
                }
            }
        }
    }

    #[test]
    fn edt_stops_when_asked() {
        let blocked: Vec<bool> = (0..40 * 50).map(|i| i % 97 == 0).collect();
        let mut calls = 0;
        let mut twice = || {
            calls += 1;
            calls < 2
        };
        assert!(distance_transform_until(&blocked, 40, 50, true, &mut twice).is_none());
        assert_eq!(calls, 2, "it stops at the first refusal");
    }

    /// Every pass asks: a refusal at any point stops the transform there, so a caller's
    /// deadline bounds the buffer's fill and the output too, not only the 1-D transforms.
    #[test]
    fn edt_asks_in_every_pass() {
        let (rows, cols) = (300, 200);
        let blocked: Vec<bool> = (0..rows * cols).map(|i| i % 89 == 0).collect();
        let mut total = 0;
        assert!(
            distance_transform_until(&blocked, rows, cols, true, &mut || {
                total += 1;
                true
            })
            .is_some()
        );
        // fill + rows + output each ask every EDT_ROWS rows, the columns every EDT_BLOCK
        let pr = rows + 2;
        let expected =
            2 * pr.div_ceil(EDT_ROWS) + (cols + 2).div_ceil(EDT_BLOCK) + rows.div_ceil(EDT_ROWS);
        assert_eq!(total, expected);
        // a refusal on the very first question returns before anything is written
        let mut first = 0;
        assert!(
            distance_transform_until(&blocked, rows, cols, true, &mut || {
                first += 1;
                false
            })
            .is_none()
        );
        assert_eq!(first, 1);
    }

    #[test]
    fn cell_of_is_the_floored_cell_in_bounds() {
        let g = GridGeometry::new(7, 5, [-1.25, 2.0], 0.5).unwrap();
        let mut rng = crate::rng::Rng::new(8);
        let mut pts: Vec<[f64; 2]> = (0..20_000)
            .map(|_| [rng.range(-3.0, 3.0), rng.range(0.0, 7.0)])
            .collect();
        // cell edges and the grid's own edges, where truncation and flooring could differ
        for i in -2..=12 {
            for j in -2..=16 {
                pts.push([-1.25 + 0.5 * i as f64, 2.0 + 0.5 * j as f64]);
                pts.push([-1.25 + 0.5 * i as f64 - 1e-12, 2.0 + 0.5 * j as f64 - 1e-12]);
            }
        }
        for [x, y] in pts {
            let (r, c) = g.cell_signed(x, y);
            let want = g.in_bounds(r, c).then_some((r as usize, c as usize));
            assert_eq!(g.cell_of(x, y), want, "{x} {y}");
        }
        assert_eq!(g.cell_of(f64::NAN, 2.5), None);
        assert_eq!(g.cell_of(0.0, f64::INFINITY), None);
    }

    #[test]
    fn f32_convention() {
        let g = GridGeometry::new(1, 4, [0.0, 0.0], 1.0).unwrap();
        let grid = OccupancyGrid::from_f32(&[-1.0, 0.2, 0.5, 1.0], g, 0.5).unwrap();
        assert_eq!(
            grid.cells(),
            &[
                CellState::Unknown,
                CellState::Free,
                CellState::Occupied,
                CellState::Occupied
            ]
        );
        assert!(matches!(
            OccupancyGrid::from_f32(&[0.0, f32::NAN, 0.0, 0.0], g, 0.5),
            Err(PlannerError::NonFinite { index: 1, .. })
        ));
        assert!(matches!(
            OccupancyGrid::from_f32(&[0.0; 3], g, 0.5),
            Err(PlannerError::ShapeMismatch { .. })
        ));
        assert_eq!(g.cell_of(3.5, 0.2), Some((0, 3)));
        assert_eq!(g.cell_of(4.0, 0.2), None);
    }
}
