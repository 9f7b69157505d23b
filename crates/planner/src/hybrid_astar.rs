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
use crate::heuristic::ObstacleHeuristic;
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
    heuristic: Option<(u64, [u64; 2], Arc<ObstacleHeuristic>)>,
}

/// The hybrid A* planner. Holds its configuration and caches (footprint table per resolution,
/// Dijkstra field per grid and goal) behind a mutex, so `plan` takes `&self` and the planner
/// can be shared between threads.
#[derive(Debug)]
pub struct HybridAStar {
    config: HybridAStarConfig,
    caches: Mutex<Caches>,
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

    /// A collision checker for `grid` with this planner's footprint settings, reusing the cached
    /// footprint table when the resolution is unchanged.
    pub fn checker(&self, grid: OccupancyGrid) -> Result<CollisionChecker, PlannerError> {
        let res = grid.geometry().resolution;
        let cached = self.caches().table.clone();
        let table = match cached {
            Some(t) if t.resolution() == res && *t.config() == self.config.collision => t,
            _ => {
                let t = Arc::new(FootprintTable::new(self.config.collision, res)?);
                self.caches().table = Some(t.clone());
                t
            }
        };
        CollisionChecker::with_table(grid, table)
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
        let checker = self.checker(grid)?;
        self.plan_with_checker(&checker, start, goal)
    }

    /// Like [`Self::plan`] with a prepared checker (its footprint settings are used as given).
    pub fn plan_with_checker(
        &self,
        checker: &CollisionChecker,
        start: [f64; 3],
        goal: [f64; 3],
    ) -> Result<PlanResult, PlannerError> {
        let t0 = Instant::now();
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
        let heur = self.obstacle_heuristic(checker, goal);
        let motion = self.sweep_checker(checker)?;
        let mut search = Search::new(&self.config, &motion, &heur, start, goal, t0);
        Ok(search.run())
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

    /// Drops the cached Dijkstra field (for benchmarks that must not reuse it).
    pub fn clear_heuristic_cache(&self) {
        self.caches().heuristic = None;
    }

    /// The cached Dijkstra field for this checker's grid and goal cell.
    pub fn obstacle_heuristic(
        &self,
        checker: &CollisionChecker,
        goal: [f64; 3],
    ) -> Arc<ObstacleHeuristic> {
        let fp = checker.grid().fingerprint()
            ^ checker
                .config()
                .inscribed_radius_about_rotation_centre()
                .to_bits()
                .rotate_left(17)
            ^ u64::from(checker.config().unknown_is_occupied)
            ^ (u64::from(checker.config().outside_is_occupied) << 1);
        let g = checker.geometry();
        let cell = g.cell_signed(goal[0], goal[1]);
        let key = [cell.0 as u64, cell.1 as u64];
        if let Some((f, k, h)) = &self.caches().heuristic {
            if *f == fp && *k == key {
                return h.clone();
            }
        }
        let h = Arc::new(ObstacleHeuristic::compute(checker, [goal[0], goal[1]]));
        self.caches().heuristic = Some((fp, key, h.clone()));
        h
    }
}

struct Search<'a> {
    cfg: &'a HybridAStarConfig,
    checker: &'a CollisionChecker,
    heur: &'a ObstacleHeuristic,
    start: [f64; 3],
    goal: [f64; 3],
    t0: Instant,
    prims: Vec<Primitive>,
    kappa_max: f64,
    radius: f64,
    curve: CurveKind,
    nh_euclid_only: bool,
    check_step: f64,
    nodes: Vec<Node>,
    map: FxMap<u64, u32>,
    open: BinaryHeap<QItem>,
    stats: SearchStats,
}

impl<'a> Search<'a> {
    fn new(
        cfg: &'a HybridAStarConfig,
        checker: &'a CollisionChecker,
        heur: &'a ObstacleHeuristic,
        start: [f64; 3],
        goal: [f64; 3],
        t0: Instant,
    ) -> Self {
        let res = checker.geometry().resolution;
        let kappa_max = cfg.model.max_curvature();
        let check_step = (0.25 * res).min(0.5 * cfg.output_step);
        let step = if cfg.step_length > 0.0 {
            cfg.step_length
        } else {
            1.5 * res * std::f64::consts::SQRT_2
        };
        let mut prims = Vec::new();
        let dirs: &[i8] = if cfg.allow_reverse { &[1, -1] } else { &[1] };
        let k = cfg.curvature_steps as i32;
        let max_dth = 2.5f64.to_radians();
        for &dir in dirs {
            for i in -k..=k {
                let kappa = kappa_max * i as f64 / k as f64;
                let n = ((step / check_step).ceil() as usize)
                    .max((step * kappa.abs() / max_dth).ceil() as usize)
                    .max(1);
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
                let sub = (1..=n)
                    .map(|j| at(step * j as f64 / n as f64 * dir as f64))
                    .collect();
                let m = ((step / cfg.output_step).ceil() as usize)
                    .max((step * kappa.abs() / 5f64.to_radians()).ceil() as usize)
                    .max(1);
                let out = (1..=m)
                    .map(|j| at(step * j as f64 / m as f64 * dir as f64))
                    .collect();
                let mut cost = step * if dir < 0 { cfg.costs.reverse } else { 1.0 };
                cost += cfg.costs.steering * step * kappa.abs() / kappa_max;
                let sub: Vec<[f64; 3]> = sub;
                prims.push(Primitive {
                    dir,
                    kappa,
                    length: step,
                    sub_sc: sub.iter().map(|d| d[2].sin_cos()).collect(),
                    sub,
                    out,
                    cost,
                });
            }
        }
        if cfg.model.turns_in_place() {
            for sign in [1.0, -1.0] {
                let turn = sign * cfg.turn_in_place_step;
                let n = (cfg.turn_in_place_step / max_dth).ceil().max(1.0) as usize;
                let sub: Vec<[f64; 3]> = (1..=n)
                    .map(|j| [0.0, 0.0, turn * j as f64 / n as f64])
                    .collect();
                prims.push(Primitive {
                    dir: 0,
                    kappa: 0.0,
                    length: 0.0,
                    out: sub.clone(),
                    sub_sc: sub.iter().map(|d| d[2].sin_cos()).collect(),
                    sub,
                    cost: cfg.costs.turn_in_place * cfg.turn_in_place_step,
                });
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
            heur,
            start,
            goal,
            t0,
            prims,
            kappa_max,
            radius: 1.0 / kappa_max,
            curve,
            nh_euclid_only: cfg.model.turns_in_place(),
            check_step,
            nodes: Vec::new(),
            map: FxMap::default(),
            open: BinaryHeap::new(),
            stats: SearchStats::default(),
        }
    }

    fn bin_key(&self, p: [f64; 3]) -> Option<u64> {
        let g = self.checker.geometry();
        let (r, c) = g.cell_signed(p[0], p[1]);
        if !g.in_bounds(r, c) {
            return None;
        }
        let nb = self.cfg.heading_bins;
        let hb = ((p[2].rem_euclid(TAU) / TAU) * nb as f64).floor() as usize % nb;
        Some(((r as u64 * g.cols as u64) + c as u64) * nb as u64 + hb as u64)
    }

    fn heuristic(&self, p: [f64; 3]) -> f64 {
        let h2 = self.heur.value(p[0], p[1]);
        if !h2.is_finite() {
            return f64::INFINITY;
        }
        let hn = if self.nh_euclid_only {
            ((p[0] - self.goal[0]).powi(2) + (p[1] - self.goal[1]).powi(2)).sqrt()
        } else {
            LengthTable::get(self.curve).length(to_frame(p, self.goal), self.radius)
        };
        self.cfg.heuristic_weight * h2.max(hn)
    }

    fn no_path(&mut self, reason: NoPathReason) -> PlanResult {
        self.stats.nodes = self.nodes.len();
        self.stats.elapsed = self.t0.elapsed();
        Err(NoPath {
            reason,
            stats: self.stats,
        })
    }

    fn run(&mut self) -> PlanResult {
        if !self.heur.reachable(self.start[0], self.start[1]) {
            return self.no_path(NoPathReason::Disconnected);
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
            closed: false,
        });
        self.map.insert(k0, 0);
        let h0 = self.heuristic(self.start);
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
            if self.stats.expansions >= self.cfg.max_expansions {
                return self.no_path(NoPathReason::ExpansionLimit);
            }
            if self.stats.expansions.is_multiple_of(16) && self.t0.elapsed() > self.cfg.time_budget
            {
                return self.no_path(NoPathReason::TimeLimit);
            }
            self.stats.expansions += 1;
            let node = self.nodes[ni];
            // goal within tolerance?
            let p = node.pose;
            let dxy = ((p[0] - self.goal[0]).powi(2) + (p[1] - self.goal[1]).powi(2)).sqrt();
            let dth = crate::collision::angle_diff(p[2], self.goal[2]).abs();
            if dxy <= self.cfg.goal_tolerance_xy && dth <= self.cfg.goal_tolerance_theta {
                return Ok(self.reconstruct(ni, None));
            }
            // analytic expansion
            let h_raw = item.h / self.cfg.heuristic_weight;
            let interval = 1 + (h_raw / self.cfg.analytic_scale).floor() as usize;
            since_shot += 1;
            if since_shot >= interval {
                since_shot = 0;
                self.stats.analytic_attempts += 1;
                if let Some(path) = self.analytic_shot(p) {
                    self.stats.analytic_success = true;
                    return Ok(self.reconstruct(ni, Some(path)));
                }
            }
            self.expand(ni);
        }
        self.no_path(NoPathReason::SearchExhausted)
    }

    fn analytic_shot(&self, p: [f64; 3]) -> Option<CurvePath> {
        let path = match self.curve {
            CurveKind::ReedsShepp => ReedsShepp::new(self.radius)
                .ok()?
                .shortest_unchecked(p, self.goal),
            CurveKind::Dubins => Dubins::new(self.radius)
                .ok()?
                .shortest_unchecked(p, self.goal),
        };
        // collision-check along the path in driving order; the goal itself was checked with
        // the nominal footprint, the poses before it with the swept one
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
                if self.checker.collides(r[0], r[1], r[2]) {
                    return None;
                }
            }
            q = advance(q, seg.steer, seg.length, self.radius);
        }
        Some(path)
    }

    /// Whether every sub-pose of `prim` from `base` (with `(sin, cos)` of its heading) is free.
    fn motion_free(&self, base: [f64; 3], (s, c): (f64, f64), prim: &Primitive) -> bool {
        let n = prim.sub.len();
        let at = |k: usize| {
            let d = prim.sub[k];
            let (ds, dc) = prim.sub_sc[k];
            let x = base[0] + c * d[0] - s * d[1];
            let y = base[1] + s * d[0] + c * d[1];
            // sin/cos of base + dθ by angle addition
            let (ss, cc) = (s * dc + c * ds, c * dc - s * ds);
            self.checker.collides_sc(x, y, base[2] + d[2], ss, cc)
        };
        if n == 0 || at(n - 1) {
            return n == 0;
        }
        !(0..n - 1).any(at)
    }

    fn expand(&mut self, ni: usize) {
        let node = self.nodes[ni];
        let parent_key = self.bin_key(node.pose);
        let base_sc = node.pose[2].sin_cos();
        for (pi, prim) in self.prims.iter().enumerate() {
            if !self.cfg.allow_reverse && prim.dir < 0 {
                continue;
            }
            let Some(last) = prim.sub.last() else {
                continue;
            };
            let end = compose(node.pose, *last);
            let Some(key) = self.bin_key(end) else {
                continue;
            };
            if Some(key) == parent_key {
                continue;
            }
            let existing = self.map.get(&key).copied();
            if let Some(e) = existing {
                if self.nodes[e as usize].closed {
                    continue;
                }
            }
            // cost
            let mut g = node.g + prim.cost;
            let moving = prim.dir != 0;
            if node.parent != NO_PARENT && node.dir != 0 && moving && node.dir != prim.dir {
                g += self.cfg.costs.direction_switch;
            }
            if moving && node.dir != 0 {
                g += self.cfg.costs.steering_change * (prim.kappa - node.kappa).abs()
                    / self.kappa_max;
            }
            if let Some(e) = existing {
                if self.nodes[e as usize].g <= g {
                    continue;
                }
            }
            // collision: the end pose first (most likely to collide), then the rest in order
            if !self.motion_free(node.pose, base_sc, prim) {
                continue;
            }
            let h = self.heuristic(end);
            if !h.is_finite() {
                continue;
            }
            let idx = self.nodes.len() as u32;
            self.nodes.push(Node {
                pose: end,
                g,
                parent: ni as u32,
                prim: pi as u16,
                dir: if moving { prim.dir } else { node.dir },
                kappa: if moving { prim.kappa } else { node.kappa },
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
        }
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
        let mut cost = self.nodes[last].g;
        if let Some(path) = shot {
            let from = self.nodes[last].pose;
            let samples = path.sample(from, out_step);
            for s in samples.iter().skip(1) {
                poses.push(s.pose);
                dirs.push(s.direction);
            }
            length += path.length();
            let mut prev_dir = self.nodes[last].dir;
            for seg in &path.segments {
                if seg.length.abs() <= 1e-12 {
                    continue;
                }
                let d: i8 = if seg.length < 0.0 { -1 } else { 1 };
                cost += seg.length.abs() * if d < 0 { self.cfg.costs.reverse } else { 1.0 };
                if prev_dir != 0 && prev_dir != d {
                    cost += self.cfg.costs.direction_switch;
                }
                prev_dir = d;
            }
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
