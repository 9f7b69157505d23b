//! Hybrid A* after Dolgov, Thrun, Montemerlo and Diebel (2008).
//!
//! The search space `(x, y, θ)` is binned into grid cells × heading bins; every bin keeps the
//! *continuous* pose that reached it, so the path is made of exact motion primitives rather than
//! cell centres. Primitives are forward (and, when allowed, reverse) arcs at several curvatures up
//! to the model's limit, plus turning on the spot for a skid-steer base. Costs: length (reverse
//! multiplied), a direction-switch penalty, a steering penalty and a steering-change penalty.
//!
//! The heuristic is the maximum of the Reeds-Shepp (or, forward-only, Dubins) length from the
//! precomputed [`crate::lut::LengthTable`] and the 2-D Dijkstra distance from the goal over the
//! inflated grid ([`crate::ObstacleHeuristic`], cached per grid and goal). Every few expansions,
//! more often as the heuristic shrinks, the planner tries an analytic Reeds-Shepp (Dubins) shot
//! to the goal and accepts it when the shared checker finds it collision-free.
//!
//! Every call terminates: it stops after [`HybridAStarConfig::max_expansions`] expansions or
//! [`HybridAStarConfig::time_budget`], whichever comes first, and reports a [`NoPathReason`].
//! Results are deterministic for a given input unless the time budget cuts the search.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};
use std::f64::consts::TAU;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use octopath_kinematics::SkidSteer;

use crate::collision::{CollisionChecker, CollisionConfig, Footprint, FootprintTable};
use crate::curves::{advance, CurvePath, Dubins, ReedsShepp, Steer};
use crate::error::{check_finite, check_non_negative, check_positive, PlannerError};
use crate::grid::OccupancyGrid;
use crate::heuristic::{DeadlinePassed, ObstacleHeuristic};
use crate::lut::{CurveKind, LengthTable};

/// How the robot may move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MotionModel {
    /// A skid-steer (or differential-drive) base: arcs up to `max_curvature` (1/m) and, when
    /// `turn_in_place` is set, rotations on the spot.
    SkidSteer {
        /// Largest curvature of the arc primitives (1/m).
        max_curvature: f64,
        /// Whether to add turn-on-the-spot primitives.
        turn_in_place: bool,
    },
    /// A car-like robot with a minimum turning radius (m); for comparisons with car planners.
    CarLike {
        /// Minimum turning radius (m).
        min_turning_radius: f64,
    },
}

impl MotionModel {
    /// Largest arc curvature (1/m).
    pub fn max_curvature(&self) -> f64 {
        match *self {
            MotionModel::SkidSteer { max_curvature, .. } => max_curvature,
            MotionModel::CarLike { min_turning_radius } => 1.0 / min_turning_radius,
        }
    }

    /// Whether rotations on the spot are allowed.
    pub fn turns_in_place(&self) -> bool {
        matches!(
            self,
            MotionModel::SkidSteer {
                turn_in_place: true,
                ..
            }
        )
    }
}

/// Cost weights of hybrid A*; a path's cost is `Σ length · (1 or reverse) + penalties`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostWeights {
    /// Multiplier (≥ 1) on the length driven in reverse.
    pub reverse: f64,
    /// Added per change of driving direction (m-equivalent).
    pub direction_switch: f64,
    /// Added per metre times `|κ| / κ_max` (prefers straight driving).
    pub steering: f64,
    /// Added per `|Δκ| / κ_max` between consecutive primitives (prefers smooth steering).
    pub steering_change: f64,
    /// Cost per radian turned on the spot (m-equivalent).
    pub turn_in_place: f64,
}

impl Default for CostWeights {
    fn default() -> Self {
        Self {
            reverse: 2.0,
            direction_switch: 3.0,
            steering: 0.1,
            steering_change: 0.2,
            turn_in_place: 0.5,
        }
    }
}

/// Settings of hybrid A*.
#[derive(Debug, Clone, PartialEq)]
pub struct HybridAStarConfig {
    /// Footprint, margin and unknown/outside policy of the shared checker.
    pub collision: CollisionConfig,
    /// Motion model.
    pub model: MotionModel,
    /// Whether reverse primitives (and Reeds-Shepp rather than Dubins) are used.
    pub allow_reverse: bool,
    /// Heading bins of the search (default 72).
    pub heading_bins: usize,
    /// Non-zero curvatures per side: `k` gives `κ_max · {1/k, 2/k, …, 1}` left and right plus
    /// straight (default 2, i.e. five arcs per direction).
    pub curvature_steps: usize,
    /// Arc length of a primitive (m); `0` picks `1.5 ·` the cell diagonal so that successors
    /// leave their cell.
    pub step_length: f64,
    /// Heading change of a turn-on-the-spot primitive (rad).
    pub turn_in_place_step: f64,
    /// Cost weights.
    pub costs: CostWeights,
    /// Multiplier on the heuristic (1 keeps it admissible up to the grid approximations; larger
    /// is faster and less optimal). Default 1.5: on the 20 % random maps it cuts expansions by
    /// about 80× for paths about 6 % longer than with 1.
    pub heuristic_weight: f64,
    /// Distance scale (m) of the analytic expansion: a shot is tried every
    /// `1 + ⌊h / analytic_scale⌋` expansions, so every expansion near the goal.
    pub analytic_scale: f64,
    /// Expansion limit.
    pub max_expansions: usize,
    /// Wall-clock limit.
    pub time_budget: Duration,
    /// Position tolerance (m) for accepting a search node as the goal.
    pub goal_tolerance_xy: f64,
    /// Heading tolerance (rad) for accepting a search node as the goal.
    pub goal_tolerance_theta: f64,
    /// Spacing (m) of the output poses (primitives are also collision-checked at
    /// `min(output_step, resolution/2)`).
    pub output_step: f64,
    /// Shortest reversing segment (m) a path may hold, in the search and in the analytic
    /// shots; dropped only when no path keeps it. Default the footprint length; 0 turns it off.
    pub min_reverse_length: f64,
    /// How often the bins are refined (cells and primitive length halved, heading bins
    /// doubled) after an exhausted search before "search exhausted" is reported (default 2).
    pub refinements: usize,
}

impl HybridAStarConfig {
    /// Defaults for a skid-steer robot: reverse allowed when the robot's `v_min < 0`, arcs up to
    /// 1 m radius and turning on the spot.
    pub fn skid_steer(robot: &SkidSteer, footprint: Footprint) -> Self {
        Self {
            collision: CollisionConfig {
                footprint,
                ..CollisionConfig::default()
            },
            model: MotionModel::SkidSteer {
                max_curvature: 1.0,
                turn_in_place: true,
            },
            allow_reverse: robot.limits().v_min < 0.0,
            ..Self::car(footprint, 1.0)
        }
    }

    /// Defaults for a car-like robot with minimum turning radius `min_turning_radius` (m).
    pub fn car(footprint: Footprint, min_turning_radius: f64) -> Self {
        Self {
            collision: CollisionConfig {
                footprint,
                ..CollisionConfig::default()
            },
            model: MotionModel::CarLike { min_turning_radius },
            allow_reverse: true,
            heading_bins: 72,
            curvature_steps: 2,
            step_length: 0.0,
            turn_in_place_step: 15f64.to_radians(),
            costs: CostWeights::default(),
            heuristic_weight: 1.5,
            analytic_scale: 5.0,
            max_expansions: 200_000,
            time_budget: Duration::from_secs(2),
            goal_tolerance_xy: 0.1,
            goal_tolerance_theta: 5f64.to_radians(),
            output_step: 0.1,
            min_reverse_length: footprint.length,
            refinements: 2,
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), PlannerError> {
        self.collision.validate()?;
        check_positive("max_curvature", self.model.max_curvature())?;
        if self.heading_bins < 4 || self.heading_bins > 3600 {
            return Err(PlannerError::InvalidParameter {
                name: "heading_bins",
                reason: format!("must be in 4..=3600, got {}", self.heading_bins),
            });
        }
        if self.curvature_steps == 0 || self.curvature_steps > 16 {
            return Err(PlannerError::InvalidParameter {
                name: "curvature_steps",
                reason: format!("must be in 1..=16, got {}", self.curvature_steps),
            });
        }
        check_non_negative("step_length", self.step_length)?;
        check_positive("turn_in_place_step", self.turn_in_place_step)?;
        if !(self.costs.reverse.is_finite() && self.costs.reverse >= 1.0) {
            return Err(PlannerError::InvalidParameter {
                name: "costs.reverse",
                reason: format!("must be finite and >= 1, got {}", self.costs.reverse),
            });
        }
        check_non_negative("costs.direction_switch", self.costs.direction_switch)?;
        check_non_negative("costs.steering", self.costs.steering)?;
        check_non_negative("costs.steering_change", self.costs.steering_change)?;
        check_non_negative("costs.turn_in_place", self.costs.turn_in_place)?;
        check_positive("heuristic_weight", self.heuristic_weight)?;
        check_positive("analytic_scale", self.analytic_scale)?;
        if self.max_expansions == 0 {
            return Err(PlannerError::InvalidParameter {
                name: "max_expansions",
                reason: "must be > 0".into(),
            });
        }
        check_non_negative("goal_tolerance_xy", self.goal_tolerance_xy)?;
        check_non_negative("goal_tolerance_theta", self.goal_tolerance_theta)?;
        check_non_negative("min_reverse_length", self.min_reverse_length)?;
        if self.refinements > 4 {
            return Err(PlannerError::InvalidParameter {
                name: "refinements",
                reason: format!("must be in 0..=4, got {}", self.refinements),
            });
        }
        check_positive("output_step", self.output_step)
    }
}

/// Why a search found no path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NoPathReason {
    /// The 2-D search over the inflated grid does not connect the start to the goal: no path
    /// exists for any heading (a proof, decided before the search).
    Disconnected,
    /// Every reachable search bin was expanded without reaching the goal: none exists at this
    /// discretisation.
    SearchExhausted,
    /// The expansion limit was reached.
    ExpansionLimit,
    /// The time budget was used up.
    TimeLimit,
}

impl std::fmt::Display for NoPathReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            NoPathReason::Disconnected => "start and goal are not connected in the inflated grid",
            NoPathReason::SearchExhausted => "search space exhausted",
            NoPathReason::ExpansionLimit => "expansion limit reached",
            NoPathReason::TimeLimit => "time budget used up",
        })
    }
}

/// Counters of one search.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SearchStats {
    /// Nodes expanded.
    pub expansions: usize,
    /// Nodes created.
    pub nodes: usize,
    /// Analytic shots tried.
    pub analytic_attempts: usize,
    /// Whether the goal was reached by an analytic shot.
    pub analytic_success: bool,
    /// Wall-clock time of the call.
    pub elapsed: Duration,
    /// Of which the set-up before the first expansion (checker, distance transform, tables).
    pub setup: Duration,
    /// Refinement level of the last search run (0: the configured bins).
    pub refinements: usize,
}

/// A search that found nothing: the reason and the counters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoPath {
    /// Why.
    pub reason: NoPathReason,
    /// Counters.
    pub stats: SearchStats,
}

/// A path: poses and the driving direction into each pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Poses `[x, y, θ]`, the start first, the goal (or the accepted goal node) last; θ is
    /// continuous. Spaced at most [`HybridAStarConfig::output_step`] apart (and cusps included).
    pub poses: Vec<[f64; 3]>,
    /// `directions[i]` is the motion from `poses[i-1]` to `poses[i]`: `1` forward, `-1` reverse,
    /// `0` turning on the spot; `directions[0]` repeats `directions[1]` (0 for a 1-pose plan).
    pub directions: Vec<i8>,
    /// Path length (m), translations only.
    pub length: f64,
    /// Search cost of the path.
    pub cost: f64,
    /// Counters.
    pub stats: SearchStats,
}

/// A search's result: a [`Plan`] or a [`NoPath`].
pub type PlanResult = Result<Plan, NoPath>;

// -------------------------------------------------------------------------------------------------

#[derive(Default)]
struct FxHasher(u64);
impl Hasher for FxHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}
type FxMap<K, V> = HashMap<K, V, BuildHasherDefault<FxHasher>>;

/// One motion primitive in the body frame.
#[derive(Debug, Clone)]
struct Primitive {
    /// +1, −1 or 0 (on the spot).
    dir: i8,
    /// Signed curvature (1/m); 0 for straight and on-the-spot turns.
    kappa: f64,
    /// Translation length (m).
    length: f64,
    /// Intermediate and final relative poses at the collision-check spacing.
    sub: Vec<[f64; 3]>,
    /// `(sin, cos)` of each `sub` pose's heading change.
    sub_sc: Vec<(f64, f64)>,
    /// Intermediate and final relative poses at the output spacing.
    out: Vec<[f64; 3]>,
    /// Base cost (length, reverse, steering, turn); switch and steering change are added later.
    cost: f64,
}

#[derive(Debug, Clone, Copy)]
struct Node {
    pose: [f64; 3],
    g: f64,
    parent: u32,
    prim: u16,
    dir: i8,
    kappa: f64,
    /// Length (m) driven in the current direction since the last switch.
    run: f32,
    closed: bool,
}

#[derive(Clone, Copy, PartialEq)]
struct QItem {
    f: f64,
    h: f64,
    node: u32,
}
impl Eq for QItem {}
impl Ord for QItem {
    fn cmp(&self, o: &Self) -> Ordering {
        o.f.total_cmp(&self.f)
            .then_with(|| o.h.total_cmp(&self.h))
            .then_with(|| o.node.cmp(&self.node))
    }
}
impl PartialOrd for QItem {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

const NO_PARENT: u32 = u32::MAX;

/// `p ⊕ d`: a relative pose applied to a world pose.
#[inline]
fn compose(p: [f64; 3], d: [f64; 3]) -> [f64; 3] {
    let (s, c) = p[2].sin_cos();
    [
        p[0] + c * d[0] - s * d[1],
        p[1] + s * d[0] + c * d[1],
        p[2] + d[2],
    ]
}

/// The goal-frame pose of `p`.
#[inline]
fn to_frame(p: [f64; 3], frame: [f64; 3]) -> [f64; 3] {
    let (s, c) = frame[2].sin_cos();
    let (dx, dy) = (p[0] - frame[0], p[1] - frame[1]);
    [c * dx + s * dy, -s * dx + c * dy, p[2] - frame[2]]
}

#[derive(Debug)]
struct Caches {
    table: Option<Arc<FootprintTable>>,
    sweep_table: Option<Arc<FootprintTable>>,
    /// The last grid's checker, by grid fingerprint.
    checker: Option<(u64, CollisionChecker)>,
    /// The last (lazy, partly settled) Dijkstra field, by grid/inflation key and goal cell.
    heuristic: Option<(u64, [u64; 2], ObstacleHeuristic)>,
}

/// The hybrid A* planner. Holds its configuration and caches (footprint tables per resolution,
/// the last grid's checker and the last Dijkstra field per grid and goal) behind a mutex, so
/// `plan` takes `&self` and the planner can be shared between threads.
#[derive(Debug)]
pub struct HybridAStar {
    config: HybridAStarConfig,
    caches: Mutex<Caches>,
}

/// A search the time budget stopped before it expanded anything.
fn out_of_time(t0: Instant, setup: Duration) -> PlanResult {
    Err(NoPath {
        reason: NoPathReason::TimeLimit,
        stats: SearchStats {
            elapsed: t0.elapsed(),
            setup,
            ..SearchStats::default()
        },
    })
}

impl HybridAStar {
    /// A planner after validating `config`.
    pub fn new(config: HybridAStarConfig) -> Result<Self, PlannerError> {
        config.validate()?;
        Ok(Self {
            config,
            caches: Mutex::new(Caches {
                table: None,
                sweep_table: None,
                checker: None,
                heuristic: None,
            }),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &HybridAStarConfig {
        &self.config
    }

    fn caches(&self) -> std::sync::MutexGuard<'_, Caches> {
        // A panic while holding the lock cannot leave the caches inconsistent (they are only
        // replaced whole), so a poisoned lock is simply reused.
        self.caches.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn out_of_time(&self, t0: Instant) -> bool {
        t0.elapsed() > self.config.time_budget
    }

    /// A collision checker for `grid` with this planner's footprint settings, reusing the cached
    /// footprint table when the resolution is unchanged (and the last grid's checker when the
    /// grid is the same).
    pub fn checker(&self, grid: OccupancyGrid) -> Result<CollisionChecker, PlannerError> {
        let fp = grid.fingerprint();
        let built = self.checker_for(grid, fp, None)?;
        // without a deadline the build always finishes
        built.ok_or_else(|| PlannerError::InvalidParameter {
            name: "grid",
            reason: "the checker's set-up was interrupted".into(),
        })
    }

    /// The checker for `grid` (cached), or `None` when `deadline` passed while building it.
    fn checker_for(
        &self,
        grid: OccupancyGrid,
        fp: u64,
        deadline: Option<Instant>,
    ) -> Result<Option<CollisionChecker>, PlannerError> {
        let res = grid.geometry().resolution;
        if let Some((f, ch)) = &self.caches().checker {
            if *f == fp && ch.geometry() == grid.geometry() && *ch.config() == self.config.collision
            {
                return Ok(Some(ch.clone()));
            }
        }
        let cached = self.caches().table.clone();
        let table = match cached {
            Some(t) if t.resolution() == res && *t.config() == self.config.collision => t,
            _ => {
                let t = Arc::new(FootprintTable::new(self.config.collision, res)?);
                self.caches().table = Some(t.clone());
                t
            }
        };
        let ch = match deadline {
            Some(d) => match CollisionChecker::with_table_until(grid, table, d)? {
                Some(ch) => ch,
                None => return Ok(None),
            },
            None => CollisionChecker::with_table(grid, table)?,
        };
        self.caches().checker = Some((fp, ch.clone()));
        Ok(Some(ch))
    }

    /// Plans from `start` to `goal` (`[x, y, θ]` of the rotation centre) on `grid`.
    ///
    /// Errors (for the bindings' `ValueError`): non-finite poses, a start or goal off the grid or
    /// in collision. A search that finds nothing returns `Ok(Err(NoPath))`.
    pub fn plan(
        &self,
        grid: OccupancyGrid,
        start: [f64; 3],
        goal: [f64; 3],
    ) -> Result<PlanResult, PlannerError> {
        self.plan_since(grid, start, goal, Instant::now())
    }

    /// [`Self::plan`] for a call that began at `started` (for example before the caller built
    /// `grid`): the time budget counts from then and covers every set-up step — the checker's
    /// distance transform, the heuristic and the search. A budget already spent returns
    /// [`NoPathReason::TimeLimit`] at once, before the start and goal are collision-checked.
    pub fn plan_since(
        &self,
        grid: OccupancyGrid,
        start: [f64; 3],
        goal: [f64; 3],
        started: Instant,
    ) -> Result<PlanResult, PlannerError> {
        check_finite("start", &start)?;
        check_finite("goal", &goal)?;
        let geom = *grid.geometry();
        for (name, p) in [("start", start), ("goal", goal)] {
            if !geom.contains(p[0], p[1]) {
                return Err(PlannerError::OutsideGrid {
                    name,
                    x: p[0],
                    y: p[1],
                });
            }
        }
        if self.out_of_time(started) {
            return Ok(out_of_time(started, started.elapsed()));
        }
        let fp = grid.fingerprint();
        let deadline = started.checked_add(self.config.time_budget);
        let Some(checker) = self.checker_for(grid, fp, deadline)? else {
            return Ok(out_of_time(started, started.elapsed()));
        };
        self.plan_inner(&checker, fp, start, goal, started)
    }

    /// Like [`Self::plan`] with a prepared checker (its footprint settings are used as given).
    pub fn plan_with_checker(
        &self,
        checker: &CollisionChecker,
        start: [f64; 3],
        goal: [f64; 3],
    ) -> Result<PlanResult, PlannerError> {
        let t0 = Instant::now();
        let fp = checker.grid().fingerprint();
        self.plan_inner(checker, fp, start, goal, t0)
    }

    fn plan_inner(
        &self,
        checker: &CollisionChecker,
        fp: u64,
        start: [f64; 3],
        goal: [f64; 3],
        t0: Instant,
    ) -> Result<PlanResult, PlannerError> {
        check_finite("start", &start)?;
        check_finite("goal", &goal)?;
        let geom = *checker.geometry();
        for (name, p) in [("start", start), ("goal", goal)] {
            if !geom.contains(p[0], p[1]) {
                return Err(PlannerError::OutsideGrid {
                    name,
                    x: p[0],
                    y: p[1],
                });
            }
            if checker.collides(p[0], p[1], p[2]) {
                return Err(PlannerError::InCollision {
                    name,
                    x: p[0],
                    y: p[1],
                    theta: p[2],
                });
            }
        }
        let motion = self.sweep_checker(checker)?;
        if self.out_of_time(t0) {
            return Ok(out_of_time(t0, t0.elapsed()));
        }
        let (key, cell) = self.heuristic_key(checker, fp, goal);
        let cached = self.caches().heuristic.take();
        let mut heur = match cached {
            Some((f, c, h)) if f == key && c == cell => h,
            _ => ObstacleHeuristic::new(checker, [goal[0], goal[1]]),
        };
        let result = self.search((&motion, checker), &mut heur, start, goal, t0);
        self.caches().heuristic = Some((key, cell, heur));
        Ok(result)
    }

    /// The refinement ladder: the search at the configured bins (first with the minimum
    /// reversing length, then without), and after an exhausted search again with every bin
    /// halved, up to [`HybridAStarConfig::refinements`] times. Budgets and counters span all.
    fn search(
        &self,
        (motion, nominal): (&CollisionChecker, &CollisionChecker),
        heur: &mut ObstacleHeuristic,
        start: [f64; 3],
        goal: [f64; 3],
        t0: Instant,
    ) -> PlanResult {
        let cfg = &self.config;
        let rule =
            (cfg.allow_reverse && cfg.min_reverse_length > 0.0).then_some(cfg.min_reverse_length);
        let mut rungs: Vec<(usize, Option<f64>)> = Vec::new();
        for level in 0..=cfg.refinements {
            rungs.push((level, rule));
            if rule.is_some() && (level == 0 || level == cfg.refinements) {
                rungs.push((level, None));
            }
        }
        let setup = t0.elapsed();
        let mut total = SearchStats {
            setup,
            ..SearchStats::default()
        };
        let mut reason = NoPathReason::SearchExhausted;
        for (level, min_reverse) in rungs {
            let left = cfg.max_expansions.saturating_sub(total.expansions);
            let mut s = Search::new(cfg, (motion, nominal), heur, start, goal, t0, level, left);
            s.min_reverse = min_reverse.unwrap_or(0.0);
            let r = s.run();
            let st = match &r {
                Ok(p) => p.stats,
                Err(np) => np.stats,
            };
            total.expansions += st.expansions;
            total.nodes += st.nodes;
            total.analytic_attempts += st.analytic_attempts;
            total.analytic_success = st.analytic_success;
            total.refinements = level;
            total.elapsed = t0.elapsed();
            match r {
                Ok(mut plan) => {
                    plan.stats = total;
                    return Ok(plan);
                }
                Err(np) => {
                    reason = np.reason;
                    if reason != NoPathReason::SearchExhausted {
                        break;
                    }
                }
            }
        }
        Err(NoPath {
            reason,
            stats: total,
        })
    }

    /// Spacing (m) and heading step (rad) at which motions are collision-checked.
    pub fn check_spacing(&self, resolution: f64) -> (f64, f64) {
        (
            (0.25 * resolution).min(0.5 * self.config.output_step),
            2.5f64.to_radians(),
        )
    }

    /// The margin added for motion checks: half of what a footprint point can sweep between two
    /// checked poses (translation plus rotation times the circumscribed radius), plus the
    /// sagitta of an output step (so that poses interpolated linearly between output poses are
    /// covered too) and 1 mm. Checking every pose with it makes the
    /// continuous motion collision-free for the nominal footprint.
    pub fn sweep_margin(&self, resolution: f64) -> f64 {
        let (ds, dth) = self.check_spacing(resolution);
        let mut c = self.config.collision;
        c.safety_margin += 0.5 * ds;
        let sagitta = self.config.output_step.powi(2) * self.config.model.max_curvature() / 8.0;
        0.5 * (ds + c.circumscribed_radius_about_rotation_centre() * dth) + sagitta + 1e-3
    }

    /// The checker used for motions: `checker`'s grid with the footprint grown by
    /// [`Self::sweep_margin`].
    pub fn sweep_checker(
        &self,
        checker: &CollisionChecker,
    ) -> Result<CollisionChecker, PlannerError> {
        let res = checker.geometry().resolution;
        let mut cfg = *checker.config();
        cfg.safety_margin += self.sweep_margin(res);
        let cached = self.caches().sweep_table.clone();
        let table = match cached {
            Some(t) if t.resolution() == res && *t.config() == cfg => t,
            _ => {
                let t = Arc::new(FootprintTable::new(cfg, res)?);
                self.caches().sweep_table = Some(t.clone());
                t
            }
        };
        checker.with_other_table(table)
    }

    /// Drops the per-map caches: the last grid's checker and Dijkstra field (for benchmarks
    /// that must not reuse them).
    pub fn clear_heuristic_cache(&self) {
        let mut c = self.caches();
        c.heuristic = None;
        c.checker = None;
    }

    fn heuristic_key(
        &self,
        checker: &CollisionChecker,
        fp: u64,
        goal: [f64; 3],
    ) -> (u64, [u64; 2]) {
        let key = fp
            ^ checker
                .config()
                .inscribed_radius_about_rotation_centre()
                .to_bits()
                .rotate_left(17)
            ^ u64::from(checker.config().unknown_is_occupied)
            ^ (u64::from(checker.config().outside_is_occupied) << 1);
        let cell = checker.geometry().cell_signed(goal[0], goal[1]);
        (key, [cell.0 as u64, cell.1 as u64])
    }

    /// The whole Dijkstra field for this checker's grid and goal cell (every reachable cell
    /// settled); the search itself settles only what it needs.
    pub fn obstacle_heuristic(
        &self,
        checker: &CollisionChecker,
        goal: [f64; 3],
    ) -> ObstacleHeuristic {
        ObstacleHeuristic::compute(checker, [goal[0], goal[1]])
    }
}

/// Lengths of each motion's primitives relative to the nominal step, shortest first: longer
/// ones are used where the nominal one ends in its own bin, shorter ones where it collides.
const LENGTH_SCALES: [f64; 5] = [0.25, 0.5, 1.0, 2.0, 4.0];
/// Analytic candidates (cheapest first) collision-checked per shot.
const SHOTS_PER_EXPANSION: usize = 3;

struct Search<'a> {
    cfg: &'a HybridAStarConfig,
    /// The swept-footprint checker for turning motions.
    checker: &'a CollisionChecker,
    /// The nominal checker, enough for straight motions: a rectangle moved along its own axis
    /// by less than its length stays inside the union of its two end poses.
    nominal: &'a CollisionChecker,
    heur: &'a mut ObstacleHeuristic,
    start: [f64; 3],
    goal: [f64; 3],
    t0: Instant,
    deadline: Option<Instant>,
    prims: Vec<Primitive>,
    /// Per motion (direction, curvature), its primitives' indices, shortest first.
    families: Vec<Vec<usize>>,
    kappa_max: f64,
    radius: f64,
    curve: CurveKind,
    nh_euclid_only: bool,
    check_step: f64,
    /// Bin size (m), bins per grid cell side and heading bins at this refinement level.
    bin_cell: f64,
    sub: usize,
    heading_bins: usize,
    max_expansions: usize,
    /// Shortest allowed reversing segment (m); 0 when unconstrained.
    min_reverse: f64,
    nodes: Vec<Node>,
    map: FxMap<u64, u32>,
    open: BinaryHeap<QItem>,
    stats: SearchStats,
}

impl<'a> Search<'a> {
    #[allow(clippy::too_many_arguments)]
    fn new(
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
        let mut prims = Vec::new();
        let mut families = Vec::new();
        let dirs: &[i8] = if cfg.allow_reverse { &[1, -1] } else { &[1] };
        let k = cfg.curvature_steps as i32;
        let max_dth = 2.5f64.to_radians();
        for &dir in dirs {
            for i in -k..=k {
                let kappa = kappa_max * i as f64 / k as f64;
                let mut family = Vec::new();
                for v in LENGTH_SCALES {
                    let len = step * v;
                    if v < 1.0 && len < check_step {
                        continue;
                    }
                    family.push(prims.len());
                    prims.push(Primitive::arc(cfg, dir, kappa, kappa_max, len, check_step));
                }
                families.push(family);
            }
        }
        if cfg.model.turns_in_place() {
            for sign in [1.0, -1.0] {
                let mut family = Vec::new();
                for v in LENGTH_SCALES {
                    let turn = sign * cfg.turn_in_place_step * v;
                    let n = (turn.abs() / max_dth).ceil().max(1.0) as usize;
                    let sub: Vec<[f64; 3]> = (1..=n)
                        .map(|j| [0.0, 0.0, turn * j as f64 / n as f64])
                        .collect();
                    family.push(prims.len());
                    prims.push(Primitive {
                        dir: 0,
                        kappa: 0.0,
                        length: 0.0,
                        out: sub.clone(),
                        sub_sc: sub.iter().map(|d| d[2].sin_cos()).collect(),
                        sub,
                        cost: cfg.costs.turn_in_place * turn.abs(),
                    });
                }
                families.push(family);
            }
        }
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
            t0,
            deadline: t0.checked_add(cfg.time_budget),
            prims,
            families,
            kappa_max,
            radius: 1.0 / kappa_max,
            curve,
            nh_euclid_only: cfg.model.turns_in_place(),
            check_step,
            bin_cell: res / sub as f64,
            sub,
            heading_bins: cfg.heading_bins * sub,
            max_expansions,
            min_reverse: 0.0,
            nodes: Vec::new(),
            map: FxMap::default(),
            open: BinaryHeap::new(),
            stats: SearchStats::default(),
        }
    }

    fn bin_key(&self, p: [f64; 3]) -> Option<u64> {
        let g = self.checker.geometry();
        let r = ((p[1] - g.origin[1]) / self.bin_cell).floor();
        let c = ((p[0] - g.origin[0]) / self.bin_cell).floor();
        let (rows, cols) = ((g.rows * self.sub) as f64, (g.cols * self.sub) as f64);
        if !(r >= 0.0 && c >= 0.0 && r < rows && c < cols) {
            return None;
        }
        let nb = self.heading_bins;
        let hb = ((p[2].rem_euclid(TAU) / TAU) * nb as f64).floor() as usize % nb;
        Some(((r as u64 * cols as u64) + c as u64) * nb as u64 + hb as u64)
    }

    fn heuristic(&mut self, p: [f64; 3]) -> Result<f64, DeadlinePassed> {
        let h2 = self.heur.value_by(p[0], p[1], self.deadline)?;
        if !h2.is_finite() {
            return Ok(f64::INFINITY);
        }
        let hn = if self.nh_euclid_only {
            ((p[0] - self.goal[0]).powi(2) + (p[1] - self.goal[1]).powi(2)).sqrt()
        } else {
            LengthTable::get(self.curve).length(to_frame(p, self.goal), self.radius)
        };
        Ok(self.cfg.heuristic_weight * h2.max(hn))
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
    fn reverse_run_ok(&self, run: f64) -> bool {
        run <= 0.0 || run + 1e-9 >= self.min_reverse
    }

    fn run(&mut self) -> PlanResult {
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
            closed: false,
        });
        self.map.insert(k0, 0);
        let Ok(h0) = self.heuristic(self.start) else {
            return self.no_path(NoPathReason::TimeLimit);
        };
        self.open.push(QItem {
            f: h0,
            h: h0,
            node: 0,
        });
        let mut since_shot = usize::MAX / 2;
        while let Some(item) = self.open.pop() {
            let ni = item.node as usize;
            if self.nodes[ni].closed {
                continue;
            }
            self.nodes[ni].closed = true;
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
            let h_raw = item.h / self.cfg.heuristic_weight;
            let interval = 1 + (h_raw / self.cfg.analytic_scale).floor() as usize;
            since_shot += 1;
            if since_shot >= interval {
                since_shot = 0;
                self.stats.analytic_attempts += 1;
                if let Some(path) = self.analytic_shot(&node) {
                    self.stats.analytic_success = true;
                    return Ok(self.reconstruct(ni, Some(path)));
                }
            }
            if self.expand(ni).is_err() {
                return self.no_path(NoPathReason::TimeLimit);
            }
        }
        self.no_path(NoPathReason::SearchExhausted)
    }

    /// The search cost of driving `path` from a node that arrived with direction `dir`:
    /// length (reverse multiplied), steering on the arcs and a switch penalty per change of
    /// direction, including the change at the join. `None` when the path holds a reversing run
    /// shorter than the minimum (a run carried in from the node counts, `run` metres).
    fn shot_cost(&self, dir: i8, run: f64, path: &CurvePath) -> Option<f64> {
        let c = &self.cfg.costs;
        let (mut cost, mut prev, mut rev) = (0.0, dir, if dir < 0 { run } else { 0.0 });
        for seg in path.segments.iter().filter(|s| s.length.abs() > 1e-12) {
            let d: i8 = if seg.length < 0.0 { -1 } else { 1 };
            let l = seg.length.abs();
            cost += l * if d < 0 { c.reverse } else { 1.0 };
            if seg.steer != Steer::Straight {
                cost += c.steering * l;
            }
            if prev != 0 && prev != d {
                cost += c.direction_switch;
            }
            if d < 0 {
                rev += l;
            } else {
                if !self.reverse_run_ok(rev) {
                    return None;
                }
                rev = 0.0;
            }
            prev = d;
        }
        self.reverse_run_ok(rev).then_some(cost)
    }

    /// The cheapest collision-free analytic path from `node` to the goal among the
    /// [`SHOTS_PER_EXPANSION`] cheapest candidates (by [`Self::shot_cost`]), if any.
    fn analytic_shot(&self, node: &Node) -> Option<CurvePath> {
        let p = node.pose;
        let mut cands: Vec<(f64, CurvePath)> = match self.curve {
            CurveKind::ReedsShepp => ReedsShepp::new(self.radius)
                .ok()?
                .all_paths(p, self.goal)
                .ok()?,
            CurveKind::Dubins => vec![Dubins::new(self.radius)
                .ok()?
                .shortest_unchecked(p, self.goal)],
        }
        .into_iter()
        .filter_map(|c| Some((self.shot_cost(node.dir, f64::from(node.run), &c)?, c)))
        .collect();
        cands.sort_by(|a, b| a.0.total_cmp(&b.0));
        cands
            .into_iter()
            .take(SHOTS_PER_EXPANSION)
            .map(|(_, c)| c)
            .find(|c| !c.segments.is_empty() && self.curve_free(p, c))
    }

    /// Collision check along `path` from `p` in driving order; the goal itself was checked
    /// with the nominal footprint, the poses before it with the swept one.
    fn curve_free(&self, p: [f64; 3], path: &CurvePath) -> bool {
        let last_seg = path.segments.iter().rposition(|s| s.length.abs() > 1e-12);
        let mut q = p;
        for (si, seg) in path.segments.iter().enumerate() {
            let l = seg.length.abs();
            if l <= 1e-12 {
                continue;
            }
            let max_dth = 2.5f64.to_radians();
            let turn = if seg.steer == Steer::Straight {
                0.0
            } else {
                l / self.radius
            };
            let n = ((l / self.check_step).ceil() as usize)
                .max((turn / max_dth).ceil() as usize)
                .max(1);
            for k in 1..=n {
                if Some(si) == last_seg && k == n {
                    break;
                }
                let s = seg.length * k as f64 / n as f64;
                let r = advance(q, seg.steer, s, self.radius);
                let checker = if seg.steer == Steer::Straight {
                    self.nominal
                } else {
                    self.checker
                };
                if checker.collides(r[0], r[1], r[2]) {
                    return false;
                }
            }
            q = advance(q, seg.steer, seg.length, self.radius);
        }
        true
    }

    /// Whether every sub-pose of `prim` from `base` (with `(sin, cos)` of its heading) is free.
    fn motion_free(&self, base: [f64; 3], (s, c): (f64, f64), prim: &Primitive) -> bool {
        let n = prim.sub.len();
        let checker = if prim.dir != 0 && prim.kappa == 0.0 {
            self.nominal
        } else {
            self.checker
        };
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
        !(0..n - 1).any(at)
    }

    /// Creates the successors of node `ni`. Per motion, the longest primitive that is free is
    /// used; shorter ones are tried only when the longer one collides (or leaves the grid), and
    /// never one that stays in the node's bin.
    fn expand(&mut self, ni: usize) -> Result<(), DeadlinePassed> {
        let prims = std::mem::take(&mut self.prims);
        let families = std::mem::take(&mut self.families);
        let r = self.expand_with(ni, &prims, &families);
        self.prims = prims;
        self.families = families;
        r
    }

    fn expand_with(
        &mut self,
        ni: usize,
        prims: &[Primitive],
        families: &[Vec<usize>],
    ) -> Result<(), DeadlinePassed> {
        let node = self.nodes[ni];
        let parent_key = self.bin_key(node.pose);
        let base_sc = node.pose[2].sin_cos();
        for family in families {
            // the nominal primitive, or the first longer one that leaves the node's bin
            let nominal = family.len().saturating_sub(3);
            let Some(mut v) = (nominal..family.len()).find(|&v| {
                let end = prims[family[v]].sub.last().map(|d| compose(node.pose, *d));
                end.is_none_or(|e| self.bin_key(e) != parent_key)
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
                let end = compose(node.pose, *last);
                let key = self.bin_key(end);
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
                let existing = self.map.get(&key).copied();
                if let Some(e) = existing {
                    if self.nodes[e as usize].closed {
                        break;
                    }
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
                if let Some(e) = existing {
                    if self.nodes[e as usize].g <= g {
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
                    closed: false,
                });
                if let Some(e) = existing {
                    // the old node stays in the heap but is marked closed so it is skipped
                    self.nodes[e as usize].closed = true;
                }
                self.map.insert(key, idx);
                self.open.push(QItem {
                    f: g + h,
                    h,
                    node: idx,
                });
                break;
            }
        }
        Ok(())
    }

    fn reconstruct(&mut self, last: usize, shot: Option<CurvePath>) -> Plan {
        let mut chain = Vec::new();
        let mut i = last as u32;
        while i != NO_PARENT {
            chain.push(i as usize);
            i = self.nodes[i as usize].parent;
        }
        chain.reverse();
        let mut poses = vec![self.start];
        let mut dirs: Vec<i8> = vec![0];
        let mut length = 0.0;
        let out_step = self.cfg.output_step;
        for w in chain.windows(2) {
            let (a, b) = (self.nodes[w[0]], self.nodes[w[1]]);
            let prim = &self.prims[b.prim as usize];
            let base = a.pose;
            for d in &prim.out {
                poses.push(compose(base, *d));
                dirs.push(prim.dir);
            }
            length += prim.length;
        }
        let end = self.nodes[last];
        let mut cost = end.g;
        if let Some(path) = shot {
            let samples = path.sample(end.pose, out_step);
            for s in samples.iter().skip(1) {
                poses.push(s.pose);
                dirs.push(s.direction);
            }
            length += path.length();
            // the min-reverse rule is off here when the shot passed it anyway: cost only
            let saved = self.min_reverse;
            self.min_reverse = 0.0;
            cost += self.shot_cost(end.dir, 0.0, &path).unwrap_or(0.0);
            self.min_reverse = saved;
        }
        if dirs.len() > 1 {
            dirs[0] = dirs[1];
        }
        self.stats.nodes = self.nodes.len();
        self.stats.elapsed = self.t0.elapsed();
        Plan {
            poses,
            directions: dirs,
            length,
            cost,
            stats: self.stats,
        }
    }
}

impl Primitive {
    /// An arc (straight for `kappa = 0`) of `len` metres driven in direction `dir`.
    fn arc(
        cfg: &HybridAStarConfig,
        dir: i8,
        kappa: f64,
        kappa_max: f64,
        len: f64,
        check_step: f64,
    ) -> Self {
        let max_dth = 2.5f64.to_radians();
        let at = |s: f64| {
            if kappa.abs() < 1e-12 {
                advance([0.0; 3], Steer::Straight, s, 1.0)
            } else {
                let r = 1.0 / kappa.abs();
                let steer = if kappa > 0.0 {
                    Steer::Left
                } else {
                    Steer::Right
                };
                advance([0.0; 3], steer, s, r)
            }
        };
        let n = ((len / check_step).ceil() as usize)
            .max((len * kappa.abs() / max_dth).ceil() as usize)
            .max(1);
        let sub: Vec<[f64; 3]> = (1..=n)
            .map(|j| at(len * j as f64 / n as f64 * dir as f64))
            .collect();
        let m = ((len / cfg.output_step).ceil() as usize)
            .max((len * kappa.abs() / 5f64.to_radians()).ceil() as usize)
            .max(1);
        let out = (1..=m)
            .map(|j| at(len * j as f64 / m as f64 * dir as f64))
            .collect();
        let mut cost = len * if dir < 0 { cfg.costs.reverse } else { 1.0 };
        cost += cfg.costs.steering * len * kappa.abs() / kappa_max;
        Self {
            dir,
            kappa,
            length: len,
            sub_sc: sub.iter().map(|d| d[2].sin_cos()).collect(),
            sub,
            out,
            cost,
        }
    }
}
