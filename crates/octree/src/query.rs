//! Read-only queries: point look-ups, ray casting, bounding-box leaves,
//! ego-centred dense windows and 2-D projections.

use rayon::prelude::*;

use crate::key::{OcTreeKey, TREE_DEPTH, TREE_MAX_VAL};
use crate::ray::{axis_step, normalized};
use crate::sensor::probability;
use crate::tree::{corner_to_centre_key, NodeInfo, Octree, LEAF};
use crate::OctreeError;

/// Leaves returned by [`Octree::leaves_in_bbx`], as parallel arrays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BoxLeaves {
    /// Centre of each leaf (metres).
    pub centers: Vec<[f32; 3]>,
    /// Edge length of each leaf (metres; coarser for pruned leaves).
    pub sizes: Vec<f32>,
    /// Log-odds of each leaf.
    pub log_odds: Vec<f32>,
}

/// 2-D occupancy grid made by [`Octree::projection_2d`].
#[derive(Clone, Debug, PartialEq)]
pub struct Projection2d {
    /// World x of the grid's minimum corner (metres).
    pub x0: f64,
    /// World y of the grid's minimum corner (metres).
    pub y0: f64,
    /// Cell edge length (the tree resolution).
    pub resolution: f64,
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
    /// Row-major `[y][x]`: 1 occupied, 0 free, -1 unknown.
    pub cells: Vec<i8>,
}

/// Largest grid [`Octree::projection_2d`] and [`Octree::dense_window`] will allocate.
pub const MAX_GRID_CELLS: usize = 1 << 28;

/// Most point look-ups one [`Octree::dense_window`] call may make: output cells × sub-grid
/// samples per cell × height samples. It bounds the call's time (a few seconds at most) the way
/// [`MAX_GRID_CELLS`] bounds its memory; the default 64 × 64 window at 0.25 m over a 2 m band
/// of a 0.1 m tree makes about 7·10⁵.
pub const MAX_WINDOW_SAMPLES: u64 = 1 << 27;

impl Octree {
    fn key_checked(&self, p: [f32; 3]) -> Option<OcTreeKey> {
        if !p.iter().all(|c| c.is_finite()) {
            return None;
        }
        self.coder.point_to_key(p)
    }

    /// OctoMap `search(point, depth)` (depth 0 or 16 = finest): the node
    /// containing `point`, possibly a pruned coarser leaf; `None` if unknown
    /// or outside the tree.
    pub fn search(&self, point: [f32; 3], depth: u32) -> Option<NodeInfo> {
        if depth > TREE_DEPTH {
            return None;
        }
        self.search_key(self.key_checked(point)?, depth)
    }

    /// Log-odds at `point` at full resolution, `None` if unknown.
    pub fn log_odds_at(&self, point: [f32; 3]) -> Option<f32> {
        self.search(point, TREE_DEPTH).map(|n| n.log_odds)
    }

    /// Occupancy probability at `point` (finest level), `None` if unknown.
    pub fn occupancy_at(&self, point: [f32; 3]) -> Option<f32> {
        self.search(point, TREE_DEPTH)
            .map(|n| probability(n.log_odds as f64) as f32)
    }

    /// Occupancy probability of the node at `depth` (1..=16) containing
    /// `point`: a coarser map whose inner values are the max of children.
    pub fn occupancy_at_depth(
        &self,
        point: [f32; 3],
        depth: u32,
    ) -> Result<Option<f32>, OctreeError> {
        if !(1..=TREE_DEPTH).contains(&depth) {
            return Err(OctreeError::InvalidArgument(format!(
                "depth {depth} not in 1..=16"
            )));
        }
        Ok(self
            .search(point, depth)
            .map(|n| probability(n.log_odds as f64) as f32))
    }

    /// Batched [`Octree::occupancy_at_depth`]; unknown or out-of-tree points
    /// give NaN. Runs on the tree's thread pool for large batches.
    pub fn occupancy_batch(
        &self,
        points: &[[f32; 3]],
        depth: u32,
    ) -> Result<Vec<f32>, OctreeError> {
        if !(1..=TREE_DEPTH).contains(&depth) {
            return Err(OctreeError::InvalidArgument(format!(
                "depth {depth} not in 1..=16"
            )));
        }
        let f = |p: &[f32; 3]| {
            self.search(*p, depth)
                .map_or(f32::NAN, |n| probability(n.log_odds as f64) as f32)
        };
        Ok(match &self.pool {
            Some(pool) if points.len() > 4096 => {
                pool.install(|| points.par_iter().map(f).collect())
            }
            _ => points.iter().map(f).collect(),
        })
    }

    /// Batched log-odds at full resolution (NaN where unknown).
    pub fn log_odds_batch(&self, points: &[[f32; 3]]) -> Vec<f32> {
        let f = |p: &[f32; 3]| self.log_odds_at(*p).unwrap_or(f32::NAN);
        match &self.pool {
            Some(pool) if points.len() > 4096 => {
                pool.install(|| points.par_iter().map(f).collect())
            }
            _ => points.iter().map(f).collect(),
        }
    }

    /// OctoMap `castRay`: walk from `origin` along `direction` and return the
    /// centre of the first occupied cell. `Ok(None)` when the ray leaves
    /// `max_range` (if > 0), hits unknown space (unless `ignore_unknown`) or
    /// the tree bounds. Errors on a non-finite/zero direction or bad origin.
    pub fn cast_ray(
        &self,
        origin: [f32; 3],
        direction: [f32; 3],
        max_range: f64,
        ignore_unknown: bool,
    ) -> Result<Option<[f32; 3]>, OctreeError> {
        if !direction.iter().all(|c| c.is_finite()) || max_range.is_nan() {
            return Err(OctreeError::InvalidArgument(
                "non-finite direction or max_range".into(),
            ));
        }
        if !origin.iter().all(|c| c.is_finite()) {
            return Err(OctreeError::InvalidOrigin("non-finite coordinate"));
        }
        let mut key = self
            .coder
            .point_to_key(origin)
            .ok_or(OctreeError::InvalidOrigin("outside the key range"))?;
        let occ = |k: OcTreeKey| {
            self.search_index(k, TREE_DEPTH)
                .map(|(n, _)| self.model.is_occupied(self.nodes[n].val))
        };
        match occ(key) {
            Some(true) => return Ok(Some(self.coder.key_to_point(key))),
            Some(false) => {}
            None if !ignore_unknown => return Ok(None),
            None => {}
        }
        let dir = normalized(direction);
        let res = self.coder.resolution;
        let mut step = [0i32; 3];
        let mut t_max = [f64::MAX; 3];
        let mut t_delta = [f64::MAX; 3];
        for i in 0..3 {
            step[i] = axis_step(dir[i]);
            if step[i] != 0 {
                let border = self.coder.key_to_coord(key.0[i]) + step[i] as f64 * res * 0.5;
                t_max[i] = (border - origin[i] as f64) / dir[i] as f64;
                t_delta[i] = res / (dir[i].abs() as f64);
            }
        }
        if step == [0; 3] {
            return Err(OctreeError::InvalidArgument("ray direction is zero".into()));
        }
        let range_set = max_range > 0.0;
        let max_sq = max_range * max_range;
        loop {
            let dim = if t_max[0] < t_max[1] {
                if t_max[0] < t_max[2] {
                    0
                } else {
                    2
                }
            } else if t_max[1] < t_max[2] {
                1
            } else {
                2
            };
            if (step[dim] < 0 && key.0[dim] == 0) || (step[dim] > 0 && key.0[dim] == u16::MAX) {
                return Ok(None);
            }
            key.0[dim] = key.0[dim].wrapping_add_signed(step[dim] as i16);
            t_max[dim] += t_delta[dim];
            let end = self.coder.key_to_point(key);
            if range_set {
                let mut d2 = 0.0f64;
                for j in 0..3 {
                    let d = end[j] - origin[j];
                    d2 += (d * d) as f64;
                }
                if d2 > max_sq {
                    return Ok(None);
                }
            }
            match occ(key) {
                Some(true) => return Ok(Some(end)),
                Some(false) => {}
                None if !ignore_unknown => return Ok(None),
                None => {}
            }
        }
    }

    pub(crate) fn bbx_keys(
        &self,
        min: [f32; 3],
        max: [f32; 3],
    ) -> Result<([u16; 3], [u16; 3]), OctreeError> {
        let mut lo = [0u16; 3];
        let mut hi = [0u16; 3];
        for i in 0..3 {
            if min[i].is_nan() || max[i].is_nan() || min[i] > max[i] {
                return Err(OctreeError::InvalidArgument(
                    "bounding box must be ordered and not NaN".into(),
                ));
            }
            let k = |c: f32| {
                let s = (self.coder.factor * c as f64).floor() + TREE_MAX_VAL as f64;
                s.clamp(0.0, 65535.0) as u16
            };
            lo[i] = k(min[i]);
            hi[i] = k(max[i]);
        }
        Ok((lo, hi))
    }

    /// Visit leaves overlapping the key box `[lo, hi]` (inclusive): `(corner key, depth, log-odds)`.
    fn visit_box<F: FnMut(OcTreeKey, u32, f32)>(&self, lo: [u16; 3], hi: [u16; 3], f: &mut F) {
        if !self.has_root() {
            return;
        }
        let mut stack = vec![(0usize, 0u32, OcTreeKey([0; 3]))];
        while let Some((n, d, k)) = stack.pop() {
            let node = self.nodes[n];
            let span = if d >= TREE_DEPTH {
                1u32
            } else {
                1u32 << (TREE_DEPTH - d)
            };
            let overlaps = (0..3).all(|a| {
                (k.0[a] as u32) <= hi[a] as u32 && (k.0[a] as u32 + span - 1) >= lo[a] as u32
            });
            if !overlaps {
                continue;
            }
            if node.child == LEAF || d >= TREE_DEPTH {
                f(k, d, node.val);
                continue;
            }
            let half = (span / 2) as u16;
            let kids: Vec<(usize, usize)> = self.kids(n).collect();
            for &(c, slot) in kids.iter().rev() {
                let mut ck = k;
                for (a, kk) in ck.0.iter_mut().enumerate() {
                    if (c >> a) & 1 == 1 {
                        *kk += half;
                    }
                }
                stack.push((slot, d + 1, ck));
            }
        }
    }

    /// All leaves intersecting the axis-aligned box `[min, max]` (metres), in
    /// depth-first order, like OctoMap's `leaf_bbx_iterator`.
    pub fn leaves_in_bbx(&self, min: [f32; 3], max: [f32; 3]) -> Result<BoxLeaves, OctreeError> {
        let (lo, hi) = self.bbx_keys(min, max)?;
        let mut out = BoxLeaves::default();
        self.visit_box(lo, hi, &mut |k, d, v| {
            out.centers
                .push(self.coder.key_to_point_depth(corner_to_centre_key(k, d), d));
            out.sizes.push(self.coder.node_size(d) as f32);
            out.log_odds.push(v);
        });
        Ok(out)
    }

    /// Every leaf of the tree: `(centre key, depth, log-odds)` in depth-first order.
    pub fn leaves(&self) -> Vec<(OcTreeKey, u32, f32)> {
        let mut v = Vec::new();
        self.visit_box([0; 3], [u16::MAX; 3], &mut |k, d, l| {
            v.push((corner_to_centre_key(k, d), d, l))
        });
        v
    }

    /// Scale log-odds into [-1, 1]: `l / clamp_max` for `l > 0`,
    /// `l / |clamp_min|` for `l < 0`, clamped to the interval.
    pub fn scaled_log_odds(&self, l: f32) -> f32 {
        if l > 0.0 {
            (l / self.model.clamp_max.abs()).min(1.0)
        } else if l < 0.0 {
            (l / self.model.clamp_min.abs()).max(-1.0)
        } else {
            0.0
        }
    }

    /// Log-odds of the nodes containing `(kx, ky, zkeys[i])` for ascending `zkeys` (`None`
    /// where unknown), found in one descent shared by the whole column: the samples split by
    /// their z bit at each level, so a column costs about one path plus its samples instead of
    /// one path per sample. Same answers as [`Octree::search_key`] at full depth.
    fn column(&self, kx: u16, ky: u16, zkeys: &[u16], out: &mut [Option<f32>]) {
        out.iter_mut().for_each(|o| *o = None);
        if self.has_root() && !zkeys.is_empty() {
            self.column_rec(0, 0, kx, ky, zkeys, out);
        }
    }

    fn column_rec(
        &self,
        n: usize,
        d: u32,
        kx: u16,
        ky: u16,
        zkeys: &[u16],
        out: &mut [Option<f32>],
    ) {
        if d == TREE_DEPTH || self.nodes[n].child == LEAF {
            let v = self.nodes[n].val;
            out.iter_mut().for_each(|o| *o = Some(v));
            return;
        }
        let level = TREE_DEPTH - 1 - d;
        let xy = ((kx >> level) & 1) as usize | ((((ky >> level) & 1) as usize) << 1);
        let split = zkeys.partition_point(|z| (z >> level) & 1 == 0);
        let (low, high) = zkeys.split_at(split);
        let (out_low, out_high) = out.split_at_mut(split);
        for (zs, os, z_bit) in [(low, out_low, 0), (high, out_high, 4)] {
            if zs.is_empty() {
                continue;
            }
            if let Some(child) = self.child_slot(n, xy | z_bit) {
                self.column_rec(child, d + 1, kx, ky, zs, os);
            }
        }
    }

    /// Ego-centred dense window rotated by `yaw` (radians, about +z).
    ///
    /// `shape` is `[rows, cols]` (2-D: max over the whole `z_range` band) or
    /// `[rows, cols, slices]` (3-D: `slices` equal height slices of the band).
    /// Cell `(r, c)` has local coordinates `x = (rows/2 - r - 0.5) * cell`
    /// (row 0 is the front) and `y = (cols/2 - c - 0.5) * cell` (column 0 is
    /// the left), rotated by `yaw` and shifted by `center_xy`. Heights are
    /// sampled at the tree resolution, and so is the cell's area when `cell`
    /// is wider than a voxel (a sub-grid of `ceil(cell / resolution)²` points). Values are
    /// [`Octree::scaled_log_odds`] of the max known log-odds over the samples;
    /// a cell with no known sample is exactly 0. Output is row-major in
    /// `shape` order.
    pub fn dense_window(
        &self,
        center_xy: [f32; 2],
        yaw: f32,
        shape: &[usize],
        cell: f32,
        z_range: (f32, f32),
    ) -> Result<Vec<f32>, OctreeError> {
        let (rows, cols, slices) = match *shape {
            [r, c] => (r, c, 0),
            [r, c, s] if s > 0 => (r, c, s),
            _ => {
                return Err(OctreeError::InvalidArgument(
                    "shape must be [rows, cols] or [rows, cols, slices>0]".into(),
                ))
            }
        };
        let (z0, z1) = z_range;
        let finite = center_xy.iter().all(|v| v.is_finite())
            && yaw.is_finite()
            && z0.is_finite()
            && z1.is_finite();
        if !(finite && cell.is_finite() && cell > 0.0) || z1 < z0 {
            return Err(OctreeError::InvalidArgument(
                "non-finite window parameters, cell <= 0 or z_range reversed".into(),
            ));
        }
        let per = slices.max(1);
        let total = rows
            .checked_mul(cols)
            .and_then(|v| v.checked_mul(per))
            .ok_or(OctreeError::CapacityExceeded)?;
        if total > MAX_GRID_CELLS {
            return Err(OctreeError::CapacityExceeded);
        }
        let res = self.coder.resolution as f32;
        // Count the work in f64 before anything is allocated: a huge height band or a cell far
        // wider than the tree's voxels would otherwise ask for more samples than memory holds.
        let (band_samples, slice_samples) = if slices == 0 {
            let n = ((z1 as f64 - z0 as f64) / res as f64).ceil().max(1.0);
            (n, n)
        } else {
            let m = ((z1 as f64 - z0 as f64) / slices as f64 / res as f64)
                .ceil()
                .max(1.0);
            (m * slices as f64, m)
        };
        let sub = (cell as f64 / res as f64).ceil().max(1.0);
        let work = total as f64 * sub * sub * band_samples;
        if slice_samples > MAX_WINDOW_SAMPLES as f64 || work > MAX_WINDOW_SAMPLES as f64 {
            return Err(OctreeError::InvalidArgument(format!(
                "the window needs {work:.3e} point look-ups ({total} cells, {sub:.0}² samples \
                 per cell for `cell` {cell} m, {band_samples:.0} height samples for `z_range` \
                 {z0}..{z1} m at resolution {res} m), more than the limit of \
                 {MAX_WINDOW_SAMPLES}; narrow `z_range`, `cell` or `shape`"
            )));
        }
        // height samples of each output slice
        let band: Vec<Vec<f32>> = if slices == 0 {
            let n = (((z1 - z0) / res).ceil() as usize).max(1);
            vec![(0..n)
                .map(|k| z0 + (k as f32 + 0.5) * (z1 - z0) / n as f32)
                .collect()]
        } else {
            let dz = (z1 - z0) / slices as f32;
            let m = ((dz / res).ceil() as usize).max(1);
            (0..slices)
                .map(|s| {
                    (0..m)
                        .map(|j| z0 + s as f32 * dz + (j as f32 + 0.5) * dz / m as f32)
                        .collect()
                })
                .collect()
        };
        // A cell wider than the tree's voxels is sampled on a sub-grid at the tree resolution,
        // so thin obstacles and free rays inside it are not missed.
        let m = ((cell / res).ceil() as usize).max(1);
        let offsets: Vec<f32> = (0..m)
            .map(|i| ((i as f32 + 0.5) / m as f32 - 0.5) * cell)
            .collect();
        // Every height sample of every slice as a z key (ascending, as the band is), so that
        // one descent per (x, y) column serves all of them.
        let mut zkeys = Vec::new();
        let mut zslice = Vec::new();
        for (slice, zs) in band.iter().enumerate() {
            for &z in zs {
                if let Some(k) = self.coder.coord_to_key_checked(z as f64) {
                    zkeys.push(k);
                    zslice.push(slice);
                }
            }
        }
        let (sy, cy) = yaw.sin_cos();
        let row = |r: usize| -> Vec<f32> {
            let mut out = Vec::with_capacity(cols * per);
            let lx = (rows as f32 / 2.0 - r as f32 - 0.5) * cell;
            let mut best = vec![None::<f32>; band.len()];
            let mut found = vec![None::<f32>; zkeys.len()];
            for c in 0..cols {
                let ly = (cols as f32 / 2.0 - c as f32 - 0.5) * cell;
                best.iter_mut().for_each(|b| *b = None);
                for &ox in &offsets {
                    for &oy in &offsets {
                        let (px, py) = (lx + ox, ly + oy);
                        let x = center_xy[0] + cy * px - sy * py;
                        let y = center_xy[1] + sy * px + cy * py;
                        let (Some(kx), Some(ky)) = (
                            self.coder.coord_to_key_checked(x as f64),
                            self.coder.coord_to_key_checked(y as f64),
                        ) else {
                            continue;
                        };
                        self.column(kx, ky, &zkeys, &mut found);
                        for (&slice, l) in zslice.iter().zip(&found) {
                            if let Some(l) = *l {
                                let b = &mut best[slice];
                                *b = Some(b.map_or(l, |v: f32| v.max(l)));
                            }
                        }
                    }
                }
                out.extend(
                    best.iter()
                        .map(|b| b.map_or(0.0, |l| self.scaled_log_odds(l))),
                );
            }
            out
        };
        let parts: Vec<Vec<f32>> = match &self.pool {
            Some(pool) if rows > 1 => pool.install(|| (0..rows).into_par_iter().map(row).collect()),
            _ => (0..rows).map(row).collect(),
        };
        Ok(parts.concat())
    }

    /// Project the leaves overlapping the height band `[z_min, z_max]` onto
    /// an x/y grid at the tree resolution covering their extent: a cell is
    /// occupied (1) if any overlapping leaf is occupied, free (0) if only
    /// free leaves overlap it, unknown (-1) otherwise.
    pub fn projection_2d(&self, z_min: f32, z_max: f32) -> Result<Projection2d, OctreeError> {
        let (lo, hi) = self.bbx_keys([-f32::MAX, -f32::MAX, z_min], [f32::MAX, f32::MAX, z_max])?;
        let mut leaves = Vec::new();
        self.visit_box(lo, hi, &mut |k, d, v| leaves.push((k, d, v)));
        let res = self.coder.resolution;
        if leaves.is_empty() {
            return Ok(Projection2d {
                x0: 0.0,
                y0: 0.0,
                resolution: res,
                width: 0,
                height: 0,
                cells: Vec::new(),
            });
        }
        let mut kmin = [u32::MAX; 2];
        let mut kmax = [0u32; 2];
        for &(k, d, _) in &leaves {
            let span = 1u32 << (TREE_DEPTH - d);
            for a in 0..2 {
                kmin[a] = kmin[a].min(k.0[a] as u32);
                kmax[a] = kmax[a].max(k.0[a] as u32 + span - 1);
            }
        }
        let width = (kmax[0] - kmin[0] + 1) as usize;
        let height = (kmax[1] - kmin[1] + 1) as usize;
        if width.checked_mul(height).is_none_or(|n| n > MAX_GRID_CELLS) {
            return Err(OctreeError::CapacityExceeded);
        }
        let mut cells = vec![-1i8; width * height];
        for pass_occ in [false, true] {
            for &(k, d, v) in &leaves {
                let occ = self.model.is_occupied(v);
                if occ != pass_occ {
                    continue;
                }
                let span = 1u32 << (TREE_DEPTH - d);
                let x0 = k.0[0] as u32 - kmin[0];
                let y0 = k.0[1] as u32 - kmin[1];
                for y in y0..y0 + span {
                    let rowb = y as usize * width;
                    for x in x0..x0 + span {
                        let c = &mut cells[rowb + x as usize];
                        if occ {
                            *c = 1;
                        } else if *c < 0 {
                            *c = 0;
                        }
                    }
                }
            }
        }
        let x0 = (kmin[0] as i64 - TREE_MAX_VAL as i64) as f64 * res;
        let y0 = (kmin[1] as i64 - TREE_MAX_VAL as i64) as f64 * res;
        Ok(Projection2d {
            x0,
            y0,
            resolution: res,
            width,
            height,
            cells,
        })
    }
}
