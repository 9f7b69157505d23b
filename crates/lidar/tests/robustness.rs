//! Property tests: no input makes the parser, decoder or assembler panic or hang, every
//! rejection carries a reason, and what comes out is well-formed.

mod common;

use std::sync::OnceLock;

use octopath_lidar::{
    AssemblerConfig, DecodeStats, Decoder, DecoderConfig, Packet, PacketError, PointCloud,
    ScanAssembler, PACKET_LEN,
};
use proptest::prelude::*;

fn real_packets() -> &'static [Vec<u8>] {
    static P: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    P.get_or_init(common::fixture_packets)
}

fn decoder() -> Decoder {
    Decoder::new(common::calibration(), DecoderConfig::default()).unwrap()
}

fn well_formed(c: &PointCloud, cfg: &DecoderConfig) {
    assert!(c.is_consistent());
    for i in 0..c.len() {
        assert!(c.ring[i] < 40);
        assert!(c.x[i].is_finite() && c.y[i].is_finite() && c.z[i].is_finite());
        assert!(c.time[i].is_finite());
        let r = (f64::from(c.x[i]).powi(2) + f64::from(c.y[i]).powi(2) + f64::from(c.z[i]).powi(2))
            .sqrt();
        assert!(
            r >= cfg.min_range_m - 1e-4 && r <= cfg.max_range_m + 1e-4,
            "range {r}"
        );
    }
}

/// Every error is a known variant with a non-empty message, and `DecodeStats` files it under
/// exactly one reason.
fn check_rejection(e: &PacketError) {
    assert!(!e.to_string().is_empty());
    let mut s = DecodeStats::default();
    s.record_rejection(e);
    assert_eq!(s.packets_rejected(), 1);
}

/// An edit of a real packet.
#[derive(Debug, Clone)]
enum Edit {
    Set(usize, u8),
    Truncate(usize),
    Extend(Vec<u8>),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        6 => (0..PACKET_LEN, any::<u8>()).prop_map(|(i, v)| Edit::Set(i, v)),
        // Bytes that matter most: block markers/azimuths and the tail.
        3 => (prop::sample::select(vec![0usize, 1, 2, 3, 124, 126, 127, 1240, 1245, 1248,
            1250, 1253, 1254, 1256, 1257, 1258, 1259, 1260, 1261]), any::<u8>())
            .prop_map(|(i, v)| Edit::Set(i, v)),
        1 => (0..PACKET_LEN + 8).prop_map(Edit::Truncate),
        1 => prop::collection::vec(any::<u8>(), 0..8).prop_map(Edit::Extend),
    ]
}

fn apply(mut b: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for e in edits {
        match e {
            Edit::Set(i, v) => {
                if let Some(x) = b.get_mut(*i) {
                    *x = *v;
                }
            }
            Edit::Truncate(n) => b.truncate(*n),
            Edit::Extend(v) => b.extend_from_slice(v),
        }
    }
    b
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..1400)) {
        match Packet::parse(&bytes) {
            Ok(p) => {
                let mut c = PointCloud::new();
                decoder().decode_packet(&p, &mut c);
                well_formed(&c, &DecoderConfig::default());
            }
            Err(e) => check_rejection(&e),
        }
    }

    #[test]
    fn packet_sized_noise_is_rejected_with_a_reason(
        mut bytes in prop::collection::vec(any::<u8>(), PACKET_LEN..=PACKET_LEN),
        marker in any::<bool>(),
    ) {
        if marker {
            for b in 0..10 {
                bytes[124 * b] = 0xFF;
                bytes[124 * b + 1] = 0xEE;
            }
        }
        if let Err(e) = Packet::parse(&bytes) {
            check_rejection(&e);
        }
    }

    #[test]
    fn corrupted_real_packets(idx in 0usize..384, edits in prop::collection::vec(edit(), 1..6)) {
        let b = apply(real_packets()[idx].clone(), &edits);
        let dec = decoder();
        let mut c = PointCloud::new();
        match dec.decode_bytes(&b, &mut c) {
            Ok(counts) => {
                prop_assert_eq!(counts.kept as usize, c.len());
                well_formed(&c, dec.config());
            }
            Err(e) => {
                check_rejection(&e);
                prop_assert!(c.is_empty());
            }
        }
    }

    #[test]
    fn assembler_survives_any_stream(
        ops in prop::collection::vec(
            (0usize..384, prop::collection::vec(edit(), 0..3), any::<bool>()), 1..400),
        cut in -400.0f64..400.0,
        emit_partial in any::<bool>(),
        min_range in 0.0f64..2.0,
        span in 0.5f64..250.0,
    ) {
        let cfg = DecoderConfig { min_range_m: min_range, max_range_m: min_range + span };
        let dec = Decoder::new(common::calibration(), cfg).unwrap();
        let mut asm = ScanAssembler::new(dec, AssemblerConfig {
            cut_azimuth_deg: cut,
            emit_partial,
            ..AssemblerConfig::default()
        }).unwrap();
        let mut revs = Vec::new();
        let mut rejected = 0u64;
        for (idx, edits, corrupt) in &ops {
            let b = if *corrupt {
                apply(real_packets()[*idx].clone(), edits)
            } else {
                real_packets()[*idx].clone()
            };
            if let Err(e) = asm.push_bytes(&b) {
                check_rejection(&e);
                rejected += 1;
            }
            while let Some(r) = asm.pop_revolution() {
                revs.push(r);
            }
        }
        asm.finish();
        while let Some(r) = asm.pop_revolution() {
            revs.push(r);
        }
        let s = *asm.stats();
        prop_assert_eq!(s.packets_rejected(), rejected);
        prop_assert_eq!(s.packets_accepted + rejected, ops.len() as u64);
        let mut emitted = 0u64;
        for r in &revs {
            well_formed(&r.points, &cfg);
            prop_assert!(r.complete || emit_partial);
            prop_assert!(r.packets as u64 <= s.packets_accepted);
            emitted += r.points.len() as u64;
        }
        if emit_partial {
            prop_assert_eq!(emitted, s.points.kept);
        } else {
            prop_assert!(emitted <= s.points.kept);
        }
        let complete: Vec<i64> = revs.iter().filter(|r| r.complete).map(|r| r.index).collect();
        prop_assert!(complete.windows(2).all(|w| w[1] > w[0]));
    }
}

#[test]
fn in_order_real_stream_rejects_nothing() {
    let mut asm = ScanAssembler::new(decoder(), AssemblerConfig::default()).unwrap();
    for p in real_packets() {
        asm.push_bytes(p).unwrap();
    }
    assert_eq!(asm.stats().packets_rejected(), 0);
}
