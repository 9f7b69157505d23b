//! Decoder for Hesai Pandar40 / Pandar40P LiDAR UDP data packets (the 40-channel sensor of the
//! OctoPath paper), in pure Rust with no Python in it; `octopath-pyo3-bindings` wraps it.
//!
//! * [`Calibration`] — the per-laser elevation and azimuth offset, parsed from the vendor CSV.
//! * [`Packet`] — one 1262-byte (or 1266-byte, with UDP sequence number) packet, validated:
//!   10 blocks of 40 returns and the tail (return mode, motor speed, UTC time).
//! * [`Decoder`] — turns packets into points ([`PointCloud`], struct of arrays: x, y, z,
//!   intensity, time, ring) with range limits and dual-return de-duplication.
//! * [`ScanAssembler`] — feeds packets in order and hands out whole [`Revolution`]s cut at an
//!   azimuth, with [`DecodeStats`] counting every packet accepted or rejected and why.
//! * [`Receiver`] — a live stream: a UDP socket read on a thread of its own, revolutions
//!   queued with host receive stamps, lost / late / malformed datagrams counted.
//! * [`RangeCodec`] — revolutions as range images (rings × columns of 4 mm ranges), lossless:
//!   points rebuilt from one are the decoder's or the simulator's to the bit.
//! * [`GridBeams`] — a grid of beam directions (the simulator's, a grid range image's), kept
//!   compact: per-laser elevations times per-column azimuths, the same bits as
//!   [`grid_direction`].
//! * [`timing`] — per-point firing times from the Pandar40P manual's tables.
//!
//! Geometry and frame follow the independent decoder whose output is this crate's ground truth
//! (tier4/nebula; see [`Decoder`] and [`PointCloud`]). Nothing here panics on packet bytes:
//! every rejection is a [`PacketError`] naming the reason.
//!
//! ```no_run
//! use octopath_lidar::{AssemblerConfig, Calibration, Decoder, DecoderConfig, ScanAssembler};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let cal = Calibration::from_csv(&std::fs::read_to_string("Pandar40P.csv")?)?;
//! let decoder = Decoder::new(cal, DecoderConfig::default())?;
//! let mut asm = ScanAssembler::new(decoder, AssemblerConfig::default())?;
//! # let payloads: Vec<Vec<u8>> = Vec::new();
//! for payload in &payloads {
//!     let _ = asm.push_bytes(payload); // rejections are counted in asm.stats()
//!     while let Some(rev) = asm.pop_revolution() {
//!         println!("revolution {}: {} points", rev.index, rev.points.len());
//!     }
//! }
//! # Ok(())
//! # }
//! ```

#![deny(missing_docs)]

mod beams;
mod calibration;
pub mod chunk;
mod decode;
mod error;
mod packet;
mod range_image;
mod receiver;
mod scan;
pub mod timing;

pub use beams::{ColumnBeams, GridBeams};
pub use calibration::{Calibration, LaserAngles, LASER_COUNT};
pub use decode::{Decoder, DecoderConfig, PointCloud, PointCounts};
pub use error::{CalibrationError, ConfigError, PacketError, RangeImageError};
pub use packet::{
    Block, DateTime, Packet, ReturnMode, BLOCKS_PER_PACKET, DISTANCE_UNIT_M, PACKET_LEN,
    PACKET_LEN_WITH_SEQUENCE,
};
pub use range_image::{
    grid_direction, round_half_away, ColumnModel, RangeCodec, RangeImage, RANGE_UNIT_M,
};
pub use receiver::{
    Next, Received, Receiver, ReceiverConfig, ReceiverError, ReceiverStats, SequenceCounts,
    SequenceTracker, StreamEnd,
};
pub use scan::{AssemblerConfig, DecodeStats, Revolution, ScanAssembler};
