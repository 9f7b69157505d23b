//! Queries built on the pose check: a whole path, and the nearest free pose.

use std::f64::consts::PI;

use super::{angle_diff, CollisionChecker};

impl CollisionChecker {
    /// Whether every pose of `poses` (`[x, y, θ]`) is free and the straight interpolation
    /// between neighbours, sampled every `step` metres and every 2° of heading, is free too.
    ///
    /// Returns the index of the first pose whose lead-in collides, or `None` when free.
    pub fn check_path(&self, poses: &[[f64; 3]], step: f64) -> Option<usize> {
        let step = if step.is_finite() && step > 0.0 {
            step
        } else {
            0.25 * self.grid.geometry().resolution
        };
        let ang_step = 2.0f64.to_radians();
        for (i, p) in poses.iter().enumerate() {
            if self.collides(p[0], p[1], p[2]) {
                return Some(i);
            }
            if i == 0 {
                continue;
            }
            let q = poses[i - 1];
            let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
            let dth = angle_diff(p[2], q[2]);
            let n = ((d / step).ceil() as usize).max((dth.abs() / ang_step).ceil() as usize);
            for k in 1..n {
                let t = k as f64 / n as f64;
                if self.collides(
                    q[0] + t * (p[0] - q[0]),
                    q[1] + t * (p[1] - q[1]),
                    q[2] + t * dth,
                ) {
                    return Some(i);
                }
            }
        }
        None
    }

    /// The nearest free pose to `(x, y)` with heading `theta` or, failing that, any of 16
    /// headings, searching the lattice of points `(x, y) + (dc, dr)·resolution` by increasing
    /// distance (ties by `dr`, then `dc`) up to `max_distance` metres.
    ///
    /// The lattice is visited ring by ring and only where the answer can change: with the
    /// outside occupied, only where the footprint's centre can lie on the grid; otherwise only
    /// out to where the footprint leaves the grid (every pose beyond is free). The work is
    /// therefore bounded by the grid and the footprint, whatever `max_distance` is.
    pub fn nearest_free_pose(
        &self,
        x: f64,
        y: f64,
        theta: f64,
        max_distance: f64,
    ) -> Option<[f64; 3]> {
        if self.check_pose(x, y, theta) {
            return Some([x, y, theta]);
        }
        if !(x.is_finite() && y.is_finite() && theta.is_finite() && max_distance >= 0.0) {
            return None;
        }
        let g = self.grid.geometry();
        let res = g.resolution;
        let cfg = self.table.config;
        let [gx0, gy0] = g.origin;
        let (gx1, gy1) = (gx0 + g.cols as f64 * res, gy0 + g.rows as f64 * res);
        // lattice offsets, clamped far inside i64 so that squares fit an i128
        let cells = |v: f64| v.clamp(-1e15, 1e15);
        let reach = cells((max_distance / res).floor()) as i64;
        let span = |lo: f64, hi: f64, at: f64| {
            (
                cells(((lo - at) / res).ceil()) as i64,
                cells(((hi - at) / res).floor()) as i64,
            )
        };
        let (clip, k_lo, k_hi) = if cfg.outside_is_occupied {
            // a free pose has its rectangle's centre on the grid
            let m = cfg.footprint.center_offset[0].hypot(cfg.footprint.center_offset[1]) + res;
            let (c0, c1) = span(gx0 - m, gx1 + m, x);
            let (r0, r1) = span(gy0 - m, gy1 + m, y);
            let near = 0.max(c0).max(-c1).max(r0).max(-r1);
            let far = c0.abs().max(c1.abs()).max(r0.abs()).max(r1.abs());
            (Some([r0, r1, c0, c1]), near, far)
        } else {
            // Past `m` the footprint misses the grid, so the first ring wholly past it is free
            // and no point farther than √2 times that ring can come before it.
            let m = cfg.circumscribed_radius_about_rotation_centre() + 2.0 * res;
            let (c0, c1) = span(gx0 - m, gx1 + m, x);
            let (r0, r1) = span(gy0 - m, gy1 + m, y);
            let far = c0.abs().max(c1.abs()).max(r0.abs()).max(r1.abs());
            (
                None,
                0,
                (far as f64 * std::f64::consts::SQRT_2).ceil() as i64 + 1,
            )
        };
        let k_hi = k_hi.min(reach);
        let inside = |dr: i64, dc: i64| {
            clip.is_none_or(|[r0, r1, c0, c1]| (r0..=r1).contains(&dr) && (c0..=c1).contains(&dc))
        };
        let try_cell = |dr: i64, dc: i64| -> Option<[f64; 3]> {
            let (px, py) = (x + dc as f64 * res, y + dr as f64 * res);
            (0..16)
                .map(|k| theta + PI * (k as f64 / 8.0))
                .find(|&th| self.check_pose(px, py, th))
                .map(|th| [px, py, th])
        };
        // Points of ring k (Chebyshev distance k) have d² >= k², so everything queued below k²
        // comes before the ring: pop it first.
        let mut queue = std::collections::BinaryHeap::new();
        for k in k_lo..=k_hi.saturating_add(1) {
            let bound = i128::from(k) * i128::from(k);
            while let Some(&std::cmp::Reverse((d2, dr, dc))) = queue.peek() {
                if k <= k_hi && d2 >= bound {
                    break;
                }
                queue.pop();
                if let Some(p) = try_cell(dr, dc) {
                    return Some(p);
                }
            }
            if k > k_hi {
                break;
            }
            let mut push = |dr: i64, dc: i64| {
                let d2 = i128::from(dr) * i128::from(dr) + i128::from(dc) * i128::from(dc);
                if inside(dr, dc) && (d2 as f64).sqrt() * res <= max_distance {
                    queue.push(std::cmp::Reverse((d2, dr, dc)));
                }
            };
            if k == 0 {
                push(0, 0);
                continue;
            }
            let [r0, r1, c0, c1] = clip.unwrap_or([i64::MIN, i64::MAX, i64::MIN, i64::MAX]);
            for dr in [-k, k] {
                if (r0..=r1).contains(&dr) {
                    (c0.max(-k)..=c1.min(k)).for_each(|dc| push(dr, dc));
                }
            }
            for dc in [-k, k] {
                if (c0..=c1).contains(&dc) {
                    (r0.max(1 - k)..=r1.min(k - 1)).for_each(|dr| push(dr, dc));
                }
            }
        }
        None
    }
}
