//! Conversion of parsed packets into Cartesian points.

use crate::calibration::{Calibration, LASER_COUNT};
use crate::error::{ConfigError, PacketError};
use crate::packet::{Packet, BLOCKS_PER_PACKET, DISTANCE_UNIT_M};
use crate::timing::{block_offset_us, LASER_FIRING_OFFSET_US};

/// Settings of the point decoder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecoderConfig {
    /// Points closer than this (m) are dropped; the default 0.3 m is the Pandar40P's blind
    /// zone and nebula's `Pandar40::min_range`.
    pub min_range_m: f64,
    /// Points farther than this (m) are dropped; the default 200 m is the sensor's rated range
    /// and nebula's `Pandar40::max_range`.
    pub max_range_m: f64,
}

impl Default for DecoderConfig {
    /// 0.3 m to 200 m, the limits the ground-truth decoder used.
    fn default() -> Self {
        Self {
            min_range_m: 0.3,
            max_range_m: 200.0,
        }
    }
}

impl DecoderConfig {
    /// Checks that `0 ≤ min_range_m ≤ max_range_m` and both are finite.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(self.min_range_m.is_finite() && self.min_range_m >= 0.0) {
            return Err(ConfigError {
                name: "min_range_m",
                reason: format!("must be finite and >= 0, got {}", self.min_range_m),
            });
        }
        if !(self.max_range_m.is_finite() && self.max_range_m >= self.min_range_m) {
            return Err(ConfigError {
                name: "max_range_m",
                reason: format!(
                    "must be finite and >= min_range_m ({}), got {}",
                    self.min_range_m, self.max_range_m
                ),
            });
        }
        Ok(())
    }
}

/// Points as a struct of arrays, one `Vec` per field, all of equal length — the layout NumPy
/// can adopt without copying (one 1-D array per field).
///
/// Frame: the sensor frame of the ground truth and of nebula / Hesai's SDK — `y` along azimuth
/// 0° (the sensor's front, connector at the back), `x` along azimuth 90° (azimuth grows
/// clockwise seen from above, so `x` points to the right), `z` up; metres. This is a right-handed
/// frame. To get ROS REP-103 (x forward, y left) use `(y, −x, z)`; this crate does not do it for
/// you because only the convention above was verified against the ground truth.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointCloud {
    /// x = d·cos(el)·sin(az), metres.
    pub x: Vec<f32>,
    /// y = d·cos(el)·cos(az), metres.
    pub y: Vec<f32>,
    /// z = d·sin(el), metres.
    pub z: Vec<f32>,
    /// Raw reflectivity 0–255 as the sensor reports it.
    pub intensity: Vec<u8>,
    /// Firing time, seconds since the UNIX epoch on the sensor's clock (see
    /// [`crate::Packet::time_ns`] and [`crate::timing`]).
    pub time: Vec<f64>,
    /// Laser index 0..39 (CSV laser id − 1); the index is the firing channel, not sorted by
    /// elevation.
    pub ring: Vec<u16>,
}

impl PointCloud {
    /// An empty cloud.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty cloud with room for `n` points in every array (a dual-return revolution of a
    /// Pandar40P has at most 144,000 points).
    pub fn with_capacity(n: usize) -> Self {
        let mut c = Self::default();
        c.reserve(n);
        c
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Removes all points, keeping the allocations for reuse.
    pub fn clear(&mut self) {
        self.x.clear();
        self.y.clear();
        self.z.clear();
        self.intensity.clear();
        self.time.clear();
        self.ring.clear();
    }

    /// Reserves room for `n` more points in every array.
    pub fn reserve(&mut self, n: usize) {
        self.x.reserve(n);
        self.y.reserve(n);
        self.z.reserve(n);
        self.intensity.reserve(n);
        self.time.reserve(n);
        self.ring.reserve(n);
    }

    /// Appends one point.
    #[inline]
    pub fn push(&mut self, x: f32, y: f32, z: f32, intensity: u8, time: f64, ring: u16) {
        self.x.push(x);
        self.y.push(y);
        self.z.push(z);
        self.intensity.push(intensity);
        self.time.push(time);
        self.ring.push(ring);
    }

    /// Moves all points of `other` to the end of `self`, leaving `other` empty.
    pub fn append(&mut self, other: &mut PointCloud) {
        self.x.append(&mut other.x);
        self.y.append(&mut other.y);
        self.z.append(&mut other.z);
        self.intensity.append(&mut other.intensity);
        self.time.append(&mut other.time);
        self.ring.append(&mut other.ring);
    }

    /// Whether all arrays have the same length (always true unless a caller edited the public
    /// fields by hand).
    pub fn is_consistent(&self) -> bool {
        let n = self.x.len();
        self.y.len() == n
            && self.z.len() == n
            && self.intensity.len() == n
            && self.time.len() == n
            && self.ring.len() == n
    }
}

/// What happened to the returns of the packets decoded.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PointCounts {
    /// Returns turned into points.
    pub kept: u64,
    /// Returns with distance 0 (no echo), dropped.
    pub zero_distance: u64,
    /// Returns outside `[min_range_m, max_range_m]`, dropped.
    pub out_of_range: u64,
    /// Dual-return duplicates (both blocks report the same distance and reflectivity), dropped
    /// once per pair so the echo appears once.
    pub duplicate: u64,
}

impl PointCounts {
    /// Adds `other` to `self`.
    pub fn add(&mut self, other: &PointCounts) {
        self.kept += other.kept;
        self.zero_distance += other.zero_distance;
        self.out_of_range += other.out_of_range;
        self.duplicate += other.duplicate;
    }
}

/// One decoded point, handed from the decoder to a sink.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Point {
    pub laser: usize,
    pub x: f32,
    pub y: f32,
    pub z: f32,
    pub intensity: u8,
    pub time: f64,
}

/// Points of one return group staged in fixed arrays, then appended to a [`PointCloud`] with
/// one bulk copy per field (cheaper than six `Vec::push` per point).
pub(crate) struct Staging {
    len: usize,
    x: [f32; MAX_GROUP_POINTS],
    y: [f32; MAX_GROUP_POINTS],
    z: [f32; MAX_GROUP_POINTS],
    intensity: [u8; MAX_GROUP_POINTS],
    time: [f64; MAX_GROUP_POINTS],
    ring: [u16; MAX_GROUP_POINTS],
}

/// At most 2 returns × 40 lasers per group.
const MAX_GROUP_POINTS: usize = 2 * LASER_COUNT;

impl Staging {
    pub(crate) fn new() -> Self {
        Self {
            len: 0,
            x: [0.0; MAX_GROUP_POINTS],
            y: [0.0; MAX_GROUP_POINTS],
            z: [0.0; MAX_GROUP_POINTS],
            intensity: [0; MAX_GROUP_POINTS],
            time: [0.0; MAX_GROUP_POINTS],
            ring: [0; MAX_GROUP_POINTS],
        }
    }

    #[inline]
    pub(crate) fn push(&mut self, p: Point) {
        let i = self.len;
        if i < MAX_GROUP_POINTS {
            self.x[i] = p.x;
            self.y[i] = p.y;
            self.z[i] = p.z;
            self.intensity[i] = p.intensity;
            self.time[i] = p.time;
            self.ring[i] = p.laser as u16;
            self.len = i + 1;
        }
    }

    /// Appends the staged points to `out` and empties the stage; returns how many.
    pub(crate) fn flush_into(&mut self, out: &mut PointCloud) -> usize {
        let n = self.len;
        out.x.extend_from_slice(&self.x[..n]);
        out.y.extend_from_slice(&self.y[..n]);
        out.z.extend_from_slice(&self.z[..n]);
        out.intensity.extend_from_slice(&self.intensity[..n]);
        out.time.extend_from_slice(&self.time[..n]);
        out.ring.extend_from_slice(&self.ring[..n]);
        self.len = 0;
        n
    }
}

/// Turns parsed packets into points using a [`Calibration`].
///
/// Geometry (the one the ground truth uses, as do nebula and Hesai's SDK): with `d` = distance ×
/// 4 mm, `az` = block azimuth + the laser's azimuth offset and `el` = the laser's elevation,
/// `x = d cos(el) sin(az)`, `y = d cos(el) cos(az)`, `z = d sin(el)` (see [`PointCloud`] for the
/// frame). Computed in f64 with `sin/cos(az)` from the angle-addition formula on the per-block
/// and per-laser values, then stored as f32.
#[derive(Debug, Clone, PartialEq)]
pub struct Decoder {
    calibration: Calibration,
    config: DecoderConfig,
}

impl Decoder {
    /// A decoder for one sensor's calibration; fails if `config` is invalid.
    pub fn new(calibration: Calibration, config: DecoderConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            calibration,
            config,
        })
    }

    /// The calibration in use.
    pub fn calibration(&self) -> &Calibration {
        &self.calibration
    }

    /// The settings in use.
    pub fn config(&self) -> &DecoderConfig {
        &self.config
    }

    /// Appends the points of one packet to `out` and says how many returns were kept or dropped.
    pub fn decode_packet(&self, packet: &Packet, out: &mut PointCloud) -> PointCounts {
        let mut counts = PointCounts::default();
        let n = packet.return_mode.returns();
        let t0 = packet.time_s();
        let mut stage = Staging::new();
        let mut first = 0;
        while first + n <= BLOCKS_PER_PACKET {
            self.decode_group(packet, first, t0, &mut counts, |p| stage.push(p));
            stage.flush_into(out);
            first += n;
        }
        counts
    }

    /// Parses `bytes` with [`Packet::parse`] and decodes it into `out` (unchanged on error).
    pub fn decode_bytes(
        &self,
        bytes: &[u8],
        out: &mut PointCloud,
    ) -> Result<PointCounts, PacketError> {
        let packet = Packet::parse(bytes)?;
        Ok(self.decode_packet(&packet, out))
    }

    /// Decodes the return group (1 block, or a dual-return pair) starting at `first`, handing
    /// each kept point to `sink`.
    // `laser` indexes five per-laser tables and the blocks' arrays: a range loop is clearest.
    #[allow(clippy::needless_range_loop)]
    pub(crate) fn decode_group<F>(
        &self,
        packet: &Packet,
        first: usize,
        packet_time_s: f64,
        counts: &mut PointCounts,
        mut sink: F,
    ) where
        F: FnMut(Point),
    {
        let n = packet.return_mode.returns();
        let Some(group) = packet.blocks.get(first..first + n) else {
            return;
        };
        let Some(head) = group.first() else {
            return;
        };
        let (sa, ca) = (f64::from(head.azimuth) * 0.01).to_radians().sin_cos();
        let cal = &self.calibration;
        let (min_r, max_r) = (self.config.min_range_m, self.config.max_range_m);
        // Firing time of each block of the group (s); the laser offset is added per point.
        let mut block_time = [0.0f64; 2];
        for (r, t) in block_time.iter_mut().enumerate().take(n) {
            *t = packet_time_s + block_offset_us(first + r, packet.return_mode) * 1e-6;
        }
        for laser in 0..LASER_COUNT {
            let laser_dt = LASER_FIRING_OFFSET_US[laser] * 1e-6;
            for (r, block) in group.iter().enumerate() {
                let raw = block.distance[laser];
                if raw == 0 {
                    counts.zero_distance += 1;
                    continue;
                }
                let d = f64::from(raw) * DISTANCE_UNIT_M;
                if d < min_r || d > max_r {
                    counts.out_of_range += 1;
                    continue;
                }
                let refl = block.reflectivity[laser];
                // Of identical returns keep only the last one (nebula keeps the last too).
                if group[r + 1..]
                    .iter()
                    .any(|o| o.distance[laser] == raw && o.reflectivity[laser] == refl)
                {
                    counts.duplicate += 1;
                    continue;
                }
                let [x, y, z] = firing_point(cal, laser, sa, ca, d);
                let time = block_time.get(r).copied().unwrap_or(packet_time_s) + laser_dt;
                counts.kept += 1;
                sink(Point {
                    laser,
                    x,
                    y,
                    z,
                    intensity: refl,
                    time,
                });
            }
        }
    }
}

/// The point of `laser` at distance `d` (m) in a firing whose block azimuth has sine `sa` and
/// cosine `ca`: the decoder's geometry (see [`Decoder`]), shared with
/// [`crate::RangeCodec`] so that points rebuilt from a range image are the decoder's to the bit.
#[inline]
pub(crate) fn firing_point(cal: &Calibration, laser: usize, sa: f64, ca: f64, d: f64) -> [f32; 3] {
    // Rotation by the laser's azimuth offset (angle addition).
    let sin_az = sa * cal.cos_az_off[laser] + ca * cal.sin_az_off[laser];
    let cos_az = ca * cal.cos_az_off[laser] - sa * cal.sin_az_off[laser];
    let xy = d * cal.cos_el[laser];
    [
        (xy * sin_az) as f32,
        (xy * cos_az) as f32,
        (d * cal.sin_el[laser]) as f32,
    ]
}
