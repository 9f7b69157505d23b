//! A uniform 2-D grid over the scene's footprint: the acceleration structure for ray casting and
//! for the expert's clearance queries.
//!
//! Every obstacle here is vertical and stands on the ground, so a horizontal grid loses nothing:
//! a ray visits the cells its horizontal projection crosses (Amanatides–Woo traversal, in the
//! ray's own parameter `t`) and stops as soon as a hit lies before the current cell's exit. A
//! grid rather than a BVH because scenes are flat, obstacles are of similar size and evenly
//! spread, and the traversal order gives front-to-back early exit for free. Cell lists are
//! stored as one compressed array (offsets + indices) in insertion order, so traversal and
//! results are deterministic.

use crate::geometry::Shape;

/// Shapes remembered per ray as already tested (a power of two).
const MAILBOX: usize = 8;

/// Uniform grid of cells, each listing the indices of the shapes whose (expanded) bounding
/// rectangle overlaps it.
#[derive(Debug, Clone)]
pub struct Grid {
    origin: [f64; 2],
    cell: f64,
    inv_cell: f64,
    nx: usize,
    ny: usize,
    offsets: Vec<u32>,
    items: Vec<u32>,
    skip: Vec<u8>,
    /// Each shape's [`Shape::yaw_sin_cos`], computed once (not once per ray group).
    trig: Vec<(f64, f64)>,
}

impl Grid {
    /// Builds a grid with cells of side `cell` over `bounds` (`[x_min, y_min, x_max, y_max]`);
    /// each shape goes into every cell its bounding rectangle grown by `margin` overlaps.
    pub fn build(shapes: &[Shape], bounds: [f64; 4], cell: f64, margin: f64) -> Self {
        let nx = (((bounds[2] - bounds[0]) / cell).ceil() as usize).max(1);
        let ny = (((bounds[3] - bounds[1]) / cell).ceil() as usize).max(1);
        let origin = [bounds[0], bounds[1]];
        let mut counts = vec![0u32; nx * ny + 1];
        let range = |s: &Shape| {
            let b = s.aabb();
            let clamp_x = |v: f64| (((v - origin[0]) / cell).floor().max(0.0) as usize).min(nx - 1);
            let clamp_y = |v: f64| (((v - origin[1]) / cell).floor().max(0.0) as usize).min(ny - 1);
            (
                clamp_x(b[0] - margin),
                clamp_x(b[2] + margin),
                clamp_y(b[1] - margin),
                clamp_y(b[3] + margin),
            )
        };
        for s in shapes {
            let (x0, x1, y0, y1) = range(s);
            for iy in y0..=y1 {
                for ix in x0..=x1 {
                    counts[iy * nx + ix + 1] += 1;
                }
            }
        }
        for i in 1..counts.len() {
            counts[i] += counts[i - 1];
        }
        let mut fill = counts.clone();
        let mut items = vec![0u32; counts[nx * ny] as usize];
        for (k, s) in shapes.iter().enumerate() {
            let (x0, x1, y0, y1) = range(s);
            for iy in y0..=y1 {
                for ix in x0..=x1 {
                    let c = iy * nx + ix;
                    items[fill[c] as usize] = k as u32;
                    fill[c] += 1;
                }
            }
        }
        let skip = chebyshev_skip(&counts, nx, ny);
        Self {
            trig: shapes.iter().map(Shape::yaw_sin_cos).collect(),
            origin,
            cell,
            inv_cell: 1.0 / cell,
            nx,
            ny,
            offsets: counts,
            items,
            skip,
        }
    }

    /// The shapes listed in the cell holding `p` (empty outside the grid).
    #[inline]
    pub fn items_at(&self, p: [f64; 2]) -> &[u32] {
        let fx = (p[0] - self.origin[0]) * self.inv_cell;
        let fy = (p[1] - self.origin[1]) * self.inv_cell;
        if !(fx >= 0.0 && fy >= 0.0) {
            return &[];
        }
        let (ix, iy) = (fx as usize, fy as usize);
        if ix >= self.nx || iy >= self.ny {
            return &[];
        }
        self.cell_items(iy * self.nx + ix)
    }

    #[inline]
    fn cell_items(&self, c: usize) -> &[u32] {
        &self.items[self.offsets[c] as usize..self.offsets[c + 1] as usize]
    }

    /// The cell holding the ray point at `t` and the ray parameters of its next x and y
    /// boundaries.
    #[inline]
    fn enter(&self, o: [f64; 3], d: [f64; 3], inv: [f64; 2], t: f64) -> (usize, usize, f64, f64) {
        let px = o[0] + t * d[0];
        let py = o[1] + t * d[1];
        // Truncation is floor for the non-negative values kept (and avoids a libm call).
        let ix = (((px - self.origin[0]) * self.inv_cell).max(0.0) as usize).min(self.nx - 1);
        let iy = (((py - self.origin[1]) * self.inv_cell).max(0.0) as usize).min(self.ny - 1);
        self.cell_times(o, d, inv, ix, iy)
    }

    /// Nearest hit of the ray `o + t d`, `t < t_max`, among `shapes` (the ones the grid was built
    /// from): `(t, shape index)`.
    pub fn cast(
        &self,
        shapes: &[Shape],
        o: [f64; 3],
        d: [f64; 3],
        t_max: f64,
    ) -> Option<(f64, u32)> {
        let mut best: Option<(f64, u32)> = None;
        let mut limit = t_max;
        let mut mailbox = [u32::MAX; MAILBOX];
        let mut slot = 0usize;
        self.traverse(o, d, t_max, |items, _, _| {
            for &k in items {
                // Large shapes span many cells: skip those this ray tested lately.
                if mailbox.contains(&k) {
                    continue;
                }
                mailbox[slot] = k;
                slot = (slot + 1) & (MAILBOX - 1);
                if let Some(t) = shapes[k as usize].ray(o, d, limit) {
                    limit = t;
                    best = Some((t, k));
                }
            }
            limit
        });
        best
    }

    /// Casts a group of rays from `o` that share the unit horizontal direction `u`: ray `i` is
    /// `o + t (c_i u, s_i)` with `c_i = cos e_i > 0`, `s_i = sin e_i`, sought for
    /// `t < limits[i]`. One traversal serves them all (the beams of one LiDAR column with the
    /// same azimuth offset). Writes each ray's nearest hit parameter into `hits` (`None` if
    /// none), exactly as [`Self::cast`] would find it ray by ray.
    pub fn cast_group(
        &self,
        shapes: &[Shape],
        o: [f64; 3],
        u: [f64; 2],
        slopes: &[(f64, f64)],
        limits: &mut [f64],
        hits: &mut [Option<f64>],
    ) {
        // Traverse in horizontal distance r = t c_i.
        let mut r_lim = [0.0f64; 64];
        let n = slopes.len().min(64);
        let mut r_max = 0.0f64;
        for i in 0..n {
            r_lim[i] = limits[i] * slopes[i].0;
            r_max = r_max.max(r_lim[i]);
            hits[i] = None;
        }
        if r_max <= 0.0 {
            return;
        }
        let mut mailbox = [u32::MAX; MAILBOX];
        let mut slot = 0usize;
        self.traverse(o, [u[0], u[1], 0.0], r_max, |items, r_in, _| {
            for &k in items {
                if mailbox.contains(&k) {
                    continue;
                }
                mailbox[slot] = k;
                slot = (slot + 1) & (MAILBOX - 1);
                // Shared by the group's rays: the shape as seen from their common origin.
                let k = k as usize;
                let shape = shapes[k].from_origin_with(o, self.trig[k]);
                for i in 0..n {
                    if r_lim[i] <= r_in {
                        continue;
                    }
                    let (c, s) = slopes[i];
                    let d = [c * u[0], c * u[1], s];
                    if let Some(t) = shape.ray(d, limits[i]) {
                        limits[i] = t;
                        r_lim[i] = t * c;
                        hits[i] = Some(t);
                    }
                }
            }
            let mut m = 0.0f64;
            for &r in &r_lim[..n] {
                m = m.max(r);
            }
            m
        });
    }

    /// Visits, front to back, the non-empty cells that the horizontal projection of `o + t d`
    /// crosses for `t < t_max`: `visit(items, t_in, t_out)` gets a cell's shape indices and the
    /// ray parameters where the ray enters and leaves it, and returns the parameter beyond which
    /// nothing more is wanted (the traversal stops at the first cell starting past it).
    ///
    /// Empty space is skipped: in an empty cell whose Chebyshev distance to the nearest
    /// non-empty cell is `k ≥ 2`, the ray jumps to the exit of the empty `(2k − 1)²` block
    /// around it. The result is the same as visiting every cell.
    pub fn traverse(
        &self,
        o: [f64; 3],
        d: [f64; 3],
        t_max: f64,
        mut visit: impl FnMut(&[u32], f64, f64) -> f64,
    ) {
        // Near-zero horizontal components count as zero (no boundary crossed that way).
        let dz = |v: f64| if v.abs() < 1e-15 { 0.0 } else { v };
        let d = [dz(d[0]), dz(d[1]), d[2]];
        let inv = [
            if d[0] == 0.0 { 0.0 } else { 1.0 / d[0] },
            if d[1] == 0.0 { 0.0 } else { 1.0 / d[1] },
        ];
        let x_max = self.origin[0] + self.nx as f64 * self.cell;
        let y_max = self.origin[1] + self.ny as f64 * self.cell;
        // Clip the horizontal projection to the grid.
        let (mut t0, mut t1) = (0.0_f64, t_max);
        for (oi, di, inv_di, lo, hi) in [
            (o[0], d[0], inv[0], self.origin[0], x_max),
            (o[1], d[1], inv[1], self.origin[1], y_max),
        ] {
            if di == 0.0 {
                if oi < lo || oi >= hi {
                    return;
                }
            } else {
                let (ta, tb) = ((lo - oi) * inv_di, (hi - oi) * inv_di);
                t0 = t0.max(ta.min(tb));
                t1 = t1.min(ta.max(tb));
            }
        }
        if t0 > t1 {
            return;
        }
        let (sx, sy) = (d[0] > 0.0, d[1] > 0.0);
        let dtx = if d[0] == 0.0 {
            f64::INFINITY
        } else {
            self.cell * inv[0].abs()
        };
        let dty = if d[1] == 0.0 {
            f64::INFINITY
        } else {
            self.cell * inv[1].abs()
        };
        let (mut ix, mut iy, mut tx, mut ty) = self.enter(o, d, inv, t0);
        let mut limit = t1;
        let mut t_in = t0;
        loop {
            let c = iy * self.nx + ix;
            let (lo, hi) = (self.offsets[c] as usize, self.offsets[c + 1] as usize);
            if lo == hi {
                let k = self.skip[c] as usize;
                if k >= 2 {
                    // Exit of the empty block [ix − k + 1, ix + k − 1] × [iy − k + 1, iy + k − 1].
                    let bx = if sx { ix + k } else { ix + 1 - k.min(ix + 1) };
                    let by = if sy { iy + k } else { iy + 1 - k.min(iy + 1) };
                    let ex = if d[0] != 0.0 {
                        (self.origin[0] + bx as f64 * self.cell - o[0]) * inv[0]
                    } else {
                        f64::INFINITY
                    };
                    let ey = if d[1] != 0.0 {
                        (self.origin[1] + by as f64 * self.cell - o[1]) * inv[1]
                    } else {
                        f64::INFINITY
                    };
                    let exit = ex.min(ey);
                    if exit >= limit {
                        break;
                    }
                    if exit > tx.min(ty) {
                        // The cell beyond the block boundary reached first (both at a corner);
                        // the other index from the position there.
                        let (mut jx, mut jy, _, _) = self.enter(o, d, inv, exit);
                        if ex <= ey {
                            jx = if sx { bx } else { bx.wrapping_sub(1) };
                        }
                        if ey <= ex {
                            jy = if sy { by } else { by.wrapping_sub(1) };
                        }
                        if jx >= self.nx || jy >= self.ny {
                            break;
                        }
                        (ix, iy, tx, ty) = self.cell_times(o, d, inv, jx, jy);
                        t_in = exit;
                        continue;
                    }
                }
            } else {
                limit = limit.min(visit(&self.items[lo..hi], t_in, tx.min(ty)));
            }
            let cell_exit = tx.min(ty);
            if cell_exit >= limit {
                break;
            }
            t_in = cell_exit;
            if tx < ty {
                tx += dtx;
                if sx {
                    ix += 1;
                    if ix >= self.nx {
                        break;
                    }
                } else {
                    if ix == 0 {
                        break;
                    }
                    ix -= 1;
                }
            } else {
                ty += dty;
                if sy {
                    iy += 1;
                    if iy >= self.ny {
                        break;
                    }
                } else {
                    if iy == 0 {
                        break;
                    }
                    iy -= 1;
                }
            }
        }
    }

    /// For cell `(ix, iy)`, the ray parameters of its next x and y boundaries.
    #[inline]
    fn cell_times(
        &self,
        o: [f64; 3],
        d: [f64; 3],
        inv: [f64; 2],
        ix: usize,
        iy: usize,
    ) -> (usize, usize, f64, f64) {
        let boundary = |i: usize, di: f64, inv_di: f64, org: f64, oi: f64| {
            if di == 0.0 {
                f64::INFINITY
            } else {
                let b = org + (i as f64 + if di > 0.0 { 1.0 } else { 0.0 }) * self.cell;
                (b - oi) * inv_di
            }
        };
        (
            ix,
            iy,
            boundary(ix, d[0], inv[0], self.origin[0], o[0]),
            boundary(iy, d[1], inv[1], self.origin[1], o[1]),
        )
    }
}

/// Chebyshev distance (in cells, capped at 255) from every cell to the nearest non-empty one,
/// by the exact two-pass 8-neighbour transform.
fn chebyshev_skip(offsets: &[u32], nx: usize, ny: usize) -> Vec<u8> {
    let inf = u16::MAX;
    let mut dist = vec![inf; nx * ny];
    for c in 0..nx * ny {
        if offsets[c + 1] > offsets[c] {
            dist[c] = 0;
        }
    }
    let get = |dist: &Vec<u16>, x: isize, y: isize| -> u16 {
        if x < 0 || y < 0 || x >= nx as isize || y >= ny as isize {
            inf
        } else {
            dist[y as usize * nx + x as usize]
        }
    };
    for y in 0..ny as isize {
        for x in 0..nx as isize {
            let mut v = dist[y as usize * nx + x as usize];
            for (dx, dy) in [(-1, 0), (-1, -1), (0, -1), (1, -1)] {
                v = v.min(get(&dist, x + dx, y + dy).saturating_add(1));
            }
            dist[y as usize * nx + x as usize] = v;
        }
    }
    for y in (0..ny as isize).rev() {
        for x in (0..nx as isize).rev() {
            let mut v = dist[y as usize * nx + x as usize];
            for (dx, dy) in [(1, 0), (1, 1), (0, 1), (-1, 1)] {
                v = v.min(get(&dist, x + dx, y + dy).saturating_add(1));
            }
            dist[y as usize * nx + x as usize] = v;
        }
    }
    dist.into_iter().map(|v| v.min(255) as u8).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Cylinder;

    #[test]
    fn grid_matches_brute_force() {
        let mut shapes = Vec::new();
        for i in 0..40 {
            let f = i as f64;
            shapes.push(Shape::Cylinder(Cylinder {
                center: [(f * 7.3) % 40.0 - 20.0, (f * 3.1) % 40.0 - 20.0],
                radius: 0.3 + (f * 0.37) % 1.0,
                z_min: 0.0,
                z_max: 2.0,
            }));
        }
        let grid = Grid::build(&shapes, [-22.0, -22.0, 22.0, 22.0], 2.0, 0.0);
        for k in 0..720 {
            let a = k as f64 * 0.5_f64.to_radians();
            let d = [a.cos() * 0.99, a.sin() * 0.99, -0.02];
            let d = {
                let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                [d[0] / n, d[1] / n, d[2] / n]
            };
            let o = [0.5, -0.25, 1.0];
            let brute = shapes
                .iter()
                .enumerate()
                .filter_map(|(i, s)| s.ray(o, d, 60.0).map(|t| (t, i as u32)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            assert_eq!(grid.cast(&shapes, o, d, 60.0), brute, "ray {k}");
        }
    }

    #[test]
    fn empty_space_skipping_matches_brute_force() {
        use crate::geometry::{OrientedBox, Wall};
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut shapes = Vec::new();
        for _ in 0..30 {
            let c = [
                rng.random_range(-100.0..100.0),
                rng.random_range(-60.0..60.0),
            ];
            shapes.push(Shape::Box(OrientedBox {
                center: c,
                half_extents: [rng.random_range(0.2..3.0), rng.random_range(0.2..3.0)],
                yaw: rng.random_range(0.0..3.0),
                z_min: 0.0,
                z_max: 3.0,
            }));
        }
        shapes.push(Shape::Wall(Wall {
            a: [-90.0, 50.0],
            b: [80.0, 55.0],
            z_min: 0.0,
            z_max: 3.0,
        }));
        let grid = Grid::build(&shapes, [-110.0, -70.0, 110.0, 70.0], 2.0, 0.0);
        for k in 0..20000 {
            let o = [
                rng.random_range(-105.0..105.0),
                rng.random_range(-65.0..65.0),
                1.0,
            ];
            let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let d = match k % 50 {
                0 => [1.0, 0.0, 0.0],
                1 => [0.0, -1.0, 0.0],
                _ => [a.cos(), a.sin(), 0.0],
            };
            let brute = shapes
                .iter()
                .enumerate()
                .filter_map(|(i, s)| s.ray(o, d, 300.0).map(|t| (t, i as u32)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            assert_eq!(
                grid.cast(&shapes, o, d, 300.0),
                brute,
                "ray {k}: {o:?} {d:?}"
            );
        }
    }
}
