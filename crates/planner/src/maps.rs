//! Seeded benchmark and test maps: the same maps for the Rust tests, the benchmark example and
//! (through the bindings) the Python benchmark against other planners.
//!
//! All maps are 100 × 100 m at 0.5 m (200 × 200 cells, origin (0, 0)) unless stated otherwise,
//! free space plus occupied rectangles, and come with a start and goal pose.

use std::f64::consts::PI;

use crate::grid::{CellState, GridGeometry, OccupancyGrid};
use crate::rng::Rng;

/// A map with a query.
#[derive(Debug, Clone)]
pub struct BenchMap {
    /// Short name, e.g. `"random20"`.
    pub name: String,
    /// The grid.
    pub grid: OccupancyGrid,
    /// Start pose.
    pub start: [f64; 3],
    /// Goal pose.
    pub goal: [f64; 3],
}

fn empty(rows: usize, cols: usize, res: f64) -> OccupancyGrid {
    // 200 × 200 at 0.5 m and the other sizes used here are always valid
    let g = GridGeometry {
        rows,
        cols,
        origin: [0.0, 0.0],
        resolution: res,
    };
    OccupancyGrid::new(g, vec![CellState::Free; rows * cols]).unwrap_or_else(|_| unreachable!())
}

/// Marks the world rectangle `[x0, x1] × [y0, y1]` occupied; returns how many cells changed.
pub fn fill_rect(grid: &mut OccupancyGrid, x0: f64, y0: f64, x1: f64, y1: f64) -> usize {
    let g = *grid.geometry();
    let res = g.resolution;
    let c0 = ((x0 - g.origin[0]) / res).floor().max(0.0) as usize;
    let r0 = ((y0 - g.origin[1]) / res).floor().max(0.0) as usize;
    let c1 = (((x1 - g.origin[0]) / res).ceil().max(0.0) as usize).min(g.cols);
    let r1 = (((y1 - g.origin[1]) / res).ceil().max(0.0) as usize).min(g.rows);
    let mut changed = 0;
    for r in r0..r1 {
        for c in c0..c1 {
            if grid.get(r, c) != CellState::Occupied {
                grid.set(r, c, CellState::Occupied);
                changed += 1;
            }
        }
    }
    changed
}

/// 100 × 100 m with random square obstacles (0.5–2.5 m) covering `fraction` of the area, the
/// 6 × 6 m squares around start (5, 5, 0) and goal (95, 95, 0) kept free.
pub fn random_obstacles(fraction: f64, seed: u64) -> BenchMap {
    let mut grid = empty(200, 200, 0.5);
    let mut rng = Rng::new(seed);
    let start = [5.0, 5.0, 0.0];
    let goal = [95.0, 95.0, 0.0];
    let target = (fraction.clamp(0.0, 0.6) * 40000.0) as usize;
    let keep = |x: f64, y: f64| {
        ((x - start[0]).abs() < 3.0 && (y - start[1]).abs() < 3.0)
            || ((x - goal[0]).abs() < 3.0 && (y - goal[1]).abs() < 3.0)
    };
    let mut occupied = 0usize;
    let mut guard = 0;
    while occupied < target && guard < 1_000_000 {
        guard += 1;
        let side = 0.5 * (1 + rng.below(5)) as f64;
        let x = 0.5 * rng.below(200) as f64;
        let y = 0.5 * rng.below(200) as f64;
        if keep(x, y) || keep(x + side, y + side) || keep(x, y + side) || keep(x + side, y) {
            continue;
        }
        occupied += fill_rect(&mut grid, x, y, x + side, y + side);
    }
    BenchMap {
        name: format!("random{}", (fraction * 100.0).round() as u32),
        grid,
        start,
        goal,
    }
}

/// A 40 m wide wall across the map pierced by one straight corridor `width` metres wide.
pub fn narrow_corridor(width: f64) -> BenchMap {
    let mut grid = empty(200, 200, 0.5);
    let (lo, hi) = (50.0 - 0.5 * width, 50.0 + 0.5 * width);
    let _ = fill_rect(&mut grid, 30.0, 0.0, 70.0, lo);
    let _ = fill_rect(&mut grid, 30.0, hi, 70.0, 100.0);
    BenchMap {
        name: format!("corridor{width}"),
        grid,
        start: [10.0, 20.0, 0.0],
        goal: [90.0, 80.0, 0.0],
    }
}

/// Two 1 m thick walls that force an S-shaped route: the first leaves a 6 m gap on the right,
/// the second a 6 m gap on the left.
pub fn s_wall() -> BenchMap {
    let mut grid = empty(200, 200, 0.5);
    let _ = fill_rect(&mut grid, 0.0, 33.0, 94.0, 34.0);
    let _ = fill_rect(&mut grid, 6.0, 66.0, 100.0, 67.0);
    BenchMap {
        name: "s_wall".into(),
        grid,
        start: [10.0, 10.0, 0.0],
        goal: [90.0, 90.0, PI],
    }
}

/// A goal inside a closed 10 × 10 m box: no path exists (2-D disconnected).
pub fn dead_end_box() -> BenchMap {
    let mut grid = empty(200, 200, 0.5);
    let _ = fill_rect(&mut grid, 60.0, 60.0, 71.0, 61.0);
    let _ = fill_rect(&mut grid, 60.0, 70.0, 71.0, 71.0);
    let _ = fill_rect(&mut grid, 60.0, 60.0, 61.0, 71.0);
    let _ = fill_rect(&mut grid, 70.0, 60.0, 71.0, 71.0);
    BenchMap {
        name: "dead_end".into(),
        grid,
        start: [10.0, 10.0, 0.0],
        goal: [65.5, 65.5, 0.0],
    }
}

/// A 20 m long, 2 m wide dead-end corridor (open to the west) with the start inside facing its
/// closed end and the goal outside behind it: a forward-only car cannot turn round, while the
/// grid is 2-D connected, so only the search itself can prove that no path exists.
pub fn dead_end_corridor() -> BenchMap {
    let mut grid = empty(80, 160, 0.25);
    let _ = fill_rect(&mut grid, 10.0, 8.0, 31.0, 9.0);
    let _ = fill_rect(&mut grid, 10.0, 11.0, 31.0, 12.0);
    let _ = fill_rect(&mut grid, 30.0, 8.0, 31.0, 12.0);
    BenchMap {
        name: "dead_end_corridor".into(),
        grid,
        start: [20.0, 10.0, 0.0],
        goal: [5.0, 10.0, PI],
    }
}

/// A local 16 × 16 m ego window at 0.25 m (64 × 64 cells, origin (−8, −8)) with `count` random
/// 0.5–1.5 m boxes kept off a 2 m circle around the ego pose and off the goal (6, 2, 0).
pub fn local_window(count: usize, seed: u64) -> BenchMap {
    let mut grid = empty(64, 64, 0.25);
    let g = GridGeometry {
        origin: [-8.0, -8.0],
        ..*grid.geometry()
    };
    grid = OccupancyGrid::new(g, grid.cells().to_vec()).unwrap_or_else(|_| unreachable!());
    let mut rng = Rng::new(seed);
    let goal = [6.0, 2.0, 0.0];
    let mut placed = 0;
    let mut guard = 0;
    while placed < count && guard < 10_000 {
        guard += 1;
        let side = rng.range(0.5, 1.5);
        let x = rng.range(-8.0, 8.0);
        let y = rng.range(-8.0, 8.0);
        let (cx, cy) = (x + 0.5 * side, y + 0.5 * side);
        if cx.hypot(cy) < 2.0 + side || (cx - goal[0]).hypot(cy - goal[1]) < 1.5 + side {
            continue;
        }
        let _ = fill_rect(&mut grid, x, y, x + side, y + side);
        placed += 1;
    }
    BenchMap {
        name: "local16".into(),
        grid,
        start: [0.0, 0.0, 0.0],
        goal,
    }
}

/// 100 × 100 m with random 2–6 m boxes (0.5 m steps) covering `fraction` of the area, the
/// 8 × 8 m squares around start (8, 8, 0) and goal (92, 92, 0) kept free: obstacles scaled for
/// a 4.3 × 2 m car (the planning peers' setting), which [`random_obstacles`]' 0.5–2.5 m
/// squares leave no way through at 20 %.
pub fn random_boxes(fraction: f64, seed: u64) -> BenchMap {
    let mut grid = empty(200, 200, 0.5);
    let mut rng = Rng::new(seed);
    let start = [8.0, 8.0, 0.0];
    let goal = [92.0, 92.0, 0.0];
    let target = (fraction.clamp(0.0, 0.6) * 40000.0) as usize;
    let mut occupied = 0usize;
    let mut guard = 0;
    while occupied < target && guard < 100_000 {
        guard += 1;
        let side = 0.5 * (rng.range(2.0, 6.0) / 0.5).round();
        let x = 0.5 * rng.below(200) as f64;
        let y = 0.5 * rng.below(200) as f64;
        let (cx, cy) = (x + 0.5 * side, y + 0.5 * side);
        let near = |p: [f64; 3]| {
            (cx - p[0]).abs() < 4.0 + 0.5 * side && (cy - p[1]).abs() < 4.0 + 0.5 * side
        };
        if near(start) || near(goal) {
            continue;
        }
        occupied += fill_rect(&mut grid, x, y, x + side, y + side);
    }
    BenchMap {
        name: format!("boxes{}", (fraction * 100.0).round() as u32),
        grid,
        start,
        goal,
    }
}
