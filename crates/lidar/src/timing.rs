//! Per-point firing times of the Pandar40P.
//!
//! A point's time is `packet time + block offset + laser offset` (all offsets negative: the
//! packet timestamp is taken after its last firing). The numbers are those of the Pandar40P
//! user manual's "laser firing time" section as transcribed by two independent decoders:
//!
//! * tier4/nebula, `nebula_hesai_decoders/decoders/pandar_40.hpp`:
//!   `firing_time_offset_ns_[40]` and
//!   `block_offset_ns = -28580 - 55560 * ((10 - block_id - 1) / n_returns)`;
//! * Hesai's Pandar40P SDK (`HesaiTechnology/Pandar40P_Apollo`, `pandar40p_internal.cc`):
//!   `blockOffset_[b] = 55.56 * (9 - b) + 28.58` µs and the same `laserOffset_` table (that file
//!   assigns `laserOffset_[9]` twice, 33.71 then 54.67, and never sets `[7]`; nebula's table has
//!   `[7] = 54.67`, `[9] = 33.71`, which we follow as the evidently intended one).
//!
//! In dual-return mode a packet holds 5 firings, each reported as two blocks; both blocks of a
//! pair share the firing time, hence the division by the number of returns.

use crate::calibration::LASER_COUNT;
use crate::packet::{ReturnMode, BLOCKS_PER_PACKET};

/// Time of each laser's firing relative to its block's firing, in microseconds (negative: lasers
/// fire before the block's reference instant). Index = laser 0..39.
pub const LASER_FIRING_OFFSET_US: [f64; LASER_COUNT] = [
    -42.22, -28.47, -16.04, -3.62, -45.49, -31.74, -47.46, -54.67, -20.62, -33.71, //
    -40.91, -8.19, -20.62, -27.16, -50.73, -8.19, -14.74, -36.98, -45.49, -52.70, //
    -23.89, -31.74, -38.95, -11.47, -18.65, -25.19, -48.76, -6.23, -12.77, -35.01, //
    -21.92, -9.50, -43.52, -29.77, -17.35, -4.92, -42.22, -28.47, -16.04, -3.62,
];

/// Period between two firings (blocks in single-return mode, block pairs in dual), µs.
pub const FIRING_PERIOD_US: f64 = 55.56;
/// Offset of the last firing before the packet timestamp, µs.
pub const LAST_FIRING_OFFSET_US: f64 = 28.58;

/// Offset of block `block` (0..9) from the packet time in microseconds (≤ 0), for a return mode.
/// Blocks past the last give the offset of the last block.
pub fn block_offset_us(block: usize, mode: ReturnMode) -> f64 {
    let later_blocks = (BLOCKS_PER_PACKET - 1).saturating_sub(block);
    let later_firings = later_blocks / mode.returns();
    -(LAST_FIRING_OFFSET_US + FIRING_PERIOD_US * later_firings as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_offsets() {
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        assert!(close(block_offset_us(9, ReturnMode::Strongest), -28.58));
        assert!(close(
            block_offset_us(0, ReturnMode::Last),
            -(28.58 + 9.0 * 55.56)
        ));
        // Dual: blocks 2k and 2k+1 share a firing.
        assert!(close(
            block_offset_us(0, ReturnMode::Dual),
            -(28.58 + 4.0 * 55.56)
        ));
        assert!(close(
            block_offset_us(1, ReturnMode::Dual),
            -(28.58 + 4.0 * 55.56)
        ));
        assert!(close(block_offset_us(8, ReturnMode::Dual), -28.58));
        assert!(close(block_offset_us(9, ReturnMode::Dual), -28.58));
        assert!(close(block_offset_us(42, ReturnMode::Dual), -28.58));
        assert!(LASER_FIRING_OFFSET_US
            .iter()
            .all(|&o| (-55.0..0.0).contains(&o)));
    }
}
