//! The holonomic-with-obstacles heuristic: 2-D Dijkstra from the goal over the inflated grid.
//!
//! A cell is *inflated-blocked* when every pose whose rotation centre lies in it collides for
//! every heading: its centre's obstacle distance plus half a cell diagonal is below the
//! footprint's inscribed radius about the rotation centre (or it is blocked itself). The field
//! therefore never blocks a cell the robot could use, so a start cell the field does not reach
//! proves that no path exists (the dead-end verdict of hybrid A*).

use crate::grid::NEIGHBOURS_8;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::collision::CollisionChecker;

/// Distances (m) of 8-connected grid paths from the goal cell; infinite where unreachable.
#[derive(Debug, Clone)]
pub struct ObstacleHeuristic {
    rows: usize,
    cols: usize,
    origin: [f64; 2],
    resolution: f64,
    field: Vec<f32>,
}

#[derive(Clone, Copy, PartialEq)]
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

impl ObstacleHeuristic {
    /// Runs Dijkstra from the cell holding `goal_xy` over `checker`'s grid inflated by the
    /// footprint's inscribed radius about the rotation centre.
    pub fn compute(checker: &CollisionChecker, goal_xy: [f64; 2]) -> Self {
        let g = *checker.geometry();
        let (rows, cols, res) = (g.rows, g.cols, g.resolution);
        let r_in = checker.config().inscribed_radius_about_rotation_centre();
        let h = 0.5 * res * std::f64::consts::SQRT_2;
        let dist = checker.distance_field();
        let blocked: Vec<bool> = (0..rows * cols)
            .map(|i| {
                checker.is_blocked((i / cols) as i64, (i % cols) as i64)
                    || (dist[i] as f64) + h < r_in
            })
            .collect();
        let mut field = vec![f32::INFINITY; rows * cols];
        let mut heap = BinaryHeap::new();
        if let Some((r, c)) = g.cell_of(goal_xy[0], goal_xy[1]) {
            let i = r * cols + c;
            field[i] = 0.0;
            heap.push(Item(0.0, i as u32));
        }
        let diag = (res * std::f64::consts::SQRT_2) as f32;
        let straight = res as f32;
        while let Some(Item(d, i)) = heap.pop() {
            let i = i as usize;
            if d > field[i] {
                continue;
            }
            let (r, c) = ((i / cols) as i64, (i % cols) as i64);
            for (dr, dc) in NEIGHBOURS_8 {
                let (nr, nc) = (r + dr, c + dc);
                if nr < 0 || nc < 0 || nr >= rows as i64 || nc >= cols as i64 {
                    continue;
                }
                let j = nr as usize * cols + nc as usize;
                if blocked[j] {
                    continue;
                }
                let nd = d + if dr != 0 && dc != 0 { diag } else { straight };
                if nd < field[j] {
                    field[j] = nd;
                    heap.push(Item(nd, j as u32));
                }
            }
        }
        Self {
            rows,
            cols,
            origin: g.origin,
            resolution: res,
            field,
        }
    }

    /// The grid distance (m) from the goal to the cell holding `(x, y)`, minus one cell diagonal
    /// for the continuous position inside the cells; infinite if unreachable or off the grid.
    #[inline]
    pub fn value(&self, x: f64, y: f64) -> f64 {
        let r = ((y - self.origin[1]) / self.resolution).floor();
        let c = ((x - self.origin[0]) / self.resolution).floor();
        if r < 0.0 || c < 0.0 || r >= self.rows as f64 || c >= self.cols as f64 {
            return f64::INFINITY;
        }
        let v = self.field[r as usize * self.cols + c as usize] as f64;
        (v - self.resolution * std::f64::consts::SQRT_2).max(0.0)
    }

    /// Whether the cell holding `(x, y)` is reachable from the goal's.
    pub fn reachable(&self, x: f64, y: f64) -> bool {
        self.value(x, y).is_finite()
    }

    /// The raw field (m), row-major like the grid.
    pub fn field(&self) -> &[f32] {
        &self.field
    }
}
