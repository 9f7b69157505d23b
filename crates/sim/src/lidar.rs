//! A simulated Hesai Pandar40P: 40 lasers at the calibrated elevations and azimuth offsets,
//! spinning at 10 Hz with a configurable azimuth step, mounted on the robot.
//!
//! # Frames
//!
//! Scan points are returned in the **sensor frame in REP-103 convention**: x forward (the
//! sensor's azimuth 0), y left, z up. Hesai's own frame (that of `octopath-lidar`'s decoder) has
//! y towards azimuth 0 and x towards azimuth 90°, the azimuth growing clockwise seen from above;
//! a point `(x, y, z)` here is `(−y, x, z)` in Hesai's frame and Hesai's `(x_h, y_h, z_h)` is
//! `(y_h, −x_h, z_h)` here. So laser `l` in column `k` points along
//! `(cos e cos a, −cos e sin a, sin e)` with `e` its elevation and `a = k·step + offset_l` its
//! Hesai azimuth ([`Lidar::beam_direction`]).
//!
//! The sensor frame sits on the robot at [`Mount`]: a translation and roll–pitch–yaw (applied
//! as `R = Rz(yaw) Ry(pitch) Rx(roll)`) from the robot's base frame (REP-103 `base_link`, at
//! ground level under the robot's centre). World = robot pose ∘ mount ∘ sensor.
//!
//! # Timing
//!
//! A revolution starting at `t0` lasts `1 / rate_hz`; column `k` of `n` fires at
//! `t0 + k / (n · rate_hz)`, each laser `l` at that time plus its firing offset from
//! `octopath_lidar::timing::LASER_FIRING_OFFSET_US` (point times carry it; the geometry uses the
//! column time). With [`SweepMotion::Sweep`] the sensor pose and the actors are taken at each
//! column's time (motion distortion as a real spinning sensor shows it, points still in the
//! sensor frame *at their own firing time*); with [`SweepMotion::Frozen`] (the default) the
//! whole revolution sees the world and the robot at `t0`, so one pose per scan is exact.
//!
//! # Casting
//!
//! With a level mount (no roll or pitch) the lasers of one column that share an azimuth offset
//! (the Pandar40P has three offsets) point along one horizontal direction, so one grid
//! traversal serves each such group ([`crate::Scene::cast_group`]); a tilted mount casts beam by
//! beam. Either way the intersections are exact and analytic.
//!
//! # Resolution, noise and determinism
//!
//! Ranges are rounded to `range_unit`, by default the Pandar40P's 4 mm ([`RANGE_UNIT_M`]),
//! after the range limits are applied, so a scan is exactly a range image of
//! [`octopath_lidar::RangeCodec::grid`].
//!
//! Range noise is Gaussian (σ = `range_noise`), dropouts are independent with probability
//! `dropout`; both come from a counter-based generator ([`BeamNoise`]): column `k` of a scan
//! reads the SplitMix64 sequence that starts at a key hashed from (scan seed, `k`), its lasers
//! in order (one normal per laser, then one uniform per laser when `dropout > 0`). A column's
//! numbers depend only on (seed, column, laser), never on how columns are split between
//! threads: serial and parallel scans are bit-identical. (A ChaCha8 generator keyed per column
//! did the same at about 3x the cost: its key set-up and block refills were 8 % of a scan.)

use octopath_kinematics::Pose2;
use octopath_lidar::{
    round_half_away, timing::LASER_FIRING_OFFSET_US, Calibration, GridBeams, LASER_COUNT,
    RANGE_UNIT_M,
};
use rand::{Rng, RngCore};
use rand_distr::StandardNormal;
use rayon::prelude::*;

use crate::error::{check_positive, check_range, SimError};
use crate::geometry::Shape;
use crate::scene::Scene;

/// Where the sensor sits on the robot: translation (m) and roll, pitch, yaw (rad) of the sensor
/// frame in the robot's base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mount {
    /// Sensor origin in the base frame (m): forward, left, up.
    pub translation: [f64; 3],
    /// Roll, pitch, yaw (rad), `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub rpy: [f64; 3],
}

impl Default for Mount {
    /// On top of a Scout 2.0: centred, 0.9 m above the ground, level, facing forward.
    fn default() -> Self {
        Self {
            translation: [0.0, 0.0, 0.9],
            rpy: [0.0; 3],
        }
    }
}

impl Mount {
    /// The rotation matrix (row-major) of the sensor frame in the base frame.
    pub fn rotation(&self) -> [[f64; 3]; 3] {
        let (sr, cr) = self.rpy[0].sin_cos();
        let (sp, cp) = self.rpy[1].sin_cos();
        let (sy, cy) = self.rpy[2].sin_cos();
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    }
}

/// Whether the world moves during a revolution (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepMotion {
    /// Robot and actors at the revolution's start time for every beam.
    Frozen,
    /// Robot and actors at each column's firing time.
    Sweep,
}

/// Settings of the simulated LiDAR.
#[derive(Debug, Clone, PartialEq)]
pub struct LidarConfig {
    /// Per-laser elevations and azimuth offsets.
    pub calibration: Calibration,
    /// Revolutions per second (Hz).
    pub rate_hz: f64,
    /// Azimuth step between columns (deg); `360 / step` must be a whole number.
    pub azimuth_step_deg: f64,
    /// Sensor pose on the robot.
    pub mount: Mount,
    /// Standard deviation of the Gaussian range noise (m); 0 switches it off.
    pub range_noise: f64,
    /// Probability that a beam returns nothing.
    pub dropout: f64,
    /// Ranges are rounded to whole multiples of this (m): the Pandar40P's 4 mm
    /// ([`RANGE_UNIT_M`], the default) makes every scan a lossless range image; 0 keeps exact
    /// ranges.
    pub range_unit: f64,
    /// Returns nearer than this are dropped (m).
    pub min_range: f64,
    /// Returns farther than this are dropped (m).
    pub max_range: f64,
    /// Moving or frozen world during a revolution.
    pub motion: SweepMotion,
    /// Cast columns in parallel with rayon (results are identical either way).
    pub parallel: bool,
}

impl LidarConfig {
    /// The Pandar40P's defaults for a calibration: 10 Hz, 0.2° step (1800 × 40 = 72 000 beams),
    /// default mount, 2 cm range noise, no dropouts, 4 mm range unit, 0.3–200 m, frozen world,
    /// parallel.
    pub fn pandar40p(calibration: Calibration) -> Self {
        Self {
            calibration,
            rate_hz: 10.0,
            azimuth_step_deg: 0.2,
            mount: Mount::default(),
            range_noise: 0.02,
            dropout: 0.0,
            range_unit: RANGE_UNIT_M,
            min_range: 0.3,
            max_range: 200.0,
            motion: SweepMotion::Frozen,
            parallel: true,
        }
    }
}

/// One revolution's returns, struct of arrays (one entry per return).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scan {
    /// Revolution start time (s).
    pub t0: f64,
    /// Points in the sensor frame (REP-103: x forward, y left, z up), metres.
    pub points: Vec<[f32; 3]>,
    /// Laser (ring) index 0..39, the calibration's row order.
    pub ring: Vec<u8>,
    /// Column (azimuth step) index.
    pub column: Vec<u16>,
    /// Range of each return in the Pandar40P's 4 mm units ([`RANGE_UNIT_M`]), the cell of a
    /// range image a recording stores; empty unless `range_unit` is that unit and
    /// `max_range` fits 16 bits of it. Handed over so that a writer need not re-derive it.
    pub units: Vec<u16>,
    /// Firing time of each return (s).
    pub time: Vec<f64>,
}

impl Scan {
    /// An empty scan starting at `t0` with room for `capacity` returns.
    fn with_capacity(t0: f64, capacity: usize) -> Self {
        Self {
            t0,
            points: Vec::with_capacity(capacity),
            ring: Vec::with_capacity(capacity),
            column: Vec::with_capacity(capacity),
            units: Vec::with_capacity(capacity),
            time: Vec::with_capacity(capacity),
        }
    }

    /// Number of returns.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are no returns.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

/// Something that gives the robot's ground-truth pose at a time: a fixed [`Pose2`] or a track.
pub trait PoseAt: Sync {
    /// The pose at time `t` (s).
    fn pose_at(&self, t: f64) -> Pose2;
}

impl PoseAt for Pose2 {
    fn pose_at(&self, _t: f64) -> Pose2 {
        *self
    }
}

/// Poses at increasing times, linearly interpolated (clamped at the ends).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PoseTrack {
    /// Times (s), increasing.
    pub times: Vec<f64>,
    /// Poses at those times.
    pub poses: Vec<Pose2>,
}

impl PoseAt for PoseTrack {
    fn pose_at(&self, t: f64) -> Pose2 {
        let n = self.times.len().min(self.poses.len());
        if n == 0 {
            return Pose2::default();
        }
        if t <= self.times[0] {
            return self.poses[0];
        }
        if t >= self.times[n - 1] {
            return self.poses[n - 1];
        }
        let i = self.times[..n]
            .partition_point(|&v| v <= t)
            .saturating_sub(1);
        let (t0, t1) = (self.times[i], self.times[i + 1]);
        let u = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
        let (a, b) = (self.poses[i], self.poses[i + 1]);
        Pose2::new(
            a.x + u * (b.x - a.x),
            a.y + u * (b.y - a.y),
            a.theta + u * (b.theta - a.theta),
        )
    }
}

/// The simulated sensor: validated settings with the beam directions precomputed.
#[derive(Debug, Clone)]
pub struct Lidar {
    config: LidarConfig,
    columns: usize,
    /// Sensor-frame unit directions (compact: they are read for every return).
    beams: GridBeams,
    /// The same directions in the base frame's orientation, column-major `[k * 40 + l]`, for a
    /// tilted mount only (a level one casts by azimuth groups).
    dirs_base: Vec<[f64; 3]>,
    mount_t: [f64; 3],
    /// Lasers sharing an azimuth offset: (offset in deg, lasers, their (cos e, sin e)).
    groups: Vec<LaserGroup>,
}

impl Lidar {
    /// Validates the settings and precomputes the beams.
    pub fn new(config: LidarConfig) -> Result<Self, SimError> {
        check_positive("rate_hz", config.rate_hz)?;
        check_range("rate_hz", config.rate_hz, 0.1, 100.0)?;
        check_range("azimuth_step_deg", config.azimuth_step_deg, 0.01, 10.0)?;
        let columns_f = 360.0 / config.azimuth_step_deg;
        if (columns_f - columns_f.round()).abs() > 1e-6 {
            return Err(SimError::InvalidParameter {
                name: "azimuth_step_deg",
                reason: format!(
                    "360 / step must be a whole number, got {}",
                    config.azimuth_step_deg
                ),
            });
        }
        check_range("range_noise", config.range_noise, 0.0, 10.0)?;
        check_range("dropout", config.dropout, 0.0, 1.0)?;
        check_range("range_unit", config.range_unit, 0.0, 1.0)?;
        check_range("min_range", config.min_range, 0.0, 1e4)?;
        check_positive("max_range", config.max_range)?;
        if config.max_range <= config.min_range {
            return Err(SimError::InvalidParameter {
                name: "max_range",
                reason: format!(
                    "must exceed min_range ({}), got {}",
                    config.min_range, config.max_range
                ),
            });
        }
        let m = config.mount;
        if m.translation
            .iter()
            .chain(m.rpy.iter())
            .any(|v| !v.is_finite())
        {
            return Err(SimError::NonFinite("mount"));
        }
        let columns = columns_f.round() as usize;
        let r = m.rotation();
        let beams = GridBeams::new(&config.calibration, config.azimuth_step_deg, columns);
        let tilted = m.rpy[0] != 0.0 || m.rpy[1] != 0.0;
        let mut dirs_base = Vec::new();
        for k in (0..columns).filter(|_| tilted) {
            let col = beams.column(k);
            for l in 0..LASER_COUNT {
                let d = col.direction(l);
                dirs_base.push([
                    r[0][0] * d[0] + r[0][1] * d[1] + r[0][2] * d[2],
                    r[1][0] * d[0] + r[1][1] * d[1] + r[1][2] * d[2],
                    r[2][0] * d[0] + r[2][1] * d[1] + r[2][2] * d[2],
                ]);
            }
        }
        let lasers = config.calibration.lasers();
        let mut groups: Vec<LaserGroup> = Vec::new();
        for (l, laser) in lasers.iter().enumerate() {
            let (se, ce) = laser.elevation_deg.to_radians().sin_cos();
            match groups.iter_mut().find(|g| g.0 == laser.azimuth_offset_deg) {
                Some(g) => {
                    g.1.push(l);
                    g.2.push((ce, se));
                }
                None => groups.push((laser.azimuth_offset_deg, vec![l], vec![(ce, se)])),
            }
        }
        Ok(Self {
            groups,
            mount_t: m.translation,
            config,
            columns,
            beams,
            dirs_base,
        })
    }

    /// The settings.
    pub fn config(&self) -> &LidarConfig {
        &self.config
    }

    /// Columns per revolution (`360 / azimuth_step_deg`).
    pub fn columns(&self) -> usize {
        self.columns
    }

    /// Beams per revolution (columns × 40).
    pub fn beams(&self) -> usize {
        self.columns * LASER_COUNT
    }

    /// Duration of one revolution (s).
    pub fn period(&self) -> f64 {
        1.0 / self.config.rate_hz
    }

    /// Unit direction of laser `laser` in column `column`, sensor frame (REP-103); `None` out of
    /// range.
    pub fn beam_direction(&self, column: usize, laser: usize) -> Option<[f64; 3]> {
        self.beams.get(column, laser)
    }

    /// The sensor's world position and the rotation base→world for a robot pose (planar).
    fn origin(&self, pose: Pose2) -> ([f64; 3], f64, f64) {
        let (s, c) = pose.theta.sin_cos();
        let t = self.mount_t;
        (
            [
                pose.x + c * t[0] - s * t[1],
                pose.y + s * t[0] + c * t[1],
                t[2],
            ],
            s,
            c,
        )
    }

    /// Scans `scene` for one revolution starting at `t0`, the robot following `trajectory`;
    /// `seed` drives the noise. Deterministic for given inputs, serial or parallel.
    pub fn scan(&self, scene: &Scene, trajectory: &dyn PoseAt, t0: f64, seed: u64) -> Scan {
        let period = self.period();
        let n = self.columns;
        let sweep = self.config.motion == SweepMotion::Sweep;
        // Actors near enough to be seen, with their angular extent from the sensor, so that each
        // column tests only those it can hit. Sweep mode widens by the motion in a revolution.
        let mid = if sweep { t0 + 0.5 * period } else { t0 };
        let pose0 = trajectory.pose_at(mid);
        let origin0 = self.origin(pose0);
        let o0 = origin0.0;
        let slack = if sweep {
            0.5 * period * (scene.max_actor_speed() + 3.0)
        } else {
            0.0
        };
        let mut culled: Vec<(usize, f64, f64)> = Vec::new(); // (actor, centre azimuth, half width)
        for (i, a) in scene.actors.iter().enumerate() {
            let p = a.pose_at(mid);
            let (dx, dy) = (p.x - o0[0], p.y - o0[1]);
            let dist = dx.hypot(dy);
            let rad = a.bounding_radius() + slack;
            if dist - rad > self.config.max_range {
                continue;
            }
            let half = if dist <= rad + 1e-6 {
                std::f64::consts::PI
            } else {
                (rad / dist).asin()
            };
            culled.push((i, dy.atan2(dx), half));
        }
        let frozen_shapes: Vec<Shape> = if sweep {
            Vec::new()
        } else {
            culled
                .iter()
                .map(|&(i, _, _)| scene.actors[i].shape_at(t0))
                .collect()
        };
        let (off_lo, off_hi) = self
            .config
            .calibration
            .lasers()
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), l| {
                (lo.min(l.azimuth_offset_deg), hi.max(l.azimuth_offset_deg))
            });
        let spread = 0.5 * (off_hi - off_lo).to_radians() + 1e-3;
        let mid_off = 0.5 * (off_hi + off_lo);
        // A tilted sensor's beams leave their column's azimuth: no angular culling then.
        let tilted = self.config.mount.rpy[0] != 0.0 || self.config.mount.rpy[1] != 0.0;
        let noisy = self.config.range_noise > 0.0 || self.config.dropout > 0.0;
        let dropout = self.config.dropout > 0.0;
        let unit = self.config.range_unit;
        // Kept ranges are at most `max_range`, so their units fit 16 bits when it does.
        let hand_over =
            unit == RANGE_UNIT_M && round_half_away(self.config.max_range / unit) <= 65535.0;

        let column = |k: usize, out: &mut Scan, actors: &mut Vec<Shape>| {
            let tk = t0 + k as f64 * period / n as f64;
            let pose = if sweep { trajectory.pose_at(tk) } else { pose0 };
            let (o, s, c) = if sweep { self.origin(pose) } else { origin0 };
            // World azimuth of the column's centre beam (REP yaw = −Hesai azimuth).
            let yaw = pose.theta + self.config.mount.rpy[2]
                - (k as f64 * self.config.azimuth_step_deg + mid_off).to_radians();
            // The actors this column can hit, gathered into a buffer reused across columns.
            actors.clear();
            for (j, &(i, az, half)) in culled.iter().enumerate() {
                let diff = octopath_kinematics::integrate::wrap_angle(az - yaw).abs();
                if tilted || diff <= half + spread + 0.02 {
                    actors.push(if sweep {
                        scene.actors[i].shape_at(tk)
                    } else {
                        frozen_shapes[j]
                    });
                }
            }
            let actors: &[Shape] = actors;
            let mut rng = noisy.then(|| BeamNoise::new(seed, k as u64));
            let beams = self.beams.column(k);
            let mut hits = [None; LASER_COUNT];
            if tilted {
                for (l, hit) in hits.iter_mut().enumerate() {
                    let db = self.dirs_base[k * LASER_COUNT + l];
                    let d = [c * db[0] - s * db[1], s * db[0] + c * db[1], db[2]];
                    *hit = scene.cast_ray(o, d, self.config.max_range + 1.0, actors);
                }
            } else {
                // Level sensor: the lasers of one azimuth offset share a horizontal direction.
                let mut group_hits = [None; LASER_COUNT];
                for (offset, lasers, slopes) in &self.groups {
                    let yaw = pose.theta + self.config.mount.rpy[2]
                        - (k as f64 * self.config.azimuth_step_deg + offset).to_radians();
                    let (sy, cy) = yaw.sin_cos();
                    scene.cast_group(
                        o,
                        [cy, sy],
                        slopes,
                        self.config.max_range + 1.0,
                        actors,
                        &mut group_hits[..lasers.len()],
                    );
                    for (j, &l) in lasers.iter().enumerate() {
                        hits[l] = group_hits[j];
                    }
                }
            }
            for (l, firing_offset) in LASER_FIRING_OFFSET_US.iter().enumerate() {
                let hit = hits[l];
                let (noise, dropped) = match rng.as_mut() {
                    Some(r) => {
                        let z: f64 = r.sample(StandardNormal);
                        // No uniform drawn without dropouts (it would always keep the beam).
                        let dropped = dropout && r.random::<f64>() < self.config.dropout;
                        (z * self.config.range_noise, dropped)
                    }
                    None => (0.0, false),
                };
                let Some(t) = hit else { continue };
                let range = t + noise;
                if dropped || range < self.config.min_range || range > self.config.max_range {
                    continue;
                }
                // The sensor's resolution: a whole number of units (4 mm, as a Pandar40P
                // reports it, so that a recording stores the scan as a lossless range image).
                let range = if unit > 0.0 {
                    let u = round_half_away(range / unit);
                    if hand_over {
                        out.units.push(u as u16);
                    }
                    u * unit
                } else {
                    range
                };
                let ds = beams.direction(l);
                out.points.push([
                    (range * ds[0]) as f32,
                    (range * ds[1]) as f32,
                    (range * ds[2]) as f32,
                ]);
                out.ring.push(l as u8);
                out.column.push(k as u16);
                out.time.push(tk + firing_offset * 1e-6);
            }
        };

        let chunk = 50usize;
        if !self.config.parallel {
            // Straight into the scan's arrays.
            let mut scan = Scan::with_capacity(t0, n * LASER_COUNT);
            let mut actors = Vec::with_capacity(culled.len());
            for k in 0..n {
                column(k, &mut scan, &mut actors);
            }
            return scan;
        }
        let chunks: Vec<Scan> = (0..n.div_ceil(chunk))
            .into_par_iter()
            .map(|ci| {
                let mut out = Scan::with_capacity(t0, chunk * LASER_COUNT);
                let mut actors = Vec::with_capacity(culled.len());
                for k in ci * chunk..((ci + 1) * chunk).min(n) {
                    column(k, &mut out, &mut actors);
                }
                out
            })
            .collect();
        let total: usize = chunks.iter().map(Scan::len).sum();
        let mut scan = Scan::with_capacity(t0, total);
        for ch in chunks {
            scan.points.extend_from_slice(&ch.points);
            scan.ring.extend_from_slice(&ch.ring);
            scan.column.extend_from_slice(&ch.column);
            scan.units.extend_from_slice(&ch.units);
            scan.time.extend_from_slice(&ch.time);
        }
        scan
    }
}

/// The noise of one scan column: a SplitMix64 sequence (Steele, Lea and Flood 2014) starting at
/// a key mixed from the scan seed and the column, so that any column's numbers can be made on
/// their own, in any order or thread, for the cost of two mixes (no key schedule).
#[derive(Debug, Clone)]
pub(crate) struct BeamNoise {
    state: u64,
}

/// SplitMix64's increment (the golden ratio in 64 bits).
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's output function: a bijective 64-bit mix.
#[inline]
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl BeamNoise {
    /// The sequence of column `column` of the scan seeded `seed`.
    #[inline]
    pub(crate) fn new(seed: u64, column: u64) -> Self {
        Self {
            state: mix64(seed ^ mix64(column.wrapping_add(1).wrapping_mul(GOLDEN))),
        }
    }
}

impl RngCore for BeamNoise {
    #[inline]
    fn next_u32(&mut self) -> u32 {
        (self.next_u64() >> 32) as u32
    }

    #[inline]
    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GOLDEN);
        mix64(self.state)
    }

    fn fill_bytes(&mut self, dst: &mut [u8]) {
        for chunk in dst.chunks_mut(8) {
            let v = self.next_u64().to_le_bytes();
            chunk.copy_from_slice(&v[..chunk.len()]);
        }
    }
}

/// Lasers sharing one azimuth offset: the offset (deg), their indices, their `(cos e, sin e)`.
type LaserGroup = (f64, Vec<usize>, Vec<(f64, f64)>);

#[cfg(test)]
mod tests {
    use super::*;

    /// The column generators' uniforms and normals have the right moments, neighbouring
    /// columns and seeds are uncorrelated, and a column's numbers do not depend on which other
    /// columns were made before (they are a function of seed and column alone).
    #[test]
    fn beam_noise_is_uniform_normal_and_uncorrelated() {
        let n = 200_000usize;
        let (mut sum, mut sum2, mut prod) = (0.0, 0.0, 0.0);
        let (mut zs, mut zs2, mut z4) = (0.0, 0.0, 0.0);
        for k in 0..n as u64 {
            let mut a = BeamNoise::new(42, k);
            let mut b = BeamNoise::new(42, k + 1);
            let (u, v): (f64, f64) = (a.random(), b.random());
            sum += u;
            sum2 += u * u;
            prod += (u - 0.5) * (v - 0.5);
            let z: f64 = BeamNoise::new(7, k).sample(StandardNormal);
            zs += z;
            zs2 += z * z;
            z4 += z.powi(4);
        }
        let m = n as f64;
        assert!((sum / m - 0.5).abs() < 5.0 * (1.0 / 12.0 / m).sqrt());
        assert!((sum2 / m - 1.0 / 3.0).abs() < 0.003);
        // Correlation of neighbouring columns: σ of the estimate is 1 / sqrt(n).
        assert!((prod / m * 12.0).abs() < 5.0 / m.sqrt());
        assert!((zs / m).abs() < 5.0 / m.sqrt());
        assert!((zs2 / m - 1.0).abs() < 0.02);
        assert!((z4 / m - 3.0).abs() < 0.1, "kurtosis {}", z4 / m);
        // Order independence.
        let first: Vec<u64> = (0..5).map(|_| BeamNoise::new(9, 3).next_u64()).collect();
        let mut late = BeamNoise::new(9, 3);
        let _ = BeamNoise::new(9, 2).next_u64();
        assert_eq!(first[0], late.next_u64());
        assert_ne!(
            BeamNoise::new(9, 3).next_u64(),
            BeamNoise::new(10, 3).next_u64()
        );
    }
}
