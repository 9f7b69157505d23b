//! Scan insertion: validation, parallel ray tracing into sparse bitmaps
//! ("bricks" of 8x8x8 leaves), and one ordered depth-first tree update.
//!
//! Why this equals OctoMap's sequential `insertPointCloud`: OctoMap updates
//! every key of the de-duplicated free set once (miss) and every key of the
//! occupied set once (hit), the sets being disjoint. The early abort of
//! `updateNode` only depends on the value the key had *before* the batch
//! (updates of other keys, expansion and pruning never change the value or
//! known-ness at a key), so the set of effective updates is order-free. The
//! final state of a node is fixed by the last update passing through it, at
//! which point its children are final; so evaluating prune-or-max bottom-up
//! once per touched node gives the same tree. Pruned leaves are expanded
//! exactly when at least one effective update lies below them.
//!
//! Speed: each beam is traced with the fused walk `ray::mark_beam`
//! (OctoMap's DDA with identical arithmetic, marking the current brick's
//! bitmap directly and following neighbour links between bricks). The
//! tree pass splits sorted brick slices down to depth 13; below that each
//! brick is applied with bit masks (`Octree::update_brick`), and a subtree
//! that does not exist yet is written directly in its final, pruned form
//! (every leaf in it gets `apply(0, hit|miss)`, so prune-or-max only
//! depends on which leaves are present and of which kind).

use rayon::prelude::*;

use crate::brick::{finish_bricks, merge_parts, Brick, BrickMap, Part};
use crate::key::{KeyCoder, OcTreeKey};
use crate::ray::{clipped_end, for_each_ray_key, mark_beam, norm_f32, sub, Start};
use crate::tree::Octree;
use crate::OctreeError;

/// Summary of one insertion.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct InsertStats {
    /// Number of input points.
    pub points: usize,
    /// Number of beams traced (after `discretize` de-duplication).
    pub rays: usize,
    /// Distinct cells updated as free (misses).
    pub free_cells: usize,
    /// Distinct cells updated as occupied (hits).
    pub occupied_cells: usize,
    /// Tree size after the insertion.
    pub num_nodes: usize,
}

/// A validated beam: origin -> `end`, with the end cell occupied if `hit`.
#[derive(Clone, Copy, Default)]
pub(crate) struct Beam {
    pub end: [f32; 3],
    pub key: OcTreeKey,
    pub hit: bool,
}

fn check_origin(coder: &KeyCoder, origin: [f32; 3]) -> Result<OcTreeKey, OctreeError> {
    if !origin.iter().all(|c| c.is_finite()) {
        return Err(OctreeError::InvalidOrigin("non-finite coordinate"));
    }
    coder.point_to_key(origin).ok_or(OctreeError::InvalidOrigin(
        "outside the key range of the tree",
    ))
}

/// `computeUpdate`'s per-point decision: full beam + hit, or clipped beam.
#[inline]
fn beam_for(
    coder: &KeyCoder,
    origin: [f32; 3],
    p: [f32; 3],
    max_range: f64,
) -> Result<Beam, &'static str> {
    if !p.iter().all(|c| c.is_finite()) {
        return Err("non-finite coordinate");
    }
    if max_range < 0.0 || norm_f32(sub(p, origin)) <= max_range {
        let key = coder
            .point_to_key(p)
            .ok_or("outside the key range of the tree")?;
        Ok(Beam {
            end: p,
            key,
            hit: true,
        })
    } else {
        let end = clipped_end(origin, p, max_range);
        let key = coder
            .point_to_key(end)
            .ok_or("beam clipped at max_range ends outside the key range")?;
        Ok(Beam {
            end,
            key,
            hit: false,
        })
    }
}

impl Octree {
    /// OctoMap `insertPointCloud(scan, origin, maxrange, lazy_eval, discretize)`.
    ///
    /// `max_range < 0` means unlimited. All points are validated first: on
    /// error (non-finite or out-of-range point or origin) the tree is
    /// unchanged and the error names the first bad point. The resulting tree
    /// is identical to OctoMap's for every thread count.
    pub fn insert_point_cloud(
        &mut self,
        points: &[[f32; 3]],
        origin: [f32; 3],
        max_range: f64,
        discretize: bool,
        lazy: bool,
    ) -> Result<InsertStats, OctreeError> {
        if max_range.is_nan() {
            return Err(OctreeError::InvalidArgument("max_range is NaN".into()));
        }
        let coder = self.coder;
        let ko = check_origin(&coder, origin)?;
        let (bricks, rays) = if discretize {
            let beams = self.discrete_beams(points, origin, max_range)?;
            (self.trace(&beams, |_, b| Ok(*b), origin, ko)?, beams.len())
        } else {
            // each point's beam is made where it is traced (no list of beams)
            let beam = |index, p: &[f32; 3]| {
                beam_for(&coder, origin, *p, max_range)
                    .map_err(|reason| OctreeError::InvalidPoint { index, reason })
            };
            (self.trace(points, beam, origin, ko)?, points.len())
        };
        let mut stats = InsertStats {
            points: points.len(),
            rays,
            ..Default::default()
        };
        for b in &bricks {
            for w in 0..8 {
                stats.occupied_cells += b.occ[w].count_ones() as usize;
                stats.free_cells += b.free[w].count_ones() as usize;
            }
        }
        if let Some(a) = self.decay_per_insert {
            self.decay_occupied(a)?;
        }
        self.apply_bricks(&bricks, lazy)?;
        stats.num_nodes = self.num_nodes;
        Ok(stats)
    }

    /// `computeDiscreteUpdate`'s beams: one per distinct endpoint cell, to
    /// its centre, in Morton order of the cells.
    fn discrete_beams(
        &self,
        points: &[[f32; 3]],
        origin: [f32; 3],
        max_range: f64,
    ) -> Result<Vec<Beam>, OctreeError> {
        let coder = self.coder;
        // computeDiscreteUpdate: unique endpoint keys, replaced by cell centres
        let mut keys = Vec::with_capacity(points.len());
        for (index, p) in points.iter().enumerate() {
            if !p.iter().all(|c| c.is_finite()) {
                return Err(OctreeError::InvalidPoint {
                    index,
                    reason: "non-finite coordinate",
                });
            }
            let k = coder.point_to_key(*p).ok_or(OctreeError::InvalidPoint {
                index,
                reason: "outside the key range of the tree",
            })?;
            keys.push((k.morton(), index));
        }
        keys.sort_unstable();
        keys.dedup_by_key(|e| e.0);
        let mut beams = Vec::with_capacity(keys.len());
        let mut first_err: Option<(usize, &'static str)> = None;
        for (m, index) in keys {
            let c = coder.key_to_point(OcTreeKey::from_morton(m));
            match beam_for(&coder, origin, c, max_range) {
                Ok(b) => beams.push(b),
                Err(reason) => {
                    if first_err.is_none_or(|(i, _)| index < i) {
                        first_err = Some((index, reason));
                    }
                }
            }
        }
        match first_err {
            Some((index, reason)) => Err(OctreeError::InvalidPoint { index, reason }),
            None => Ok(beams),
        }
    }

    /// Trace the beams of `items` (`beam` makes item `i`'s beam or the error
    /// naming it), on the pool's threads in chunks; the error of the first
    /// failing item in order, if any (the tree is not touched here).
    fn trace<T: Sync>(
        &self,
        items: &[T],
        beam: impl Fn(usize, &T) -> Result<Beam, OctreeError> + Sync,
        origin: [f32; 3],
        ko: OcTreeKey,
    ) -> Result<Vec<Brick>, OctreeError> {
        let coder = self.coder;
        let start = Start::new(&coder, origin, ko);
        let run = |base: usize, chunk: &[T]| -> Result<Part, OctreeError> {
            let mut map = BrickMap::new(1024.max(chunk.len() / 4));
            for (i, item) in chunk.iter().enumerate() {
                let b = beam(base + i, item)?;
                mark_beam(&mut map, &coder, &start, b.end, b.key, b.hit);
            }
            Ok(Part::new(map.bricks))
        };
        let parts: Vec<Result<Part, OctreeError>> = match &self.pool {
            Some(pool) if items.len() >= 256 => {
                let chunk = items.len().div_ceil(self.threads * 4).max(64);
                pool.install(|| {
                    items
                        .par_chunks(chunk)
                        .enumerate()
                        .map(|(c, part)| run(c * chunk, part))
                        .collect()
                })
            }
            _ => vec![run(0, items)],
        };
        // chunks are in order and each stops at its first error
        Ok(merge_parts(parts.into_iter().collect::<Result<_, _>>()?))
    }

    /// OctoMap `insertRay(origin, end, maxrange, lazy_eval)`: misses along the
    /// beam and a hit at `end` (only a clipped miss beam if `max_range > 0`
    /// and the beam is longer). Equivalent to OctoMap's per-key updates.
    pub fn insert_ray(
        &mut self,
        origin: [f32; 3],
        end: [f32; 3],
        max_range: f64,
        lazy: bool,
    ) -> Result<(), OctreeError> {
        let coder = self.coder;
        let ko = check_origin(&coder, origin)?;
        if !end.iter().all(|c| c.is_finite()) || max_range.is_nan() {
            return Err(OctreeError::InvalidPoint {
                index: 0,
                reason: "non-finite coordinate",
            });
        }
        let mr = if max_range > 0.0 { max_range } else { -1.0 };
        let beam = beam_for(&coder, origin, end, mr)
            .map_err(|reason| OctreeError::InvalidPoint { index: 0, reason })?;
        let mut map = BrickMap::new(16);
        let start = Start::new(&coder, origin, ko);
        mark_beam(&mut map, &coder, &start, beam.end, beam.key, beam.hit);
        let bricks = finish_bricks(vec![map.bricks]);
        self.apply_bricks(&bricks, lazy)
    }

    /// OctoMap `updateNode(point, occupied, lazy_eval)` for one cell.
    pub fn update_node(
        &mut self,
        point: [f32; 3],
        occupied: bool,
        lazy: bool,
    ) -> Result<(), OctreeError> {
        if !point.iter().all(|c| c.is_finite()) {
            return Err(OctreeError::InvalidPoint {
                index: 0,
                reason: "non-finite coordinate",
            });
        }
        let key = self
            .coder
            .point_to_key(point)
            .ok_or(OctreeError::InvalidPoint {
                index: 0,
                reason: "outside the key range of the tree",
            })?;
        self.update_keys(&[(key, occupied)], lazy)
    }

    /// Apply hit/miss updates to distinct cells as one batch (same result as
    /// OctoMap calling `updateNode` for each, in any order). If a key appears
    /// twice, a hit wins (like `computeUpdate`'s removal of occupied cells).
    pub fn update_keys(
        &mut self,
        updates: &[(OcTreeKey, bool)],
        lazy: bool,
    ) -> Result<(), OctreeError> {
        let mut map = BrickMap::new(updates.len() / 8 + 8);
        for &(k, hit) in updates {
            map.set(k, hit);
        }
        let bricks = finish_bricks(vec![map.bricks]);
        self.apply_bricks(&bricks, lazy)
    }
}

impl Octree {
    /// OctoMap `computeRayKeys(origin, end)`: the free-space keys of a beam
    /// (origin cell first, end cell excluded); `None` if either end is
    /// non-finite or outside the key range.
    pub fn compute_ray_keys(&self, origin: [f32; 3], end: [f32; 3]) -> Option<Vec<OcTreeKey>> {
        if !origin.iter().chain(end.iter()).all(|c| c.is_finite()) {
            return None;
        }
        let ko = self.coder.point_to_key(origin)?;
        let ke = self.coder.point_to_key(end)?;
        let mut v = Vec::new();
        for_each_ray_key(&self.coder, origin, end, ko, ke, |k| v.push(k));
        Some(v)
    }
}

#[cfg(test)]
mod timing {
    use super::*;

    /// The trace alone (the fused walks into one brick map, no tree update) for a raw
    /// little-endian `f32` scan, for measuring changes to the walk:
    /// `TRACE_SCAN=street.bin TRACE_RES=0.1 TRACE_OZ=1.8 cargo test --release -p
    /// octopath-octree --lib trace_timing -- --ignored --nocapture` (origin `(0, 0, OZ)`).
    /// Prints the minimum and median over `TRACE_REPS` runs (31).
    #[test]
    #[ignore = "a timing tool, run by hand"]
    fn trace_timing() {
        let var = |name: &str, default: &str| std::env::var(name).unwrap_or(default.into());
        let Ok(bytes) = std::fs::read(var("TRACE_SCAN", "")) else {
            eprintln!("TRACE_SCAN names no readable scan file");
            return;
        };
        let res: f64 = var("TRACE_RES", "0.1").parse().expect("TRACE_RES");
        let oz: f32 = var("TRACE_OZ", "0").parse().expect("TRACE_OZ");
        let reps: usize = var("TRACE_REPS", "31").parse().expect("TRACE_REPS");
        let f: Vec<f32> = bytes
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        let coder = KeyCoder::new(res);
        let origin = [0.0, 0.0, oz];
        let ko = coder.point_to_key(origin).expect("origin in range");
        let start = Start::new(&coder, origin, ko);
        let beams: Vec<Beam> = f
            .chunks_exact(3)
            .filter_map(|c| beam_for(&coder, origin, [c[0], c[1], c[2]], -1.0).ok())
            .collect();
        let mut times = Vec::new();
        let mut cells = 0;
        for _ in 0..reps.max(1) {
            let t0 = std::time::Instant::now();
            let mut map = BrickMap::new(1024.max(beams.len() / 4));
            for b in &beams {
                mark_beam(&mut map, &coder, &start, b.end, b.key, b.hit);
            }
            times.push(t0.elapsed().as_secs_f64() * 1e3);
            cells = map
                .bricks
                .iter()
                .flat_map(|b| b.free.iter().chain(&b.occ))
                .map(|w| w.count_ones() as usize)
                .sum::<usize>();
        }
        times.sort_by(f64::total_cmp);
        println!(
            "TRACE {} beams: min {:.2} ms, median {:.2} ms, {cells} cells marked",
            beams.len(),
            times[0],
            times[times.len() / 2]
        );
    }
}
