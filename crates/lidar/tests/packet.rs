//! Packet parsing: lengths, markers, tail fields and each rejection reason.

mod common;

use octopath_lidar::{DateTime, Packet, PacketError, ReturnMode, PACKET_LEN};

fn real() -> Vec<u8> {
    common::fixture_packets().swap_remove(100)
}

#[test]
fn lengths() {
    let p = real();
    assert!(Packet::parse(&p).is_ok());
    let mut with_seq = p.clone();
    with_seq.extend_from_slice(&0xDEAD_BEEFu32.to_le_bytes());
    let parsed = Packet::parse(&with_seq).unwrap();
    assert_eq!(parsed.sequence, Some(0xDEAD_BEEF));
    assert_eq!(parsed.blocks, Packet::parse(&p).unwrap().blocks);
    for len in [0, 1, 1261, 1263, 1265, 1267, 1500] {
        let mut b = p.clone();
        b.resize(len, 0);
        assert_eq!(Packet::parse(&b), Err(PacketError::Length { len }));
    }
}

#[test]
fn each_reason() {
    let p = real();
    let bad = |edit: &dyn Fn(&mut Vec<u8>)| {
        let mut b = p.clone();
        edit(&mut b);
        Packet::parse(&b).unwrap_err()
    };
    assert_eq!(
        bad(&|b| b[124 * 3] = 0),
        PacketError::BlockMarker {
            block: 3,
            found: [0, 0xEE]
        }
    );
    assert!(matches!(
        bad(&|b| b[124 * 7 + 2..124 * 7 + 4].copy_from_slice(&36000u16.to_le_bytes())),
        PacketError::Azimuth {
            block: 7,
            value: 36000
        }
    ));
    assert_eq!(
        bad(&|b| b[1254] = 0x33),
        PacketError::ReturnMode { value: 0x33 }
    );
    assert!(matches!(
        bad(&|b| b[124 * 5 + 2] ^= 1),
        PacketError::DualPairAzimuth { block: 4, .. }
    ));
    assert!(matches!(
        bad(&|b| b[1257] = 13),
        PacketError::DateTime { month: 13, .. }
    ));
    assert!(matches!(
        bad(&|b| b[1258] = 31),
        PacketError::DateTime { day: 31, .. }
    )); // September
    assert!(matches!(
        bad(&|b| b[1259] = 24),
        PacketError::DateTime { hour: 24, .. }
    ));
    assert_eq!(
        bad(&|b| b[1250..1254].copy_from_slice(&1_000_000u32.to_le_bytes())),
        PacketError::Timestamp { value: 1_000_000 }
    );
    // Messages name the place.
    assert!(bad(&|b| b[124 * 3] = 0).to_string().contains("block 3"));
}

#[test]
fn single_return_needs_no_pairs() {
    let mut b = real();
    b[1254] = 0x37;
    b[124 * 5 + 2] ^= 1; // pairs no longer share an azimuth: fine in single mode
    let p = Packet::parse(&b).unwrap();
    assert_eq!(p.return_mode, ReturnMode::Strongest);
    b[1254] = 0x38;
    assert_eq!(Packet::parse(&b).unwrap().return_mode, ReturnMode::Last);
}

#[test]
fn time_is_utc_plus_microseconds() {
    let mut b = real();
    // 2023-01-11 01:22:29 UTC = 1673400149 s; 711850 us.
    b[1256..1262].copy_from_slice(&[23, 1, 11, 1, 22, 29]);
    b[1250..1254].copy_from_slice(&711_850u32.to_le_bytes());
    let p = Packet::parse(&b).unwrap();
    assert_eq!(p.time_ns(), 1_673_400_149_711_850_000);
    assert!((p.time_s() - 1_673_400_149.711_85).abs() < 1e-6);
    let leap = DateTime {
        year: 2024,
        month: 2,
        day: 29,
        hour: 0,
        minute: 0,
        second: 0,
    };
    assert!(leap.is_valid());
    assert_eq!(leap.unix_seconds(), 1_709_164_800);
    assert!(!DateTime { year: 2023, ..leap }.is_valid());
    assert_eq!(
        DateTime {
            year: 2000,
            month: 1,
            day: 1,
            hour: 0,
            minute: 0,
            second: 0
        }
        .unix_seconds(),
        946_684_800
    );
}

#[test]
fn fields_of_a_real_packet() {
    let b = real();
    let p = Packet::parse(&b).unwrap();
    assert_eq!(b.len(), PACKET_LEN);
    for (i, blk) in p.blocks.iter().enumerate() {
        assert_eq!(
            blk.azimuth,
            u16::from_le_bytes([b[124 * i + 2], b[124 * i + 3]])
        );
        assert_eq!(
            blk.distance[5],
            u16::from_le_bytes([b[124 * i + 4 + 15], b[124 * i + 5 + 15]])
        );
        assert_eq!(blk.reflectivity[5], b[124 * i + 6 + 15]);
    }
    assert_eq!(p.factory_info, 0x42);
}
