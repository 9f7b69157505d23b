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
//!    bin) are tested exactly against the rotated rectangle (separating axes).
//!
//! The candidate cells are computed once per footprint and resolution with parry2d's `Cuboid`
//! distance query and are shared through [`FootprintTable`], so building a checker for a new
//! grid costs only the distance transform.

use std::f64::consts::{PI, TAU};
use std::sync::Arc;
use std::time::Instant;

use nalgebra::{Isometry2, Vector2};
use parry2d::query;
use parry2d::shape::Cuboid;

use crate::error::{check_finite, check_non_negative, check_positive, PlannerError};
use crate::grid::{distance_transform_until, CellState, GridGeometry, OccupancyGrid};
use crate::num::{round_usize, wrap_tau};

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
    config: CollisionConfig,
    resolution: f64,
    /// Per heading bin, candidate `(d_row, d_col)` offsets.
    offsets: Vec<Vec<(i32, i32)>>,
    /// Largest `|d_row|` or `|d_col|` among the offsets.
    reach: i64,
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

/// The shared collision checker: a grid, its obstacle distance transform and a
/// [`FootprintTable`].
#[derive(Debug, Clone)]
pub struct CollisionChecker {
    grid: Arc<OccupancyGrid>,
    table: Arc<FootprintTable>,
    blocked: Arc<Vec<bool>>,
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
                if d - 2.0 * h > self.r_circ {
                    return false;
                }
                if d - 2.0 * h > self.discs.radius && self.discs_clear(pcx, pcy, s, c) {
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
        for &(dr, dc) in &self.table.offsets[bin] {
            let (r, col) = (r0 + dr as i64, c0 + dc as i64);
            let blocked = if inside {
                self.blocked[(base + dr as i64 * cols + dc as i64) as usize]
            } else {
                self.is_blocked(r, col)
            };
            if !blocked {
                continue;
            }
            let qx = g.origin[0] + (col as f64 + 0.5) * res;
            let qy = g.origin[1] + (r as f64 + 0.5) * res;
            let (dx, dy) = (pcx - qx, pcy - qy);
            if dx.abs() < ext_x + hc
                && dy.abs() < ext_y + hc
                && (dx * c + dy * s).abs() < hx + proj
                && (-dx * s + dy * c).abs() < hy + proj
            {
                return true;
            }
        }
        false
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

    /// Whether every point within `radius` metres of `(x, y)` is clear of blocked cells, judged
    /// from the distance transform at its cell: a point of a cell is at most half a diagonal
    /// from its centre, and so is a blocked cell's nearest point from that cell's centre, so
    /// a distance above `radius` plus a diagonal is enough. `false` off the grid.
    #[inline]
    pub(crate) fn clear_beyond(&self, x: f64, y: f64, radius: f64) -> bool {
        let g = self.grid.geometry();
        match g.cell_of(x, y) {
            Some((r, c)) => {
                self.dist[r * g.cols + c] as f64 > radius + g.resolution * std::f64::consts::SQRT_2
            }
            None => false,
        }
    }

    /// Whether every disc of [`Discs`] about the rectangle's centre `(pcx, pcy)` (heading
    /// `(s, c)`) clears the nearest blocked cell, judged from the distance transform.
    #[inline]
    fn discs_clear(&self, pcx: f64, pcy: f64, s: f64, c: f64) -> bool {
        let k = self.discs;
        if k.count < 2 {
            return false;
        }
        let g = self.grid.geometry();
        let limit = k.radius + g.resolution * std::f64::consts::SQRT_2;
        let (ux, uy) = if k.along_x { (c, s) } else { (-s, c) };
        (0..k.count).all(|i| {
            let t = k.first + k.step * i as f64;
            match g.cell_of(pcx + t * ux, pcy + t * uy) {
                Some((r, col)) => self.dist[r * g.cols + col] as f64 > limit,
                None => false,
            }
        })
    }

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

#[cfg(test)]
mod tests {
    use super::*;

    fn checker(cells: &[(usize, usize)], cfg: CollisionConfig) -> CollisionChecker {
        let g = GridGeometry::new(40, 40, [0.0, 0.0], 0.1).unwrap();
        let mut grid = OccupancyGrid::new(g, vec![CellState::Free; 1600]).unwrap();
        for &(r, c) in cells {
            grid.set(r, c, CellState::Occupied);
        }
        CollisionChecker::new(grid, cfg).unwrap()
    }

    /// Brute force: does the rectangle overlap a blocked cell? (same strict SAT, all cells)
    fn brute(ch: &CollisionChecker, x: f64, y: f64, th: f64) -> bool {
        let g = ch.geometry();
        let cfg = ch.config();
        let [hx, hy] = cfg.half_extents();
        let (s, c) = th.sin_cos();
        let [ox, oy] = cfg.footprint.center_offset;
        let (pcx, pcy) = (x + c * ox - s * oy, y + s * ox + c * oy);
        let hc = 0.5 * g.resolution;
        for r in -30..g.rows as i64 + 30 {
            for col in -30..g.cols as i64 + 30 {
                if !ch.is_blocked(r, col) {
                    continue;
                }
                let qx = (col as f64 + 0.5) * g.resolution;
                let qy = (r as f64 + 0.5) * g.resolution;
                let (dx, dy) = (pcx - qx, pcy - qy);
                let (ac, as_) = (c.abs(), s.abs());
                if dx.abs() < hx * ac + hy * as_ + hc
                    && dy.abs() < hx * as_ + hy * ac + hc
                    && (dx * c + dy * s).abs() < hx + hc * (ac + as_)
                    && (-dx * s + dy * c).abs() < hy + hc * (ac + as_)
                {
                    return true;
                }
            }
        }
        false
    }

    #[test]
    fn staged_test_equals_brute_force() {
        // a short robot (two covering discs) among sparse cells, and a car-like one (four
        // discs, rotating about its rear) among dense ones
        let cases = [
            ([0.9, 0.5, 0.2, 0.05, 0.03], 60usize),
            ([1.2, 0.3, 0.4, 0.0, 0.0], 25usize),
        ];
        for ([length, width, cx, cy, margin], count) in cases {
            let cfg = CollisionConfig {
                footprint: Footprint {
                    length,
                    width,
                    center_offset: [cx, cy],
                },
                safety_margin: margin,
                ..CollisionConfig::default()
            };
            let obstacles: Vec<(usize, usize)> = (0..count)
                .map(|i| ((i * 17 + i / 40) % 40, (i * 29) % 40))
                .collect();
            let ch = checker(&obstacles, cfg);
            assert!(ch.discs.count >= 2);
            let mut rng = crate::rng::Rng::new(3);
            let mut n_coll = 0;
            for _ in 0..20000 {
                let (x, y, th) = (
                    rng.range(-0.5, 4.5),
                    rng.range(-0.5, 4.5),
                    rng.range(-7.0, 7.0),
                );
                let a = ch.collides(x, y, th);
                assert_eq!(a, brute(&ch, x, y, th), "{x} {y} {th}");
                n_coll += usize::from(a);
            }
            assert!(n_coll > 1000 && n_coll < 19000, "{n_coll}");
        }
    }

    /// Brute force: every lattice point within `max_distance`, sorted by distance.
    fn brute_nearest(ch: &CollisionChecker, p: [f64; 3], max_distance: f64) -> Option<[f64; 3]> {
        if ch.check_pose(p[0], p[1], p[2]) {
            return Some(p);
        }
        let res = ch.geometry().resolution;
        let rad = (max_distance / res).floor() as i64;
        let mut cands = Vec::new();
        for dr in -rad..=rad {
            for dc in -rad..=rad {
                let d2 = dr * dr + dc * dc;
                if (d2 as f64).sqrt() * res <= max_distance {
                    cands.push((d2, dr, dc));
                }
            }
        }
        cands.sort();
        for (_, dr, dc) in cands {
            let (px, py) = (p[0] + dc as f64 * res, p[1] + dr as f64 * res);
            for k in 0..16 {
                let th = p[2] + PI * (k as f64 / 8.0);
                if ch.check_pose(px, py, th) {
                    return Some([px, py, th]);
                }
            }
        }
        None
    }

    #[test]
    fn nearest_free_pose_equals_brute_force() {
        let mut rng = crate::rng::Rng::new(11);
        for outside in [true, false] {
            let cfg = CollisionConfig {
                footprint: Footprint {
                    length: 0.6,
                    width: 0.4,
                    center_offset: [0.15, 0.0],
                },
                outside_is_occupied: outside,
                ..CollisionConfig::default()
            };
            // dense clutter so that many queries start in collision
            let obstacles: Vec<(usize, usize)> = (0..500)
                .map(|i| ((i * 7) % 40, (i * 13 + i / 40) % 40))
                .collect();
            let ch = checker(&obstacles, cfg);
            let mut searched = 0;
            for _ in 0..300 {
                let p = [
                    rng.range(-1.0, 5.0),
                    rng.range(-1.0, 5.0),
                    rng.range(-3.0, 3.0),
                ];
                let d = rng.range(0.0, 2.5);
                searched += usize::from(ch.collides(p[0], p[1], p[2]));
                assert_eq!(
                    ch.nearest_free_pose(p[0], p[1], p[2], d),
                    brute_nearest(&ch, p, d)
                );
            }
            assert!(
                searched > 100,
                "only {searched} queries started in collision"
            );
        }
    }

    #[test]
    fn nearest_free_pose_huge_radius_is_bounded() {
        // the whole grid blocked: the search must give up after the grid, not after 1e9 m
        let cfg = CollisionConfig::default();
        let all: Vec<(usize, usize)> = (0..1600).map(|i| (i / 40, i % 40)).collect();
        let ch = checker(&all, cfg);
        assert_eq!(ch.nearest_free_pose(2.0, 2.0, 0.0, 1e9), None);
        let free = CollisionConfig {
            outside_is_occupied: false,
            ..cfg
        };
        let ch = checker(&all, free);
        let p = ch.nearest_free_pose(2.0, 2.0, 0.0, 1e9).unwrap();
        // the nearest pose whose footprint clears the 4 m grid lies just past its edge
        let edge = (2.0f64 - p[0]).abs().max((2.0 - p[1]).abs());
        assert!(edge > 2.0 && edge < 3.5, "{p:?}");
        assert_eq!(Some(p), brute_nearest(&ch, [2.0, 2.0, 0.0], 5.0));
    }

    #[test]
    fn footprint_table_refuses_huge_footprints() {
        let cfg = CollisionConfig {
            footprint: Footprint {
                length: 1e5,
                width: 1e5,
                center_offset: [0.0, 0.0],
            },
            ..CollisionConfig::default()
        };
        let err = FootprintTable::new(cfg, 0.1).unwrap_err();
        assert!(matches!(
            err,
            PlannerError::InvalidParameter {
                name: "footprint",
                ..
            }
        ));
        // the same footprint is fine at a resolution that makes it a few cells wide
        assert!(FootprintTable::new(cfg, 2e4).is_ok());
    }

    #[test]
    fn unknown_and_outside_settings() {
        let g = GridGeometry::new(20, 20, [-1.0, -1.0], 0.1).unwrap();
        let mut grid = OccupancyGrid::new(g, vec![CellState::Free; 400]).unwrap();
        grid.set(10, 10, CellState::Unknown);
        let mut cfg = CollisionConfig {
            footprint: Footprint {
                length: 0.3,
                width: 0.3,
                center_offset: [0.0, 0.0],
            },
            safety_margin: 0.0,
            ..CollisionConfig::default()
        };
        let ch = CollisionChecker::new(grid.clone(), cfg).unwrap();
        assert!(ch.collides(0.05, 0.05, 0.0));
        cfg.unknown_is_occupied = false;
        let ch = CollisionChecker::new(grid.clone(), cfg).unwrap();
        assert!(ch.check_pose(0.05, 0.05, 0.0));
        assert!(ch.collides(0.95, 0.0, 0.0)); // sticks out of the grid
        cfg.outside_is_occupied = false;
        let ch = CollisionChecker::new(grid, cfg).unwrap();
        assert!(ch.check_pose(0.95, 0.0, 0.0));
        assert!(ch.check_pose(5.0, 5.0, 0.0));
    }
}
