//! The footprint table: per heading bin, the cells a footprint can touch.

use std::f64::consts::TAU;
use std::time::Instant;

use nalgebra::{Isometry2, Vector2};
use parry2d::query;
use parry2d::shape::Cuboid;

use super::CollisionConfig;
use crate::error::{check_positive, PlannerError};

/// Most candidate-cell tests one [`FootprintTable`] may make (heading bins × the square of
/// cells around the footprint): 2²⁴, a few seconds. The Scout at 0.1 m needs about 2.6·10⁴; a
/// 40 m footprint at 0.1 m would be near the limit. Larger footprints relative to the
/// resolution are refused instead of building a table that outgrows memory and time.
pub const MAX_FOOTPRINT_TESTS: u64 = 1 << 24;

/// Footprint data that depends on the footprint and the grid resolution but not on the grid's
/// contents: per heading bin, the cell offsets (relative to the cell holding the rotation
/// centre) that the rectangle can touch. Build once and share between checkers.
#[derive(Debug, Clone)]
pub struct FootprintTable {
    pub(super) config: CollisionConfig,
    pub(super) resolution: f64,
    /// Per heading bin, candidate `(d_row, d_col)` offsets.
    pub(super) offsets: Vec<Vec<(i32, i32)>>,
    /// The same offsets per heading bin as runs of consecutive columns in one row.
    pub(super) spans: Vec<Vec<Span>>,
    /// Largest `|d_row|` or `|d_col|` among the offsets.
    pub(super) reach: i64,
}

/// Candidate cells `(d_row, d_col + k)` for `k < len` (`len ≤ 64`: one word of
/// [`super::bits::BlockedBits`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Span {
    pub(super) d_row: i32,
    pub(super) d_col: i32,
    pub(super) len: u32,
}

/// `offsets` (sorted by row, then column) as runs of consecutive columns.
fn spans(offsets: &[(i32, i32)]) -> Vec<Span> {
    let mut out: Vec<Span> = Vec::new();
    for &(dr, dc) in offsets {
        match out.last_mut() {
            Some(s) if s.d_row == dr && s.d_col + s.len as i32 == dc && s.len < 64 => s.len += 1,
            _ => out.push(Span {
                d_row: dr,
                d_col: dc,
                len: 1,
            }),
        }
    }
    out
}

impl FootprintTable {
    /// Precomputes the candidate cells for `config` at `resolution` (m).
    pub fn new(config: CollisionConfig, resolution: f64) -> Result<Self, PlannerError> {
        // without a deadline the build always finishes
        Self::build(config, resolution, None)?.ok_or_else(|| PlannerError::InvalidParameter {
            name: "footprint",
            reason: "the footprint table's build was interrupted".into(),
        })
    }

    /// [`Self::new`] that gives up (`Ok(None)`) once `deadline` has passed, checked before each
    /// heading bin: a fine footprint table is a noticeable part of a first call's set-up.
    pub fn new_until(
        config: CollisionConfig,
        resolution: f64,
        deadline: Instant,
    ) -> Result<Option<Self>, PlannerError> {
        Self::build(config, resolution, Some(deadline))
    }

    fn build(
        config: CollisionConfig,
        resolution: f64,
        deadline: Option<Instant>,
    ) -> Result<Option<Self>, PlannerError> {
        config.validate()?;
        check_positive("resolution", resolution)?;
        let [hx, hy] = config.half_extents();
        let n = config.heading_bins;
        let bin = TAU / n as f64;
        let r_circ = config.circumscribed_radius_about_rotation_centre();
        let res = resolution;
        // Any position in the cell is within res·√2/2 of its centre, any heading in the bin
        // within bin/2 of the bin centre (moving footprint points by at most r_circ·bin/2).
        let slack = 0.5 * res * std::f64::consts::SQRT_2 + r_circ * 0.5 * bin + 1e-9;
        let reach_f = ((r_circ + slack) / res).ceil() + 1.0;
        let side = 2.0 * reach_f + 1.0;
        let tests = side * side * n as f64;
        if tests.is_nan() || tests > MAX_FOOTPRINT_TESTS as f64 {
            return Err(PlannerError::InvalidParameter {
                name: "footprint",
                reason: format!(
                    "{} × {} m with safety margin {} m spans {side:.3e} cells across at \
                     resolution {res} m: {:.3e} candidate tests for {n} heading bins, more than \
                     the limit of {MAX_FOOTPRINT_TESTS}",
                    config.footprint.length,
                    config.footprint.width,
                    config.safety_margin,
                    side * side * n as f64
                ),
            });
        }
        let reach = reach_f as i32;
        // parry2d 0.25 is f32: a small extra slack keeps the candidate set a superset.
        let tol = (slack + 1e-4 * (1.0 + r_circ)) as f32;
        let robot = Cuboid::new(Vector2::new(hx as f32, hy as f32));
        let cell = Cuboid::new(Vector2::new(0.5 * res as f32, 0.5 * res as f32));
        let [cx, cy] = config.footprint.center_offset;
        let mut offsets = Vec::with_capacity(n);
        for b in 0..n {
            if deadline.is_some_and(|d| Instant::now() > d) {
                return Ok(None);
            }
            let th = b as f64 * bin;
            let (s, c) = th.sin_cos();
            // rotation centre at the centre of cell (0, 0), whose corner is the origin
            let pc = [0.5 * res + c * cx - s * cy, 0.5 * res + s * cx + c * cy];
            let iso_robot = Isometry2::new(Vector2::new(pc[0] as f32, pc[1] as f32), th as f32);
            let mut list = Vec::new();
            for dr in -reach..=reach {
                for dc in -reach..=reach {
                    let iso_cell = Isometry2::translation(
                        ((dc as f64 + 0.5) * res) as f32,
                        ((dr as f64 + 0.5) * res) as f32,
                    );
                    // `query::contact` within a prediction distance; parry2d 0.25.3's
                    // Cuboid–Cuboid `query::distance` transforms the second closest point twice
                    // and overestimates distances, so it is not used here.
                    let within = query::contact(&iso_robot, &robot, &iso_cell, &cell, tol)
                        .map_or(true, |c| c.is_some());
                    if within {
                        list.push((dr, dc));
                    }
                }
            }
            offsets.push(list);
        }
        let reach = offsets
            .iter()
            .flatten()
            .map(|&(dr, dc)| i64::from(dr.abs().max(dc.abs())))
            .max()
            .unwrap_or(0);
        Ok(Some(Self {
            config,
            resolution,
            spans: offsets.iter().map(|o| spans(o)).collect(),
            offsets,
            reach,
        }))
    }

    /// The configuration it was built for.
    pub fn config(&self) -> &CollisionConfig {
        &self.config
    }

    /// The resolution it was built for (m).
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// Candidate cell offsets `(d_row, d_col)` of heading bin `bin`.
    pub fn offsets(&self, bin: usize) -> &[(i32, i32)] {
        &self.offsets[bin % self.offsets.len()]
    }
}
