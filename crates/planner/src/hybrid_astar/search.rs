//! The search itself: bins, the open list, expansion with the adaptive primitive lengths.
//!
//! Where the time goes (callgrind instruction counts, `examples/profile_hastar` on
//! `random_boxes(0.2, 3)` at weight 1, 59,597 expansions, the process-wide tables warm; these
//! are stable where this shared machine's timings swing ±10 %): about 13,000 instructions per
//! expansion before issue #17's last round, 11,000 after. Of those now: the swept and nominal
//! footprint checks of the successors about 30 % (half of the poses reach the exact test), the
//! search loop itself (bin keys, bins, nodes, heap) about 17 %, the heuristics about 15 % (the
//! 2-D field settled lazily per plan, since the bench clears its cache, and the trilinear
//! Reeds-Shepp table), the analytic shots about 10 % (a shot's first colliding pose was its 32nd
//! of 209 on average, checked in driving order; now every 8th pose first), the per-plan set-up
//! (distance transform, primitives) 2 %. Memory was not the bottleneck: the pages of the bins
//! table in one flat, zeroed allocation advised for huge pages, and an open list holding its best
//! entry outside the heap, each changed neither the instruction count (±0.3 %) nor CPU time
//! beyond the noise. Unsigned float conversions and `floor` calls (the wheels target baseline
//! x86-64, without SSE4.1) were 8 % of the instructions in the cell look-ups alone.
//!
//! Issue #17's next round (the same query, the second plan of a process, so the Reeds-Shepp
//! table's lazily filled entries, 14 % of a first plan, are warm): 658.5 M instructions, 11,049
//! per expansion. A [`Node`] without its bin key (recomputed at each pop, where the parent's
//! bin is needed anyway, instead of once more in `expand`): 646.0 M (−1.9 %), 56 bytes instead
//! of 64. Storing the last moving primitive instead of the curvature (48 bytes, the curvature
//! read from the primitive table) was +0.5 % on top of that, so it stays an `f64`.

use std::collections::BinaryHeap;
use std::f64::consts::TAU;
use std::time::Instant;

use super::bins::{BinTable, Slot};
use super::open::QItem;
use super::primitives::{compose_sc, primitive_set, Cover, DiscSet, Primitive, Spacing};
use super::{HybridAStarConfig, NoPath, NoPathReason, PlanResult, SearchStats};
use crate::collision::CollisionChecker;
use crate::heuristic::{DeadlinePassed, ObstacleHeuristic};
use crate::lut::{CurveKind, LengthTable};
use crate::num::wrap_tau;
// -------------------------------------------------------------------------------------------------

/// One motion primitive in the body frame.
#[derive(Debug, Clone, Copy)]
pub(super) struct Node {
    pub(super) pose: [f64; 3],
    pub(super) g: f64,
    pub(super) parent: u32,
    pub(super) prim: u16,
    pub(super) dir: i8,
    pub(super) kappa: f64,
    /// Length (m) driven in the current direction since the last switch.
    pub(super) run: f32,
}

// no bin key stored: it is recomputed at each pop (cheaper than 64-byte nodes)
const _: () = assert!(std::mem::size_of::<Node>() == 56);

pub(super) const NO_PARENT: u32 = u32::MAX;

pub(super) struct Search<'a> {
    pub(super) cfg: &'a HybridAStarConfig,
    /// The swept-footprint checker for turning motions.
    pub(super) checker: &'a CollisionChecker,
    /// The nominal checker, enough for straight motions: a rectangle moved along its own axis
    /// by less than its length stays inside the union of its two end poses.
    pub(super) nominal: &'a CollisionChecker,
    pub(super) heur: &'a mut ObstacleHeuristic,
    pub(super) start: [f64; 3],
    pub(super) goal: [f64; 3],
    /// `(sin, cos)` of the goal's heading.
    goal_sc: (f64, f64),
    pub(super) t0: Instant,
    pub(super) deadline: Option<Instant>,
    pub(super) prims: Vec<Primitive>,
    /// Per motion (direction, curvature), its primitives' indices, shortest first.
    pub(super) families: Vec<Vec<usize>>,
    pub(super) kappa_max: f64,
    pub(super) radius: f64,
    pub(super) curve: CurveKind,
    pub(super) nh_euclid_only: bool,
    /// How densely motions are collision-checked.
    pub(super) spacing: Spacing,
    /// Bin size (m) at this refinement level.
    pub(super) bin_cell: f64,
    /// Bin rows, columns and heading bins at this refinement level, as floats (compared with
    /// every successor's pose).
    bin_dims: [f64; 3],
    /// Bin columns and heading bins.
    bin_dims_i: [i64; 2],
    pub(super) max_expansions: usize,
    /// Shortest allowed reversing segment (m); 0 when unconstrained.
    pub(super) min_reverse: f64,
    pub(super) nodes: Vec<Node>,
    bins: BinTable,
    open: BinaryHeap<QItem>,
    pub(super) stats: SearchStats,
}

impl<'a> Search<'a> {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        cfg: &'a HybridAStarConfig,
        (checker, nominal): (&'a CollisionChecker, &'a CollisionChecker),
        heur: &'a mut ObstacleHeuristic,
        start: [f64; 3],
        goal: [f64; 3],
        t0: Instant,
        level: usize,
        max_expansions: usize,
    ) -> Self {
        let res = checker.geometry().resolution;
        let sub = 1usize << level;
        let kappa_max = cfg.model.max_curvature();
        let check_step = (0.25 * res).min(0.5 * cfg.output_step);
        let step = if cfg.step_length > 0.0 {
            cfg.step_length
        } else {
            1.5 * res * std::f64::consts::SQRT_2
        } / sub as f64;
        let spacing = Self::spacing(cfg, nominal, check_step);
        let discs = |ch: &CollisionChecker| {
            let (centres, radius) = ch.cover_discs();
            DiscSet { centres, radius }
        };
        let (prims, families) = primitive_set(
            cfg,
            step,
            check_step,
            &spacing,
            (&discs(checker), &discs(nominal)),
        );
        let g = checker.geometry();
        let bin_count =
            (g.rows * sub) as u64 * (g.cols * sub) as u64 * (cfg.heading_bins * sub) as u64;
        let curve = if cfg.allow_reverse {
            CurveKind::ReedsShepp
        } else {
            CurveKind::Dubins
        };
        Self {
            cfg,
            checker,
            nominal,
            heur,
            start,
            goal,
            goal_sc: goal[2].sin_cos(),
            t0,
            deadline: t0.checked_add(cfg.time_budget),
            prims,
            families,
            kappa_max,
            radius: 1.0 / kappa_max,
            curve,
            nh_euclid_only: cfg.model.turns_in_place(),
            spacing,
            bin_cell: res / sub as f64,
            bin_dims: [
                (g.rows * sub) as f64,
                (g.cols * sub) as f64,
                (cfg.heading_bins * sub) as f64,
            ],
            bin_dims_i: [(g.cols * sub) as i64, (cfg.heading_bins * sub) as i64],
            max_expansions,
            min_reverse: 0.0,
            nodes: Vec::new(),
            bins: BinTable::new(bin_count),
            open: BinaryHeap::new(),
            stats: SearchStats::default(),
        }
    }

    /// The check spacing for `cfg`'s sweep margin (computed, like
    /// [`super::HybridAStar::sweep_margin`], from `cfg`'s footprint) and the footprint that
    /// `nominal` checks.
    fn spacing(cfg: &HybridAStarConfig, nominal: &CollisionChecker, check_step: f64) -> Spacing {
        let mut c = cfg.collision;
        c.safety_margin += 0.5 * check_step;
        let dth = 2.5f64.to_radians();
        let [hx, _] = nominal.config().half_extents();
        Spacing {
            budget: check_step + c.circumscribed_radius_about_rotation_centre() * dth,
            radius: nominal
                .config()
                .circumscribed_radius_about_rotation_centre(),
            straight: 0.95 * 2.0 * hx,
        }
    }

    fn bin_key(&self, p: [f64; 3]) -> Option<u64> {
        let g = self.checker.geometry();
        // unfloored: `⌊v⌋ ≥ 0` iff `v ≥ 0`, `⌊v⌋ < n` iff `v < n`, and truncation floors v ≥ 0
        let r = (p[1] - g.origin[1]) / self.bin_cell;
        let c = (p[0] - g.origin[0]) / self.bin_cell;
        let [rows, cols, nbf] = self.bin_dims;
        if !(r >= 0.0 && c >= 0.0 && r < rows && c < cols) {
            return None;
        }
        // through `i64`, in whose range all are: a conversion is then one instruction
        let [ncols, nb] = self.bin_dims_i;
        let (r, c) = (r as i64, c as i64);
        // at most `nb` (for a heading of exactly 2π after wrapping): `% nb` without a division
        let hb = ((wrap_tau(p[2]) / TAU) * nbf) as i64;
        let hb = if hb >= nb { hb - nb } else { hb };
        Some(((r * ncols + c) * nb + hb) as u64)
    }

    fn heuristic(&mut self, p: [f64; 3]) -> Result<f64, DeadlinePassed> {
        let h2 = self.heur.value_by(p[0], p[1], self.deadline)?;
        if !h2.is_finite() {
            return Ok(f64::INFINITY);
        }
        let hn = if self.nh_euclid_only {
            ((p[0] - self.goal[0]).powi(2) + (p[1] - self.goal[1]).powi(2)).sqrt()
        } else {
            LengthTable::get(self.curve).length(self.in_goal_frame(p), self.radius)
        };
        Ok(self.cfg.heuristic_weight * h2.max(hn))
    }

    /// `p` in the goal's frame.
    #[inline]
    pub(super) fn in_goal_frame(&self, p: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.goal_sc;
        let (dx, dy) = (p[0] - self.goal[0], p[1] - self.goal[1]);
        [c * dx + s * dy, -s * dx + c * dy, p[2] - self.goal[2]]
    }

    fn no_path(&mut self, reason: NoPathReason) -> PlanResult {
        self.stats.nodes = self.nodes.len();
        self.stats.elapsed = self.t0.elapsed();
        Err(NoPath {
            reason,
            stats: self.stats,
        })
    }

    /// Whether a reversing run of `run` metres may end here.
    pub(super) fn reverse_run_ok(&self, run: f64) -> bool {
        run <= 0.0 || run + 1e-9 >= self.min_reverse
    }

    pub(super) fn run(&mut self) -> PlanResult {
        match self
            .heur
            .value_by(self.start[0], self.start[1], self.deadline)
        {
            Err(DeadlinePassed) => return self.no_path(NoPathReason::TimeLimit),
            Ok(h) if !h.is_finite() => return self.no_path(NoPathReason::Disconnected),
            Ok(_) => {}
        }
        let Some(k0) = self.bin_key(self.start) else {
            return self.no_path(NoPathReason::Disconnected);
        };
        self.nodes.push(Node {
            pose: self.start,
            g: 0.0,
            parent: NO_PARENT,
            prim: 0,
            dir: 0,
            kappa: 0.0,
            run: 0.0,
        });
        self.bins.set(k0, Slot::open(0));
        let Ok(h0) = self.heuristic(self.start) else {
            return self.no_path(NoPathReason::TimeLimit);
        };
        self.open.push(QItem::new(h0, h0 as f32, 0));
        let mut since_shot = usize::MAX / 2;
        while let Some(item) = self.open.pop() {
            let ni = item.node() as usize;
            // every stored node's pose has a bin; `expand` reuses it as the parent's bin
            let Some(key) = self.bin_key(self.nodes[ni].pose) else {
                continue;
            };
            let slot = self.bins.get(key);
            if slot.closed() || slot.node() != Some(item.node()) {
                continue; // expanded, or replaced by a cheaper node
            }
            self.bins.set(key, slot.close());
            if self.stats.expansions >= self.max_expansions {
                return self.no_path(NoPathReason::ExpansionLimit);
            }
            if self.stats.expansions.is_multiple_of(16) && self.t0.elapsed() > self.cfg.time_budget
            {
                return self.no_path(NoPathReason::TimeLimit);
            }
            self.stats.expansions += 1;
            let node = self.nodes[ni];
            // goal within tolerance (and not ending on a too short reversing run)?
            let p = node.pose;
            let dxy = ((p[0] - self.goal[0]).powi(2) + (p[1] - self.goal[1]).powi(2)).sqrt();
            let dth = crate::collision::angle_diff(p[2], self.goal[2]).abs();
            let run_ok = node.dir >= 0 || self.reverse_run_ok(f64::from(node.run));
            if dxy <= self.cfg.goal_tolerance_xy && dth <= self.cfg.goal_tolerance_theta && run_ok {
                return Ok(self.reconstruct(ni, None));
            }
            // analytic expansion
            let h_raw = f64::from(item.h()) / self.cfg.heuristic_weight;
            let interval = 1 + (h_raw / self.cfg.analytic_scale).floor() as usize;
            since_shot += 1;
            if since_shot >= interval {
                since_shot = 0;
                self.stats.analytic_attempts += 1;
                let lower = self.heur.value_by(p[0], p[1], None).unwrap_or(0.0);
                if let Some(path) = self.analytic_shot(&node, lower) {
                    self.stats.analytic_success = true;
                    return Ok(self.reconstruct(ni, Some(path)));
                }
            }
            if self.expand(ni, key).is_err() {
                return self.no_path(NoPathReason::TimeLimit);
            }
        }
        self.no_path(NoPathReason::SearchExhausted)
    }

    /// Whether `cover`'s run of poses from `base` (with `(sin, cos)` of its heading) is
    /// certainly free: the grid is clear around each of its discs' bounds.
    fn run_clear(
        checker: &CollisionChecker,
        base: [f64; 3],
        (s, c): (f64, f64),
        cover: &Cover,
    ) -> bool {
        cover.discs.iter().all(|&[x, y, reach]| {
            checker.clear_beyond(base[0] + c * x - s * y, base[1] + s * x + c * y, reach)
        })
    }

    /// Whether every sub-pose of `prim` from `base` (with `(sin, cos)` of its heading) is free:
    /// the runs that their covers clear are free; the poses of the others are checked one by
    /// one, the end pose first (the one most likely to collide).
    fn motion_free(&self, base: [f64; 3], (s, c): (f64, f64), prim: &Primitive) -> bool {
        let n = prim.sub.len();
        let checker = if prim.dir != 0 && prim.kappa == 0.0 {
            self.nominal
        } else {
            self.checker
        };
        // runs not cleared by their covers (past the 64th: never cleared)
        let mut open = 0u64;
        for (j, cover) in prim.covers.iter().enumerate().take(64) {
            if !Self::run_clear(checker, base, (s, c), cover) {
                open |= 1 << j;
            }
        }
        if open == 0 && prim.covers.len() <= 64 && !prim.covers.is_empty() {
            return true;
        }
        let at = |k: usize| {
            let d = prim.sub[k];
            let (ds, dc) = prim.sub_sc[k];
            let x = base[0] + c * d[0] - s * d[1];
            let y = base[1] + s * d[0] + c * d[1];
            // sin/cos of base + dθ by angle addition
            let (ss, cc) = (s * dc + c * ds, c * dc - s * ds);
            checker.collides_sc(x, y, base[2] + d[2], ss, cc)
        };
        if n == 0 || at(n - 1) {
            return n == 0;
        }
        if prim.covers.is_empty() {
            return !(0..n - 1).any(at);
        }
        let mut k0 = 0;
        for (j, cover) in prim.covers.iter().enumerate() {
            if (j >= 64 || open & (1 << j) != 0) && (k0..cover.end.min(n - 1)).any(at) {
                return false;
            }
            k0 = cover.end;
        }
        true
    }

    /// Creates the successors of node `ni`. Per motion, the longest primitive that is free is
    /// used; shorter ones are tried only when the longer one collides (or leaves the grid), and
    /// never one that stays in the node's bin.
    fn expand(&mut self, ni: usize, key: u64) -> Result<(), DeadlinePassed> {
        let prims = std::mem::take(&mut self.prims);
        let families = std::mem::take(&mut self.families);
        let r = self.expand_with(ni, key, &prims, &families);
        self.prims = prims;
        self.families = families;
        r
    }

    fn expand_with(
        &mut self,
        ni: usize,
        key: u64,
        prims: &[Primitive],
        families: &[Vec<usize>],
    ) -> Result<(), DeadlinePassed> {
        let node = self.nodes[ni];
        let parent_key = Some(key);
        let base_sc = node.pose[2].sin_cos();
        for family in families {
            // the nominal primitive, or the first longer one that leaves the node's bin
            let nominal = family.len().saturating_sub(3);
            // the end pose and bin the search below starts with, computed here once
            let mut found = None;
            let Some(mut v) = (nominal..family.len()).find(|&v| {
                let Some(d) = prims[family[v]].sub.last() else {
                    return true;
                };
                let end = compose_sc(node.pose, base_sc, *d);
                let key = self.bin_key(end);
                found = Some((v, end, key));
                key != parent_key
            }) else {
                continue;
            };
            loop {
                let pi = family[v];
                let prim = &prims[pi];
                let moving = prim.dir != 0;
                if self.min_reverse > 0.0
                    && node.dir < 0
                    && prim.dir > 0
                    && !self.reverse_run_ok(f64::from(node.run))
                {
                    break;
                }
                let Some(last) = prim.sub.last() else {
                    break;
                };
                let (end, key) = match found.take() {
                    Some((w, end, key)) if w == v => (end, key),
                    _ => {
                        let end = compose_sc(node.pose, base_sc, *last);
                        (end, self.bin_key(end))
                    }
                };
                if key == parent_key {
                    break; // shorter ones stay in the bin too
                }
                // the next shorter primitive, tried when this one collides or leaves the grid
                let shorter = v.checked_sub(1);
                let Some(key) = key else {
                    match shorter {
                        Some(s) => {
                            v = s;
                            continue;
                        }
                        None => break,
                    }
                };
                let existing = self.bins.get(key);
                if existing.closed() {
                    break;
                }
                // cost
                let mut g = node.g + prim.cost;
                if node.parent != NO_PARENT && node.dir != 0 && moving && node.dir != prim.dir {
                    g += self.cfg.costs.direction_switch;
                }
                if moving && node.dir != 0 {
                    g += self.cfg.costs.steering_change * (prim.kappa - node.kappa).abs()
                        / self.kappa_max;
                }
                if let Some(holder) = existing.node() {
                    if self.nodes[holder as usize].g <= g {
                        break;
                    }
                }
                // collision: the end pose first (most likely to collide), then the rest
                if !self.motion_free(node.pose, base_sc, prim) {
                    match shorter {
                        Some(s) => {
                            v = s;
                            continue;
                        }
                        None => break,
                    }
                }
                let h = self.heuristic(end)?;
                if !h.is_finite() {
                    break;
                }
                let run = if !moving {
                    node.run
                } else if prim.dir == node.dir {
                    node.run + prim.length as f32
                } else {
                    prim.length as f32
                };
                let idx = self.nodes.len() as u32;
                self.nodes.push(Node {
                    pose: end,
                    g,
                    parent: ni as u32,
                    prim: pi as u16,
                    dir: if moving { prim.dir } else { node.dir },
                    kappa: if moving { prim.kappa } else { node.kappa },
                    run,
                });
                // a replaced node stays in the heap and is skipped when popped
                self.bins.set(key, Slot::open(idx));
                self.open.push(QItem::new(g + h, h as f32, idx));
                break;
            }
        }
        Ok(())
    }
}
