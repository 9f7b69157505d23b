//! RRT and RRT* in `(x, y, θ)` with Reeds-Shepp steering and a pluggable sampler.
//!
//! **Steering**: the shortest Reeds-Shepp path (turning radius [`RrtConfig::turning_radius`])
//! from the tree node to the sample, cut after [`RrtConfig::step_size`] metres, so every edge
//! is drivable by a car-like or skid-steer robot; edge cost is its length. **Nearest node**:
//! the smallest `|Δxy|² + (r·Δθ)²/4` over the tree (a linear scan; cheap for the few thousand
//! nodes these trees hold). **Collision**: edges are checked with the shared checker with the
//! footprint grown by [`RrtConfig::clearance`] plus the same swept margin hybrid A* uses, at
//! `resolution/4` spacing. **Goal**: with probability [`RrtConfig::goal_bias`] the goal is the
//! sample; a new node within [`RrtConfig::connect_radius`] of the goal tries the exact
//! Reeds-Shepp connection. RRT stops at the first solution; RRT* (Karaman & Frazzoli 2011)
//! chooses the cheapest parent among the nodes within the rewiring radius, rewires them, and
//! runs until its iteration or time limit, returning the best solution.
//!
//! **Samplers** ([`Sampler`]): [`UniformSampler`] over the grid, or [`HeatmapSampler`] — a
//! per-cell weight array (the Neural RRT* heat map) mixed with uniform sampling at a ratio.
//! Heading is uniform in both. All randomness comes from one [`Rng`] seeded by
//! [`RrtConfig::seed`].

use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::collision::{angle_diff, CollisionChecker, FootprintTable};
use crate::curves::{CurvePath, ReedsShepp};
use crate::error::{check_non_negative, check_positive, PlannerError};
use crate::grid::{GridGeometry, OccupancyGrid};
use crate::hybrid_astar::{NoPath, NoPathReason, Plan, PlanResult, SearchStats};
use crate::rng::Rng;

/// Where RRT draws its samples: a position in the world (heading is drawn by the planner).
pub trait Sampler {
    /// One position `[x, y]` (m) on `geometry`'s grid.
    fn sample(&mut self, rng: &mut Rng, geometry: &GridGeometry) -> [f64; 2];
}

/// Uniform positions over the whole grid.
#[derive(Debug, Clone, Copy, Default)]
pub struct UniformSampler;

impl Sampler for UniformSampler {
    fn sample(&mut self, rng: &mut Rng, g: &GridGeometry) -> [f64; 2] {
        let [x0, y0, x1, y1] = g.bounds();
        [rng.range(x0, x1), rng.range(y0, y1)]
    }
}

/// Positions drawn from a per-cell heat map (row-major like the grid, non-negative weights)
/// with probability `1 − uniform_ratio`, uniformly otherwise; uniform within the drawn cell.
#[derive(Debug, Clone)]
pub struct HeatmapSampler {
    cdf: Vec<f64>,
    rows: usize,
    cols: usize,
    uniform_ratio: f64,
}

impl HeatmapSampler {
    /// A sampler from `weights` (`rows × cols` of the grid it will be used with).
    ///
    /// Errors: wrong length, negative or non-finite weights, a ratio outside `[0, 1]`, or all
    /// weights zero with a ratio below 1.
    pub fn new(
        weights: &[f32],
        rows: usize,
        cols: usize,
        uniform_ratio: f64,
    ) -> Result<Self, PlannerError> {
        if weights.len() != rows * cols {
            return Err(PlannerError::ShapeMismatch {
                name: "heatmap",
                expected: rows * cols,
                got: weights.len(),
            });
        }
        if !(0.0..=1.0).contains(&uniform_ratio) {
            return Err(PlannerError::InvalidParameter {
                name: "uniform_ratio",
                reason: format!("must be in [0, 1], got {uniform_ratio}"),
            });
        }
        let mut cdf = Vec::with_capacity(weights.len());
        let mut acc = 0.0;
        for (index, &w) in weights.iter().enumerate() {
            if !w.is_finite() || w < 0.0 {
                return Err(PlannerError::NonFinite {
                    name: "heatmap",
                    index,
                });
            }
            acc += w as f64;
            cdf.push(acc);
        }
        if acc <= 0.0 && uniform_ratio < 1.0 {
            return Err(PlannerError::InvalidParameter {
                name: "heatmap",
                reason: "all weights are zero".into(),
            });
        }
        Ok(Self {
            cdf,
            rows,
            cols,
            uniform_ratio,
        })
    }
}

impl Sampler for HeatmapSampler {
    fn sample(&mut self, rng: &mut Rng, g: &GridGeometry) -> [f64; 2] {
        let total = self.cdf.last().copied().unwrap_or(0.0);
        if rng.uniform() < self.uniform_ratio
            || total <= 0.0
            || g.rows != self.rows
            || g.cols != self.cols
        {
            return UniformSampler.sample(rng, g);
        }
        let u = rng.uniform() * total;
        let i = self
            .cdf
            .partition_point(|&c| c <= u)
            .min(self.cdf.len() - 1);
        let (r, c) = (i / self.cols, i % self.cols);
        [
            g.origin[0] + (c as f64 + rng.uniform()) * g.resolution,
            g.origin[1] + (r as f64 + rng.uniform()) * g.resolution,
        ]
    }
}

/// Settings of RRT / RRT*.
#[derive(Debug, Clone, PartialEq)]
pub struct RrtConfig {
    /// Footprint and grid policy.
    pub collision: crate::collision::CollisionConfig,
    /// Reeds-Shepp turning radius of the steering (m).
    pub turning_radius: f64,
    /// Longest edge added by one extension (m).
    pub step_size: f64,
    /// Extra clearance (m) added to the footprint margin.
    pub clearance: f64,
    /// Probability of sampling the goal.
    pub goal_bias: f64,
    /// Distance (m) within which a new node tries the exact connection to the goal.
    pub connect_radius: f64,
    /// Rewiring radius of RRT* (m).
    pub rewire_radius: f64,
    /// RRT* (rewiring, runs to the limits) or plain RRT (first solution).
    pub star: bool,
    /// Iteration limit.
    pub max_iterations: usize,
    /// Wall-clock limit.
    pub time_budget: Duration,
    /// Seed of the generator.
    pub seed: u64,
    /// Spacing (m) of the output poses.
    pub output_step: f64,
}

impl Default for RrtConfig {
    fn default() -> Self {
        Self {
            collision: crate::collision::CollisionConfig::default(),
            turning_radius: 1.0,
            step_size: 2.0,
            clearance: 0.0,
            goal_bias: 0.05,
            connect_radius: 5.0,
            rewire_radius: 4.0,
            star: true,
            max_iterations: 5000,
            time_budget: Duration::from_secs(1),
            seed: 0,
            output_step: 0.1,
        }
    }
}

impl RrtConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), PlannerError> {
        self.collision.validate()?;
        check_positive("turning_radius", self.turning_radius)?;
        check_positive("step_size", self.step_size)?;
        check_non_negative("clearance", self.clearance)?;
        check_positive("connect_radius", self.connect_radius)?;
        check_positive("rewire_radius", self.rewire_radius)?;
        check_positive("output_step", self.output_step)?;
        if !(0.0..=1.0).contains(&self.goal_bias) {
            return Err(PlannerError::InvalidParameter {
                name: "goal_bias",
                reason: format!("must be in [0, 1], got {}", self.goal_bias),
            });
        }
        Ok(())
    }
}

/// Most collision-check poses along one RRT edge; longer edges count as blocked.
const MAX_EDGE_SAMPLES: f64 = 65536.0;

/// Most output poses per edge of the returned path.
const MAX_OUTPUT_SAMPLES_PER_EDGE: f64 = 1048576.0;

/// Refuses settings whose edges would need more than [`MAX_EDGE_SAMPLES`] checks (the
/// extension step against the check spacing `check_step`, which shrinks with the turning
/// radius) or more than [`MAX_OUTPUT_SAMPLES_PER_EDGE`] output poses.
fn check_edge_sizes(cfg: &RrtConfig, check_step: f64, resolution: f64) -> Result<(), PlannerError> {
    let checks = cfg.step_size / check_step;
    if checks.is_nan() || checks > MAX_EDGE_SAMPLES {
        let name = if check_step < 0.25 * resolution {
            "turning_radius"
        } else {
            "step_size"
        };
        return Err(PlannerError::InvalidParameter {
            name,
            reason: format!(
                "edges of {} m checked every {check_step:.3e} m (resolution {resolution} m, \
                 turning radius {} m) need {checks:.3e} poses each, more than the limit of \
                 {MAX_EDGE_SAMPLES}",
                cfg.step_size, cfg.turning_radius
            ),
        });
    }
    let outputs = MAX_EDGE_SAMPLES * check_step / cfg.output_step;
    if outputs.is_nan() || outputs > MAX_OUTPUT_SAMPLES_PER_EDGE {
        return Err(PlannerError::InvalidParameter {
            name: "output_step",
            reason: format!(
                "must be at least {:.3e} m at resolution {resolution} m (an edge of up to \
                 {:.3e} m would be sampled into more than {MAX_OUTPUT_SAMPLES_PER_EDGE} poses)",
                MAX_EDGE_SAMPLES * check_step / MAX_OUTPUT_SAMPLES_PER_EDGE,
                MAX_EDGE_SAMPLES * check_step
            ),
        });
    }
    Ok(())
}

struct TreeNode {
    pose: [f64; 3],
    parent: usize,
    cost: f64,
    edge: Option<CurvePath>,
}

/// RRT / RRT* planner.
#[derive(Debug, Clone)]
pub struct Rrt {
    config: RrtConfig,
}

impl Rrt {
    /// A planner after validating `config`.
    pub fn new(config: RrtConfig) -> Result<Self, PlannerError> {
        config.validate()?;
        Ok(Self { config })
    }

    /// The configuration.
    pub fn config(&self) -> &RrtConfig {
        &self.config
    }

    /// Plans from `start` to `goal` on `checker`'s grid drawing samples from `sampler`.
    ///
    /// Errors as [`crate::HybridAStar::plan`]; no solution within the limits gives
    /// `Ok(Err(NoPath))` with [`NoPathReason::ExpansionLimit`] (iterations) or
    /// [`NoPathReason::TimeLimit`].
    pub fn plan(
        &self,
        checker: &CollisionChecker,
        start: [f64; 3],
        goal: [f64; 3],
        sampler: &mut dyn Sampler,
    ) -> Result<PlanResult, PlannerError> {
        self.plan_since(checker, start, goal, sampler, Instant::now())
    }

    /// Plans on `grid` with the footprint `table` (its collision settings and resolution), the
    /// time budget counted from `t0` and covering the whole call: building the collision
    /// checker (its distance transform is the slow part on a large grid) stops at the budget
    /// too, returning [`NoPathReason::TimeLimit`]. Bad poses are refused first (non-finite, off
    /// the grid), a start or goal in collision once the checker stands.
    #[allow(clippy::too_many_arguments)]
    pub fn plan_grid_since(
        &self,
        grid: OccupancyGrid,
        table: Arc<FootprintTable>,
        start: [f64; 3],
        goal: [f64; 3],
        sampler: &mut dyn Sampler,
        t0: Instant,
    ) -> Result<PlanResult, PlannerError> {
        grid.geometry().check_endpoints(start, goal)?;
        let out_of_time = || {
            Ok(Err(NoPath {
                reason: NoPathReason::TimeLimit,
                stats: SearchStats {
                    elapsed: t0.elapsed(),
                    setup: t0.elapsed(),
                    ..SearchStats::default()
                },
            }))
        };
        // an unrepresentable deadline is no deadline
        let deadline = t0.checked_add(self.config.time_budget);
        if deadline.is_some_and(|d| Instant::now() > d) {
            return out_of_time();
        }
        let checker = match deadline {
            Some(d) => match CollisionChecker::with_table_until(grid, table, d)? {
                Some(c) => c,
                None => return out_of_time(),
            },
            None => CollisionChecker::with_table(grid, table)?,
        };
        self.plan_since(&checker, start, goal, sampler, t0)
    }

    /// [`Self::plan`] with the time budget counted from `t0`, so that a caller's own set-up
    /// (converting the grid, building the checker) is spent from the same budget: the budget
    /// then covers the whole call, and an exhausted one returns [`NoPathReason::TimeLimit`]
    /// before the first iteration.
    pub fn plan_since(
        &self,
        checker: &CollisionChecker,
        start: [f64; 3],
        goal: [f64; 3],
        sampler: &mut dyn Sampler,
        t0: Instant,
    ) -> Result<PlanResult, PlannerError> {
        let cfg = &self.config;
        let g = *checker.geometry();
        g.check_endpoints(start, goal)?;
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
        // motion checker: margin + clearance + swept margin
        let ds = 0.25 * g.resolution;
        let dth = 2.5f64.to_radians();
        let check_step = ds.min(dth * cfg.turning_radius);
        check_edge_sizes(cfg, check_step, g.resolution)?;
        let mut mc = *checker.config();
        mc.safety_margin += cfg.clearance;
        let sweep = 0.5 * (ds + (mc.circumscribed_radius_about_rotation_centre() + ds) * dth)
            + cfg.output_step.powi(2) / (8.0 * cfg.turning_radius)
            + 1e-3;
        mc.safety_margin += sweep;
        let motion = checker
            .with_other_table(std::sync::Arc::new(FootprintTable::new(mc, g.resolution)?))?;
        let rs = ReedsShepp::new(cfg.turning_radius)?;
        // An edge longer than MAX_EDGE_SAMPLES checks (a rewiring or goal edge of a huge
        // turning radius) counts as blocked rather than being sampled without bound.
        let max_edge = MAX_EDGE_SAMPLES * check_step;
        let edge_free = |from: [f64; 3], path: &CurvePath, skip_end: bool| -> bool {
            if path.length().is_nan() || path.length() > max_edge {
                return false;
            }
            let samples = path.sample(from, check_step);
            let n = samples.len();
            samples.iter().enumerate().skip(1).all(|(k, s)| {
                (skip_end && k + 1 == n) || !motion.collides(s.pose[0], s.pose[1], s.pose[2])
            })
        };
        let mut rng = Rng::new(cfg.seed);
        let mut nodes = vec![TreeNode {
            pose: start,
            parent: usize::MAX,
            cost: 0.0,
            edge: None,
        }];
        let mut best_goal: Option<usize> = None;
        let mut stats = SearchStats::default();
        let r = cfg.turning_radius;
        let metric = |a: [f64; 3], b: [f64; 3]| {
            let dth = angle_diff(a[2], b[2]);
            (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + 0.25 * (r * dth).powi(2)
        };
        let mut reason = NoPathReason::ExpansionLimit;
        for it in 0..cfg.max_iterations {
            if it % 16 == 0 && t0.elapsed() > cfg.time_budget {
                reason = NoPathReason::TimeLimit;
                break;
            }
            stats.expansions += 1;
            let target = if rng.uniform() < cfg.goal_bias {
                goal
            } else {
                let p = sampler.sample(&mut rng, &g);
                [
                    p[0],
                    p[1],
                    rng.range(-std::f64::consts::PI, std::f64::consts::PI),
                ]
            };
            // nearest (goal-node excluded: the goal is a leaf)
            let mut ni = 0;
            let mut nd = f64::INFINITY;
            for (i, n) in nodes.iter().enumerate() {
                if Some(i) == best_goal {
                    continue;
                }
                let d = metric(n.pose, target);
                if d < nd {
                    (ni, nd) = (i, d);
                }
            }
            let full = rs.shortest_unchecked(nodes[ni].pose, target);
            let edge = if full.length() > cfg.step_size {
                full.truncated(cfg.step_size)
            } else {
                full
            };
            if edge.length() < 1e-6 || !edge_free(nodes[ni].pose, &edge, false) {
                continue;
            }
            let new_pose = edge.end_pose(nodes[ni].pose);
            let (mut parent, mut cost, mut best_edge) = (ni, nodes[ni].cost + edge.length(), edge);
            let mut near = Vec::new();
            if cfg.star {
                let r2 = cfg.rewire_radius * cfg.rewire_radius;
                for (i, n) in nodes.iter().enumerate() {
                    if Some(i) != best_goal
                        && i != ni
                        && (n.pose[0] - new_pose[0]).powi(2) + (n.pose[1] - new_pose[1]).powi(2)
                            <= r2
                    {
                        near.push(i);
                    }
                }
                for &i in &near {
                    let e = rs.shortest_unchecked(nodes[i].pose, new_pose);
                    let c = nodes[i].cost + e.length();
                    if c + 1e-9 < cost && edge_free(nodes[i].pose, &e, false) {
                        (parent, cost, best_edge) = (i, c, e);
                    }
                }
            }
            let new = nodes.len();
            nodes.push(TreeNode {
                pose: new_pose,
                parent,
                cost,
                edge: Some(best_edge),
            });
            if cfg.star {
                for &i in &near {
                    if i == parent {
                        continue;
                    }
                    let e = rs.shortest_unchecked(new_pose, nodes[i].pose);
                    let c = cost + e.length();
                    if c + 1e-9 < nodes[i].cost && edge_free(new_pose, &e, false) {
                        let delta = nodes[i].cost - c;
                        nodes[i].parent = new;
                        nodes[i].edge = Some(e);
                        // propagate the saving to the subtree
                        let mut stack = vec![i];
                        while let Some(k) = stack.pop() {
                            nodes[k].cost -= delta;
                            for (m, n) in nodes.iter().enumerate() {
                                if n.parent == k {
                                    stack.push(m);
                                }
                            }
                        }
                    }
                }
            }
            // try the goal
            let dg = (new_pose[0] - goal[0]).hypot(new_pose[1] - goal[1]);
            if dg <= cfg.connect_radius {
                let e = rs.shortest_unchecked(new_pose, goal);
                let c = nodes[new].cost + e.length();
                let better = best_goal.is_none_or(|b| c + 1e-9 < nodes[b].cost);
                if better && edge_free(new_pose, &e, true) {
                    match best_goal {
                        Some(b) => {
                            nodes[b].parent = new;
                            nodes[b].cost = c;
                            nodes[b].edge = Some(e);
                        }
                        None => {
                            best_goal = Some(nodes.len());
                            nodes.push(TreeNode {
                                pose: goal,
                                parent: new,
                                cost: c,
                                edge: Some(e),
                            });
                        }
                    }
                    if !cfg.star {
                        break;
                    }
                }
            }
        }
        stats.nodes = nodes.len();
        stats.elapsed = t0.elapsed();
        let Some(gi) = best_goal else {
            return Ok(Err(NoPath { reason, stats }));
        };
        let mut chain = vec![gi];
        while let Some(&k) = chain.last() {
            if nodes[k].parent == usize::MAX {
                break;
            }
            chain.push(nodes[k].parent);
        }
        chain.reverse();
        let mut poses = vec![start];
        let mut dirs = vec![0i8];
        let mut length = 0.0;
        for w in chain.windows(2) {
            if let Some(e) = &nodes[w[1]].edge {
                for s in e
                    .sample(nodes[w[0]].pose, cfg.output_step)
                    .into_iter()
                    .skip(1)
                {
                    poses.push(s.pose);
                    dirs.push(s.direction);
                }
                length += e.length();
            }
        }
        if dirs.len() > 1 {
            dirs[0] = dirs[1];
        }
        Ok(Ok(Plan {
            poses,
            directions: dirs,
            length,
            cost: length,
            stats,
        }))
    }
}
