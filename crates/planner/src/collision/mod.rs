//! The one collision checker that every planner and the evaluation share.
//!
//! The robot is a rectangle ([`Footprint`]: length along the body x-axis, width along y, and
//! the offset of the rectangle's centre from the rotation centre, i.e. from the pose the
//! planners move) grown by a safety margin on every side. A pose **collides** when this closed
//! rectangle overlaps the interior of a *blocked* cell: an occupied cell, an unknown cell when
//! [`CollisionConfig::unknown_is_occupied`] is set, or — when
//! [`CollisionConfig::outside_is_occupied`] is set — any area outside the grid.
//!
//! [`CollisionChecker::check_pose`] answers in three stages, cheapest first:
//! 1. the obstacle distance transform at the rectangle's centre against the inscribed circle
//!    (certainly in collision) and the circumscribed circle (certainly free), O(1);
//! 2. otherwise the blocked cells among the footprint's precomputed candidate cells for the
//!    pose's heading bin (a superset valid for every position in the cell and heading in the
//!    bin) are tested exactly against the rotated rectangle (separating axes); away from the
//!    grid's edges the candidates are read a row at a time from the blocked cells packed as
//!    bits, so only the blocked ones cost a test.
//!
//! The candidate cells are computed once per footprint and resolution with parry2d's `Cuboid`
//! distance query and are shared through [`FootprintTable`], so building a checker for a new
//! grid costs only the distance transform.
//!
//! Modules: [`table`] builds the candidate cells; `queries` holds the whole-path check and the
//! nearest free pose, both built on the pose check.

mod bits;
mod queries;
mod table;
#[cfg(test)]
mod tests;

use std::f64::consts::{PI, TAU};
use std::sync::Arc;
use std::time::Instant;

use crate::error::{check_finite, check_non_negative, check_positive, PlannerError};
use crate::grid::{distance_transform_until, CellState, GridGeometry, OccupancyGrid};
use crate::num::{round_usize, wrap_tau};

use bits::BlockedBits;
pub use table::FootprintTable;

/// The robot's footprint rectangle, in the body frame of the rotation centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    /// Extent along the body x-axis (m).
    pub length: f64,
    /// Extent along the body y-axis (m).
    pub width: f64,
    /// Position of the rectangle's centre relative to the rotation centre, body frame (m);
    /// e.g. `[1.3, 0.0]` for a car whose poses are rear-axle centres.
    pub center_offset: [f64; 2],
}

impl Footprint {
    /// The AgileX Scout 2.0 (0.930 × 0.699 m), rotating about its centre.
    pub fn scout2() -> Self {
        Self {
            length: 0.930,
            width: 0.699,
            center_offset: [0.0, 0.0],
        }
    }

    fn validate(&self) -> Result<(), PlannerError> {
        check_positive("footprint.length", self.length)?;
        check_positive("footprint.width", self.width)?;
        check_finite("footprint.center_offset", &self.center_offset)
    }
}

/// Settings of the collision checker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollisionConfig {
    /// The robot rectangle.
    pub footprint: Footprint,
    /// Distance added on every side of the footprint (m).
    pub safety_margin: f64,
    /// Whether unknown cells block the robot (`true`, the safe default) or count as free.
    pub unknown_is_occupied: bool,
    /// Whether the area outside the grid blocks the robot (default `true`).
    pub outside_is_occupied: bool,
    /// Heading bins of the precomputed footprint cells (default 72, i.e. 5°).
    pub heading_bins: usize,
}

impl Default for CollisionConfig {
    fn default() -> Self {
        Self {
            footprint: Footprint::scout2(),
            safety_margin: 0.05,
            unknown_is_occupied: true,
            outside_is_occupied: true,
            heading_bins: 72,
        }
    }
}

impl CollisionConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), PlannerError> {
        self.footprint.validate()?;
        check_non_negative("safety_margin", self.safety_margin)?;
        if self.heading_bins == 0 || self.heading_bins > 3600 {
            return Err(PlannerError::InvalidParameter {
                name: "heading_bins",
                reason: format!("must be in 1..=3600, got {}", self.heading_bins),
            });
        }
        Ok(())
    }

    /// Half extents of the rectangle including the margin.
    pub fn half_extents(&self) -> [f64; 2] {
        [
            0.5 * self.footprint.length + self.safety_margin,
            0.5 * self.footprint.width + self.safety_margin,
        ]
    }

    /// Radius of the largest circle about the **rotation centre** inside the grown rectangle
    /// (0 when the rotation centre lies outside it): any pose whose rotation centre has an
    /// obstacle this close collides, which makes it the sound inflation of the 2-D heuristic.
    pub fn inscribed_radius_about_rotation_centre(&self) -> f64 {
        let [hx, hy] = self.half_extents();
        let [cx, cy] = self.footprint.center_offset;
        (hx - cx.abs()).min(hy - cy.abs()).max(0.0)
    }

    /// Radius of the smallest circle about the rotation centre containing the grown rectangle.
    pub fn circumscribed_radius_about_rotation_centre(&self) -> f64 {
        let [hx, hy] = self.half_extents();
        let [cx, cy] = self.footprint.center_offset;
        (cx * cx + cy * cy).sqrt() + (hx * hx + hy * hy).sqrt()
    }
}

/// The shared collision checker: a grid, its obstacle distance transform and a
/// [`FootprintTable`].
#[derive(Debug, Clone)]
pub struct CollisionChecker {
    grid: Arc<OccupancyGrid>,
    table: Arc<FootprintTable>,
    blocked: Arc<Vec<bool>>,
    /// The same cells as bits, for the exact test.
    bits: Arc<BlockedBits>,
    /// Distance (m) from each cell centre to the nearest blocked cell centre.
    dist: Arc<Vec<f32>>,
    half: [f64; 2],
    r_in: f64,
    r_circ: f64,
    discs: Discs,
}

/// Discs covering the grown rectangle, spaced along its long side: a pose whose discs all
/// clear the nearest blocked cell is free without the exact test. Far tighter than the one
/// circumscribed circle for an elongated footprint (a car's three discs have about half its
/// radius), so most poses near obstacles are decided from the distance transform alone.
#[derive(Debug, Clone, Copy)]
struct Discs {
    /// How many (1: only the circumscribed circle, nothing to add).
    count: usize,
    /// Centre of the first disc along the long axis, from the rectangle's centre (m).
    first: f64,
    /// Spacing of the centres (m).
    step: f64,
    /// Radius of each (m).
    radius: f64,
    /// Whether the long axis is the body x-axis.
    along_x: bool,
}

impl Discs {
    fn new([hx, hy]: [f64; 2]) -> Self {
        let (long, short) = if hx >= hy { (hx, hy) } else { (hy, hx) };
        let count = ((long / short).ceil() as usize).clamp(1, 8);
        let part = long / count as f64;
        Self {
            count,
            first: -long + part,
            step: 2.0 * part,
            radius: (part * part + short * short).sqrt(),
            along_x: hx >= hy,
        }
    }
}

/// Cells of a pass of [`CollisionChecker`]'s build between two deadline checks (a fraction of
/// a millisecond of work).
const BUILD_CHUNK: usize = 1 << 16;

impl CollisionChecker {
    /// A checker for `grid` with a footprint table built here.
    pub fn new(grid: OccupancyGrid, config: CollisionConfig) -> Result<Self, PlannerError> {
        let table = Arc::new(FootprintTable::new(config, grid.geometry().resolution)?);
        Self::with_table(grid, table)
    }

    /// A checker for `grid` reusing a precomputed table (its resolution must match the grid's).
    pub fn with_table(
        grid: OccupancyGrid,
        table: Arc<FootprintTable>,
    ) -> Result<Self, PlannerError> {
        match Self::build(grid, table, &mut || true)? {
            Some(checker) => Ok(checker),
            // never reached: nothing interrupts this build
            None => Err(PlannerError::InvalidParameter {
                name: "grid",
                reason: "the distance transform was interrupted".into(),
            }),
        }
    }

    /// [`Self::with_table`] that gives up once `deadline` has passed (checked between blocks
    /// of the distance transform, the expensive part on a large grid): `Ok(None)` then. A
    /// time-budgeted planner builds its checker inside its budget this way.
    pub fn with_table_until(
        grid: OccupancyGrid,
        table: Arc<FootprintTable>,
        deadline: Instant,
    ) -> Result<Option<Self>, PlannerError> {
        Self::build(grid, table, &mut || Instant::now() <= deadline)
    }

    fn build(
        grid: OccupancyGrid,
        table: Arc<FootprintTable>,
        keep_going: &mut dyn FnMut() -> bool,
    ) -> Result<Option<Self>, PlannerError> {
        let g = *grid.geometry();
        if (table.resolution - g.resolution).abs() > 1e-12 * g.resolution {
            return Err(PlannerError::InvalidParameter {
                name: "resolution",
                reason: format!(
                    "footprint table built for {} m, grid has {} m",
                    table.resolution, g.resolution
                ),
            });
        }
        let cfg = table.config;
        // every pass over the cells asks `keep_going` between chunks, so a deadline bounds
        // the whole build, not only the distance transform
        let mut blocked: Vec<bool> = Vec::with_capacity(grid.cells().len());
        for chunk in grid.cells().chunks(BUILD_CHUNK) {
            if !keep_going() {
                return Ok(None);
            }
            blocked.extend(chunk.iter().map(|&c| match c {
                CellState::Free => false,
                CellState::Occupied => true,
                CellState::Unknown => cfg.unknown_is_occupied,
            }));
        }
        let Some(bits) = BlockedBits::pack(&blocked, BUILD_CHUNK, keep_going) else {
            return Ok(None);
        };
        let Some(dist) = distance_transform_until(
            &blocked,
            g.rows,
            g.cols,
            cfg.outside_is_occupied,
            keep_going,
        ) else {
            return Ok(None);
        };
        let mut dist = dist;
        for chunk in dist.chunks_mut(BUILD_CHUNK) {
            if !keep_going() {
                return Ok(None);
            }
            chunk.iter_mut().for_each(|d| *d *= g.resolution as f32);
        }
        let half = cfg.half_extents();
        Ok(Some(Self {
            grid: Arc::new(grid),
            table,
            blocked: Arc::new(blocked),
            bits: Arc::new(bits),
            dist: Arc::new(dist),
            half,
            r_in: half[0].min(half[1]),
            r_circ: (half[0] * half[0] + half[1] * half[1]).sqrt(),
            discs: Discs::new(half),
        }))
    }

    /// The same grid with another footprint table (for example one with a larger margin),
    /// sharing the grid and its distance transform; the unknown/outside settings must match.
    ///
    /// The planners check motions at discrete poses with a footprint grown by half the distance
    /// any footprint point can sweep between two checks, which makes the continuous motion
    /// free for the nominal footprint; this is how they build that checker cheaply.
    pub fn with_other_table(&self, table: Arc<FootprintTable>) -> Result<Self, PlannerError> {
        let (a, b) = (self.table.config, table.config);
        if a.unknown_is_occupied != b.unknown_is_occupied
            || a.outside_is_occupied != b.outside_is_occupied
            || (table.resolution - self.table.resolution).abs() > 1e-12 * self.table.resolution
        {
            return Err(PlannerError::InvalidParameter {
                name: "table",
                reason: "resolution and unknown/outside settings must match the checker's".into(),
            });
        }
        let half = b.half_extents();
        Ok(Self {
            grid: self.grid.clone(),
            table,
            blocked: self.blocked.clone(),
            bits: self.bits.clone(),
            dist: self.dist.clone(),
            half,
            r_in: half[0].min(half[1]),
            r_circ: (half[0] * half[0] + half[1] * half[1]).sqrt(),
            discs: Discs::new(half),
        })
    }

    /// The grid.
    pub fn grid(&self) -> &OccupancyGrid {
        &self.grid
    }

    /// The grid's geometry.
    pub fn geometry(&self) -> &GridGeometry {
        self.grid.geometry()
    }

    /// The settings.
    pub fn config(&self) -> &CollisionConfig {
        &self.table.config
    }

    /// The shared footprint table.
    pub fn table(&self) -> &Arc<FootprintTable> {
        &self.table
    }

    /// Whether a cell blocks the robot (signed indices; outside by the setting).
    #[inline]
    pub fn is_blocked(&self, row: i64, col: i64) -> bool {
        let g = self.grid.geometry();
        if g.in_bounds(row, col) {
            self.blocked[row as usize * g.cols + col as usize]
        } else {
            self.table.config.outside_is_occupied
        }
    }

    /// Distance (m) from the centre of cell `(row, col)` to the nearest blocked cell's centre
    /// (the outside counted when it blocks); infinite when nothing blocks.
    #[inline]
    pub fn cell_clearance(&self, row: usize, col: usize) -> f64 {
        let g = self.grid.geometry();
        if row < g.rows && col < g.cols {
            self.dist[row * g.cols + col] as f64
        } else {
            0.0
        }
    }

    /// Approximate obstacle distance (m) at a world point: the distance transform at its cell
    /// (0 outside the grid). Used by smoothing and by the planners' clearance settings.
    #[inline]
    pub fn clearance(&self, x: f64, y: f64) -> f64 {
        match self.grid.geometry().cell_of(x, y) {
            Some((r, c)) => self.cell_clearance(r, c),
            None => 0.0,
        }
    }

    /// The raw distance transform (m), row-major like the grid.
    pub fn distance_field(&self) -> &[f32] {
        &self.dist
    }

    /// The blocked cells and the distance transform, shared (for the lazy heuristic).
    pub(crate) fn shared_fields(&self) -> (Arc<Vec<bool>>, Arc<Vec<f32>>) {
        (self.blocked.clone(), self.dist.clone())
    }

    /// Whether the pose `(x, y, θ)` of the rotation centre is collision-free.
    #[inline]
    pub fn check_pose(&self, x: f64, y: f64, theta: f64) -> bool {
        !self.collides(x, y, theta)
    }

    /// Whether the pose `(x, y, θ)` collides (the negation of [`Self::check_pose`]); non-finite
    /// poses collide.
    pub fn collides(&self, x: f64, y: f64, theta: f64) -> bool {
        let (s, c) = theta.sin_cos();
        self.collides_sc(x, y, theta, s, c)
    }

    /// [`Self::collides`] with `sin θ` and `cos θ` already known (the planners get them from
    /// angle-addition formulas instead of evaluating them per pose).
    #[inline]
    pub(crate) fn collides_sc(&self, x: f64, y: f64, theta: f64, s: f64, c: f64) -> bool {
        if !(x.is_finite() && y.is_finite() && theta.is_finite()) {
            return true;
        }
        let g = self.grid.geometry();
        let res = g.resolution;
        let [ox, oy] = self.table.config.footprint.center_offset;
        let pcx = x + c * ox - s * oy;
        let pcy = y + s * ox + c * oy;
        // Stage 1: distance transform at the rectangle's centre.
        match g.cell_of(pcx, pcy) {
            Some((r, col)) => {
                let d = self.dist[r * g.cols + col] as f64;
                let h = 0.5 * res * std::f64::consts::SQRT_2;
                if d + h < self.r_in {
                    return true;
                }
                // clearance of the centre itself (see `clearance_lower`)
                let dx = pcx - (g.origin[0] + (col as i64 as f64 + 0.5) * res);
                let dy = pcy - (g.origin[1] + (r as i64 as f64 + 0.5) * res);
                let lower = d - (dx * dx + dy * dy).sqrt() - h;
                if lower > self.r_circ {
                    return false;
                }
                if lower > self.discs.radius && self.discs_clear(pcx, pcy, s, c) {
                    return false;
                }
            }
            None => {
                if self.table.config.outside_is_occupied {
                    return true;
                }
            }
        }
        // Stage 2: exact test of the blocked candidate cells.
        let n = self.table.offsets.len();
        let bin = round_usize((wrap_tau(theta) / TAU) * n as f64) % n;
        let (r0, c0) = g.cell_signed(x, y);
        let reach = self.table.reach;
        // every candidate on the grid: index the blocked cells without bounds checks
        let inside =
            r0 >= reach && c0 >= reach && r0 + reach < g.rows as i64 && c0 + reach < g.cols as i64;
        let cols = g.cols as i64;
        let base = r0 * cols + c0;
        let [hx, hy] = self.half;
        let (ac, as_) = (c.abs(), s.abs());
        let ext_x = hx * ac + hy * as_;
        let ext_y = hx * as_ + hy * ac;
        let hc = 0.5 * res;
        let proj = hc * (ac + as_);
        // separating axes: the rectangle against blocked cell (r, col)
        let overlaps = |r: i64, col: i64| {
            let qx = g.origin[0] + (col as f64 + 0.5) * res;
            let qy = g.origin[1] + (r as f64 + 0.5) * res;
            let (dx, dy) = (pcx - qx, pcy - qy);
            dx.abs() < ext_x + hc
                && dy.abs() < ext_y + hc
                && (dx * c + dy * s).abs() < hx + proj
                && (-dx * s + dy * c).abs() < hy + proj
        };
        if inside {
            // a row of candidates per load, only its blocked cells tested
            for sp in &self.table.spans[bin] {
                let (r, col) = (r0 + i64::from(sp.d_row), c0 + i64::from(sp.d_col));
                let mut bits = self
                    .bits
                    .span((base + (r - r0) * cols + (col - c0)) as usize, sp.len);
                while bits != 0 {
                    let k = i64::from(bits.trailing_zeros());
                    bits &= bits - 1;
                    if overlaps(r, col + k) {
                        return true;
                    }
                }
            }
            return false;
        }
        self.table.offsets[bin].iter().any(|&(dr, dc)| {
            let (r, col) = (r0 + i64::from(dr), c0 + i64::from(dc));
            self.is_blocked(r, col) && overlaps(r, col)
        })
    }

    /// The discs covering the grown rectangle (see [`Discs`]): their centres in the body frame
    /// of the rotation centre, and their common radius (m). A motion can be cleared at once by
    /// bounding where each centre goes and asking [`Self::clear_beyond`] about the bound.
    pub(crate) fn cover_discs(&self) -> (Vec<[f64; 2]>, f64) {
        let k = self.discs;
        let [ox, oy] = self.table.config.footprint.center_offset;
        let centres = (0..k.count)
            .map(|i| {
                let t = k.first + k.step * i as f64;
                if k.along_x {
                    [ox + t, oy]
                } else {
                    [ox, oy + t]
                }
            })
            .collect();
        (centres, k.radius)
    }

    /// A lower bound (m) on the distance from `(x, y)` to the nearest blocked cell's square,
    /// from the distance transform at its cell (`None` off the grid): a blocked centre lies at
    /// least the transform's value from the cell's centre, so at least that less the point's
    /// own offset from the cell's centre from the point, and the square's nearest point is at
    /// most half a diagonal nearer still. Using the point's actual offset rather than its bound
    /// (half a diagonal too) sends a third fewer poses of hybrid A* on the bench's 20 % box
    /// maps to the exact test.
    #[inline]
    pub(crate) fn clearance_lower(&self, x: f64, y: f64) -> Option<f64> {
        let g = self.grid.geometry();
        let (r, c) = g.cell_of(x, y)?;
        let res = g.resolution;
        // (cell indices fit `i64`, whose conversion to a float is one instruction on x86-64)
        let dx = x - (g.origin[0] + (c as i64 as f64 + 0.5) * res);
        let dy = y - (g.origin[1] + (r as i64 as f64 + 0.5) * res);
        let d = self.dist[r * g.cols + c] as f64;
        Some(d - (dx * dx + dy * dy).sqrt() - 0.5 * res * std::f64::consts::SQRT_2)
    }

    /// Whether every point within `radius` metres of `(x, y)` is clear of blocked cells, judged
    /// from the distance transform ([`Self::clearance_lower`]); `false` off the grid.
    #[inline]
    pub(crate) fn clear_beyond(&self, x: f64, y: f64, radius: f64) -> bool {
        self.clearance_lower(x, y).is_some_and(|d| d > radius)
    }

    /// Whether every disc of [`Discs`] about the rectangle's centre `(pcx, pcy)` (heading
    /// `(s, c)`) clears the nearest blocked cell, judged from the distance transform.
    #[inline]
    fn discs_clear(&self, pcx: f64, pcy: f64, s: f64, c: f64) -> bool {
        let k = self.discs;
        if k.count < 2 {
            return false;
        }
        let (ux, uy) = if k.along_x { (c, s) } else { (-s, c) };
        (0..k.count).all(|i| {
            let t = k.first + k.step * i as f64;
            self.clear_beyond(pcx + t * ux, pcy + t * uy, k.radius)
        })
    }
}

/// `a − b` wrapped to `(−π, π]`.
#[inline]
pub(crate) fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(TAU);
    if d > PI {
        d - TAU
    } else {
        d
    }
}
