//! The holonomic-with-obstacles heuristic: 2-D Dijkstra from the goal over the inflated grid.
//!
//! A cell is *inflated-blocked* when every pose whose rotation centre lies in it collides for
//! every heading: its centre's obstacle distance plus half a cell diagonal is below the
//! footprint's inscribed radius about the rotation centre (or it is blocked itself). The field
//! therefore never blocks a cell the robot could use, so a start cell the field does not reach
//! proves that no path exists (the dead-end verdict of hybrid A*).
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
    /// Inflation threshold: a cell whose clearance is below it is inflated-blocked.
    inflate: f64,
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
            inflate: r_in - 0.5 * res * std::f64::consts::SQRT_2,
            settled: 0,
        }
    }

    /// The whole field at once (every reachable cell settled).
    pub fn compute(checker: &CollisionChecker, goal_xy: [f64; 2]) -> Self {
        let mut h = Self::new(checker, goal_xy);
        let _ = h.settle(usize::MAX, None);
        h
    }

    #[inline]
    fn is_inflated_blocked(&self, i: usize) -> bool {
        self.blocked[i] || (self.dist[i] as f64) < self.inflate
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
        let r = ((y - self.origin[1]) / self.resolution).floor();
        let c = ((x - self.origin[0]) / self.resolution).floor();
        if !(r >= 0.0 && c >= 0.0 && r < self.rows as f64 && c < self.cols as f64) {
            return None;
        }
        Some(r as usize * self.cols + c as usize)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{maps, CollisionConfig};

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
}
