//! Perturbed expert drives, for training data that shows recoveries (after DART, Laskey et al.
//! 2017, and ChauffeurNet, Bansal et al. 2018): a learner that only ever saw the expert's own
//! states has never seen how to get back from an offset it did not choose.
//!
//! In record mode, at random moments (a Poisson process of `rate` events per second, drawn
//! from the episode's own stream so every other draw is unchanged) the expert's yaw-rate
//! command is replaced for a random `duration` by a fixed turn of `yaw_rate` to a random side;
//! the expert keeps planning from the true state throughout and steers back afterwards. Each
//! physics step says whether it was perturbed, so a dataset keeps only samples whose future
//! is the expert's own driving. A perturbation starts only where the footprint has at least
//! `min_clearance` to everything, so it does not push the robot into what it is passing.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::error::{check_range, SimError};

/// How the expert's drive is perturbed (record mode).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perturbation {
    /// Perturbations started per second (0 = none).
    pub rate: f64,
    /// Range of a perturbation's length (s).
    pub duration: [f64; 2],
    /// The yaw rate held while perturbed (rad/s), to a random side.
    pub yaw_rate: f64,
    /// Smallest clearance of the footprint to anything for a perturbation to start (m).
    pub min_clearance: f64,
}

impl Default for Perturbation {
    fn default() -> Self {
        Self {
            rate: 0.0,
            duration: [0.5, 1.2],
            yaw_rate: 0.5,
            min_clearance: 0.6,
        }
    }
}

impl Perturbation {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), SimError> {
        check_range("perturb_rate", self.rate, 0.0, 10.0)?;
        check_range("perturb_duration[0]", self.duration[0], 0.0, 60.0)?;
        check_range(
            "perturb_duration[1]",
            self.duration[1],
            self.duration[0],
            60.0,
        )?;
        check_range("perturb_yaw_rate", self.yaw_rate, 0.0, 10.0)?;
        check_range("perturb_min_clearance", self.min_clearance, 0.0, 100.0)
    }
}

/// The running state of the perturbations of one episode.
#[derive(Debug, Clone)]
pub(crate) struct Perturber {
    config: Perturbation,
    rng: ChaCha8Rng,
    until: f64,
    yaw_rate: f64,
}

impl Perturber {
    pub(crate) fn new(config: Perturbation, rng: ChaCha8Rng) -> Self {
        Self {
            config,
            rng,
            until: f64::NEG_INFINITY,
            yaw_rate: 0.0,
        }
    }

    /// Whether a perturbation may start in the step at time `t` of length `dt` (a draw of
    /// the Poisson process; nothing is drawn when the rate is 0 or one is running).
    pub(crate) fn due(&mut self, t: f64, dt: f64) -> bool {
        self.config.rate > 0.0
            && t >= self.until
            && self.rng.random::<f64>() < self.config.rate * dt
    }

    /// The command at time `t`: the expert's `cmd`, or its perturbed form. `start` is the
    /// footprint's clearance when [`Self::due`] said a perturbation may start (None otherwise).
    /// Returns the command and whether it is perturbed.
    pub(crate) fn apply(
        &mut self,
        t: f64,
        cmd: (f64, f64),
        start: Option<f64>,
    ) -> ((f64, f64), bool) {
        if start.is_some_and(|c| c >= self.config.min_clearance) {
            let [lo, hi] = self.config.duration;
            let len = if hi > lo {
                self.rng.random_range(lo..hi)
            } else {
                lo
            };
            let side = if self.rng.random::<bool>() { 1.0 } else { -1.0 };
            self.until = t + len;
            self.yaw_rate = side * self.config.yaw_rate;
        }
        if t < self.until {
            ((cmd.0, self.yaw_rate), true)
        } else {
            (cmd, false)
        }
    }
}
