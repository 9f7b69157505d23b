//! The local entry point of the evaluation: plan in an ego-centred window towards a goal taken
//! from the reference route, and return the plan at the network's τo prediction times.
//!
//! # Goal selection
//! The route is a polyline in the **ego frame** (the robot at `(0, 0, 0)`). The goal is the
//! point at arc length `speed · horizon · dt` along the route, measured from the route point
//! closest to the robot (projected onto the polyline), where `speed` is
//! [`LocalConfig::speed`] (by default the robot's forward speed limit): the distance the robot
//! would cover in τo steps at that speed. Its heading is the route's direction there. A route
//! that ends earlier gives its last point. If the goal lies outside the window it is pulled
//! back along the route until it is inside; if it is in collision it moves to the nearest free
//! pose within [`LocalConfig::goal_search_radius`] ([`CollisionChecker::nearest_free_pose`]).
//!
//! # Output
//! Hybrid A* plans from `(0, 0, 0)`; the path is time-parameterised under the robot's limits
//! ([`crate::timing`]) and sampled at `t = dt, 2 dt, …, horizon · dt`, giving `horizon` poses.
//! A plan shorter in time than the horizon holds its last pose. Without a plan the robot
//! stays at the origin and the reason is reported.

use crate::collision::CollisionChecker;
use crate::error::{check_finite, check_positive, PlannerError};
use crate::grid::OccupancyGrid;
use crate::hybrid_astar::{HybridAStar, NoPathReason, Plan};
use crate::timing::{time_parameterise, VelocityLimits};

/// Settings of the local planner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalConfig {
    /// Speed (m/s) that sets the goal distance `speed · horizon · dt` along the route.
    pub speed: f64,
    /// How far (m) an occupied goal may be moved to a free pose.
    pub goal_search_radius: f64,
    /// Limits of the time parameterisation.
    pub limits: VelocityLimits,
}

/// Why the local planner returned no plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LocalFailure {
    /// The route has no point inside the window.
    RouteOutsideWindow,
    /// No free pose near the route goal.
    NoFreeGoal,
    /// Hybrid A* found no path.
    NoPath(NoPathReason),
}

/// The result of [`plan_local`].
#[derive(Debug, Clone, PartialEq)]
pub struct LocalPlan {
    /// `horizon` poses `[x, y, θ]` at `t = dt … horizon·dt` (ego frame).
    pub points: Vec<[f64; 3]>,
    /// The goal used (after moving it to a free pose), if one was found.
    pub goal: Option<[f64; 3]>,
    /// The full plan, when one was found.
    pub plan: Option<Plan>,
    /// Why there is no plan (the points then all equal the origin).
    pub failure: Option<LocalFailure>,
}

/// Pose on `route` at arc length `dist` from the projection of the origin.
fn route_goal(route: &[[f64; 2]], dist: f64) -> [f64; 3] {
    if route.len() == 1 {
        return [route[0][0], route[0][1], 0.0];
    }
    // projection of the origin onto the polyline
    let (mut best, mut seg, mut frac) = (f64::INFINITY, 0usize, 0.0);
    for k in 0..route.len() - 1 {
        let (a, b) = (route[k], route[k + 1]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l2 = dx * dx + dy * dy;
        let t = if l2 > 0.0 {
            ((-a[0] * dx - a[1] * dy) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (px, py) = (a[0] + t * dx, a[1] + t * dy);
        let d = px.hypot(py);
        if d < best {
            (best, seg, frac) = (d, k, t);
        }
    }
    let mut rest = dist;
    let mut k = seg;
    let mut t = frac;
    loop {
        let (a, b) = (route[k], route[k + 1]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l = dx.hypot(dy);
        let th = dy.atan2(dx);
        let left = (1.0 - t) * l;
        if rest <= left || k + 2 >= route.len() {
            let s = if l > 0.0 {
                (t + rest.min(left) / l).min(1.0)
            } else {
                1.0
            };
            return [a[0] + s * dx, a[1] + s * dy, th];
        }
        rest -= left;
        k += 1;
        t = 0.0;
    }
}

/// Plans in the ego window `grid` towards the goal on `route` `horizon` steps of `dt` ahead.
///
/// Errors: an empty or non-finite route, `horizon == 0`, `dt ≤ 0`, or the origin pose in
/// collision / off the grid (the latter as [`PlannerError::InCollision`] /
/// [`PlannerError::OutsideGrid`] with name `"start"`).
pub fn plan_local(
    planner: &HybridAStar,
    grid: OccupancyGrid,
    route: &[[f64; 2]],
    horizon: usize,
    dt: f64,
    cfg: &LocalConfig,
) -> Result<LocalPlan, PlannerError> {
    if route.is_empty() {
        return Err(PlannerError::InvalidParameter {
            name: "route",
            reason: "must have at least one point".into(),
        });
    }
    for (i, p) in route.iter().enumerate() {
        check_finite("route", p).map_err(|_| PlannerError::NonFinite {
            name: "route",
            index: 2 * i,
        })?;
    }
    if horizon == 0 {
        return Err(PlannerError::InvalidParameter {
            name: "horizon",
            reason: "must be > 0".into(),
        });
    }
    check_positive("dt", dt)?;
    check_positive("speed", cfg.speed)?;
    let checker: CollisionChecker = planner.checker(grid)?;
    let start = [0.0, 0.0, 0.0];
    let g = *checker.geometry();
    if !g.contains(0.0, 0.0) {
        return Err(PlannerError::OutsideGrid {
            name: "start",
            x: 0.0,
            y: 0.0,
        });
    }
    if checker.collides(0.0, 0.0, 0.0) {
        return Err(PlannerError::InCollision {
            name: "start",
            x: 0.0,
            y: 0.0,
            theta: 0.0,
        });
    }
    let stay = |failure: LocalFailure, goal: Option<[f64; 3]>| LocalPlan {
        points: vec![start; horizon],
        goal,
        plan: None,
        failure: Some(failure),
    };
    // goal along the route, pulled back into the window
    let want = cfg.speed * horizon as f64 * dt;
    let mut goal = route_goal(route, want);
    let mut d = want;
    let shrink = 0.5 * g.resolution;
    while !g.contains(goal[0], goal[1]) {
        d -= shrink;
        if d < 0.0 {
            return Ok(stay(LocalFailure::RouteOutsideWindow, None));
        }
        goal = route_goal(route, d);
    }
    let Some(goal) = checker.nearest_free_pose(goal[0], goal[1], goal[2], cfg.goal_search_radius)
    else {
        return Ok(stay(LocalFailure::NoFreeGoal, Some(goal)));
    };
    let plan = match planner.plan_with_checker(&checker, start, goal)? {
        Ok(p) => p,
        Err(np) => return Ok(stay(LocalFailure::NoPath(np.reason), Some(goal))),
    };
    let traj = time_parameterise(&plan.poses, &plan.directions, &cfg.limits)?;
    let times: Vec<f64> = (1..=horizon).map(|k| k as f64 * dt).collect();
    Ok(LocalPlan {
        points: traj.sample(&times),
        goal: Some(goal),
        plan: Some(plan),
        failure: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn goal_along_route() {
        let route = [[-2.0, 0.0], [3.0, 0.0], [3.0, 10.0]];
        let g = route_goal(&route, 5.0);
        assert!((g[0] - 3.0).abs() < 1e-12 && (g[1] - 2.0).abs() < 1e-12);
        assert!((g[2] - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let end = route_goal(&route, 100.0);
        assert_eq!([end[0], end[1]], [3.0, 10.0]);
    }
}
