use thiserror::Error;

/// Why a calibration CSV was rejected: every variant names the line (1-based, as an editor shows
/// it) so a user can fix the file.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CalibrationError {
    /// The text holds no data rows at all.
    #[error("calibration has no data rows")]
    Empty,
    /// A row does not have the three fields `laser id, elevation, azimuth`.
    #[error("line {line}: expected 3 comma-separated fields (laser id, elevation, azimuth), found {found}")]
    FieldCount {
        /// 1-based line number.
        line: usize,
        /// Number of fields found.
        found: usize,
    },
    /// A field is not a number (or the laser id not an integer).
    #[error("line {line}: field `{field}` is not a valid number: {text:?}")]
    BadNumber {
        /// 1-based line number.
        line: usize,
        /// Which field: `laser id`, `elevation` or `azimuth`.
        field: &'static str,
        /// The offending text.
        text: String,
    },
    /// An angle is NaN, infinite, or out of its physical range.
    #[error("line {line}: {field} {value} deg is out of range ({reason})")]
    AngleOutOfRange {
        /// 1-based line number.
        line: usize,
        /// `elevation` or `azimuth`.
        field: &'static str,
        /// The value as parsed.
        value: f64,
        /// The accepted range.
        reason: &'static str,
    },
    /// A laser id outside `1..=40`.
    #[error("line {line}: laser id {id} is outside 1..={max}")]
    LaserIdOutOfRange {
        /// 1-based line number.
        line: usize,
        /// The id as written.
        id: i64,
        /// The largest valid id (the laser count).
        max: usize,
    },
    /// The same laser id appears twice.
    #[error("line {line}: laser id {id} appears a second time")]
    DuplicateLaser {
        /// 1-based line number of the second occurrence.
        line: usize,
        /// The repeated id.
        id: usize,
    },
    /// Fewer than 40 lasers were given.
    #[error(
        "calibration has {found} lasers, expected {expected} (first missing id: {first_missing})"
    )]
    MissingLasers {
        /// Number of distinct lasers found.
        found: usize,
        /// Number required.
        expected: usize,
        /// The lowest id that is absent.
        first_missing: usize,
    },
    /// Slices handed to [`crate::Calibration::from_angles`] do not have 40 entries.
    #[error("`{name}` has {len} entries, expected {expected}")]
    Length {
        /// Argument name.
        name: &'static str,
        /// Its length.
        len: usize,
        /// Required length.
        expected: usize,
    },
}

/// Why a UDP payload was rejected as a Pandar40P data packet. Each variant is one reason counted
/// separately by [`crate::DecodeStats`], so a user can tell a wrong port (length) from corruption
/// (block marker) from an unsupported sensor mode (return mode).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum PacketError {
    /// The payload is neither 1262 bytes nor 1266 bytes (with UDP sequence number).
    #[error("payload is {len} bytes; a Pandar40P data packet is 1262 bytes, or 1266 with a trailing UDP sequence number")]
    Length {
        /// The payload length.
        len: usize,
    },
    /// A block does not start with the start-of-block marker `0xFFEE` (bytes `FF EE`).
    #[error("block {block} starts with bytes {found:02X?}, expected [FF, EE]")]
    BlockMarker {
        /// 0-based block index.
        block: usize,
        /// The two bytes found.
        found: [u8; 2],
    },
    /// A block azimuth is 360.00 deg or more.
    #[error("block {block} azimuth {value} (0.01 deg) is not below 36000")]
    Azimuth {
        /// 0-based block index.
        block: usize,
        /// The raw azimuth.
        value: u16,
    },
    /// The return-mode byte is none of 0x37 (strongest), 0x38 (last), 0x39 (dual).
    #[error("return mode byte 0x{value:02X} is not 0x37 (strongest), 0x38 (last) or 0x39 (dual)")]
    ReturnMode {
        /// The byte found.
        value: u8,
    },
    /// In dual-return mode the two blocks of a pair must share one azimuth.
    #[error("dual return: blocks {block} and {} have azimuths {first} and {second}", block + 1)]
    DualPairAzimuth {
        /// 0-based index of the first block of the pair.
        block: usize,
        /// Its azimuth (0.01 deg).
        first: u16,
        /// The second block's azimuth (0.01 deg).
        second: u16,
    },
    /// The tail's UTC date-time is not a valid calendar time.
    #[error(
        "invalid UTC date-time {year:04}-{month:02}-{day:02} {hour:02}:{minute:02}:{second:02}"
    )]
    DateTime {
        /// Full year (2000 + byte).
        year: u16,
        /// Month byte.
        month: u8,
        /// Day byte.
        day: u8,
        /// Hour byte.
        hour: u8,
        /// Minute byte.
        minute: u8,
        /// Second byte.
        second: u8,
    },
    /// The microsecond timestamp is 1,000,000 or more (it is the fraction of the UTC second).
    #[error(
        "timestamp {value} us is not below 1000000 (it is the microsecond part of the UTC second)"
    )]
    Timestamp {
        /// The raw value.
        value: u32,
    },
}

/// A decoder or assembler setting out of range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("invalid setting `{name}`: {reason}")]
pub struct ConfigError {
    /// The setting's name.
    pub name: &'static str,
    /// Why it was rejected.
    pub reason: String,
}

/// Why a range image or its codec was rejected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RangeImageError {
    /// The image's arrays do not fit its column count or the codec's model.
    #[error("malformed range image: {0}")]
    Shape(&'static str),
    /// A grid step outside `[0.01, 10]` degrees or not dividing 360.
    #[error("azimuth step must be in [0.01, 10] deg and divide 360, got {0}")]
    Step(f64),
    /// An image with another number of returns than its frame promises.
    #[error("the range image holds {found} points, not {expected}")]
    Count {
        /// Returns in the image.
        found: usize,
        /// Returns expected.
        expected: usize,
    },
    /// A stored chunk that fails its checks (checksum, codec, size).
    #[error("{0}")]
    Chunk(String),
}
