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

/// Uniform grid of cells, each listing the indices of the shapes whose (expanded) bounding
/// rectangle overlaps it.
#[derive(Debug, Clone)]
pub struct Grid {
    origin: [f64; 2],
    cell: f64,
    nx: usize,
    ny: usize,
    offsets: Vec<u32>,
    items: Vec<u32>,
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
        Self {
            origin,
            cell,
            nx,
            ny,
            offsets: counts,
            items,
        }
    }

    /// The shapes listed in the cell holding `p` (empty outside the grid).
    #[inline]
    pub fn items_at(&self, p: [f64; 2]) -> &[u32] {
        let fx = (p[0] - self.origin[0]) / self.cell;
        let fy = (p[1] - self.origin[1]) / self.cell;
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

    /// Nearest hit of the ray `o + t d`, `t < t_max`, among `shapes` (the ones the grid was built
    /// from): `(t, shape index)`.
    pub fn cast(
        &self,
        shapes: &[Shape],
        o: [f64; 3],
        d: [f64; 3],
        t_max: f64,
    ) -> Option<(f64, u32)> {
        let x_max = self.origin[0] + self.nx as f64 * self.cell;
        let y_max = self.origin[1] + self.ny as f64 * self.cell;
        // Clip the horizontal projection to the grid.
        let (mut t0, mut t1) = (0.0_f64, t_max);
        for (oi, di, lo, hi) in [
            (o[0], d[0], self.origin[0], x_max),
            (o[1], d[1], self.origin[1], y_max),
        ] {
            if di.abs() < 1e-15 {
                if oi < lo || oi >= hi {
                    return None;
                }
            } else {
                let (ta, tb) = ((lo - oi) / di, (hi - oi) / di);
                t0 = t0.max(ta.min(tb));
                t1 = t1.min(ta.max(tb));
            }
        }
        if t0 > t1 {
            return None;
        }
        let px = o[0] + t0 * d[0];
        let py = o[1] + t0 * d[1];
        let mut ix = (((px - self.origin[0]) / self.cell).floor().max(0.0) as usize).min(self.nx - 1);
        let mut iy = (((py - self.origin[1]) / self.cell).floor().max(0.0) as usize).min(self.ny - 1);
        let step = |di: f64| if di > 0.0 { 1isize } else { -1isize };
        let (sx, sy) = (step(d[0]), step(d[1]));
        let next_boundary = |i: usize, s: isize, org: f64| {
            org + (i as f64 + if s > 0 { 1.0 } else { 0.0 }) * self.cell
        };
        let (mut tx, dtx) = if d[0].abs() < 1e-15 {
            (f64::INFINITY, f64::INFINITY)
        } else {
            (
                (next_boundary(ix, sx, self.origin[0]) - o[0]) / d[0],
                self.cell / d[0].abs(),
            )
        };
        let (mut ty, dty) = if d[1].abs() < 1e-15 {
            (f64::INFINITY, f64::INFINITY)
        } else {
            (
                (next_boundary(iy, sy, self.origin[1]) - o[1]) / d[1],
                self.cell / d[1].abs(),
            )
        };
        let mut best: Option<(f64, u32)> = None;
        let mut limit = t1;
        loop {
            for &k in self.cell_items(iy * self.nx + ix) {
                if let Some(t) = shapes[k as usize].ray(o, d, limit) {
                    limit = t;
                    best = Some((t, k));
                }
            }
            let cell_exit = tx.min(ty);
            if cell_exit >= limit {
                break;
            }
            if tx < ty {
                tx += dtx;
                if sx > 0 {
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
                if sy > 0 {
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
        best
    }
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
}
