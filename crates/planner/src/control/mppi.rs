//! Model Predictive Path Integral control (Williams, Aldrich & Theodorou 2017, "Model
//! Predictive Path Integral Control: From Theory to Parallel Optimization"; Nav2's MPPI
//! controller, its default local controller since ROS 2 Humble).
//!
//! The controller keeps a nominal control sequence `u_0 … u_{T−1}`. One iteration draws `K`
//! sequences `u_t + ε_t` with Gaussian `ε` (standard deviations `v_std`, `omega_std`), rolls
//! each forward through the shared [`Model`] (so the limits shape what is applied) and scores
//! it with the shared [`Scene`] cost plus the information-theoretic control cost
//! `γ Σ_t u_tᵀ Σ⁻¹ ε_t`. With `S_min` the lowest score, sample `k` weighs
//! `exp(−(S_k − S_min)/λ)` (`λ`, the temperature) and the new nominal sequence is the weighted
//! average of the applied sequences. Sample 0 is the nominal sequence itself, unperturbed, so
//! an iteration never loses the best sequence it started from. The command is the first
//! applied control of the optimised sequence; the next cycle starts from that sequence shifted
//! by one period (the warm start), so call it once per control period.
//!
//! Defaults after Nav2's MPPI documentation ("Model Predictive Path Integral Controller",
//! docs.nav2.org): `batch_size` 2000 samples (the documentation's example configuration; the
//! parameter's own default is 1000), `time_steps` 56 at `model_dt` 0.05 s (a 2.8 s horizon),
//! `temperature` 0.3, `vx_std` 0.2, `wz_std` 0.4, one iteration per cycle. The control-cost
//! weight γ is 0.005 here (Nav2's `gamma` is 0.015 against its own critics' scale).
//!
//! Speed: the rollouts are split into fixed blocks with their own noise streams, shared by
//! [`MppiConfig::threads`] scoped threads with the GIL released, so a seed gives the same
//! result on any number of threads. On a loaded 2-core machine a rollout step costs about
//! 125 ns of CPU, 60 % of it in the cost (route lattice, distance field, footprint test),
//! the rest in the limits, the ICR step and the noise; caching the footprint verdicts per
//! cell and heading bin, or rolling several samples side by side, did not change it
//! measurably, so neither is done.

use octopath_kinematics::SkidSteer;

use crate::collision::CollisionConfig;
use crate::control::cost::{CostWeights, Scene};
use crate::control::dwa::{check_common, controller_model};
use crate::control::rollout::{Model, State};
use crate::control::{check_inputs, Command, Footprints};
use crate::error::{check_finite, check_non_negative, check_positive, PlannerError};
use crate::grid::OccupancyGrid;
use crate::rng::Rng;

/// Settings of [`Mppi`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MppiConfig {
    /// Control period and rollout step (s).
    pub dt: f64,
    /// Rollout steps.
    pub horizon: usize,
    /// Sampled sequences per iteration.
    pub samples: usize,
    /// Optimisation iterations per cycle.
    pub iterations: usize,
    /// Temperature λ of the exponential weights.
    pub temperature: f64,
    /// Weight γ of the control cost.
    pub gamma: f64,
    /// Standard deviation of the speed noise (m/s).
    pub v_std: f64,
    /// Standard deviation of the yaw-rate noise (rad/s).
    pub omega_std: f64,
    /// Whether negative speeds may be applied.
    pub allow_reverse: bool,
    /// Acceleration limit (m/s²) when the robot has none.
    pub accel_max: f64,
    /// Yaw acceleration limit (rad/s²) when the robot has none.
    pub alpha_max: f64,
    /// The seed of the noise.
    pub seed: u64,
    /// Threads sharing the rollouts (1: the calling thread only); results do not depend on it.
    pub threads: usize,
    /// The cost weights.
    pub weights: CostWeights,
}

impl Default for MppiConfig {
    fn default() -> Self {
        Self {
            dt: 0.05,
            horizon: 56,
            samples: 2000,
            iterations: 1,
            temperature: 0.3,
            gamma: 0.005,
            v_std: 0.2,
            omega_std: 0.4,
            allow_reverse: false,
            accel_max: 2.5,
            alpha_max: 3.2,
            seed: 0,
            threads: 1,
            weights: CostWeights::default(),
        }
    }
}

/// The MPPI controller: its settings, its noise generator and the warm-start sequence.
#[derive(Debug, Clone)]
pub struct Mppi {
    model: Model,
    config: MppiConfig,
    footprints: Footprints,
    /// Iterations drawn since the last reset (each draws fresh noise).
    draws: u64,
    /// The nominal sequence (wanted controls).
    sequence: Vec<[f64; 2]>,
    /// Whether `sequence` comes from a previous cycle.
    warm: bool,
    /// Applied controls of every sample, `samples × horizon`.
    applied: Vec<[f64; 2]>,
    scores: Vec<f64>,
}

/// Marsaglia & Tsang's ziggurat (2000, "The Ziggurat Method for Generating Random
/// Variables") for standard normal values: 128 layers, so almost every draw costs one random
/// word, a table look-up and a multiplication instead of a logarithm.
struct Ziggurat {
    /// Acceptance thresholds of the fast path, per layer (scaled by 2³¹).
    k: [u32; 128],
    /// Layer widths (scaled by 2⁻³¹).
    w: [f64; 128],
    /// The density at the layers' edges.
    f: [f64; 128],
}

/// The ziggurat's base strip edge `r` and the layers' common area `v`.
const ZIG_R: f64 = 3.442_619_855_899;
const ZIG_V: f64 = 9.912_563_035_262_17e-3;

impl Ziggurat {
    fn new() -> Self {
        let m1 = 2_147_483_648.0_f64;
        let (mut k, mut w, mut f) = ([0u32; 128], [0.0; 128], [0.0; 128]);
        let mut dn = ZIG_R;
        let mut tn = dn;
        let q = ZIG_V / (-0.5 * dn * dn).exp();
        k[0] = ((dn / q) * m1) as u32;
        k[1] = 0;
        w[0] = q / m1;
        w[127] = dn / m1;
        f[0] = 1.0;
        f[127] = (-0.5 * dn * dn).exp();
        for i in (1..=126).rev() {
            dn = (-2.0 * (ZIG_V / dn + (-0.5 * dn * dn).exp()).ln()).sqrt();
            k[i + 1] = ((dn / tn) * m1) as u32;
            tn = dn;
            f[i] = (-0.5 * dn * dn).exp();
            w[i] = dn / m1;
        }
        Self { k, w, f }
    }

    /// One standard normal value.
    #[inline]
    fn sample(&self, rng: &mut Rng) -> f64 {
        loop {
            let bits = rng.next_u64();
            let hz = (bits >> 32) as u32 as i32;
            let iz = (bits & 127) as usize;
            let x = hz as f64 * self.w[iz];
            if hz.unsigned_abs() < self.k[iz] {
                return x;
            }
            if iz == 0 {
                // the tail beyond r
                loop {
                    let xt = -(1.0 - rng.uniform()).ln() / ZIG_R;
                    let yt = -(1.0 - rng.uniform()).ln();
                    if yt + yt >= xt * xt {
                        return if hz > 0 { ZIG_R + xt } else { -ZIG_R - xt };
                    }
                }
            }
            if self.f[iz] + rng.uniform() * (self.f[iz - 1] - self.f[iz]) < (-0.5 * x * x).exp() {
                return x;
            }
        }
    }
}

/// The shared ziggurat tables.
fn ziggurat() -> &'static Ziggurat {
    static TABLES: std::sync::OnceLock<Ziggurat> = std::sync::OnceLock::new();
    TABLES.get_or_init(Ziggurat::new)
}

/// Samples are drawn in this many blocks, each with its own noise stream.
const BLOCKS: usize = 16;

/// The seed of block `b`'s noise in draw `draw` (SplitMix64-style mixing).
fn block_seed(seed: u64, draw: u64, b: usize) -> u64 {
    let mut z = seed ^ draw.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (b as u64).rotate_left(32);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One block of samples: its applied controls and scores.
struct Block<'a> {
    first: usize,
    seed: u64,
    applied: &'a mut [[f64; 2]],
    scores: &'a mut [f64],
}

/// What every block's rollouts share.
struct Rollouts<'a> {
    model: &'a Model,
    config: &'a MppiConfig,
    scene: &'a Scene,
    sequence: &'a [[f64; 2]],
    pose: [f64; 3],
    velocity: [f64; 2],
}

impl Rollouts<'_> {
    /// Draws, rolls out and scores the samples of `block` (sample 0: the nominal sequence).
    fn run(&self, block: &mut Block<'_>) {
        let (cfg, t_n) = (self.config, self.sequence.len());
        let (iv, iw) = (
            1.0 / (cfg.v_std * cfg.v_std),
            1.0 / (cfg.omega_std * cfg.omega_std),
        );
        let mut rng = Rng::new(block.seed);
        let zig = ziggurat();
        let start = State::new(self.pose);
        for (i, (row, score)) in block
            .applied
            .chunks_mut(t_n)
            .zip(block.scores.iter_mut())
            .enumerate()
        {
            let nominal = block.first + i == 0;
            let mut s = start;
            let mut tally = self.scene.begin(&s);
            let mut prev = self.velocity;
            let mut control = 0.0;
            for (t, (out, &u)) in row.iter_mut().zip(self.sequence).enumerate() {
                let want = if nominal {
                    u
                } else {
                    let a = zig.sample(&mut rng);
                    let b = zig.sample(&mut rng);
                    [u[0] + cfg.v_std * a, u[1] + cfg.omega_std * b]
                };
                prev = self.model.limit(prev, want);
                *out = prev;
                control += u[0] * (prev[0] - u[0]) * iv + u[1] * (prev[1] - u[1]) * iw;
                if tally.collision.is_none() {
                    s = self.model.step(s, prev);
                    self.scene.add(&mut tally, t + 1, &s, prev);
                }
            }
            *score = self.scene.finish(&tally) + cfg.gamma * control;
        }
    }
}

impl Mppi {
    /// A controller for `robot` checking collisions with `collision`.
    pub fn new(
        robot: &SkidSteer,
        collision: CollisionConfig,
        config: MppiConfig,
    ) -> Result<Self, PlannerError> {
        check_common(config.dt, config.horizon)?;
        if config.samples == 0 || config.samples > 1_000_000 {
            return Err(PlannerError::InvalidParameter {
                name: "samples",
                reason: format!("must be in 1..=1000000, got {}", config.samples),
            });
        }
        if config.samples.saturating_mul(config.horizon) > 10_000_000 {
            return Err(PlannerError::InvalidParameter {
                name: "samples",
                reason: "samples × horizon must be <= 10,000,000".into(),
            });
        }
        if config.iterations > 1000 {
            return Err(PlannerError::InvalidParameter {
                name: "iterations",
                reason: format!("must be in 0..=1000, got {}", config.iterations),
            });
        }
        if config.threads == 0 || config.threads > 256 {
            return Err(PlannerError::InvalidParameter {
                name: "threads",
                reason: format!("must be in 1..=256, got {}", config.threads),
            });
        }
        check_positive("temperature", config.temperature)?;
        check_non_negative("gamma", config.gamma)?;
        check_positive("v_std", config.v_std)?;
        check_positive("omega_std", config.omega_std)?;
        config.weights.validate()?;
        let model = controller_model(
            robot,
            config.accel_max,
            config.alpha_max,
            config.allow_reverse,
            config.dt,
        )?;
        Ok(Self {
            model,
            config,
            footprints: Footprints::new(collision)?,
            draws: 0,
            sequence: vec![[0.0; 2]; config.horizon],
            warm: false,
            applied: Vec::new(),
            scores: Vec::new(),
        })
    }

    /// The settings.
    pub fn config(&self) -> &MppiConfig {
        &self.config
    }

    /// The rollout model (the robot with the acceleration limits in use).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The collision settings.
    pub fn collision(&self) -> &CollisionConfig {
        self.footprints.config()
    }

    /// The nominal (wanted) control sequence.
    pub fn sequence(&self) -> &[[f64; 2]] {
        &self.sequence
    }

    /// Drops the warm start and reseeds the noise: the next cycle behaves like a new
    /// controller's first.
    pub fn reset(&mut self) {
        self.sequence.fill([0.0; 2]);
        self.warm = false;
        self.draws = 0;
    }

    /// [`Self::reset`], then `control` (`[v, ω]`) held over the whole nominal sequence: the next
    /// cycle starts from the robot's current motion instead of from rest, as a controller that
    /// joins a drive in motion would after a few cycles (the open-loop evaluation plans each
    /// sample this way). A non-finite control is refused and changes nothing.
    pub fn reset_holding(&mut self, control: [f64; 2]) -> Result<(), PlannerError> {
        check_finite("hold", &control)?;
        self.reset();
        self.sequence.fill(control);
        Ok(())
    }

    /// One cycle from `pose` at `velocity` towards `route`.
    pub fn command(
        &mut self,
        grid: OccupancyGrid,
        pose: [f64; 3],
        velocity: [f64; 2],
        route: &[[f64; 2]],
    ) -> Result<Command, PlannerError> {
        check_inputs(pose, velocity, route)?;
        let checker = self.footprints.checker(grid)?;
        let cfg = self.config;
        let scene = Scene::new(checker, route, pose, &self.model, cfg.horizon, cfg.weights)?;
        if self.warm {
            self.sequence.rotate_left(1);
            let n = self.sequence.len();
            self.sequence[n - 1] = self.sequence[n.saturating_sub(2)];
        }
        Ok(self.optimise(&scene, pose, velocity))
    }

    /// The optimisation on a built scene (warm start as it stands).
    pub fn optimise(&mut self, scene: &Scene, pose: [f64; 3], velocity: [f64; 2]) -> Command {
        let mut costs = Vec::with_capacity(self.config.iterations + 1);
        costs.push(
            scene
                .evaluate(&self.model, pose, velocity, &self.sequence)
                .cost,
        );
        for _ in 0..self.config.iterations {
            self.iterate(scene, pose, velocity);
            costs.push(
                scene
                    .evaluate(&self.model, pose, velocity, &self.sequence)
                    .cost,
            );
        }
        let e = scene.evaluate(&self.model, pose, velocity, &self.sequence);
        self.warm = true;
        Command {
            v: e.applied[0][0],
            omega: e.applied[0][1],
            rollout: e.poses,
            cost: e.cost,
            costs,
            collision_free: e.collision.is_none(),
        }
    }

    /// One MPPI iteration: sample, score, average.
    fn iterate(&mut self, scene: &Scene, pose: [f64; 3], velocity: [f64; 2]) {
        let (k_n, t_n) = (self.config.samples, self.config.horizon);
        self.applied.resize(k_n * t_n, [0.0; 2]);
        self.scores.resize(k_n, 0.0);
        self.draws = self.draws.wrapping_add(1);
        // Fixed blocks of samples, each with its own noise stream, so the result does not
        // depend on how many threads share them.
        let per = k_n.div_ceil(BLOCKS);
        let mut jobs: Vec<Block<'_>> = self
            .applied
            .chunks_mut(per * t_n)
            .zip(self.scores.chunks_mut(per))
            .enumerate()
            .map(|(b, (applied, scores))| Block {
                first: b * per,
                seed: block_seed(self.config.seed, self.draws, b),
                applied,
                scores,
            })
            .collect();
        let job = Rollouts {
            model: &self.model,
            config: &self.config,
            scene,
            sequence: &self.sequence,
            pose,
            velocity,
        };
        let threads = self.config.threads.clamp(1, jobs.len().max(1));
        if threads == 1 {
            jobs.iter_mut().for_each(|b| job.run(b));
        } else {
            let share = jobs.len().div_ceil(threads);
            std::thread::scope(|sc| {
                let mut groups = jobs.chunks_mut(share);
                let mine = groups.next();
                for g in groups {
                    let job = &job;
                    sc.spawn(move || g.iter_mut().for_each(|b| job.run(b)));
                }
                if let Some(g) = mine {
                    g.iter_mut().for_each(|b| job.run(b));
                }
            });
        }
        let cfg = self.config;
        let s_min = self.scores.iter().copied().fold(f64::INFINITY, f64::min);
        let mut total = 0.0;
        for s in &mut self.scores {
            *s = (-(*s - s_min) / cfg.temperature).exp();
            total += *s;
        }
        if !(total.is_finite() && total > 0.0) {
            return;
        }
        let mut acc = vec![[0.0; 2]; t_n];
        for (k, &w) in self.scores.iter().enumerate() {
            if w < 1e-12 {
                continue;
            }
            for (a, u) in acc.iter_mut().zip(&self.applied[k * t_n..(k + 1) * t_n]) {
                a[0] += w * u[0];
                a[1] += w * u[1];
            }
        }
        for (u, a) in self.sequence.iter_mut().zip(acc) {
            *u = [a[0] / total, a[1] / total];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ziggurat_is_standard_normal() {
        let z = Ziggurat::new();
        let mut rng = Rng::new(7);
        let n = 400_000;
        let (mut m1, mut m2, mut tail2, mut tail3) = (0.0, 0.0, 0usize, 0usize);
        for _ in 0..n {
            let x = z.sample(&mut rng);
            m1 += x;
            m2 += x * x;
            tail2 += usize::from(x.abs() > 2.0);
            tail3 += usize::from(x.abs() > 3.0);
        }
        let (m1, m2) = (m1 / n as f64, m2 / n as f64);
        assert!(m1.abs() < 0.01, "mean {m1}");
        assert!((m2 - 1.0).abs() < 0.01, "variance {m2}");
        // P(|X| > 2) = 0.04550, P(|X| > 3) = 0.00270
        let (p2, p3) = (tail2 as f64 / n as f64, tail3 as f64 / n as f64);
        assert!((p2 - 0.0455).abs() < 0.002, "{p2}");
        assert!((p3 - 0.0027).abs() < 0.0005, "{p3}");
    }
}
