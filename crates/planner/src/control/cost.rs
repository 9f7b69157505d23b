//! The one trajectory cost both controllers minimise.
//!
//! A rollout `p_0 … p_T` (applied controls `u_0 … u_{T−1}`) costs, with the [`CostWeights`]
//! `w`, the mean taken over the evaluated poses `p_1 … p_n`:
//!
//! ```text
//! w.route     · mean e(p_t)²                      lateral offset e from the route (m²)
//! w.heading   · mean (1 − cos(θ_t − φ(p_t)))       φ: the route's direction nearest p_t
//! w.clearance · mean max(0, 1 − m(p_t)/inflation)² m: obstacle distance beyond the inscribed
//!                                                     radius (the checker's distance field)
//! − w.progress · (s(p_T) − s(p_0)) / L_h          s: arc length along the route, L_h = v_max T dt
//! w.speed     · (1 − mean v_t / v_max)
//! w.goal      · |p_T − route end| / L_h           only when the route ends within reach
//! w.collision · (T − k + 1) / T                   k: the first pose that collides (footprint
//!                                                     test of the shared checker); the poses
//!                                                     after it are not evaluated
//! ```
//!
//! The lateral offset, the arc length and the direction come from a [`RouteField`]: the route
//! near the robot (the stretch within reach of its projection on the route) sampled on a
//! lattice aligned with the grid, at twice its cell size, around the robot and interpolated
//! bilinearly, so a pose costs a few lookups however long the route is. The signed offset is interpolated before squaring,
//! which keeps it exact across a straight route. Weights are sized after Nav2's critics (costs
//! of a few to a few tens), which is the scale MPPI's temperature 0.3 expects.

use crate::collision::CollisionChecker;
use crate::control::rollout::{Model, State};
use crate::error::{check_non_negative, check_positive, PlannerError};

/// Weights of the cost terms (see the [module documentation](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostWeights {
    /// Squared lateral offset from the route (per m²).
    pub route: f64,
    /// Heading misalignment with the route direction.
    pub heading: f64,
    /// Reward for progress along the route over the horizon's reach.
    pub progress: f64,
    /// Obstacle proximity inside `inflation`.
    pub clearance: f64,
    /// Distance (m) beyond the inscribed radius where the clearance cost starts.
    pub inflation: f64,
    /// Driving slower than the speed limit.
    pub speed: f64,
    /// Distance to the route's end when it is within reach.
    pub goal: f64,
    /// A collision (scaled by how early it happens).
    pub collision: f64,
}

impl Default for CostWeights {
    fn default() -> Self {
        Self {
            route: 20.0,
            heading: 10.0,
            progress: 30.0,
            clearance: 10.0,
            inflation: 0.5,
            speed: 5.0,
            goal: 20.0,
            collision: 1000.0,
        }
    }
}

impl CostWeights {
    /// Checks every weight.
    pub fn validate(&self) -> Result<(), PlannerError> {
        for (name, v) in [
            ("route_weight", self.route),
            ("heading_weight", self.heading),
            ("progress_weight", self.progress),
            ("clearance_weight", self.clearance),
            ("speed_weight", self.speed),
            ("goal_weight", self.goal),
            ("collision_weight", self.collision),
        ] {
            check_non_negative(name, v)?;
        }
        check_positive("inflation", self.inflation)
    }
}

/// One route segment `a → a + d` starting at arc length `s0`.
#[derive(Debug, Clone, Copy)]
struct Seg {
    a: [f64; 2],
    d: [f64; 2],
    len: f64,
    s0: f64,
}

/// What the route says at a point: signed lateral offset (m, positive left of the route), arc
/// length of the nearest route point (m) and the route's unit direction there (interpolated
/// between lattice nodes, so unit only up to rounding at corners).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RouteSample {
    /// Signed lateral offset (m).
    pub offset: f64,
    /// Arc length along the route (m).
    pub s: f64,
    /// Route direction, x.
    pub tx: f64,
    /// Route direction, y.
    pub ty: f64,
}

/// Largest lattice side of a [`RouteField`] (nodes).
const MAX_NODES: usize = 512;

/// The route near the robot, sampled on a lattice around it.
#[derive(Debug, Clone)]
pub struct RouteField {
    segs: Vec<Seg>,
    /// The route's only point when it has no segment.
    point: Option<[f64; 2]>,
    end: [f64; 2],
    length: f64,
    origin: [f64; 2],
    inv_res: f64,
    nx: usize,
    ny: usize,
    nodes: Vec<RouteSample>,
}

impl RouteField {
    /// The field of `route` within `reach` metres of `centre`, on lattice nodes at
    /// `align + (i, j)·res`.
    pub fn new(
        route: &[[f64; 2]],
        centre: [f64; 2],
        reach: f64,
        align: [f64; 2],
        res: f64,
    ) -> Result<Self, PlannerError> {
        check_positive("resolution", res)?;
        check_positive("reach", reach)?;
        let mut pts: Vec<[f64; 2]> = Vec::with_capacity(route.len());
        for &p in route {
            if pts
                .last()
                .is_none_or(|q: &[f64; 2]| (p[0] - q[0]).hypot(p[1] - q[1]) > 1e-9)
            {
                pts.push(p);
            }
        }
        let Some(&end) = pts.last() else {
            return Err(PlannerError::InvalidParameter {
                name: "route",
                reason: "must have at least one point".into(),
            });
        };
        let mut all = Vec::with_capacity(pts.len().saturating_sub(1));
        let mut s = 0.0;
        for w in pts.windows(2) {
            let d = [w[1][0] - w[0][0], w[1][1] - w[0][1]];
            let len = d[0].hypot(d[1]);
            all.push(Seg {
                a: w[0],
                d,
                len,
                s0: s,
            });
            s += len;
        }
        let mut field = Self {
            point: all.is_empty().then_some(end),
            segs: all,
            end,
            length: s,
            origin: [0.0; 2],
            inv_res: 1.0 / res,
            nx: 0,
            ny: 0,
            nodes: Vec::new(),
        };
        // keep the stretch within reach (in arc length) of the robot's projection
        if !field.segs.is_empty() {
            let s_r = field.exact(centre[0], centre[1]).s;
            field
                .segs
                .retain(|g| g.s0 + g.len >= s_r - reach && g.s0 <= s_r + reach);
        }
        // at most MAX_NODES² nodes; beyond the lattice, samples are exact
        let half = reach.min(0.5 * (MAX_NODES - 2) as f64 * res);
        let lo = [centre[0] - half, centre[1] - half];
        let i0 = ((lo[0] - align[0]) / res).floor();
        let j0 = ((lo[1] - align[1]) / res).floor();
        field.origin = [align[0] + i0 * res, align[1] + j0 * res];
        let n = ((2.0 * half / res).ceil() as usize + 2).min(MAX_NODES);
        (field.nx, field.ny) = (n, n);
        let mut nodes = Vec::with_capacity(n * n);
        for j in 0..n {
            for i in 0..n {
                let x = field.origin[0] + i as f64 * res;
                let y = field.origin[1] + j as f64 * res;
                nodes.push(field.exact(x, y));
            }
        }
        field.nodes = nodes;
        Ok(field)
    }

    /// Total length of the route (m).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The route's last point.
    pub fn end(&self) -> [f64; 2] {
        self.end
    }

    /// The exact sample at `(x, y)` from the kept segments.
    pub fn exact(&self, x: f64, y: f64) -> RouteSample {
        if let Some(p) = self.point {
            let (dx, dy) = (p[0] - x, p[1] - y);
            let d = dx.hypot(dy);
            let (tx, ty) = if d > 1e-12 {
                (dx / d, dy / d)
            } else {
                (1.0, 0.0)
            };
            return RouteSample {
                offset: d,
                s: -d,
                tx,
                ty,
            };
        }
        let mut best = (f64::INFINITY, 0.0, 0.0, 0usize);
        for (k, g) in self.segs.iter().enumerate() {
            let (qx, qy) = (x - g.a[0], y - g.a[1]);
            let t = ((qx * g.d[0] + qy * g.d[1]) / (g.len * g.len)).clamp(0.0, 1.0);
            let (ex, ey) = (qx - t * g.d[0], qy - t * g.d[1]);
            let d2 = ex * ex + ey * ey;
            if d2 < best.0 {
                let cross = g.d[0] * qy - g.d[1] * qx;
                best = (d2, t, if cross < 0.0 { -1.0 } else { 1.0 }, k);
            }
        }
        let (d2, t, sign, k) = best;
        match self.segs.get(k) {
            Some(g) => RouteSample {
                offset: sign * d2.sqrt(),
                s: g.s0 + t * g.len,
                tx: g.d[0] / g.len,
                ty: g.d[1] / g.len,
            },
            // nothing kept (cannot happen: the projection's own segment is kept)
            None => RouteSample {
                offset: 0.0,
                s: 0.0,
                tx: 1.0,
                ty: 0.0,
            },
        }
    }

    /// The sample at `(x, y)`: bilinear on the lattice, exact outside it.
    #[inline]
    pub fn sample(&self, x: f64, y: f64) -> RouteSample {
        let fx = (x - self.origin[0]) * self.inv_res;
        let fy = (y - self.origin[1]) * self.inv_res;
        // truncation is the floor for the non-negative values let through
        if !(fx >= 0.0 && fy >= 0.0 && fx < (self.nx - 1) as f64 && fy < (self.ny - 1) as f64) {
            return self.exact(x, y);
        }
        let (i, j) = (fx as usize, fy as usize);
        let (ax, ay) = (fx - i as f64, fy - j as f64);
        let k = j * self.nx + i;
        let (n00, n10, n01, n11) = (
            self.nodes[k],
            self.nodes[k + 1],
            self.nodes[k + self.nx],
            self.nodes[k + self.nx + 1],
        );
        let mix = |f: fn(&RouteSample) -> f64| {
            let bottom = f(&n00) + ax * (f(&n10) - f(&n00));
            let top = f(&n01) + ax * (f(&n11) - f(&n01));
            bottom + ay * (top - bottom)
        };
        RouteSample {
            offset: mix(|n| n.offset),
            s: mix(|n| n.s),
            tx: mix(|n| n.tx),
            ty: mix(|n| n.ty),
        }
    }
}

/// One cycle's scene: the checker, the route field, the weights and the horizon.
#[derive(Debug, Clone)]
pub struct Scene {
    checker: CollisionChecker,
    field: RouteField,
    weights: CostWeights,
    r_in: f64,
    inv_res: f64,
    inv_inflation: f64,
    v_max: f64,
    horizon: usize,
    /// `v_max · horizon · dt`, the normaliser of progress and goal distance (m).
    reach: f64,
    /// The route's end, when it lies within reach of the start.
    goal: Option<[f64; 2]>,
}

/// The running sums of one rollout's cost.
#[derive(Debug, Clone, Copy)]
pub struct Tally {
    n: usize,
    route: f64,
    heading: f64,
    clearance: f64,
    speed: f64,
    s0: f64,
    last: [f64; 3],
    s_last: f64,
    /// The 1-based step of the first colliding pose.
    pub collision: Option<usize>,
}

impl Scene {
    /// The scene of one cycle from `pose` for a `horizon`-step rollout of `model`.
    pub fn new(
        checker: CollisionChecker,
        route: &[[f64; 2]],
        pose: [f64; 3],
        model: &Model,
        horizon: usize,
        weights: CostWeights,
    ) -> Result<Self, PlannerError> {
        weights.validate()?;
        if horizon == 0 {
            return Err(PlannerError::InvalidParameter {
                name: "horizon",
                reason: "must be > 0".into(),
            });
        }
        let l = model.robot().limits();
        let v_max = l.v_max.max(-l.v_min);
        check_positive("v_max", v_max)?;
        let reach = v_max * horizon as f64 * model.dt();
        let g = *checker.geometry();
        let cfg = *checker.config();
        let margin = cfg.circumscribed_radius_about_rotation_centre() + g.resolution;
        let field = RouteField::new(
            route,
            [pose[0], pose[1]],
            reach + margin,
            g.origin,
            2.0 * g.resolution,
        )?;
        let start = field.exact(pose[0], pose[1]);
        let goal = (field.length() - start.s <= reach).then_some(field.end());
        Ok(Self {
            r_in: cfg.inscribed_radius_about_rotation_centre(),
            inv_res: 1.0 / g.resolution,
            inv_inflation: 1.0 / weights.inflation,
            checker,
            field,
            weights,
            v_max,
            horizon,
            reach,
            goal,
        })
    }

    /// The collision checker.
    pub fn checker(&self) -> &CollisionChecker {
        &self.checker
    }

    /// The route field.
    pub fn route(&self) -> &RouteField {
        &self.field
    }

    /// Obstacle distance (m) at `(x, y)` from the checker's distance field; infinite outside
    /// the grid, whose outside never blocks the controllers.
    #[inline]
    fn clearance(&self, x: f64, y: f64) -> f64 {
        let g = self.checker.geometry();
        let fx = (x - g.origin[0]) * self.inv_res;
        let fy = (y - g.origin[1]) * self.inv_res;
        if fx >= 0.0 && fy >= 0.0 && fx < g.cols as f64 && fy < g.rows as f64 {
            // truncation is the floor for these non-negative values
            self.checker.distance_field()[fy as usize * g.cols + fx as usize] as f64
        } else {
            f64::INFINITY
        }
    }

    /// Starts the tally of a rollout from `start`.
    #[inline]
    pub fn begin(&self, start: &State) -> Tally {
        let s0 = self.field.sample(start.pose[0], start.pose[1]).s;
        Tally {
            n: 0,
            route: 0.0,
            heading: 0.0,
            clearance: 0.0,
            speed: 0.0,
            s0,
            last: start.pose,
            s_last: s0,
            collision: None,
        }
    }

    /// Adds step `t` (1-based): the applied control `u` led to `s`. Returns `false` once the
    /// rollout has collided (the caller may stop).
    #[inline]
    pub fn add(&self, tally: &mut Tally, t: usize, s: &State, u: [f64; 2]) -> bool {
        if tally.collision.is_some() {
            return false;
        }
        let [x, y, th] = s.pose;
        if self.checker.collides_sc(x, y, th, s.sin, s.cos) {
            tally.collision = Some(t);
            return false;
        }
        let r = self.field.sample(x, y);
        tally.n += 1;
        tally.route += r.offset * r.offset;
        // the interpolated unit directions are unit up to a corner's rounding
        tally.heading += 1.0 - (s.cos * r.tx + s.sin * r.ty);
        let m = self.clearance(x, y) - self.r_in;
        if m < self.weights.inflation {
            let e = 1.0 - m * self.inv_inflation;
            tally.clearance += e * e;
        }
        tally.speed += u[0];
        tally.last = s.pose;
        tally.s_last = r.s;
        true
    }

    /// The cost of a finished tally.
    pub fn finish(&self, tally: &Tally) -> f64 {
        let w = &self.weights;
        let mut cost = 0.0;
        if tally.n > 0 {
            let n = tally.n as f64;
            cost += w.route * tally.route / n
                + w.heading * tally.heading / n
                + w.clearance * tally.clearance / n;
        }
        cost -= w.progress * (tally.s_last - tally.s0) / self.reach;
        let mean_v = tally.speed / self.horizon as f64;
        cost += w.speed * (1.0 - mean_v / self.v_max);
        if let Some(g) = self.goal {
            let d = (tally.last[0] - g[0]).hypot(tally.last[1] - g[1]);
            cost += w.goal * d / self.reach;
        }
        if let Some(k) = tally.collision {
            cost += w.collision * (self.horizon + 1 - k) as f64 / self.horizon as f64;
        }
        cost
    }

    /// Rolls `wanted` forward with `model` from `pose` at `velocity` and scores it; returns
    /// the applied controls, the poses, the cost and the first colliding step.
    pub fn evaluate(
        &self,
        model: &Model,
        pose: [f64; 3],
        velocity: [f64; 2],
        wanted: &[[f64; 2]],
    ) -> Evaluated {
        let mut s = State::new(pose);
        let mut tally = self.begin(&s);
        let mut prev = velocity;
        let mut applied = Vec::with_capacity(wanted.len());
        let mut poses = Vec::with_capacity(wanted.len() + 1);
        poses.push(pose);
        for (t, &u) in wanted.iter().enumerate() {
            prev = model.limit(prev, u);
            s = model.step(s, prev);
            self.add(&mut tally, t + 1, &s, prev);
            applied.push(prev);
            poses.push(s.pose);
        }
        Evaluated {
            cost: self.finish(&tally),
            collision: tally.collision,
            applied,
            poses,
        }
    }
}

/// A rollout with its cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluated {
    /// The applied controls.
    pub applied: Vec<[f64; 2]>,
    /// The poses, the start included.
    pub poses: Vec<[f64; 3]>,
    /// The cost.
    pub cost: f64,
    /// The 1-based step of the first colliding pose.
    pub collision: Option<usize>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn field_matches_exact_projection() {
        let route: Vec<[f64; 2]> = (0..60)
            .map(|k| {
                let t = k as f64 * 0.25;
                [t, 1.5 * (0.3 * t).sin()]
            })
            .collect();
        let f = RouteField::new(&route, [3.0, 0.5], 4.0, [-4.0, -8.0], 0.5).unwrap();
        for k in 0..200 {
            let x = 0.5 + 0.03 * k as f64;
            let y = 1.0 * (0.11 * k as f64).sin();
            let (a, b) = (f.sample(x, y), f.exact(x, y));
            assert!((a.offset - b.offset).abs() < 0.05, "{x} {y}");
            assert!((a.s - b.s).abs() < 0.1, "{x} {y}");
        }
        // straight route: interpolation is exact
        let line = [[-5.0, 1.0], [20.0, 1.0]];
        let f = RouteField::new(&line, [0.0, 0.0], 4.0, [0.0, 0.0], 0.25).unwrap();
        let r = f.sample(1.37, -0.61);
        assert!((r.offset + 1.61).abs() < 1e-9 && (r.s - 6.37).abs() < 1e-9);
    }
}
