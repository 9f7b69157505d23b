//! The expert driver: the stand-in for the paper's "manually driven" trajectories.
//!
//! It knows the scene and every actor's future exactly (ground truth). Every `replan_period` it
//! samples *lateral-offset plans* around the reference route — target offsets `d*` on a grid
//! across the corridor, each reached by a smooth (cubic smoothstep) transition in arc length,
//! combined with a few target speeds — rolls each out with the robot's kinematic model and its
//! own tracking controller over a short horizon, and scores it:
//!
//! * **feasibility** — the footprint (covered by two circles) keeps a hard margin from static
//!   geometry and from every actor *at the time the robot would be there*, over the horizon and
//!   while braking to a stop and standing for `terminal_hold` seconds after it;
//! * **clearance** — a quadratic penalty when closer than the style's preferred clearance;
//! * **progress** along the route; **route deviation** (`d²`); **comfort** (switching target).
//!
//! The best plan is tracked by a Frenet-frame path-following law (route curvature feed-forward
//! plus feedback on lateral and heading error). This is a sampling "lattice in (d, v)" planner
//! in the spirit of a human keeping to a lane and swerving: it shares nothing with the hybrid A*
//! baseline (no grid search, no motion primitives, no heuristic, no cost map).
//!
//! Style varies per episode ([`ExpertStyle::sample`]): speed factor, preferred clearance,
//! reaction delay (a chosen plan takes effect that much later; rollouts account for it),
//! steering gain.

use octopath_kinematics::integrate::wrap_angle;
use octopath_kinematics::{Pose2, SkidSteer};
use rand::Rng;

use crate::error::{check_positive, check_range, SimError};
use crate::geometry::Shape;
use crate::route::Route;
use crate::scene::Scene;

/// Settings of the expert that do not vary between episodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpertConfig {
    /// Rollout horizon (s).
    pub horizon: f64,
    /// Rollout step (s).
    pub rollout_dt: f64,
    /// Time between plans (s).
    pub replan_period: f64,
    /// Spacing of target offsets across the corridor (m).
    pub offset_step: f64,
    /// Target speeds as fractions of the desired speed.
    pub speed_fractions: [f64; 4],
    /// How long a plan's end state must stay safe at a standstill (s).
    pub terminal_hold: f64,
    /// Smallest allowed clearance of the footprint's circles to anything (m).
    pub hard_margin: f64,
    /// Range of the speed factor (fraction of the route's desired speed).
    pub speed_factor: [f64; 2],
    /// Range of the preferred clearance (m).
    pub clearance: [f64; 2],
    /// Range of the reaction delay (s).
    pub reaction_delay: [f64; 2],
}

impl Default for ExpertConfig {
    fn default() -> Self {
        Self {
            horizon: 3.6,
            rollout_dt: 0.2,
            replan_period: 0.2,
            offset_step: 0.25,
            speed_fractions: [1.0, 0.6, 0.3, 0.0],
            terminal_hold: 2.0,
            hard_margin: 0.06,
            speed_factor: [0.75, 1.0],
            clearance: [0.35, 0.7],
            reaction_delay: [0.0, 0.3],
        }
    }
}

impl ExpertConfig {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), SimError> {
        check_range("expert.horizon", self.horizon, 0.5, 20.0)?;
        check_range("expert.rollout_dt", self.rollout_dt, 0.01, 1.0)?;
        check_range("expert.replan_period", self.replan_period, 0.01, 2.0)?;
        check_range("expert.offset_step", self.offset_step, 0.05, 2.0)?;
        for f in self.speed_fractions {
            check_range("expert.speed_fractions", f, 0.0, 1.0)?;
        }
        check_range("expert.terminal_hold", self.terminal_hold, 0.0, 20.0)?;
        check_range("expert.hard_margin", self.hard_margin, 0.0, 2.0)?;
        for (name, r, hi) in [
            ("expert.speed_factor", self.speed_factor, 1.0),
            ("expert.clearance", self.clearance, 3.0),
            ("expert.reaction_delay", self.reaction_delay, 2.0),
        ] {
            check_range(name, r[0], 0.0, hi)?;
            check_range(name, r[1], r[0], hi)?;
        }
        check_positive("expert.speed_factor", self.speed_factor[1])
    }
}

/// One episode's driving style.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpertStyle {
    /// Fraction of the route's desired speed the expert aims for.
    pub speed_factor: f64,
    /// Preferred clearance to anything (m).
    pub clearance: f64,
    /// Delay between choosing a plan and acting on it (s).
    pub reaction_delay: f64,
    /// Multiplier of the lateral feedback gain.
    pub steering_gain: f64,
}

impl ExpertStyle {
    /// Draws a style uniformly within the config's ranges.
    pub fn sample(config: &ExpertConfig, rng: &mut impl Rng) -> Self {
        let mut u = |r: [f64; 2]| {
            if r[1] > r[0] {
                rng.random_range(r[0]..r[1])
            } else {
                r[0]
            }
        };
        Self {
            speed_factor: u(config.speed_factor),
            clearance: u(config.clearance),
            reaction_delay: u(config.reaction_delay),
            steering_gain: u([0.8, 1.25]),
        }
    }
}

/// A lateral-offset plan: offset `d0` until `s0`, a smooth transition to `d1` over `len`
/// metres, then `d1`; target speed `speed`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// Offset before the transition (m).
    pub d0: f64,
    /// Offset after it (m).
    pub d1: f64,
    /// Unwrapped arc length where the transition starts (m).
    pub s0: f64,
    /// Transition length (m).
    pub len: f64,
    /// Target speed (m/s).
    pub speed: f64,
}

impl Plan {
    fn offset(&self, s: f64) -> (f64, f64) {
        let u = ((s - self.s0) / self.len).clamp(0.0, 1.0);
        let d = self.d0 + (self.d1 - self.d0) * u * u * (3.0 - 2.0 * u);
        let slope = if u > 0.0 && u < 1.0 {
            (self.d1 - self.d0) * 6.0 * u * (1.0 - u) / self.len
        } else {
            0.0
        };
        (d, slope)
    }
}

/// Arc length along a route, unwrapped across a loop's seam.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Progress {
    s: f64,
    d: f64,
    heading: f64,
    curvature: f64,
}

fn track(route: &Route, prev_s: f64, p: [f64; 2]) -> Progress {
    let pr = route.project(p, Some(prev_s), 1.0);
    let len = route.length();
    let mut delta = pr.s - route.normalize_s(prev_s);
    if route.closed && len > 0.0 {
        delta = (delta + 0.5 * len).rem_euclid(len) - 0.5 * len;
    }
    Progress {
        s: prev_s + delta,
        d: pr.d,
        heading: pr.heading,
        curvature: pr.curvature,
    }
}

/// Robot state as the expert sees it (ground truth).
#[derive(Debug, Clone, Copy, PartialEq)]
struct State {
    pose: Pose2,
    control: (f64, f64),
    prog: Progress,
}

/// The expert driver of one episode.
#[derive(Debug, Clone)]
pub struct Expert {
    config: ExpertConfig,
    style: ExpertStyle,
    model: SkidSteer,
    footprint: [f64; 2],
    v_des: f64,
    /// Plans with their activation times, oldest first; the first is active.
    plans: Vec<(f64, Plan)>,
    s: f64,
    next_plan: f64,
    /// Plans for which no candidate was feasible (the expert braked as best it could).
    pub infeasible_plans: usize,
}

impl Expert {
    /// An expert for `scene`, driving `model` with `footprint` (length, width), starting at
    /// `start` at time `t`.
    pub fn new(
        scene: &Scene,
        config: ExpertConfig,
        style: ExpertStyle,
        model: SkidSteer,
        footprint: [f64; 2],
        start: Pose2,
        t: f64,
    ) -> Result<Self, SimError> {
        config.validate()?;
        let pr = scene.route.project([start.x, start.y], None, 0.0);
        let v_des = (scene.route.desired_speed * style.speed_factor).min(model.limits().v_max);
        let plan = Plan {
            d0: 0.0,
            d1: 0.0,
            s0: pr.s,
            len: 1.0,
            speed: v_des,
        };
        Ok(Self {
            config,
            style,
            model,
            footprint,
            v_des,
            plans: vec![(t, plan)],
            s: pr.s,
            next_plan: t,
            infeasible_plans: 0,
        })
    }

    /// The style of this episode.
    pub fn style(&self) -> ExpertStyle {
        self.style
    }

    /// The plan being tracked now.
    pub fn active_plan(&self) -> Plan {
        self.plans[0].1
    }

    /// Unwrapped arc length of the robot along the route (m).
    pub fn progress(&self) -> f64 {
        self.s
    }

    fn plan_at(plans: &[(f64, Plan)], t: f64) -> Plan {
        let mut p = plans[0].1;
        for &(ta, q) in plans {
            if ta <= t + 1e-9 {
                p = q;
            }
        }
        p
    }

    /// The tracking law: a command `(v, ω)` following `plan` from `state`.
    fn control(&self, route: &Route, plan: &Plan, state: &State) -> (f64, f64) {
        let pr = state.prog;
        let (d_ref, slope) = plan.offset(pr.s);
        let theta_ref = pr.heading + slope.atan();
        let e_d = (pr.d - d_ref).clamp(-1.5, 1.5);
        let e_th = wrap_angle(state.pose.theta - theta_ref);
        let k = pr.curvature;
        let kappa_ff = k / (1.0 - k * d_ref).max(0.2);
        let mut v = plan.speed;
        if !route.closed {
            let left = (route.length() - pr.s - 0.3).max(0.0);
            v = v.min((2.0 * 0.8 * self.model.limits().accel_max.min(1.5) * left).sqrt());
        }
        // Slow down for large heading errors rather than swinging wide.
        v *= (1.0 - e_th.abs() / 1.2).clamp(0.2, 1.0);
        if v < 0.05 {
            return (0.0, 0.0);
        }
        let kd = 1.5 * self.style.steering_gain;
        let kth = 2.0 * kd.sqrt();
        let omega = v * (kappa_ff - kd * e_d - kth * e_th.sin());
        (v, omega)
    }

    fn step_state(&self, route: &Route, plan: &Plan, st: &State, dt: f64) -> State {
        let cmd = self.control(route, plan, st);
        let u = self.model.saturate_step(st.control, cmd, dt);
        let pose = self.model.step(st.pose, u.0, u.1, dt);
        State {
            pose,
            control: u,
            prog: track(route, st.prog.s, [pose.x, pose.y]),
        }
    }

    fn clearance(&self, scene: &Scene, pose: &Pose2, actors: &[Shape]) -> (f64, f64) {
        footprint_clearance(scene, self.footprint, pose, actors)
    }

    /// The command for the physics step at time `t` from the robot's true pose and applied
    /// control; replans when due.
    pub fn command(
        &mut self,
        scene: &Scene,
        t: f64,
        pose: Pose2,
        control: (f64, f64),
    ) -> (f64, f64) {
        let route = &scene.route;
        let prog = track(route, self.s, [pose.x, pose.y]);
        self.s = prog.s;
        while self.plans.len() > 1 && self.plans[1].0 <= t + 1e-9 {
            self.plans.remove(0);
        }
        let state = State {
            pose,
            control,
            prog,
        };
        if t + 1e-9 >= self.next_plan {
            self.next_plan = t + self.config.replan_period;
            self.replan(scene, t, state);
        }
        let plan = self.plans[0].1;
        self.control(route, &plan, &state)
    }

    fn replan(&mut self, scene: &Scene, t: f64, state: State) {
        let cfg = self.config;
        let route = &scene.route;
        let dt = cfg.rollout_dt;
        let delay_steps = (self.style.reaction_delay / dt).round() as usize;
        let steps = (cfg.horizon / dt).round() as usize;
        let hold_steps = (cfg.terminal_hold / 0.5).ceil() as usize;
        // Actors that can come near within the look-ahead, at every rollout time.
        let reach = 6.0
            + (self.model.limits().v_max.min(3.0) + scene.max_actor_speed())
                * ((delay_steps + steps) as f64 * dt + cfg.terminal_hold);
        let relevant: Vec<usize> = scene
            .actors
            .iter()
            .enumerate()
            .filter(|(_, a)| {
                let p = a.pose_at(t);
                (p.x - state.pose.x).hypot(p.y - state.pose.y) < reach + a.bounding_radius()
            })
            .map(|(i, _)| i)
            .collect();
        let total = delay_steps + steps;
        let shapes_at = |tt: f64| -> Vec<Shape> {
            relevant
                .iter()
                .map(|&i| scene.actors[i].shape_at(tt))
                .collect()
        };
        let predicted: Vec<Vec<Shape>> =
            (0..=total).map(|k| shapes_at(t + k as f64 * dt)).collect();
        let terminal: Vec<Vec<Shape>> = (1..=hold_steps)
            .map(|k| shapes_at(t + total as f64 * dt + 0.5 * k as f64))
            .collect();

        // The reaction delay: the plans already chosen run first.
        let mut st = state;
        let mut delay_clear = f64::INFINITY;
        for (k, shapes) in predicted.iter().enumerate().skip(1).take(delay_steps) {
            let plan = Self::plan_at(&self.plans, t + (k - 1) as f64 * dt);
            st = self.step_state(route, &plan, &st, dt);
            let (a, b) = self.clearance(scene, &st.pose, shapes);
            delay_clear = delay_clear.min(a.min(b));
        }
        let t_branch = t + delay_steps as f64 * dt;
        let current = Self::plan_at(&self.plans, t_branch);
        let (d_now, _) = current.offset(st.prog.s);
        let [lo, hi] = scene.corridor;
        let n_off = ((hi - lo) / cfg.offset_step).floor() as i64;
        let mut targets: Vec<f64> = (0..=n_off)
            .map(|i| lo + i as f64 * cfg.offset_step)
            .collect();
        targets.push(0.0);
        targets.push(current.d1);
        let v_now = st.control.0;
        let trans = 2.0 + 1.0 * v_now.abs().max(0.5);
        let mut best: Option<(f64, Plan)> = None;
        let mut fallback: Option<(f64, Plan)> = None;
        for &d1 in &targets {
            for &frac in &cfg.speed_fractions {
                let speed = frac * self.v_des;
                let plan = if (d1 - current.d1).abs() < 1e-9 {
                    Plan { speed, ..current }
                } else {
                    Plan {
                        d0: d_now,
                        d1,
                        s0: st.prog.s,
                        len: trans,
                        speed,
                    }
                };
                let (cost, min_clear) = self.evaluate(
                    scene,
                    &plan,
                    &st,
                    &predicted[delay_steps..],
                    &terminal,
                    current.d1,
                );
                let min_clear = min_clear.min(delay_clear);
                if min_clear >= cfg.hard_margin && best.as_ref().is_none_or(|(c, _)| cost < *c) {
                    best = Some((cost, plan));
                }
                // Fallback when nothing is feasible: the most clearance, slower preferred.
                let score = min_clear - 0.01 * frac;
                if fallback.as_ref().is_none_or(|(c, _)| score > *c) {
                    fallback = Some((score, plan));
                }
            }
        }
        let chosen = match (best, fallback) {
            (Some((_, p)), _) => p,
            (None, Some((_, p))) => {
                self.infeasible_plans += 1;
                p
            }
            (None, None) => current,
        };
        // Every queued plan activates by `t_branch` (the delay is constant), so the new one
        // goes last.
        if delay_steps == 0 {
            self.plans = vec![(t, chosen)];
        } else {
            self.plans.push((t_branch, chosen));
        }
    }

    /// Rolls `plan` out from `st`; returns (cost, smallest clearance).
    fn evaluate(
        &self,
        scene: &Scene,
        plan: &Plan,
        st: &State,
        predicted: &[Vec<Shape>],
        terminal: &[Vec<Shape>],
        previous_target: f64,
    ) -> (f64, f64) {
        let cfg = self.config;
        let route = &scene.route;
        let dt = cfg.rollout_dt;
        let pref = self.style.clearance;
        let mut s = *st;
        let mut min_clear = f64::INFINITY;
        let mut clear_cost = 0.0;
        let mut dev_cost = 0.0;
        for shapes in predicted.iter().skip(1) {
            s = self.step_state(route, plan, &s, dt);
            let (a, b) = self.clearance(scene, &s.pose, shapes);
            let c = a.min(b);
            min_clear = min_clear.min(c);
            if min_clear < cfg.hard_margin {
                return (f64::INFINITY, min_clear);
            }
            clear_cost += (pref - c).max(0.0).powi(2) * dt;
            dev_cost += s.prog.d * s.prog.d * dt;
        }
        // Brake to a stop and stand: still safe?
        let v = s.control.0.max(0.0);
        let stop = v * v / (2.0 * self.model.limits().accel_max.min(1.5));
        let (sn, cs) = s.pose.theta.sin_cos();
        let rest = Pose2::new(s.pose.x + stop * cs, s.pose.y + stop * sn, s.pose.theta);
        for shapes in terminal {
            let (a, b) = self.clearance(scene, &rest, shapes);
            min_clear = min_clear.min(a.min(b));
        }
        if min_clear < cfg.hard_margin {
            return (f64::INFINITY, min_clear);
        }
        let progress = s.prog.s - st.prog.s;
        let horizon = cfg.horizon;
        let cost = 30.0 * clear_cost - 2.0 * progress
            + 0.6 * (dev_cost + horizon * plan.d1 * plan.d1)
            + 0.8 * (plan.d1 - previous_target).powi(2);
        (cost, min_clear)
    }
}

/// The two circles covering a `footprint` (length, width) at `pose`: centres a quarter length
/// ahead of and behind the centre, and their common radius.
pub fn footprint_circles(footprint: [f64; 2], pose: &Pose2) -> ([[f64; 2]; 2], f64) {
    let off = 0.25 * footprint[0];
    let r = off.hypot(0.5 * footprint[1]);
    let (s, c) = pose.theta.sin_cos();
    (
        [
            [pose.x + off * c, pose.y + off * s],
            [pose.x - off * c, pose.y - off * s],
        ],
        r,
    )
}

/// Clearance (m) of a footprint at `pose` to the static scene and to `actors` (their shapes at
/// the time of interest), as `(static, actors)`: the signed distance of its two covering
/// circles ([`footprint_circles`]), so it is conservative by at most the circles' overhang
/// (about 0.1 m for the Scout 2.0), negative in contact. Static clearance is capped at the
/// scene's distance-grid cap; far actors are measured from their bounding circles.
pub fn footprint_clearance(
    scene: &Scene,
    footprint: [f64; 2],
    pose: &Pose2,
    actors: &[Shape],
) -> (f64, f64) {
    let (cs, r) = footprint_circles(footprint, pose);
    let st = scene
        .static_clearance(cs[0])
        .min(scene.static_clearance(cs[1]))
        - r;
    let mut ac = f64::INFINITY;
    for a in actors {
        let (c, br) = a.bounding_circle();
        let far =
            crate::geometry::norm2(c[0] - pose.x, c[1] - pose.y) - br - r - 0.5 * footprint[0];
        if far > 3.0 {
            ac = ac.min(far);
            continue;
        }
        ac = ac.min(a.signed_distance(cs[0]).min(a.signed_distance(cs[1])) - r);
    }
    (st, ac)
}
