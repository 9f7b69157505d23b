//! Sensor model: hit/miss update and clamping thresholds in log-odds.

use crate::OctreeError;

/// `octomap::logodds`: `(float) log(p / (1 - p))`, computed in double.
#[inline]
pub fn logodds(p: f64) -> f32 {
    (p / (1.0 - p)).ln() as f32
}

/// `octomap::probability`: `1 - 1 / (1 + exp(l))`, computed in double.
#[inline]
pub fn probability(l: f64) -> f64 {
    1.0 - (1.0 / (1.0 + l.exp()))
}

/// Sensor model stored as `f32` log-odds exactly as OctoMap computes them.
/// Defaults are OctoMap's: hit 0.7, miss 0.4, clamp 0.1192 / 0.971, threshold 0.5.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorModel {
    /// Log-odds added for a hit (endpoint).
    pub hit: f32,
    /// Log-odds added for a miss (traversed cell).
    pub miss: f32,
    /// Lower clamping bound.
    pub clamp_min: f32,
    /// Upper clamping bound.
    pub clamp_max: f32,
    /// Occupancy threshold: a node is occupied iff `log_odds >= occ_threshold`.
    pub occ_threshold: f32,
}

impl Default for SensorModel {
    fn default() -> Self {
        SensorModel {
            hit: logodds(0.7),
            miss: logodds(0.4),
            clamp_min: logodds(0.1192),
            clamp_max: logodds(0.971),
            occ_threshold: logodds(0.5),
        }
    }
}

impl SensorModel {
    /// Build from probabilities (like `setProbHit`, `setProbMiss`,
    /// `setClampingThresMin/Max`, `setOccupancyThres`). Probabilities must lie
    /// in (0, 1), hit >= 0.5, miss <= 0.5 and clamp_min <= occ_threshold <= clamp_max.
    pub fn from_probabilities(
        hit: f64,
        miss: f64,
        clamp_min: f64,
        clamp_max: f64,
        occ_threshold: f64,
    ) -> Result<Self, OctreeError> {
        for p in [hit, miss, clamp_min, clamp_max, occ_threshold] {
            if !(p > 0.0 && p < 1.0) {
                return Err(OctreeError::InvalidSensorModel(
                    "probabilities must lie in (0, 1)",
                ));
            }
        }
        let m = SensorModel {
            hit: logodds(hit),
            miss: logodds(miss),
            clamp_min: logodds(clamp_min),
            clamp_max: logodds(clamp_max),
            occ_threshold: logodds(occ_threshold),
        };
        if m.hit < 0.0 {
            return Err(OctreeError::InvalidSensorModel(
                "hit probability must be >= 0.5",
            ));
        }
        if m.miss > 0.0 {
            return Err(OctreeError::InvalidSensorModel(
                "miss probability must be <= 0.5",
            ));
        }
        // A threshold outside the clamping range would classify a saturated free cell as
        // occupied (or a saturated occupied one as free): refuse it rather than answer wrongly.
        if !(m.clamp_min <= m.occ_threshold && m.occ_threshold <= m.clamp_max) {
            return Err(OctreeError::InvalidSensorModel(
                "clamp_min <= occupancy_threshold <= clamp_max must hold",
            ));
        }
        Ok(m)
    }

    /// `updateNodeLogOdds`: add, then clamp (min checked first).
    #[inline]
    pub fn apply(&self, v: f32, update: f32) -> f32 {
        let v = v + update;
        if v < self.clamp_min {
            self.clamp_min
        } else if v > self.clamp_max {
            self.clamp_max
        } else {
            v
        }
    }

    /// The early-abort test of `updateNode`: true when a known leaf with
    /// value `v` is already at the clamp in the direction of `update`.
    #[inline]
    pub fn saturated(&self, v: f32, update: f32) -> bool {
        (update >= 0.0 && v >= self.clamp_max) || (update <= 0.0 && v <= self.clamp_min)
    }

    /// `toMaxLikelihood` value of a node.
    #[inline]
    pub fn max_likelihood(&self, v: f32) -> f32 {
        if v >= self.occ_threshold {
            self.clamp_max
        } else {
            self.clamp_min
        }
    }

    /// Whether log-odds `v` counts as occupied.
    #[inline]
    pub fn is_occupied(&self, v: f32) -> bool {
        v >= self.occ_threshold
    }
}
