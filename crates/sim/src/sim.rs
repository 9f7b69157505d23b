//! Episodes driven step by step, as GridSim's modes: **record** (the expert drives), **drive**
//! (an outside controller gives `(v, ω)` every physics step) and the pieces **replay** needs
//! ([`Simulator::scan_at`] re-derives a scan from a recorded pose and time).
//!
//! Time starts at 0. Physics runs at `robot.physics_hz`; LiDAR revolution `k` covers
//! `[k T, (k + 1) T)` with `T = 1 / rate_hz`, and its [`Frame`] is handed out by the step that
//! completes it, stamped with the revolution's start `k T` and the poses and readings of that
//! instant. A high-rate [`StateSample`] log holds every physics step.
//!
//! Determinism: the scene comes from the episode seed; the robot's noise and the expert's style
//! each draw from their own ChaCha8 stream derived from it, the scans' noise from a
//! counter-based generator keyed by [`scan_seed`] for frame `k` and the column
//! ([`crate::Lidar`]), in a fixed order, with no hash-map iteration and no
//! thread-count dependence. The same seed and parameters give bit-identical outputs on a given
//! build; across platforms they can differ only where the platform's `sin`/`cos`/`exp` differ in
//! the last bit.

use std::sync::Arc;

use octopath_kinematics::Pose2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::error::{check_range, SimError};
use crate::expert::{Expert, ExpertConfig, ExpertStyle};
use crate::lidar::{Lidar, LidarConfig, PoseTrack, Scan};
use crate::perturb::{Perturbation, Perturber};
use crate::robot::{Robot, RobotConfig};
use crate::scene::{Scene, SceneParams};

/// Who drives an episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// The expert drives ([`Episode::step`]).
    Record,
    /// An outside controller drives ([`Episode::step_with`]).
    Drive,
}

/// Everything an episode is simulated from, besides the seed.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Scene generation parameters.
    pub scene: SceneParams,
    /// The LiDAR; `None` simulates no scans (fast expert-only runs).
    pub lidar: Option<LidarConfig>,
    /// Robot and odometry sensors.
    pub robot: RobotConfig,
    /// The expert driver.
    pub expert: ExpertConfig,
    /// Episode length (s).
    pub duration: f64,
    /// Perturbations of the expert's drive (record mode; none by default).
    pub perturbation: Perturbation,
}

impl SimConfig {
    /// Defaults for a scene, with the given LiDAR (or none), 30 s episodes.
    pub fn new(scene: SceneParams, lidar: Option<LidarConfig>) -> Self {
        Self {
            scene,
            lidar,
            robot: RobotConfig::default(),
            expert: ExpertConfig::default(),
            duration: 30.0,
            perturbation: Perturbation::default(),
        }
    }
}

/// The seed of frame `frame`'s scan noise in an episode of seed `seed` (SplitMix64 mixing).
pub fn scan_seed(seed: u64, frame: u64) -> u64 {
    let mut z = seed ^ 0x9E37_79B9_7F4A_7C15_u64.wrapping_mul(frame.wrapping_add(0x5CA1));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A validated configuration that starts episodes.
#[derive(Debug, Clone)]
pub struct Simulator {
    config: SimConfig,
    lidar: Option<Lidar>,
    steps_per_frame: usize,
}

impl Simulator {
    /// Validates every parameter (scene, LiDAR, robot, expert, duration) before anything runs.
    pub fn new(config: SimConfig) -> Result<Self, SimError> {
        config.scene.validate()?;
        config.robot.validate()?;
        config.expert.validate()?;
        config.perturbation.validate()?;
        check_range("duration", config.duration, 0.0, 1e6)?;
        let lidar = config.lidar.clone().map(Lidar::new).transpose()?;
        let rate = config.lidar.as_ref().map_or(10.0, |l| l.rate_hz);
        let ratio = config.robot.physics_hz / rate;
        if (ratio - ratio.round()).abs() > 1e-9 || ratio.round() < 1.0 {
            return Err(SimError::InvalidParameter {
                name: "physics_hz",
                reason: format!(
                    "must be a whole multiple of the LiDAR rate ({rate} Hz), got {}",
                    config.robot.physics_hz
                ),
            });
        }
        Ok(Self {
            steps_per_frame: ratio.round() as usize,
            config,
            lidar,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The LiDAR, if scans are simulated.
    pub fn lidar(&self) -> Option<&Lidar> {
        self.lidar.as_ref()
    }

    /// Generates the scene of episode `seed`.
    pub fn scene(&self, seed: u64) -> Result<Scene, SimError> {
        Scene::generate(&self.config.scene, seed)
    }

    /// Starts episode `seed` in `mode`.
    pub fn episode(&self, seed: u64, mode: Mode) -> Result<Episode, SimError> {
        let scene = Arc::new(self.scene(seed)?);
        self.episode_in(scene, seed, mode)
    }

    /// Starts an episode in a given (for example hand-built) scene.
    pub fn episode_in(
        &self,
        scene: Arc<Scene>,
        seed: u64,
        mode: Mode,
    ) -> Result<Episode, SimError> {
        let (p, h) = scene.route.at(scene.start_s);
        let start = Pose2::new(p[0], p[1], h);
        let mut robot_rng = ChaCha8Rng::seed_from_u64(seed);
        robot_rng.set_stream(1);
        let mut style_rng = ChaCha8Rng::seed_from_u64(seed);
        style_rng.set_stream(2);
        let mut perturb_rng = ChaCha8Rng::seed_from_u64(seed);
        perturb_rng.set_stream(4);
        let robot = Robot::new(self.config.robot, start, &mut robot_rng)?;
        let expert = match mode {
            Mode::Record => {
                let style = ExpertStyle::sample(&self.config.expert, &mut style_rng);
                Some(Expert::new(
                    &scene,
                    self.config.expert,
                    style,
                    *robot.model(),
                    self.config.robot.footprint,
                    start,
                    0.0,
                )?)
            }
            Mode::Drive => None,
        };
        let pr = scene.route.project([start.x, start.y], None, 0.0);
        let mut ep = Episode {
            sim: self.clone(),
            scene,
            seed,
            mode,
            robot,
            expert,
            rng: robot_rng,
            step: 0,
            log: Vec::new(),
            revolution: Vec::new(),
            stats: EpisodeStats::default(),
            route_s: pr.s,
            in_collision: false,
            perturber: Perturber::new(self.config.perturbation, perturb_rng),
            perturbed: false,
        };
        ep.record_sample((0.0, 0.0));
        Ok(ep)
    }

    /// A scan of `scene` from a robot at `pose` for the revolution starting at `t` (actors at
    /// `t`, world frozen): replay's re-derivation. `seed` drives the noise; pass
    /// [`scan_seed`]`(episode_seed, frame)` to reproduce a recorded frame.
    pub fn scan_at(&self, scene: &Scene, pose: Pose2, t: f64, seed: u64) -> Option<Scan> {
        self.lidar.as_ref().map(|l| l.scan(scene, &pose, t, seed))
    }
}

/// What a footprint touched.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Collider {
    /// A static obstacle (index into [`Scene::obstacles`]).
    Static(usize),
    /// A moving actor (index into [`Scene::actors`]).
    Actor(usize),
}

/// The start of a contact between the robot's footprint and the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collision {
    /// Time (s).
    pub time: f64,
    /// What was hit.
    pub with: Collider,
    /// The robot's speed (m/s).
    pub speed: f64,
    /// The robot's true pose.
    pub pose: Pose2,
}

/// Running statistics of an episode.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EpisodeStats {
    /// Contacts (each counted once, at its start).
    pub collisions: Vec<Collision>,
    /// Physics steps spent in contact.
    pub collision_steps: usize,
    /// Distance driven (m, ground truth).
    pub distance: f64,
    /// Largest lateral distance from the route (m).
    pub max_route_deviation: f64,
    /// Sum of |lateral distance| over steps (divide by steps for the mean).
    pub sum_route_deviation: f64,
    /// Physics steps simulated.
    pub steps: usize,
    /// Frames handed out.
    pub frames: usize,
    /// Expert plans for which nothing was feasible.
    pub infeasible_plans: usize,
}

impl EpisodeStats {
    /// Mean lateral distance from the route (m).
    pub fn mean_route_deviation(&self) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            self.sum_route_deviation / self.steps as f64
        }
    }
}

/// One physics step of the high-rate log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateSample {
    /// Time (s).
    pub time: f64,
    /// Ground-truth pose.
    pub pose: Pose2,
    /// EKF estimate `[x, y, θ, v, ω]`.
    pub estimate: [f64; 5],
    /// The command given (m/s, rad/s).
    pub command: (f64, f64),
    /// The control applied after saturation (m/s, rad/s).
    pub control: (f64, f64),
    /// True forward speed and yaw rate (with slip).
    pub true_twist: (f64, f64),
    /// Encoder readings `(ω_l, ω_r)` (rad/s).
    pub wheels: [f64; 2],
    /// Gyro reading (rad/s).
    pub gyro: f64,
    /// Whether the footprint touches anything.
    pub in_collision: bool,
    /// Whether the command was a perturbation, not the expert's ([`Perturbation`]).
    pub perturbed: bool,
}

/// One LiDAR frame, handed out when its revolution is complete.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Frame index `k`.
    pub index: u64,
    /// Revolution start `k T` (s); poses and readings are those of this instant.
    pub time: f64,
    /// The scan (sensor frame), `None` when the simulator has no LiDAR.
    pub scan: Option<Scan>,
    /// Ground-truth pose.
    pub pose: Pose2,
    /// Estimated pose (EKF) `[x, y, θ, v, ω]`.
    pub estimate: [f64; 5],
    /// Encoder wheel speeds (rad/s).
    pub wheels: [f64; 2],
    /// Gyro yaw rate (rad/s).
    pub gyro: f64,
    /// The noise seed of the scan.
    pub scan_seed: u64,
}

/// An episode in progress.
#[derive(Debug, Clone)]
pub struct Episode {
    sim: Simulator,
    scene: Arc<Scene>,
    seed: u64,
    mode: Mode,
    robot: Robot,
    expert: Option<Expert>,
    rng: ChaCha8Rng,
    step: usize,
    log: Vec<StateSample>,
    revolution: Vec<StateSample>,
    stats: EpisodeStats,
    route_s: f64,
    in_collision: bool,
    perturber: Perturber,
    perturbed: bool,
}

impl Episode {
    /// The scene.
    pub fn scene(&self) -> &Arc<Scene> {
        &self.scene
    }

    /// The episode seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.step as f64 / self.sim.config.robot.physics_hz
    }

    /// The robot (ground truth, readings, EKF).
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The expert's style (record mode).
    pub fn style(&self) -> Option<ExpertStyle> {
        self.expert.as_ref().map(Expert::style)
    }

    /// The robot's clearance (m) to the scene now, true pose and actors at the current time:
    /// `(static, actors)` as [`crate::footprint_clearance`] measures it (negative in contact).
    pub fn clearance(&self) -> (f64, f64) {
        let actors = self.scene.actor_shapes_at(self.time());
        crate::footprint_clearance(
            &self.scene,
            self.sim.config.robot.footprint,
            &self.robot.pose,
            &actors,
        )
    }

    /// Statistics so far.
    pub fn stats(&self) -> &EpisodeStats {
        &self.stats
    }

    /// The high-rate log so far (since the last [`Self::take_log`]).
    pub fn log(&self) -> &[StateSample] {
        &self.log
    }

    /// Takes the high-rate log out (keeps memory bounded in long episodes).
    pub fn take_log(&mut self) -> Vec<StateSample> {
        std::mem::take(&mut self.log)
    }

    /// Whether the episode is over: its duration is reached, or (record mode, open route) the
    /// expert has stopped at the route's end.
    pub fn done(&self) -> bool {
        if self.time() >= self.sim.config.duration - 1e-9 {
            return true;
        }
        let route = &self.scene.route;
        self.mode == Mode::Record
            && !route.closed
            && self.route_s >= route.length() - 0.5
            && self.robot.control.0.abs() < 1e-3
    }

    /// Record mode: the expert drives one physics step. Returns the frame this step completes.
    pub fn step(&mut self) -> Result<Option<Frame>, SimError> {
        let Some(expert) = self.expert.as_mut() else {
            return Err(SimError::WrongMode(
                "step() needs record mode; use step_with(v, omega) in drive mode".into(),
            ));
        };
        let t = self.step as f64 / self.sim.config.robot.physics_hz;
        let cmd = expert.command(&self.scene, t, self.robot.pose, self.robot.control);
        self.stats.infeasible_plans = expert.infeasible_plans;
        let dt = 1.0 / self.sim.config.robot.physics_hz;
        let start = self.perturber.due(t, dt).then(|| {
            let (a, b) = self.clearance();
            a.min(b)
        });
        let (cmd, perturbed) = self.perturber.apply(t, cmd, start);
        self.perturbed = perturbed;
        self.advance(cmd)
    }

    /// Drive mode: one physics step under the outside command `(v, ω)` (saturated by the
    /// robot's limits). Returns the frame this step completes.
    pub fn step_with(&mut self, v: f64, omega: f64) -> Result<Option<Frame>, SimError> {
        if self.mode != Mode::Drive {
            return Err(SimError::WrongMode(
                "step_with() needs drive mode; the expert drives in record mode".into(),
            ));
        }
        if !(v.is_finite() && omega.is_finite()) {
            return Err(SimError::NonFinite("command"));
        }
        self.advance((v, omega))
    }

    /// Record mode: steps until the next frame (or the end); `None` once done.
    pub fn next_frame(&mut self) -> Result<Option<Frame>, SimError> {
        while !self.done() {
            if let Some(f) = self.step()? {
                return Ok(Some(f));
            }
        }
        Ok(None)
    }

    /// Record mode: runs to the end, handing every frame to `on_frame`.
    pub fn run(&mut self, mut on_frame: impl FnMut(Frame)) -> Result<&EpisodeStats, SimError> {
        while let Some(f) = self.next_frame()? {
            on_frame(f);
        }
        Ok(&self.stats)
    }

    fn advance(&mut self, cmd: (f64, f64)) -> Result<Option<Frame>, SimError> {
        let dt = 1.0 / self.sim.config.robot.physics_hz;
        let before = self.robot.pose;
        self.robot.step(cmd, dt, &mut self.rng)?;
        self.step += 1;
        let p = self.robot.pose;
        self.stats.distance += (p.x - before.x).hypot(p.y - before.y);
        self.record_sample(cmd);
        let spf = self.sim.steps_per_frame;
        if !self.step.is_multiple_of(spf) {
            return Ok(None);
        }
        // The revolution [t0, t0 + T) is complete.
        let k = (self.step / spf - 1) as u64;
        let samples = std::mem::take(&mut self.revolution);
        let first = samples[0];
        let seed = scan_seed(self.seed, k);
        let scan = self.sim.lidar.as_ref().map(|l| {
            let track = PoseTrack {
                times: samples.iter().map(|s| s.time).collect(),
                poses: samples.iter().map(|s| s.pose).collect(),
            };
            l.scan(&self.scene, &track, first.time, seed)
        });
        // The sample at the end of this revolution starts the next one.
        if let Some(last) = samples.last() {
            self.revolution.push(*last);
        }
        self.stats.frames += 1;
        Ok(Some(Frame {
            index: k,
            time: first.time,
            scan,
            pose: first.pose,
            estimate: first.estimate,
            wheels: first.wheels,
            gyro: first.gyro,
            scan_seed: seed,
        }))
    }

    fn record_sample(&mut self, cmd: (f64, f64)) {
        let t = self.time();
        let pose = self.robot.pose;
        let rect = self.sim.config.robot.footprint_at(pose);
        let hit = self
            .scene
            .static_collision(&rect)
            .map(Collider::Static)
            .or_else(|| self.scene.actor_collision(&rect, t).map(Collider::Actor));
        if let Some(with) = hit {
            self.stats.collision_steps += 1;
            if !self.in_collision {
                self.stats.collisions.push(Collision {
                    time: t,
                    with,
                    speed: self.robot.true_twist.0,
                    pose,
                });
            }
        }
        self.in_collision = hit.is_some();
        let pr = self
            .scene
            .route
            .project([pose.x, pose.y], Some(self.route_s), 2.0);
        let route = &self.scene.route;
        let len = route.length();
        let mut delta = pr.s - route.normalize_s(self.route_s);
        if route.closed && len > 0.0 {
            delta = (delta + 0.5 * len).rem_euclid(len) - 0.5 * len;
        }
        self.route_s += delta;
        self.stats.max_route_deviation = self.stats.max_route_deviation.max(pr.d.abs());
        self.stats.sum_route_deviation += pr.d.abs();
        self.stats.steps += 1;
        let sample = StateSample {
            time: t,
            pose,
            estimate: self.robot.estimate(),
            command: cmd,
            control: self.robot.control,
            true_twist: self.robot.true_twist,
            wheels: self.robot.readings.wheels,
            gyro: self.robot.readings.gyro,
            in_collision: hit.is_some(),
            perturbed: self.perturbed,
        };
        self.log.push(sample);
        self.revolution.push(sample);
    }
}
