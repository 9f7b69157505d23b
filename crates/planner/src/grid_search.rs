//! 8-connected A* over grid cells with a clearance, the label generator of Neural RRT*.
//!
//! Wang et al. (2020) train Neural RRT*'s network on A* paths that keep a robot clearance from
//! obstacles; [`grid_astar`] is that search. It works on cells, not metres: a path is a list
//! of `(row, col)` cells of an [`OccupancyGrid`] (rows along y, columns along x, see
//! [`crate::grid`]), each one 8-adjacent to the next.
//!
//! # Traversability
//!
//! A cell is *blocked* when it is occupied, or unknown and [`GridSearchConfig::unknown_is_occupied`]
//! is set. At clearance `c` a cell is *traversable* when it is not blocked and its centre lies
//! at least `c` cell widths from the centre of every blocked cell (the crate's exact Euclidean
//! distance transform). Clearances 0 and 1 therefore both exclude only the blocked cells, and a
//! clearance `c ≥ 1` leaves at least `c − 1` free cells between the path and an obstacle. The
//! outside of the grid is never entered and does not count as an obstacle (a local window's
//! border is not a wall). A diagonal step is allowed only when both cells it cuts past are
//! traversable, so a path never squeezes between two diagonally touching obstacles.
//!
//! # Search
//!
//! Step costs are exact (1 straight, √2 diagonal, in cells) and the heuristic is the octile
//! distance, which is admissible and consistent for these costs, so the returned path is a
//! shortest one. When no path exists at the requested clearance the search is repeated with
//! one cell less, down to 0; [`GridPath::clearance`] reports the clearance the path keeps.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::SQRT_2;

use thiserror::Error;

use crate::grid::{distance_transform, CellState, OccupancyGrid, NEIGHBOURS_8};

/// Errors of [`grid_astar`] for inputs no search can use.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum GridSearchError {
    /// A start or goal cell lies outside the grid.
    #[error("`{name}` cell ({row}, {col}) lies outside the {rows} x {cols} grid")]
    OutsideGrid {
        /// Which cell ("start" or "goal").
        name: &'static str,
        /// Its row (may be negative).
        row: i64,
        /// Its column (may be negative).
        col: i64,
        /// Rows of the grid.
        rows: usize,
        /// Columns of the grid.
        cols: usize,
    },
    /// A start or goal cell is blocked (occupied, or unknown counted as occupied).
    #[error("`{name}` cell ({row}, {col}) is blocked")]
    Blocked {
        /// Which cell ("start" or "goal").
        name: &'static str,
        /// Its row.
        row: usize,
        /// Its column.
        col: usize,
    },
}

/// Settings of [`grid_astar`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GridSearchConfig {
    /// Requested clearance in cells (see the [module documentation](self)); the search falls
    /// back to smaller clearances when no path keeps this one.
    pub clearance: usize,
    /// Whether unknown cells block (default false: unknown space counts as free).
    pub unknown_is_occupied: bool,
}

impl Default for GridSearchConfig {
    fn default() -> Self {
        Self {
            clearance: 4,
            unknown_is_occupied: false,
        }
    }
}

/// A path found by [`grid_astar`].
#[derive(Debug, Clone, PartialEq)]
pub struct GridPath {
    /// The cells `(row, col)` from the start to the goal (both included), each one 8-adjacent
    /// to the next.
    pub cells: Vec<(usize, usize)>,
    /// The clearance (cells) every cell of the path keeps: the requested one or the largest
    /// smaller one at which a path exists.
    pub clearance: usize,
    /// Path length in cells (1 per straight step, √2 per diagonal one).
    pub cost: f64,
    /// Cells expanded over all tried clearances.
    pub expansions: usize,
}

/// The octile distance (cells) between two cells: the length of the shortest 8-connected path
/// on an empty grid.
pub fn octile_distance(a: (usize, usize), b: (usize, usize)) -> f64 {
    let dr = a.0.abs_diff(b.0) as f64;
    let dc = a.1.abs_diff(b.1) as f64;
    let (lo, hi) = if dr < dc { (dr, dc) } else { (dc, dr) };
    (hi - lo) + SQRT_2 * lo
}

/// Distance (cells) from every cell centre to the nearest blocked cell centre (infinite when
/// nothing blocks), unknown cells blocking when `unknown_is_occupied`; the field
/// [`grid_astar`] thresholds.
pub fn clearance_field(grid: &OccupancyGrid, unknown_is_occupied: bool) -> Vec<f32> {
    let g = grid.geometry();
    let blocked: Vec<bool> = grid
        .cells()
        .iter()
        .map(|&c| is_blocked(c, unknown_is_occupied))
        .collect();
    distance_transform(&blocked, g.rows, g.cols, false)
}

fn is_blocked(c: CellState, unknown_is_occupied: bool) -> bool {
    match c {
        CellState::Free => false,
        CellState::Occupied => true,
        CellState::Unknown => unknown_is_occupied,
    }
}

fn check_cell(
    grid: &OccupancyGrid,
    name: &'static str,
    cell: (i64, i64),
    unknown_is_occupied: bool,
) -> Result<(usize, usize), GridSearchError> {
    let g = grid.geometry();
    if !g.in_bounds(cell.0, cell.1) {
        return Err(GridSearchError::OutsideGrid {
            name,
            row: cell.0,
            col: cell.1,
            rows: g.rows,
            cols: g.cols,
        });
    }
    let (row, col) = (cell.0 as usize, cell.1 as usize);
    if is_blocked(grid.get(row, col), unknown_is_occupied) {
        return Err(GridSearchError::Blocked { name, row, col });
    }
    Ok((row, col))
}

/// Shortest 8-connected path from `start` to `goal` (cells `(row, col)`) keeping
/// `config.clearance` cells from obstacles, falling back to smaller clearances (see the
/// [module documentation](self)).
///
/// Returns `Ok(None)` when no path exists even at clearance 0, and an error when the start or
/// goal lies outside the grid or is blocked.
pub fn grid_astar(
    grid: &OccupancyGrid,
    start: (i64, i64),
    goal: (i64, i64),
    config: &GridSearchConfig,
) -> Result<Option<GridPath>, GridSearchError> {
    let s = check_cell(grid, "start", start, config.unknown_is_occupied)?;
    let t = check_cell(grid, "goal", goal, config.unknown_is_occupied)?;
    let dist = clearance_field(grid, config.unknown_is_occupied);
    let cols = grid.geometry().cols;
    let mut search = Search::new(grid.geometry().len());
    let mut expansions = 0;
    for clearance in (0..=config.clearance).rev() {
        // Blocked cells have distance 0, so `d >= max(c, 0.5)` also excludes them at c = 0.
        let need = (clearance as f32).max(0.5);
        let ok = |i: usize| dist[i] >= need;
        if !ok(s.0 * cols + s.1) || !ok(t.0 * cols + t.1) {
            continue;
        }
        let found = search.run(grid.geometry().rows, cols, s, t, &ok);
        expansions += search.expansions;
        if let Some((cells, cost)) = found {
            return Ok(Some(GridPath {
                cells,
                clearance,
                cost,
                expansions,
            }));
        }
    }
    Ok(None)
}

#[derive(Clone, Copy, PartialEq)]
struct Open {
    f: f64,
    g: f64,
    index: u32,
}
impl Eq for Open {}
impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        // Min-heap on f; among equal f prefer the deeper node (larger g), then the index.
        o.f.total_cmp(&self.f)
            .then_with(|| self.g.total_cmp(&o.g))
            .then_with(|| o.index.cmp(&self.index))
    }
}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// Reusable A* buffers.
struct Search {
    g: Vec<f64>,
    parent: Vec<u32>,
    closed: Vec<bool>,
    heap: BinaryHeap<Open>,
    expansions: usize,
}

const NO_PARENT: u32 = u32::MAX;

impl Search {
    fn new(n: usize) -> Self {
        Self {
            g: vec![f64::INFINITY; n],
            parent: vec![NO_PARENT; n],
            closed: vec![false; n],
            heap: BinaryHeap::new(),
            expansions: 0,
        }
    }

    fn run(
        &mut self,
        rows: usize,
        cols: usize,
        s: (usize, usize),
        t: (usize, usize),
        ok: &dyn Fn(usize) -> bool,
    ) -> Option<(Vec<(usize, usize)>, f64)> {
        self.g.fill(f64::INFINITY);
        self.parent.fill(NO_PARENT);
        self.closed.fill(false);
        self.heap.clear();
        self.expansions = 0;
        let si = s.0 * cols + s.1;
        let ti = t.0 * cols + t.1;
        self.g[si] = 0.0;
        self.heap.push(Open {
            f: octile_distance(s, t),
            g: 0.0,
            index: si as u32,
        });
        let free = |r: i64, c: i64| {
            r >= 0
                && c >= 0
                && (r as usize) < rows
                && (c as usize) < cols
                && ok(r as usize * cols + c as usize)
        };
        while let Some(Open { g, index, .. }) = self.heap.pop() {
            let i = index as usize;
            if self.closed[i] {
                continue;
            }
            self.closed[i] = true;
            self.expansions += 1;
            if i == ti {
                let mut cells = Vec::new();
                let mut k = i;
                while k != NO_PARENT as usize {
                    cells.push((k / cols, k % cols));
                    k = self.parent[k] as usize;
                }
                cells.reverse();
                return Some((cells, g));
            }
            let (r, c) = ((i / cols) as i64, (i % cols) as i64);
            for (dr, dc) in NEIGHBOURS_8 {
                let (nr, nc) = (r + dr, c + dc);
                if !free(nr, nc) {
                    continue;
                }
                let diagonal = dr != 0 && dc != 0;
                if diagonal && !(free(r + dr, c) && free(r, c + dc)) {
                    continue;
                }
                let j = nr as usize * cols + nc as usize;
                if self.closed[j] {
                    continue;
                }
                let ng = g + if diagonal { SQRT_2 } else { 1.0 };
                if ng < self.g[j] {
                    self.g[j] = ng;
                    self.parent[j] = index;
                    let h = octile_distance((nr as usize, nc as usize), t);
                    self.heap.push(Open {
                        f: ng + h,
                        g: ng,
                        index: j as u32,
                    });
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::GridGeometry;
    use proptest::prelude::*;

    fn empty(rows: usize, cols: usize) -> OccupancyGrid {
        let g = GridGeometry::new(rows, cols, [0.0, 0.0], 1.0).unwrap();
        OccupancyGrid::new(g, vec![CellState::Free; rows * cols]).unwrap()
    }

    fn cfg(clearance: usize) -> GridSearchConfig {
        GridSearchConfig {
            clearance,
            unknown_is_occupied: false,
        }
    }

    /// A vertical wall at `col` with free rows `gap`.
    fn wall(rows: usize, cols: usize, col: usize, gap: std::ops::Range<usize>) -> OccupancyGrid {
        let mut g = empty(rows, cols);
        for r in (0..rows).filter(|r| !gap.contains(r)) {
            g.set(r, col, CellState::Occupied);
        }
        g
    }

    fn check_steps(p: &GridPath) -> f64 {
        let mut cost = 0.0;
        for w in p.cells.windows(2) {
            let (dr, dc) = (w[0].0.abs_diff(w[1].0), w[0].1.abs_diff(w[1].1));
            assert!(
                dr <= 1 && dc <= 1 && dr + dc > 0,
                "{:?} -> {:?}",
                w[0],
                w[1]
            );
            cost += if dr + dc == 2 { SQRT_2 } else { 1.0 };
        }
        cost
    }

    #[test]
    fn empty_grid_gives_the_octile_distance() {
        let g = empty(30, 40);
        for (s, t) in [((0, 0), (29, 39)), ((5, 30), (20, 2)), ((7, 7), (7, 7))] {
            let p = grid_astar(&g, s, t, &cfg(0)).unwrap().unwrap();
            let (s, t) = ((s.0 as usize, s.1 as usize), (t.0 as usize, t.1 as usize));
            assert!((p.cost - octile_distance(s, t)).abs() < 1e-9);
            assert_eq!(p.cells.len(), s.0.abs_diff(t.0).max(s.1.abs_diff(t.1)) + 1);
            assert_eq!((p.cells[0], *p.cells.last().unwrap()), (s, t));
            assert!((check_steps(&p) - p.cost).abs() < 1e-9);
        }
        // Clearance needs obstacles: an empty grid keeps any clearance.
        let p = grid_astar(&g, (0, 0), (29, 39), &cfg(4)).unwrap().unwrap();
        assert_eq!(p.clearance, 4);
    }

    #[test]
    fn a_wall_with_a_one_cell_gap() {
        // Straight into and out of the gap (no corner cutting past the wall), octile otherwise:
        // (0,0) -> (15,9): 9√2 + 6; two straight steps; (15,11) -> (0,20): 9√2 + 6.
        let g = wall(20, 21, 10, 15..16);
        let p = grid_astar(&g, (0, 0), (0, 20), &cfg(0)).unwrap().unwrap();
        assert!((p.cost - (14.0 + 18.0 * SQRT_2)).abs() < 1e-9, "{}", p.cost);
        assert!(p.cells.contains(&(15, 10)));
        assert_eq!(p.clearance, 0);
        // Closed wall: no path, not an error.
        let closed = wall(20, 21, 10, 0..0);
        assert_eq!(grid_astar(&closed, (0, 0), (0, 20), &cfg(0)).unwrap(), None);
    }

    #[test]
    fn clearance_is_kept_and_falls_back_in_a_narrow_gap() {
        // A wide gap (rows 5..15): clearance 4 holds; every cell at least 4 cells from the wall.
        let g = wall(30, 31, 15, 5..15);
        let p = grid_astar(&g, (10, 0), (10, 30), &cfg(4)).unwrap().unwrap();
        assert_eq!(p.clearance, 4);
        let field = clearance_field(&g, false);
        assert!(p.cells.iter().all(|&(r, c)| field[r * 31 + c] >= 4.0));
        // A path hugging the gap edge would be shorter: clearance made it longer than without.
        let q = grid_astar(&g, (1, 0), (1, 30), &cfg(0)).unwrap().unwrap();
        let q4 = grid_astar(&g, (1, 0), (1, 30), &cfg(4));
        assert!(q4.unwrap().is_none_or(|p4| p4.cost > q.cost));
        // A 3-cell gap (rows 14..17): its middle cell is 2 cells from the wall ends.
        let narrow = wall(30, 31, 15, 14..17);
        let p = grid_astar(&narrow, (15, 0), (15, 30), &cfg(4))
            .unwrap()
            .unwrap();
        assert_eq!(p.clearance, 2);
        assert!(p.cells.contains(&(15, 15)));
    }

    #[test]
    fn bad_cells_are_errors() {
        let g = wall(10, 10, 5, 0..2);
        assert!(matches!(
            grid_astar(&g, (-1, 0), (0, 0), &cfg(0)),
            Err(GridSearchError::OutsideGrid { name: "start", .. })
        ));
        assert!(matches!(
            grid_astar(&g, (0, 0), (0, 10), &cfg(0)),
            Err(GridSearchError::OutsideGrid { name: "goal", .. })
        ));
        assert!(matches!(
            grid_astar(&g, (0, 0), (5, 5), &cfg(0)),
            Err(GridSearchError::Blocked { name: "goal", .. })
        ));
        let mut u = empty(4, 4);
        u.set(0, 0, CellState::Unknown);
        let unk = GridSearchConfig {
            clearance: 0,
            unknown_is_occupied: true,
        };
        assert!(matches!(
            grid_astar(&u, (0, 0), (3, 3), &unk),
            Err(GridSearchError::Blocked { name: "start", .. })
        ));
        assert!(grid_astar(&u, (0, 0), (3, 3), &cfg(0)).unwrap().is_some());
    }

    /// Dijkstra by repeated relaxation over the same traversability (independent of the heap
    /// search), for the optimality property.
    fn brute_cost(ok: &[bool], rows: usize, cols: usize, s: usize, t: usize) -> f64 {
        let mut d = vec![f64::INFINITY; rows * cols];
        d[s] = 0.0;
        let at = |r: i64, c: i64| {
            r >= 0
                && c >= 0
                && r < rows as i64
                && c < cols as i64
                && ok[r as usize * cols + c as usize]
        };
        loop {
            let mut changed = false;
            for i in 0..rows * cols {
                if !d[i].is_finite() {
                    continue;
                }
                let (r, c) = ((i / cols) as i64, (i % cols) as i64);
                for dr in -1..=1i64 {
                    for dc in -1..=1i64 {
                        if (dr, dc) == (0, 0) || !at(r + dr, c + dc) {
                            continue;
                        }
                        if dr != 0 && dc != 0 && !(at(r + dr, c) && at(r, c + dc)) {
                            continue;
                        }
                        let j = (r + dr) as usize * cols + (c + dc) as usize;
                        let nd = d[i] + if dr != 0 && dc != 0 { SQRT_2 } else { 1.0 };
                        if nd < d[j] - 1e-12 {
                            d[j] = nd;
                            changed = true;
                        }
                    }
                }
            }
            if !changed {
                return d[t];
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn paths_are_shortest_traversable_and_no_shorter_than_octile(
            rows in 3usize..20, cols in 3usize..20, seed in any::<u64>(), density in 0.0..0.35f64,
            clearance in 0usize..4, picks in proptest::array::uniform4(any::<u32>()),
        ) {
            let mut rng = crate::rng::Rng::new(seed);
            let mut g = empty(rows, cols);
            for r in 0..rows {
                for c in 0..cols {
                    if rng.uniform() < density {
                        g.set(r, c, CellState::Occupied);
                    }
                }
            }
            let s = ((picks[0] as usize % rows), (picks[1] as usize % cols));
            let t = ((picks[2] as usize % rows), (picks[3] as usize % cols));
            g.set(s.0, s.1, CellState::Free);
            g.set(t.0, t.1, CellState::Free);
            let field = clearance_field(&g, false);
            let p = grid_astar(&g, (s.0 as i64, s.1 as i64), (t.0 as i64, t.1 as i64), &cfg(clearance)).unwrap();
            match p {
                Some(p) => {
                    prop_assert!(p.clearance <= clearance);
                    prop_assert_eq!(p.cells[0], s);
                    prop_assert_eq!(*p.cells.last().unwrap(), t);
                    prop_assert!(p.cost >= octile_distance(s, t) - 1e-9);
                    prop_assert!((check_steps(&p) - p.cost).abs() < 1e-9);
                    let need = (p.clearance as f32).max(0.5);
                    for &(r, c) in &p.cells {
                        prop_assert!(g.get(r, c) == CellState::Free && field[r * cols + c] >= need);
                    }
                    let ok: Vec<bool> = field.iter().map(|&d| d >= need).collect();
                    let best = brute_cost(&ok, rows, cols, s.0 * cols + s.1, t.0 * cols + t.1);
                    prop_assert!((best - p.cost).abs() < 1e-9, "{} vs {}", best, p.cost);
                    if p.clearance < clearance {
                        // The fallback stopped at the largest clearance that has a path.
                        let more = (p.clearance + 1) as f32;
                        let ok: Vec<bool> = field.iter().map(|&d| d >= more).collect();
                        let si = s.0 * cols + s.1;
                        let ti = t.0 * cols + t.1;
                        prop_assert!(!ok[si] || !ok[ti] || brute_cost(&ok, rows, cols, si, ti).is_infinite());
                    }
                }
                None => {
                    let ok: Vec<bool> = field.iter().map(|&d| d >= 0.5).collect();
                    let best = brute_cost(&ok, rows, cols, s.0 * cols + s.1, t.0 * cols + t.1);
                    prop_assert!(best.is_infinite());
                }
            }
        }
    }
}
