//! Assembly of packets into whole revolutions (scans), and decoding statistics.

use std::collections::VecDeque;

use crate::calibration::LASER_COUNT;
use crate::decode::{Decoder, PointCloud, PointCounts, Staging};
use crate::error::{ConfigError, PacketError};
use crate::packet::{Packet, BLOCKS_PER_PACKET};

/// Settings of the [`ScanAssembler`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssemblerConfig {
    /// Spatial azimuth (deg) at which one revolution ends and the next begins; any finite value,
    /// taken modulo 360. Default 0 (nebula's default `cut_angle`).
    pub cut_azimuth_deg: f64,
    /// Whether revolutions that are known to be incomplete (the first one after start or
    /// [`ScanAssembler::reset`], those cut short by a jump of more than a turn, and those
    /// flushed by [`ScanAssembler::finish`]) are handed out, with `complete == false`.
    /// Default `false`: they are dropped (and counted).
    pub emit_partial: bool,
    /// A step between consecutive firings larger than this (deg) counts as an azimuth gap (lost
    /// packets). Default 1°: at 10 Hz a firing step is 0.2°, at 20 Hz 0.4°.
    pub gap_threshold_deg: f64,
}

impl Default for AssemblerConfig {
    /// Cut at 0°, drop partial revolutions, gaps above 1°.
    fn default() -> Self {
        Self {
            cut_azimuth_deg: 0.0,
            emit_partial: false,
            gap_threshold_deg: 1.0,
        }
    }
}

impl AssemblerConfig {
    /// Checks that the cut azimuth is finite and the gap threshold finite and in `(0, 180)`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !self.cut_azimuth_deg.is_finite() {
            return Err(ConfigError {
                name: "cut_azimuth_deg",
                reason: format!("must be finite, got {}", self.cut_azimuth_deg),
            });
        }
        if !(self.gap_threshold_deg.is_finite()
            && self.gap_threshold_deg > 0.0
            && self.gap_threshold_deg < 180.0)
        {
            return Err(ConfigError {
                name: "gap_threshold_deg",
                reason: format!("must be in (0, 180), got {}", self.gap_threshold_deg),
            });
        }
        Ok(())
    }
}

/// One revolution of points.
///
/// Cut per point, not per packet: a point belongs to the revolution in which its *spatial*
/// azimuth (block azimuth + laser offset) passes the cut angle — as nebula's `ScanCutter` does,
/// and as the ground truth was produced. So every laser's points cover exactly
/// `[cut, cut + 360)` once, although the lasers' ±5° azimuth offsets make packets near the cut
/// contribute to two revolutions.
#[derive(Debug, Clone, PartialEq)]
pub struct Revolution {
    /// The points, in firing order.
    pub points: PointCloud,
    /// Turn number since the assembler started (increments by one per revolution; jumps over
    /// turns that had no packets).
    pub index: i64,
    /// `true` when the revolution began at the cut crossing of the previous one and ended at its
    /// own crossing; `false` for the first one after a (re)start, one cut short by a jump of a
    /// whole turn, or one flushed by [`ScanAssembler::finish`].
    pub complete: bool,
    /// Packets that contributed at least one point.
    pub packets: u32,
    /// Azimuth steps larger than [`AssemblerConfig::gap_threshold_deg`] within the revolution
    /// (lost packets); 0 for an unbroken revolution.
    pub azimuth_gaps: u32,
}

/// Counts of everything the assembler saw: packets accepted and rejected per reason, returns
/// kept and dropped, revolutions handed out. All counts only grow until
/// [`ScanAssembler::reset_stats`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DecodeStats {
    /// Packets parsed and decoded.
    pub packets_accepted: u64,
    /// Rejected: neither 1262 nor 1266 bytes ([`PacketError::Length`]).
    pub rejected_length: u64,
    /// Rejected: a block without the `FF EE` marker ([`PacketError::BlockMarker`]).
    pub rejected_block_marker: u64,
    /// Rejected: a block azimuth ≥ 360° ([`PacketError::Azimuth`]).
    pub rejected_azimuth: u64,
    /// Rejected: unknown return-mode byte ([`PacketError::ReturnMode`]).
    pub rejected_return_mode: u64,
    /// Rejected: dual-return pair with two azimuths ([`PacketError::DualPairAzimuth`]).
    pub rejected_dual_pair_azimuth: u64,
    /// Rejected: impossible UTC date-time ([`PacketError::DateTime`]).
    pub rejected_date_time: u64,
    /// Rejected: microsecond timestamp ≥ 10⁶ ([`PacketError::Timestamp`]).
    pub rejected_timestamp: u64,
    /// Returns kept and dropped by the decoder.
    pub points: PointCounts,
    /// Points that fell into a revolution already handed out (packets arriving out of order),
    /// dropped.
    pub points_late: u64,
    /// Complete revolutions handed out.
    pub revolutions_complete: u64,
    /// Partial revolutions handed out (only with [`AssemblerConfig::emit_partial`]).
    pub revolutions_partial_emitted: u64,
    /// Partial revolutions dropped (without [`AssemblerConfig::emit_partial`]).
    pub revolutions_partial_dropped: u64,
    /// Azimuth steps larger than the gap threshold (lost packets).
    pub azimuth_gaps: u64,
}

impl DecodeStats {
    /// Counts one rejected packet under its reason.
    pub fn record_rejection(&mut self, err: &PacketError) {
        let slot = match err {
            PacketError::Length { .. } => &mut self.rejected_length,
            PacketError::BlockMarker { .. } => &mut self.rejected_block_marker,
            PacketError::Azimuth { .. } => &mut self.rejected_azimuth,
            PacketError::ReturnMode { .. } => &mut self.rejected_return_mode,
            PacketError::DualPairAzimuth { .. } => &mut self.rejected_dual_pair_azimuth,
            PacketError::DateTime { .. } => &mut self.rejected_date_time,
            PacketError::Timestamp { .. } => &mut self.rejected_timestamp,
        };
        *slot += 1;
    }

    /// Total packets rejected, all reasons.
    pub fn packets_rejected(&self) -> u64 {
        self.rejected_length
            + self.rejected_block_marker
            + self.rejected_azimuth
            + self.rejected_return_mode
            + self.rejected_dual_pair_azimuth
            + self.rejected_date_time
            + self.rejected_timestamp
    }
}

/// A revolution being filled.
#[derive(Debug)]
struct Pending {
    points: PointCloud,
    index: i64,
    packets: u32,
    gaps: u32,
    started_at_cut: bool,
    last_serial: u64,
}

impl Pending {
    fn new(index: i64, started_at_cut: bool, capacity: usize) -> Self {
        Self {
            points: PointCloud::with_capacity(capacity),
            index,
            packets: 0,
            gaps: 0,
            started_at_cut,
            last_serial: 0,
        }
    }

    /// Appends the staged points, counting the packet once.
    fn take(&mut self, serial: u64, stage: &mut Staging) {
        if stage.flush_into(&mut self.points) > 0 && self.last_serial != serial {
            self.last_serial = serial;
            self.packets += 1;
        }
    }
}

/// Feeds packets in arrival order and hands out whole revolutions cut at a configurable azimuth.
///
/// Usage: [`ScanAssembler::push_bytes`] each UDP payload (rejections are counted in
/// [`ScanAssembler::stats`] and returned), then drain [`ScanAssembler::pop_revolution`]; at end
/// of stream [`ScanAssembler::finish`] flushes what is left.
///
/// The block azimuth is unwrapped (each step is taken as the shortest turn, so the 359.9° → 0.1°
/// wrap-around counts as +0.2°), and each point goes to revolution
/// `floor((unwrapped block azimuth + laser offset − cut) / 360°)`. A revolution is complete when
/// every laser has passed the cut, i.e. when the laser with the smallest offset has.
#[derive(Debug)]
pub struct ScanAssembler {
    decoder: Decoder,
    config: AssemblerConfig,
    cut_deg: f64,
    stats: DecodeStats,
    cur: Option<(Pending, Pending)>,
    last_azimuth: Option<i64>,
    ready: VecDeque<Revolution>,
    serial: u64,
    capacity_hint: usize,
}

impl ScanAssembler {
    /// An assembler decoding with `decoder`; fails if `config` is invalid.
    pub fn new(decoder: Decoder, config: AssemblerConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            decoder,
            config,
            cut_deg: config.cut_azimuth_deg.rem_euclid(360.0),
            stats: DecodeStats::default(),
            cur: None,
            last_azimuth: None,
            ready: VecDeque::new(),
            serial: 0,
            capacity_hint: 0,
        })
    }

    /// The decoder in use.
    pub fn decoder(&self) -> &Decoder {
        &self.decoder
    }

    /// The settings in use.
    pub fn config(&self) -> &AssemblerConfig {
        &self.config
    }

    /// Counts so far.
    pub fn stats(&self) -> &DecodeStats {
        &self.stats
    }

    /// Zeroes the counts.
    pub fn reset_stats(&mut self) {
        self.stats = DecodeStats::default();
    }

    /// Parses and feeds one UDP payload. On rejection the reason is counted and returned and the
    /// assembler's state is unchanged. Returns the number of revolutions ready to pop.
    pub fn push_bytes(&mut self, bytes: &[u8]) -> Result<usize, PacketError> {
        match Packet::parse(bytes) {
            Ok(p) => Ok(self.push_packet(&p)),
            Err(e) => {
                self.stats.record_rejection(&e);
                Err(e)
            }
        }
    }

    /// Feeds one parsed packet. Returns the number of revolutions ready to pop.
    pub fn push_packet(&mut self, packet: &Packet) -> usize {
        self.stats.packets_accepted += 1;
        self.serial += 1;
        let serial = self.serial;
        let n = packet.return_mode.returns();
        let t0 = packet.time_s();
        let cal = self.decoder.calibration();
        let (min_off, max_off) = (cal.min_az_off_deg, cal.max_az_off_deg);
        let mut offsets = [0.0f64; LASER_COUNT];
        for (o, l) in offsets.iter_mut().zip(cal.lasers()) {
            *o = l.azimuth_offset_deg;
        }
        let gap = (self.config.gap_threshold_deg * 100.0).round() as i64;
        let (mut stage_cur, mut stage_next) = (Staging::new(), Staging::new());
        let mut first = 0;
        while first + n <= BLOCKS_PER_PACKET {
            let raw = i64::from(packet.blocks[first].azimuth);
            let unwrapped = match self.last_azimuth {
                None => raw,
                Some(last) => {
                    let base = last - last.rem_euclid(36_000) + raw;
                    let best = [base - 36_000, base, base + 36_000]
                        .into_iter()
                        .min_by_key(|c| (c - last).abs())
                        .unwrap_or(base);
                    if best - last > gap {
                        self.stats.azimuth_gaps += 1;
                        if let Some((cur, _)) = self.cur.as_mut() {
                            cur.gaps += 1;
                        }
                    }
                    best
                }
            };
            self.last_azimuth = Some(unwrapped);
            let az_deg = unwrapped as f64 * 0.01 - self.cut_deg;
            let turn = |off: f64| ((az_deg + off) / 360.0).floor() as i64;
            self.advance_to(turn(min_off), turn(max_off));
            let mut counts = PointCounts::default();
            let mut late = 0u64;
            if let Some((cur, next)) = self.cur.as_mut() {
                let mut target = [0u8; LASER_COUNT]; // 0 late, 1 cur, 2 next
                for (t, &off) in target.iter_mut().zip(&offsets) {
                    let r = turn(off);
                    *t = if r == cur.index {
                        1
                    } else if r == next.index {
                        2
                    } else {
                        0
                    };
                }
                self.decoder
                    .decode_group(packet, first, t0, &mut counts, |p| match target[p.laser] {
                        1 => stage_cur.push(p),
                        2 => stage_next.push(p),
                        _ => late += 1,
                    });
                cur.take(serial, &mut stage_cur);
                next.take(serial, &mut stage_next);
            }
            counts.kept -= late;
            self.stats.points.add(&counts);
            self.stats.points_late += late;
            first += n;
        }
        self.ready.len()
    }

    /// Makes `index` (the revolution of the laser with the smallest azimuth offset) the current
    /// revolution, handing out (or dropping) those it closes. `max_index` is the revolution of
    /// the laser with the largest offset: a new revolution counts as begun at its cut only if no
    /// laser is in it yet.
    fn advance_to(&mut self, index: i64, max_index: i64) {
        let hint = self.capacity_hint;
        let fresh = |i: i64| Pending::new(i, max_index < i, hint);
        match self.cur.take() {
            None => self.cur = Some((Pending::new(index, false, hint), fresh(index + 1))),
            Some((cur, next)) if index <= cur.index => self.cur = Some((cur, next)),
            Some((cur, next)) if index == cur.index + 1 => {
                let complete = cur.started_at_cut;
                self.emit(cur, complete);
                self.cur = Some((next, fresh(index + 1)));
            }
            Some((cur, next)) => {
                self.emit(cur, false);
                self.emit(next, false);
                self.cur = Some((Pending::new(index, false, hint), fresh(index + 1)));
            }
        }
    }

    fn emit(&mut self, p: Pending, complete: bool) {
        if p.points.is_empty() && !complete {
            return;
        }
        if complete {
            self.capacity_hint = self.capacity_hint.max(p.points.len());
            self.stats.revolutions_complete += 1;
        } else if self.config.emit_partial {
            self.stats.revolutions_partial_emitted += 1;
        } else {
            self.stats.revolutions_partial_dropped += 1;
            return;
        }
        self.ready.push_back(Revolution {
            points: p.points,
            index: p.index,
            complete,
            packets: p.packets,
            azimuth_gaps: p.gaps,
        });
    }

    /// The oldest revolution not yet taken, if any.
    pub fn pop_revolution(&mut self) -> Option<Revolution> {
        self.ready.pop_front()
    }

    /// Number of revolutions ready to pop.
    pub fn ready(&self) -> usize {
        self.ready.len()
    }

    /// End of stream: the revolutions still being filled are closed as partial (handed out
    /// only with [`AssemblerConfig::emit_partial`]) and the assembler starts afresh on the next
    /// packet. Returns the number of revolutions ready to pop.
    pub fn finish(&mut self) -> usize {
        if let Some((cur, next)) = self.cur.take() {
            self.emit(cur, false);
            self.emit(next, false);
        }
        self.last_azimuth = None;
        self.ready.len()
    }

    /// Forgets the revolutions being filled and those not yet popped (counts are kept), e.g.
    /// after seeking in a recording.
    pub fn reset(&mut self) {
        self.cur = None;
        self.last_azimuth = None;
        self.ready.clear();
    }
}
