//! Gradient-based path smoothing that keeps the path collision-free (after Dolgov et al. 2008).
//!
//! Each piece of constant driving direction is smoothed separately with its end points (cusps,
//! turns on the spot, start and goal) fixed. Interior points descend the sum of
//! * a smoothness term `Σ |x_{i+1} − 2 x_i + x_{i−1}|²`,
//! * an obstacle term `Σ (d_max − d(x_i))²` for points closer than `d_max` to an obstacle,
//!   `d` being the checker's distance transform (interpolated bilinearly),
//! * a curvature term that straightens points whose discrete curvature exceeds `κ_max`
//!   (a simplified form of the paper's exact curvature gradient), and
//! * optionally the paper's Voronoi-field term
//!   `ρ_V = α/(α + d_O) · d_V/(d_O + d_V) · (d_O − d_max)²/d_max²`, with `d_V` the distance to
//!   the generalised Voronoi diagram of the obstacles (computed on the grid).
//!
//! Headings are recomputed from the smoothed points. Every smoothed piece is re-checked with the
//! shared checker (densely); a piece that collides, exceeds `κ_max` by more than 10 % or turns
//! more in total than before is replaced by its unsmoothed original, so the result is never in
//! collision where the input was free.

use crate::grid::NEIGHBOURS_8;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::PI;

use crate::collision::{angle_diff, CollisionChecker};
use crate::error::{check_non_negative, check_positive, PlannerError};

/// Settings of [`smooth_path`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothConfig {
    /// Gradient steps.
    pub iterations: usize,
    /// Step size of the descent.
    pub step: f64,
    /// Weight of the smoothness term.
    pub w_smooth: f64,
    /// Weight of the obstacle term.
    pub w_obstacle: f64,
    /// Weight of the curvature term.
    pub w_curvature: f64,
    /// Weight of the Voronoi-field term (0 switches it off, the default).
    pub w_voronoi: f64,
    /// Obstacle influence distance `d_max` (m).
    pub d_max: f64,
    /// Fall-off `α` of the Voronoi field (m).
    pub voronoi_alpha: f64,
    /// Curvature limit (1/m); `f64::INFINITY` for none.
    pub kappa_max: f64,
}

impl Default for SmoothConfig {
    fn default() -> Self {
        Self {
            iterations: 100,
            step: 0.1,
            w_smooth: 1.0,
            w_obstacle: 0.5,
            w_curvature: 0.5,
            w_voronoi: 0.0,
            d_max: 1.0,
            voronoi_alpha: 1.0,
            kappa_max: f64::INFINITY,
        }
    }
}

/// A smoothed path and how many of its pieces fell back to the original.
#[derive(Debug, Clone, PartialEq)]
pub struct Smoothed {
    /// Poses `[x, y, θ]` (same count and order as the input).
    pub poses: Vec<[f64; 3]>,
    /// Directions, unchanged.
    pub directions: Vec<i8>,
    /// Pieces that were smoothed.
    pub smoothed_pieces: usize,
    /// Pieces replaced by the unsmoothed original (collision or curvature).
    pub fallback_pieces: usize,
}

/// Bilinear sampling and central-difference gradient of a cell-centred field.
struct Field<'a> {
    f: &'a [f32],
    rows: usize,
    cols: usize,
    origin: [f64; 2],
    res: f64,
}

impl Field<'_> {
    fn at(&self, x: f64, y: f64) -> f64 {
        let fx = ((x - self.origin[0]) / self.res - 0.5).clamp(0.0, (self.cols - 1) as f64);
        let fy = ((y - self.origin[1]) / self.res - 0.5).clamp(0.0, (self.rows - 1) as f64);
        let (c0, r0) = (fx.floor() as usize, fy.floor() as usize);
        let (c1, r1) = ((c0 + 1).min(self.cols - 1), (r0 + 1).min(self.rows - 1));
        let (ax, ay) = (fx - c0 as f64, fy - r0 as f64);
        let g = |r: usize, c: usize| {
            let v = self.f[r * self.cols + c] as f64;
            if v.is_finite() {
                v
            } else {
                1e6
            }
        };
        (1.0 - ay) * ((1.0 - ax) * g(r0, c0) + ax * g(r0, c1))
            + ay * ((1.0 - ax) * g(r1, c0) + ax * g(r1, c1))
    }
    fn grad(&self, x: f64, y: f64) -> [f64; 2] {
        let h = 0.5 * self.res;
        [
            (self.at(x + h, y) - self.at(x - h, y)) / (2.0 * h),
            (self.at(x, y + h) - self.at(x, y - h)) / (2.0 * h),
        ]
    }
}

#[derive(PartialEq)]
struct Item(f64, usize);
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

/// Multi-source octile Dijkstra; returns distances (cells) and the source label of each cell.
fn brushfire(rows: usize, cols: usize, sources: &[(usize, u32)]) -> (Vec<f64>, Vec<u32>) {
    let mut d = vec![f64::INFINITY; rows * cols];
    let mut lab = vec![u32::MAX; rows * cols];
    let mut heap = BinaryHeap::new();
    for &(i, l) in sources {
        d[i] = 0.0;
        lab[i] = l;
        heap.push(Item(0.0, i));
    }
    while let Some(Item(di, i)) = heap.pop() {
        if di > d[i] {
            continue;
        }
        let (r, c) = ((i / cols) as i64, (i % cols) as i64);
        for (dr, dc) in NEIGHBOURS_8 {
            let (nr, nc) = (r + dr, c + dc);
            if nr < 0 || nc < 0 || nr >= rows as i64 || nc >= cols as i64 {
                continue;
            }
            let j = nr as usize * cols + nc as usize;
            let nd = di
                + if dr != 0 && dc != 0 {
                    std::f64::consts::SQRT_2
                } else {
                    1.0
                };
            if nd < d[j] {
                d[j] = nd;
                lab[j] = lab[i];
                heap.push(Item(nd, j));
            }
        }
    }
    (d, lab)
}

/// The Voronoi field `ρ_V` of the paper on the checker's grid.
pub fn voronoi_field(checker: &CollisionChecker, alpha: f64, d_max: f64) -> Vec<f32> {
    let g = *checker.geometry();
    let (rows, cols, res) = (g.rows, g.cols, g.resolution);
    // label obstacle components (4-connected flood fill)
    let mut comp = vec![u32::MAX; rows * cols];
    let mut next = 0u32;
    let mut sources = Vec::new();
    for s in 0..rows * cols {
        if comp[s] != u32::MAX || !checker.is_blocked((s / cols) as i64, (s % cols) as i64) {
            continue;
        }
        let mut stack = vec![s];
        comp[s] = next;
        while let Some(i) = stack.pop() {
            sources.push((i, next));
            let (r, c) = ((i / cols) as i64, (i % cols) as i64);
            for (dr, dc) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
                let (nr, nc) = (r + dr, c + dc);
                if nr < 0 || nc < 0 || nr >= rows as i64 || nc >= cols as i64 {
                    continue;
                }
                let j = nr as usize * cols + nc as usize;
                if comp[j] == u32::MAX && checker.is_blocked(nr, nc) {
                    comp[j] = next;
                    stack.push(j);
                }
            }
        }
        next += 1;
    }
    if next < 2 {
        return vec![0.0; rows * cols];
    }
    let (_, lab) = brushfire(rows, cols, &sources);
    let mut vor = Vec::new();
    for i in 0..rows * cols {
        let (r, c) = (i / cols, i % cols);
        let differs =
            (c + 1 < cols && lab[i + 1] != lab[i]) || (r + 1 < rows && lab[i + cols] != lab[i]);
        if differs && !checker.is_blocked(r as i64, c as i64) {
            vor.push((i, 0));
        }
    }
    let (dv, _) = brushfire(rows, cols, &vor);
    let dist = checker.distance_field();
    (0..rows * cols)
        .map(|i| {
            let d_o = dist[i] as f64;
            let d_v = dv[i] * res;
            if d_o >= d_max || !d_v.is_finite() {
                0.0
            } else {
                (alpha / (alpha + d_o) * d_v / (d_o + d_v).max(1e-9) * (d_o - d_max).powi(2)
                    / (d_max * d_max)) as f32
            }
        })
        .collect()
}

/// Smooths `poses` (with `directions`, as in [`crate::Plan`]); see the module documentation.
pub fn smooth_path(
    checker: &CollisionChecker,
    poses: &[[f64; 3]],
    directions: &[i8],
    cfg: &SmoothConfig,
) -> Result<Smoothed, PlannerError> {
    if poses.len() != directions.len() {
        return Err(PlannerError::ShapeMismatch {
            name: "directions",
            expected: poses.len(),
            got: directions.len(),
        });
    }
    check_positive("step", cfg.step)?;
    check_positive("d_max", cfg.d_max)?;
    check_positive("voronoi_alpha", cfg.voronoi_alpha)?;
    for (n, w) in [
        ("w_smooth", cfg.w_smooth),
        ("w_obstacle", cfg.w_obstacle),
        ("w_curvature", cfg.w_curvature),
        ("w_voronoi", cfg.w_voronoi),
    ] {
        check_non_negative(n, w)?;
    }
    let g = *checker.geometry();
    let dist = Field {
        f: checker.distance_field(),
        rows: g.rows,
        cols: g.cols,
        origin: g.origin,
        res: g.resolution,
    };
    let vfield =
        (cfg.w_voronoi > 0.0).then(|| voronoi_field(checker, cfg.voronoi_alpha, cfg.d_max));
    let vor = vfield.as_ref().map(|f| Field {
        f,
        rows: g.rows,
        cols: g.cols,
        origin: g.origin,
        res: g.resolution,
    });
    let mut out = poses.to_vec();
    let (mut smoothed, mut fallback) = (0, 0);
    let n = poses.len();
    let mut i = 1;
    while i < n {
        let dir = directions[i];
        let mut j = i;
        while j + 1 < n && directions[j + 1] == dir {
            j += 1;
        }
        // piece: poses i-1..=j
        let (a, b) = (i - 1, j);
        i = j + 1;
        if dir == 0 || b - a < 4 {
            continue;
        }
        let mut x: Vec<[f64; 2]> = poses[a..=b].iter().map(|p| [p[0], p[1]]).collect();
        let m = x.len();
        for _ in 0..cfg.iterations {
            for k in 1..m - 1 {
                let (p, c, q) = (x[k - 1], x[k], x[k + 1]);
                let mut gx = cfg.w_smooth * (p[0] - 2.0 * c[0] + q[0]);
                let mut gy = cfg.w_smooth * (p[1] - 2.0 * c[1] + q[1]);
                let d = dist.at(c[0], c[1]);
                if d < cfg.d_max {
                    let gr = dist.grad(c[0], c[1]);
                    gx += cfg.w_obstacle * (cfg.d_max - d) * gr[0];
                    gy += cfg.w_obstacle * (cfg.d_max - d) * gr[1];
                }
                if cfg.kappa_max.is_finite() {
                    let (u, w) = ([c[0] - p[0], c[1] - p[1]], [q[0] - c[0], q[1] - c[1]]);
                    let lu = u[0].hypot(u[1]);
                    let dphi = angle_diff(w[1].atan2(w[0]), u[1].atan2(u[0])).abs();
                    if lu > 1e-9 && dphi / lu > cfg.kappa_max {
                        gx += cfg.w_curvature * (0.5 * (p[0] + q[0]) - c[0]);
                        gy += cfg.w_curvature * (0.5 * (p[1] + q[1]) - c[1]);
                    }
                }
                if let Some(v) = &vor {
                    let gr = v.grad(c[0], c[1]);
                    gx -= cfg.w_voronoi * gr[0];
                    gy -= cfg.w_voronoi * gr[1];
                }
                x[k] = [c[0] + cfg.step * gx, c[1] + cfg.step * gy];
            }
        }
        let mut piece: Vec<[f64; 3]> = Vec::with_capacity(m);
        for k in 0..m {
            let th = if k == 0 || k == m - 1 {
                poses[a + k][2]
            } else {
                let t = (x[k + 1][1] - x[k - 1][1]).atan2(x[k + 1][0] - x[k - 1][0]);
                let t = if dir < 0 { t + PI } else { t };
                // keep θ continuous with the original
                poses[a + k][2] + angle_diff(t, poses[a + k][2])
            };
            piece.push([x[k][0], x[k][1], th]);
        }
        let too_curved = cfg.kappa_max.is_finite()
            && piece.windows(2).any(|w| {
                let ds = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
                ds > 1e-9 && angle_diff(w[1][2], w[0][2]).abs() / ds > 1.1 * cfg.kappa_max
            });
        // a piece that turns more in total than the original is no smoother
        let turning =
            |p: &[[f64; 3]]| -> f64 { p.windows(2).map(|w| (w[1][2] - w[0][2]).abs()).sum() };
        let rougher = turning(&piece) > turning(&poses[a..=b]) + 1e-9;
        if too_curved
            || rougher
            || checker
                .check_path(&piece, 0.25 * g.resolution.min(0.1))
                .is_some()
        {
            fallback += 1;
        } else {
            out[a..=b].copy_from_slice(&piece);
            smoothed += 1;
        }
    }
    Ok(Smoothed {
        poses: out,
        directions: directions.to_vec(),
        smoothed_pieces: smoothed,
        fallback_pieces: fallback,
    })
}
