//! The holonomic-with-obstacles heuristic: 2-D Dijkstra from the goal over the inflated grid.
//!
//! A cell is *inflated-blocked* when every point of it lies closer than `r` to a blocked cell,
//! where `r` is the footprint's inscribed radius about the rotation centre (the reference point
//! the search plans): a pose whose reference point is there has an obstacle inside the disc of
//! radius `r` about it, which lies inside the footprint, so it collides for every heading. The
//! field therefore never blocks a cell a collision-free pose can use: the 2-D distance stays a
//! lower bound (up to the 8-connected grid's approximation, as before), `heuristic_weight = 1`
//! stays admissible, and a start cell the field does not reach proves that no path exists (the
//! dead-end verdict of hybrid A*).
//!
//! The test is exact where one obstacle decides it and conservative elsewhere:
//! a cell whose centre is nearer than `r` to a blocked cell's centre `d` is covered whole (per
//! axis a point of the cell is no farther from that cell's square than the centres are apart);
//! one with `d ≥ r + ` half a diagonal has a free centre; in between, the cell is split into
//! sub-squares and each must lie within `r` of some blocked square nearby (its centre's exact
//! distance plus its half diagonal). The last case is what closes the one-cell gaps between
//! obstacles that a robot as wide as two cells cannot use (Nav2's random-cell maps).
//!
//! The Dijkstra is **lazy**: [`ObstacleHeuristic::new`] only seeds the goal, and each query
//! settles cells until the asked one is final (cells are final in the order of their distance,
//! so a query never settles more than the disc of cells closer to the goal than itself). A
//! search therefore pays only for the part of the map it looks at, a call on a huge grid can stop
//! at its time budget, and the field kept in the planner's cache grows across replans on the same
//! map and goal instead of being recomputed.

use crate::grid::NEIGHBOURS_8;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::sync::Arc;
use std::time::Instant;

use crate::collision::CollisionChecker;

/// Distances (m) of 8-connected grid paths from the goal cell; infinite where unreachable.
#[derive(Debug, Clone)]
pub struct ObstacleHeuristic {
    rows: usize,
    cols: usize,
    origin: [f64; 2],
    resolution: f64,
    /// Tentative distances (m) where `state` is [`OPEN`] and final where [`DONE`]; zero (and
    /// meaningless) where [`UNSEEN`]. Zero-filled rather than filled with infinity, so the
    /// allocation is free (pages the OS zeroes when first touched) and a query pays only for
    /// the cells it reaches: a field over a 6000² grid costs nothing until it is used.
    field: Vec<f32>,
    state: Vec<u8>,
    heap: BinaryHeap<Item>,
    /// The checker's blocked cells and distance transform (shared, not copied).
    blocked: Arc<Vec<bool>>,
    dist: Arc<Vec<f32>>,
    /// The footprint's inscribed radius about the rotation centre (m).
    r_in: f64,
    /// Per cell: [`UNTESTED`], [`PASSABLE`] or [`COVERED`] (the inflation test, run once a cell).
    inflated: Vec<u8>,
    settled: usize,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Item(f32, u32);
impl Eq for Item {}
impl Ord for Item {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then_with(|| o.1.cmp(&self.1))
    }
}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// Not reached yet (distance infinite so far).
const UNSEEN: u8 = 0;
/// Reached, with a tentative distance.
const OPEN: u8 = 1;
/// Settled: the distance is final.
const DONE: u8 = 2;

/// The inflation test has not run on the cell.
const UNTESTED: u8 = 0;
/// A collision-free pose may have its reference point in the cell.
const PASSABLE: u8 = 1;
/// No collision-free pose has its reference point in the cell.
const COVERED: u8 = 2;

/// Sub-squares per cell side of the in-between case of the inflation test.
const COVER_SPLIT: usize = 4;

/// A query stopped at its deadline before the cell was settled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DeadlinePassed;

impl ObstacleHeuristic {
    /// A lazy field for `checker`'s grid inflated by the footprint's inscribed radius about the
    /// rotation centre, seeded at the cell holding `goal_xy`; nothing is settled yet.
    pub fn new(checker: &CollisionChecker, goal_xy: [f64; 2]) -> Self {
        let g = *checker.geometry();
        let (rows, cols, res) = (g.rows, g.cols, g.resolution);
        let r_in = checker.config().inscribed_radius_about_rotation_centre();
        let field = vec![0.0f32; rows * cols];
        let mut state = vec![UNSEEN; rows * cols];
        let mut heap = BinaryHeap::new();
        if let Some((r, c)) = g.cell_of(goal_xy[0], goal_xy[1]) {
            let i = r * cols + c;
            state[i] = OPEN;
            heap.push(Item(0.0, i as u32));
        }
        let (blocked, dist) = checker.shared_fields();
        Self {
            rows,
            cols,
            origin: g.origin,
            resolution: res,
            field,
            state,
            heap,
            blocked,
            dist,
            r_in,
            inflated: vec![UNTESTED; rows * cols],
            settled: 0,
        }
    }

    /// A fresh field for another goal on the same grid and footprint, keeping the inflation
    /// tests already run (they depend on the grid and the radius only, not on the goal).
    pub fn retarget(self, goal_xy: [f64; 2]) -> Self {
        let n = self.rows * self.cols;
        let mut heap = BinaryHeap::new();
        let mut state = vec![UNSEEN; n];
        if let Some(i) = self.cell(goal_xy[0], goal_xy[1]) {
            state[i] = OPEN;
            heap.push(Item(0.0, i as u32));
        }
        Self {
            field: vec![0.0; n],
            state,
            heap,
            settled: 0,
            ..self
        }
    }

    /// The whole field at once (every reachable cell settled).
    pub fn compute(checker: &CollisionChecker, goal_xy: [f64; 2]) -> Self {
        let mut h = Self::new(checker, goal_xy);
        let _ = h.settle(usize::MAX, None);
        h
    }

    /// Whether no collision-free pose has its reference point in cell `i` (tested once).
    #[inline]
    fn is_inflated_blocked(&mut self, i: usize) -> bool {
        match self.inflated[i] {
            PASSABLE => false,
            COVERED => true,
            _ => {
                let c = cover(
                    &self.blocked,
                    &self.dist,
                    (self.rows, self.cols),
                    self.resolution,
                    self.r_in,
                    i,
                );
                self.inflated[i] = if c { COVERED } else { PASSABLE };
                c
            }
        }
    }

    /// Settles cells until `target` (a cell index, or `usize::MAX` for all) is final or the
    /// heap is empty; checks `deadline` every 4096 cells.
    fn settle(&mut self, target: usize, deadline: Option<Instant>) -> Result<(), DeadlinePassed> {
        let diag = (self.resolution * std::f64::consts::SQRT_2) as f32;
        let straight = self.resolution as f32;
        let (rows, cols) = (self.rows as i64, self.cols as i64);
        while target == usize::MAX || self.state[target] != DONE {
            let Some(Item(d, i)) = self.heap.pop() else {
                return Ok(());
            };
            let i = i as usize;
            if self.state[i] == DONE || d > self.field[i] {
                continue;
            }
            self.state[i] = DONE;
            self.settled += 1;
            if self.settled.is_multiple_of(4096) {
                if let Some(t) = deadline {
                    if Instant::now() > t {
                        return Err(DeadlinePassed);
                    }
                }
            }
            let (r, c) = ((i / self.cols) as i64, (i % self.cols) as i64);
            for (dr, dc) in NEIGHBOURS_8 {
                let (nr, nc) = (r + dr, c + dc);
                if nr < 0 || nc < 0 || nr >= rows || nc >= cols {
                    continue;
                }
                let j = nr as usize * self.cols + nc as usize;
                if self.state[j] == DONE || self.is_inflated_blocked(j) {
                    continue;
                }
                let nd = d + if dr != 0 && dc != 0 { diag } else { straight };
                if self.state[j] == UNSEEN || nd < self.field[j] {
                    self.state[j] = OPEN;
                    self.field[j] = nd;
                    self.heap.push(Item(nd, j as u32));
                }
            }
        }
        Ok(())
    }

    fn cell(&self, x: f64, y: f64) -> Option<usize> {
        // unfloored: the range test is the same, and truncation floors non-negative values
        let r = (y - self.origin[1]) / self.resolution;
        let c = (x - self.origin[0]) / self.resolution;
        // (conversions through `i64`, one instruction each on x86-64; see `GridGeometry::cell_of`)
        let (rows, cols) = (self.rows as i64, self.cols as i64);
        if !(r >= 0.0 && c >= 0.0 && r < rows as f64 && c < cols as f64) {
            return None;
        }
        Some((r as i64 * cols + c as i64) as usize)
    }

    /// The grid distance (m) from the goal to the cell holding `(x, y)`, minus one cell
    /// diagonal for the continuous position inside the cells; infinite if unreachable or off
    /// the grid. Settles cells as needed; `Err` when `deadline` passed first.
    pub fn value_by(
        &mut self,
        x: f64,
        y: f64,
        deadline: Option<Instant>,
    ) -> Result<f64, DeadlinePassed> {
        let Some(i) = self.cell(x, y) else {
            return Ok(f64::INFINITY);
        };
        self.settle(i, deadline)?;
        if self.state[i] != DONE {
            return Ok(f64::INFINITY);
        }
        let v = self.field[i] as f64;
        Ok((v - self.resolution * std::f64::consts::SQRT_2).max(0.0))
    }

    /// [`Self::value_by`] without a deadline.
    pub fn value(&mut self, x: f64, y: f64) -> f64 {
        self.value_by(x, y, None).unwrap_or(f64::INFINITY)
    }

    /// Whether the cell holding `(x, y)` is reachable from the goal's.
    pub fn reachable(&mut self, x: f64, y: f64) -> bool {
        self.value(x, y).is_finite()
    }

    /// Cells settled so far (the work done, kept across the queries of cached fields).
    pub fn settled(&self) -> usize {
        self.settled
    }

    /// The field (m), row-major like the grid: final where settled, an upper bound (or
    /// infinity) elsewhere; after [`Self::compute`] final everywhere.
    pub fn field(&self) -> Vec<f32> {
        self.field
            .iter()
            .zip(&self.state)
            .map(|(&d, &s)| if s == UNSEEN { f32::INFINITY } else { d })
            .collect()
    }
}

/// Whether every point of cell `i` lies closer than `r_in` to a blocked cell (see the module
/// docs); `false` whenever that is not proved. `dist` is the distance (m) from each cell's
/// centre to the nearest blocked cell's centre, the outside counted where it blocks.
fn cover(
    blocked: &[bool],
    dist: &[f32],
    (rows, cols): (usize, usize),
    res: f64,
    r_in: f64,
    i: usize,
) -> bool {
    let half_diag = 0.5 * res * std::f64::consts::SQRT_2;
    let d = dist[i] as f64;
    if blocked[i] || d < r_in {
        return true;
    }
    if d >= r_in + half_diag {
        return false;
    }
    // the blocked cells that can be within r_in of this cell
    let k = ((r_in + res) / res).ceil() as i64;
    let (r, c) = ((i / cols) as i64, (i % cols) as i64);
    let mut near = Vec::new();
    for dr in -k..=k {
        for dc in -k..=k {
            let (nr, nc) = (r + dr, c + dc);
            let inside = nr >= 0 && nc >= 0 && nr < rows as i64 && nc < cols as i64;
            if inside && blocked[nr as usize * cols + nc as usize] {
                near.push((dr as f64 * res, dc as f64 * res));
            }
        }
    }
    // each sub-square: its centre's distance to the nearest blocked square plus its half
    // diagonal bounds the clearance of all its points
    let sub = res / COVER_SPLIT as f64;
    let rho = 0.5 * sub * std::f64::consts::SQRT_2;
    (0..COVER_SPLIT * COVER_SPLIT).all(|k| {
        let sy = -0.5 * res + (0.5 + (k / COVER_SPLIT) as f64) * sub;
        let sx = -0.5 * res + (0.5 + (k % COVER_SPLIT) as f64) * sub;
        near.iter().any(|&(qy, qx)| {
            let ex = ((sx - qx).abs() - 0.5 * res).max(0.0);
            let ey = ((sy - qy).abs() - 0.5 * res).max(0.0);
            (ex * ex + ey * ey).sqrt() + rho < r_in
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{maps, CellState, CollisionConfig};

    /// The lazy field answers every query with the distance of the whole Dijkstra run, in any
    /// query order, and settles no more than it must for a query near the goal.
    #[test]
    fn lazy_queries_equal_the_full_field() {
        let m = maps::random_obstacles(0.15, 3);
        let ch = CollisionChecker::new(m.grid.clone(), CollisionConfig::default()).unwrap();
        let full = ObstacleHeuristic::compute(&ch, [m.goal[0], m.goal[1]]);
        let mut lazy = ObstacleHeuristic::new(&ch, [m.goal[0], m.goal[1]]);
        let _ = lazy.value(m.goal[0] - 1.0, m.goal[1]);
        assert!(lazy.settled() < full.settled() / 100);
        let mut rng = crate::rng::Rng::new(5);
        for _ in 0..500 {
            let (x, y) = (rng.range(0.0, 100.0), rng.range(0.0, 100.0));
            let mut f = full.clone();
            assert_eq!(
                lazy.value(x, y).to_bits(),
                f.value(x, y).to_bits(),
                "{x} {y}"
            );
        }
    }

    /// A Nav2-benchmark-like map: 100 x 100 cells at 0.05 m, random 2 x 2-cell obstacles.
    fn nav2_like(frac: f64, seed: u64) -> CollisionChecker {
        let g = crate::GridGeometry::new(100, 100, [0.0, 0.0], 0.05).unwrap();
        let mut cells = vec![CellState::Free; 100 * 100];
        let mut rng = crate::rng::Rng::new(seed);
        let mut n = 0;
        while (n as f64) < frac * 1e4 {
            let (r, c) = (rng.range(0.0, 99.0) as usize, rng.range(0.0, 99.0) as usize);
            for (dr, dc) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                let k = (r + dr) * 100 + c + dc;
                if cells[k] == CellState::Free {
                    cells[k] = CellState::Occupied;
                    n += 1;
                }
            }
        }
        let cfg = CollisionConfig {
            footprint: crate::Footprint {
                length: 0.1,
                width: 0.1,
                center_offset: [0.0, 0.0],
            },
            safety_margin: 0.0,
            ..CollisionConfig::default()
        };
        CollisionChecker::new(crate::OccupancyGrid::new(g, cells).unwrap(), cfg).unwrap()
    }

    /// Soundness against the checker: no collision-free pose (random, at any heading) has its
    /// reference point in an inflated-blocked cell; and the test blocks more cells than the
    /// old single-distance threshold (`d + half diagonal < r`), which it contains.
    #[test]
    fn inflated_cells_hold_no_free_pose() {
        let mut rng = crate::rng::Rng::new(11);
        for (frac, seed) in [(0.1, 1), (0.15, 2), (0.2, 3)] {
            let ch = nav2_like(frac, seed);
            let mut h = ObstacleHeuristic::new(&ch, [2.5, 2.5]);
            let (mut free, n) = (0, 40_000);
            for _ in 0..n {
                let (x, y) = (rng.range(0.0, 5.0), rng.range(0.0, 5.0));
                let th = rng.range(-3.2, 3.2);
                if ch.collides(x, y, th) {
                    continue;
                }
                free += 1;
                let i = h.cell(x, y).unwrap();
                assert!(
                    !h.is_inflated_blocked(i),
                    "free pose {x} {y} {th} in a covered cell"
                );
            }
            assert!(free > n / 10);
            let half_diag = 0.05 * 0.5_f64.sqrt();
            let old: Vec<usize> = (0..10_000)
                .filter(|&i| h.blocked[i] || (h.dist[i] as f64) + half_diag < 0.05)
                .collect();
            let new = (0..10_000).filter(|&i| h.is_inflated_blocked(i)).count();
            let old_in_new = old.iter().all(|&i| h.is_inflated_blocked(i));
            let old = old.len();
            assert!(
                old_in_new && new > old,
                "{frac}: {new} covered, {old} before"
            );
        }
    }

    /// A one-cell gap in a wall is closed for a robot two cells wide (no point of the gap is
    /// 0.05 m from both sides) and open for one a cell wide.
    #[test]
    fn one_cell_gap_is_closed_for_a_two_cell_robot() {
        let g = crate::GridGeometry::new(20, 20, [0.0, 0.0], 0.05).unwrap();
        let mut cells = vec![CellState::Free; 400];
        for r in 0..20 {
            if r != 10 {
                cells[r * 20 + 10] = CellState::Occupied;
            }
        }
        let grid = crate::OccupancyGrid::new(g, cells).unwrap();
        for (width, open) in [(0.1, false), (0.04, true)] {
            let cfg = CollisionConfig {
                footprint: crate::Footprint {
                    length: width,
                    width,
                    center_offset: [0.0, 0.0],
                },
                safety_margin: 0.0,
                outside_is_occupied: false,
                ..CollisionConfig::default()
            };
            let ch = CollisionChecker::new(grid.clone(), cfg).unwrap();
            let mut h = ObstacleHeuristic::new(&ch, [0.2, 0.5]);
            assert_eq!(h.value(0.8, 0.5).is_finite(), open, "width {width}");
        }
    }

    /// A retargeted field answers as a new one for that goal.
    #[test]
    fn retargeted_field_equals_a_new_one() {
        let ch = nav2_like(0.15, 4);
        let mut a = ObstacleHeuristic::new(&ch, [1.0, 1.0]);
        let _ = a.value(4.0, 4.0);
        let mut b = a.retarget([3.9, 0.6]);
        let mut c = ObstacleHeuristic::new(&ch, [3.9, 0.6]);
        let mut rng = crate::rng::Rng::new(9);
        for _ in 0..300 {
            let (x, y) = (rng.range(0.0, 5.0), rng.range(0.0, 5.0));
            assert_eq!(b.value(x, y).to_bits(), c.value(x, y).to_bits(), "{x} {y}");
        }
    }
}
