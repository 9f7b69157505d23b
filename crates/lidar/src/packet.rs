//! Parsing of one Pandar40 / Pandar40P UDP data packet.
//!
//! Layout (little-endian), from the repository's data README (measured on the capture) and the
//! tail layout of the Pandar40P user manual as implemented by tier4/nebula
//! (`nebula_hesai_decoders/decoders/pandar_40.hpp`, struct `Tail40P`) and by Hesai's own
//! Pandar40P SDK (`HesaiTechnology/Pandar40P_Apollo`, `ParseRawData`):
//!
//! | offset | size | field |
//! |---|---|---|
//! | 0 + 124·b | 2 | start of block, bytes `FF EE` |
//! | 2 + 124·b | 2 | azimuth, 0.01 deg |
//! | 4 + 124·b + 3·l | 2 + 1 | laser `l`: distance (4 mm units), reflectivity |
//! | 1240 | 5 | reserved (status information, not decoded) |
//! | 1245 | 1 | high-temperature shutdown flag |
//! | 1246 | 2 | reserved |
//! | 1248 | 2 | motor speed, RPM |
//! | 1250 | 4 | timestamp: microseconds within the UTC second |
//! | 1254 | 1 | return mode: 0x37 strongest, 0x38 last, 0x39 dual (last + strongest) |
//! | 1255 | 1 | factory information |
//! | 1256 | 6 | UTC date-time: year − 2000, month, day, hour, minute, second |
//! | 1262 | 4 | optional UDP sequence number (1266-byte packets only) |

use crate::calibration::LASER_COUNT;
use crate::error::PacketError;

/// Length of a Pandar40P data packet without the optional sequence number.
pub const PACKET_LEN: usize = 1262;
/// Length of a Pandar40P data packet that carries a trailing u32 UDP sequence number.
pub const PACKET_LEN_WITH_SEQUENCE: usize = 1266;
/// Blocks (firings of all 40 lasers) per packet.
pub const BLOCKS_PER_PACKET: usize = 10;
/// Metres per distance unit in a Pandar40P packet (4 mm).
pub const DISTANCE_UNIT_M: f64 = 0.004;

const BLOCK_LEN: usize = 4 + 3 * LASER_COUNT;
const TAIL: usize = BLOCKS_PER_PACKET * BLOCK_LEN;

/// Return mode of the sensor, from the tail byte at offset 14.
///
/// In [`ReturnMode::Dual`] the 10 blocks are 5 pairs with one azimuth each; per the Pandar40P
/// manual and nebula's `get_return_type`, the first block of a pair holds the last return and
/// the second the strongest (or the second strongest when the last is also the strongest).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ReturnMode {
    /// `0x37`: one return per firing, the strongest.
    Strongest,
    /// `0x38`: one return per firing, the last.
    Last,
    /// `0x39`: two returns per firing (last and strongest) in paired blocks.
    Dual,
}

impl ReturnMode {
    /// Maps the tail byte to a mode; `None` for bytes the Pandar40P does not define.
    pub fn from_byte(byte: u8) -> Option<Self> {
        match byte {
            0x37 => Some(Self::Strongest),
            0x38 => Some(Self::Last),
            0x39 => Some(Self::Dual),
            _ => None,
        }
    }

    /// The tail byte of this mode.
    pub fn to_byte(self) -> u8 {
        match self {
            Self::Strongest => 0x37,
            Self::Last => 0x38,
            Self::Dual => 0x39,
        }
    }

    /// Returns per firing: 1, or 2 in dual mode (the number of blocks sharing one azimuth).
    pub fn returns(self) -> usize {
        match self {
            Self::Dual => 2,
            _ => 1,
        }
    }
}

/// One block: a simultaneous firing of all 40 lasers at one azimuth.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Block {
    /// Azimuth of the block in 0.01 deg, `0..36000`.
    pub azimuth: u16,
    /// Raw distance per laser in units of [`DISTANCE_UNIT_M`] (4 mm); 0 means no return.
    pub distance: [u16; LASER_COUNT],
    /// Reflectivity per laser, 0–255.
    pub reflectivity: [u8; LASER_COUNT],
}

/// The UTC date-time of the packet tail (whole seconds).
///
/// Without GPS/PTP synchronisation the sensor counts from a factory date (the repository's
/// capture says 2017-09-06 although it was recorded in 2023), so treat it as sensor time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct DateTime {
    /// Full year: 2000 + the tail byte (Pandar40P manual; nebula `DateTime<2000>`).
    pub year: u16,
    /// Month 1–12.
    pub month: u8,
    /// Day of month 1–31.
    pub day: u8,
    /// Hour 0–23.
    pub hour: u8,
    /// Minute 0–59.
    pub minute: u8,
    /// Second 0–60 (60 is a leap second and counts like `timegm` does, as the next minute).
    pub second: u8,
}

impl DateTime {
    /// Whether the fields form a real calendar date and time of day.
    pub fn is_valid(&self) -> bool {
        (1..=12).contains(&self.month)
            && self.day >= 1
            && self.day <= days_in_month(self.year, self.month)
            && self.hour < 24
            && self.minute < 60
            && self.second <= 60
    }

    /// Seconds since 1970-01-01T00:00:00 UTC (POSIX time, no leap seconds), like C `timegm`.
    /// Total for any field values (it does not check validity).
    pub fn unix_seconds(&self) -> i64 {
        let days = days_from_civil(
            i64::from(self.year),
            i64::from(self.month),
            i64::from(self.day),
        );
        days * 86_400
            + i64::from(self.hour) * 3600
            + i64::from(self.minute) * 60
            + i64::from(self.second)
    }
}

fn is_leap(year: u16) -> bool {
    (year.is_multiple_of(4) && !year.is_multiple_of(100)) || year.is_multiple_of(400)
}

fn days_in_month(year: u16, month: u8) -> u8 {
    match month {
        1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
        4 | 6 | 9 | 11 => 30,
        2 if is_leap(year) => 29,
        2 => 28,
        _ => 0,
    }
}

/// Days from 1970-01-01 to the given proleptic Gregorian date (H. Hinnant's `days_from_civil`
/// algorithm, public domain description at <https://howardhinnant.github.io/date_algorithms.html>).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// A parsed Pandar40P data packet: 10 blocks and the tail.
///
/// Construct it with [`Packet::parse`]; the fields are public so tests and tools can build
/// synthetic packets, and every method stays total on any field values.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Packet {
    /// The 10 blocks in packet order.
    pub blocks: [Block; BLOCKS_PER_PACKET],
    /// High-temperature shutdown flag (tail byte 5): `true` when the sensor reports it will shut
    /// down for heat (byte `0x01`).
    pub high_temperature_shutdown: bool,
    /// Motor speed in revolutions per minute (600 at 10 Hz).
    pub motor_speed_rpm: u16,
    /// Microseconds within the UTC second of [`Packet::date_time`], `0..1_000_000`.
    pub timestamp_us: u32,
    /// Strongest, last or dual return.
    pub return_mode: ReturnMode,
    /// Factory information byte (vendor-defined).
    pub factory_info: u8,
    /// UTC date-time, whole seconds.
    pub date_time: DateTime,
    /// UDP sequence number, present only in 1266-byte packets.
    pub sequence: Option<u32>,
}

fn u16_le(b: &[u8; PACKET_LEN], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

fn u32_le(b: &[u8; PACKET_LEN], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

impl Packet {
    /// Parses and validates a UDP payload.
    ///
    /// Rejected, with the first reason found: any length other than 1262 or 1266 bytes; a block
    /// not starting with `FF EE`; an azimuth ≥ 36000; an unknown return-mode byte; in dual mode
    /// two paired blocks with different azimuths; an impossible UTC date-time; a microsecond
    /// timestamp ≥ 1,000,000. Never panics, for any input.
    pub fn parse(bytes: &[u8]) -> Result<Self, PacketError> {
        let sequence = match bytes.len() {
            PACKET_LEN => None,
            PACKET_LEN_WITH_SEQUENCE => Some(u32::from_le_bytes([
                bytes[PACKET_LEN],
                bytes[PACKET_LEN + 1],
                bytes[PACKET_LEN + 2],
                bytes[PACKET_LEN + 3],
            ])),
            len => return Err(PacketError::Length { len }),
        };
        let b: &[u8; PACKET_LEN] = bytes
            .get(..PACKET_LEN)
            .and_then(|s| s.try_into().ok())
            .ok_or(PacketError::Length { len: bytes.len() })?;

        let mut blocks = [Block {
            azimuth: 0,
            distance: [0; LASER_COUNT],
            reflectivity: [0; LASER_COUNT],
        }; BLOCKS_PER_PACKET];
        for (i, block) in blocks.iter_mut().enumerate() {
            let base = i * BLOCK_LEN;
            if b[base] != 0xFF || b[base + 1] != 0xEE {
                return Err(PacketError::BlockMarker {
                    block: i,
                    found: [b[base], b[base + 1]],
                });
            }
            let azimuth = u16_le(b, base + 2);
            if azimuth >= 36_000 {
                return Err(PacketError::Azimuth {
                    block: i,
                    value: azimuth,
                });
            }
            block.azimuth = azimuth;
            for l in 0..LASER_COUNT {
                let at = base + 4 + 3 * l;
                block.distance[l] = u16_le(b, at);
                block.reflectivity[l] = b[at + 2];
            }
        }

        let rm = b[TAIL + 14];
        let return_mode = ReturnMode::from_byte(rm).ok_or(PacketError::ReturnMode { value: rm })?;
        if return_mode == ReturnMode::Dual {
            for pair in 0..BLOCKS_PER_PACKET / 2 {
                let (first, second) = (blocks[2 * pair].azimuth, blocks[2 * pair + 1].azimuth);
                if first != second {
                    return Err(PacketError::DualPairAzimuth {
                        block: 2 * pair,
                        first,
                        second,
                    });
                }
            }
        }
        let date_time = DateTime {
            year: 2000 + u16::from(b[TAIL + 16]),
            month: b[TAIL + 17],
            day: b[TAIL + 18],
            hour: b[TAIL + 19],
            minute: b[TAIL + 20],
            second: b[TAIL + 21],
        };
        if !date_time.is_valid() {
            let DateTime {
                year,
                month,
                day,
                hour,
                minute,
                second,
            } = date_time;
            return Err(PacketError::DateTime {
                year,
                month,
                day,
                hour,
                minute,
                second,
            });
        }
        let timestamp_us = u32_le(b, TAIL + 10);
        if timestamp_us >= 1_000_000 {
            return Err(PacketError::Timestamp {
                value: timestamp_us,
            });
        }
        Ok(Self {
            blocks,
            high_temperature_shutdown: b[TAIL + 5] == 0x01,
            motor_speed_rpm: u16_le(b, TAIL + 8),
            timestamp_us,
            return_mode,
            factory_info: b[TAIL + 15],
            date_time,
            sequence,
        })
    }

    /// Absolute packet time in nanoseconds since the UNIX epoch (sensor clock):
    /// `timegm(date_time) · 10⁹ + timestamp_us · 10³`, the definition of nebula's
    /// `hesai_packet::get_timestamp_ns` and of Hesai's SDK (`mktime(utc) + usec / 10⁶`, in UTC).
    /// Per the manual and nebula's block offsets, it is the time just after the packet's last
    /// firing: every point is earlier by its block and laser offsets (see [`crate::timing`]).
    pub fn time_ns(&self) -> i64 {
        self.date_time
            .unix_seconds()
            .saturating_mul(1_000_000_000)
            .saturating_add(i64::from(self.timestamp_us) * 1_000)
    }

    /// [`Packet::time_ns`] in seconds (f64: about 0.2 µs resolution at present-day epochs).
    pub fn time_s(&self) -> f64 {
        self.date_time.unix_seconds() as f64 + f64::from(self.timestamp_us) * 1e-6
    }
}
