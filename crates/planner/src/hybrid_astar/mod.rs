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
//! The first collision-free shot ends the search, as in Dolgov et al. and Nav2 Smac: so even at
//! `heuristic_weight = 1` the path is not guaranteed optimal (from a far node the shot can be a
//! costlier manoeuvre than what further expansion would find).
//!
//! Every call terminates: it stops after [`HybridAStarConfig::max_expansions`] expansions or
//! [`HybridAStarConfig::time_budget`], whichever comes first, and reports a [`NoPathReason`].
//! Results are deterministic for a given input unless the time budget cuts the search.

mod analytic;
mod bins;
mod open;
mod primitives;
mod reconstruct;
mod search;

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use octopath_kinematics::SkidSteer;

use crate::collision::{CollisionChecker, CollisionConfig, Footprint, FootprintTable};
use crate::error::{check_non_negative, check_positive, PlannerError};
use crate::grid::OccupancyGrid;
use crate::heuristic::ObstacleHeuristic;
use search::Search;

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
    /// Expansion limit (default 10⁶, a memory bound of about 200 MB of nodes and open list;
    /// the time budget is usually what ends a search).
    pub max_expansions: usize,
    /// Wall-clock limit.
    pub time_budget: Duration,
    /// Position tolerance (m) for accepting a search node as the goal.
    pub goal_tolerance_xy: f64,
    /// Heading tolerance (rad) for accepting a search node as the goal.
    pub goal_tolerance_theta: f64,
    /// Spacing (m) of the output poses; it also sets the motion checks' spacing and sweep
    /// margin ([`HybridAStar::check_spacing`], [`HybridAStar::sweep_margin`]).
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
            max_expansions: 1_000_000,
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
        let Some(table) = self.table_for(false, self.config.collision, res, deadline)? else {
            return Ok(None);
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

    /// The footprint table for `cfg` at `res`, from the cache (`sweep`: the motions' table,
    /// else the nominal one) or built there; `None` when `deadline` passed while building it.
    fn table_for(
        &self,
        sweep: bool,
        cfg: CollisionConfig,
        res: f64,
        deadline: Option<Instant>,
    ) -> Result<Option<Arc<FootprintTable>>, PlannerError> {
        let cached = {
            let c = self.caches();
            if sweep {
                c.sweep_table.clone()
            } else {
                c.table.clone()
            }
        };
        if let Some(t) = cached {
            if t.resolution() == res && *t.config() == cfg {
                return Ok(Some(t));
            }
        }
        let built = match deadline {
            Some(d) => FootprintTable::new_until(cfg, res, d)?,
            None => Some(FootprintTable::new(cfg, res)?),
        };
        let Some(t) = built.map(Arc::new) else {
            return Ok(None);
        };
        let mut c = self.caches();
        *(if sweep {
            &mut c.sweep_table
        } else {
            &mut c.table
        }) = Some(t.clone());
        Ok(Some(t))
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
        grid.geometry().check_endpoints(start, goal)?;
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
        checker.geometry().check_endpoints(start, goal)?;
        for (name, p) in [("start", start), ("goal", goal)] {
            if checker.collides(p[0], p[1], p[2]) {
                return Err(PlannerError::InCollision {
                    name,
                    x: p[0],
                    y: p[1],
                    theta: p[2],
                });
            }
        }
        let deadline = t0.checked_add(self.config.time_budget);
        let Some(motion) = self.sweep_checker_until(checker, deadline)? else {
            return Ok(out_of_time(t0, t0.elapsed()));
        };
        if self.out_of_time(t0) {
            return Ok(out_of_time(t0, t0.elapsed()));
        }
        let (key, cell) = self.heuristic_key(checker, fp, goal);
        let cached = self.caches().heuristic.take();
        let mut heur = match cached {
            Some((f, c, h)) if f == key && c == cell => h,
            Some((f, _, h)) if f == key => h.retarget([goal[0], goal[1]]),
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
        self.sweep_checker_until(checker, None)?
            .ok_or_else(|| PlannerError::InvalidParameter {
                name: "footprint",
                reason: "the sweep table's build was interrupted".into(),
            })
    }

    /// [`Self::sweep_checker`], or `None` when `deadline` passed while building its table.
    fn sweep_checker_until(
        &self,
        checker: &CollisionChecker,
        deadline: Option<Instant>,
    ) -> Result<Option<CollisionChecker>, PlannerError> {
        let res = checker.geometry().resolution;
        let mut cfg = *checker.config();
        cfg.safety_margin += self.sweep_margin(res);
        match self.table_for(true, cfg, res, deadline)? {
            Some(table) => checker.with_other_table(table).map(Some),
            None => Ok(None),
        }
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
