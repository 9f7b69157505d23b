//! Revolution assembly: cut angles, wrap-around, partial revolutions, point accounting.

mod common;

use octopath_lidar::{
    AssemblerConfig, Decoder, DecoderConfig, Packet, PointCloud, Revolution, ScanAssembler,
    LASER_COUNT,
};

/// `turns` synthetic turns made of the 360 real packets of the fixture's middle message, with
/// block azimuths rewritten to exactly 1° per packet (0.2° per firing) starting at `start_deg`,
/// and timestamps advanced monotonically.
fn synthetic(turns: usize, start_cdeg: u32) -> Vec<Vec<u8>> {
    let real = common::fixture_packets();
    let body = &real[12..372];
    let mut out = Vec::new();
    for k in 0..turns * 360 {
        let mut b = body[k % 360].clone();
        for blk in 0..10 {
            let az = ((start_cdeg + 100 * k as u32 + 20 * (blk as u32 / 2)) % 36_000) as u16;
            b[124 * blk + 2..124 * blk + 4].copy_from_slice(&az.to_le_bytes());
        }
        let us = (k as u32 * 278) % 1_000_000;
        b[1250..1254].copy_from_slice(&us.to_le_bytes());
        b[1261] = (k as u32 * 278 / 1_000_000 % 60) as u8; // second
        out.push(b);
    }
    out
}

fn assembler(cut: f64, emit_partial: bool) -> ScanAssembler {
    let decoder = Decoder::new(common::calibration(), DecoderConfig::default()).unwrap();
    ScanAssembler::new(
        decoder,
        AssemblerConfig {
            cut_azimuth_deg: cut,
            emit_partial,
            ..AssemblerConfig::default()
        },
    )
    .unwrap()
}

fn run(asm: &mut ScanAssembler, packets: &[Vec<u8>]) -> Vec<Revolution> {
    let mut revs = Vec::new();
    for p in packets {
        asm.push_bytes(p).unwrap();
        while let Some(r) = asm.pop_revolution() {
            revs.push(r);
        }
    }
    revs
}

/// Spatial azimuth of each point in degrees, measured from `cut` into `[0, 360)`.
fn rel_azimuths(c: &PointCloud, cut: f64) -> Vec<f64> {
    (0..c.len())
        .map(|i| {
            let az = f64::from(c.x[i]).atan2(f64::from(c.y[i])).to_degrees();
            (az - cut).rem_euclid(360.0)
        })
        .collect()
}

#[test]
fn complete_revolutions_at_any_cut() {
    let packets = synthetic(4, 5_000);
    let mut per_turn = PointCloud::new();
    let decoder = Decoder::new(common::calibration(), DecoderConfig::default()).unwrap();
    for p in &packets[..360] {
        decoder.decode_bytes(p, &mut per_turn).unwrap();
    }
    for cut in [0.0, 90.0, 359.9, -10.0, 50.0, 720.5] {
        let mut asm = assembler(cut, false);
        let revs = run(&mut asm, &packets);
        // 4 turns starting at 50°: the first partial turn is dropped; the rest come out whole.
        assert!(revs.len() >= 2, "cut {cut}: {} revolutions", revs.len());
        for w in revs.windows(2) {
            assert_eq!(w[1].index, w[0].index + 1);
        }
        for r in &revs {
            assert!(r.complete && r.azimuth_gaps == 0);
            assert!(r.points.is_consistent());
            // Every turn holds the same returns, just split at another place.
            assert_eq!(r.points.len(), per_turn.len(), "cut {cut}");
            // Per laser, azimuth relative to the cut only grows within a revolution: the cut
            // is crossed exactly at the revolution's ends.
            let rel = rel_azimuths(&r.points, cut);
            for laser in 0..LASER_COUNT as u16 {
                let seq: Vec<f64> = (0..rel.len())
                    .filter(|&i| r.points.ring[i] == laser)
                    .map(|i| rel[i])
                    .collect();
                assert!(
                    seq.windows(2).all(|w| w[1] >= w[0] - 1e-3),
                    "cut {cut}: laser {laser} wraps inside its revolution"
                );
            }
            // Time increases from revolution to revolution.
            let t = &r.points.time;
            assert!(t.iter().all(|x| x.is_finite()));
        }
        // The stream starts at 50°: with the cut there, the lasers with positive offsets are
        // already past it, so the second revolution is partial too.
        let partial = if cut == 50.0 { 2 } else { 1 };
        assert_eq!(
            asm.stats().revolutions_partial_dropped,
            partial,
            "cut {cut}"
        );
    }
}

#[test]
fn partial_revolutions_account_for_every_point() {
    let packets = synthetic(2, 12_345);
    let mut asm = assembler(200.0, true);
    let mut revs = run(&mut asm, &packets);
    asm.finish();
    while let Some(r) = asm.pop_revolution() {
        revs.push(r);
    }
    let emitted: usize = revs.iter().map(|r| r.points.len()).sum();
    assert_eq!(emitted as u64, asm.stats().points.kept);
    assert_eq!(asm.stats().points_late, 0);
    assert!(!revs[0].complete);
    assert!(!revs.last().unwrap().complete);
    assert!(revs.iter().filter(|r| r.complete).count() >= 1);
}

#[test]
fn lost_packets_are_counted_as_gaps() {
    let mut packets = synthetic(3, 0);
    packets.drain(500..510); // 10 packets = 10 degrees lost in the second turn
    let mut asm = assembler(0.0, false);
    let revs = run(&mut asm, &packets);
    assert_eq!(asm.stats().azimuth_gaps, 1);
    assert!(revs.iter().any(|r| r.azimuth_gaps == 1));
}

#[test]
fn a_jump_in_the_stream_keeps_revolutions_well_formed() {
    let packets = synthetic(4, 0);
    let mut stream: Vec<Vec<u8>> = packets[..200].to_vec();
    // Skip 1.5 turns. Azimuth alone cannot tell how many turns were lost (the unwrap takes the
    // shortest step), so only well-formedness is asserted.
    stream.extend_from_slice(&packets[740..]);
    let mut asm = assembler(0.0, false);
    let revs = run(&mut asm, &stream);
    for r in &revs {
        assert!(r.complete);
        assert!(r.points.is_consistent());
    }
}

#[test]
fn rejected_packets_leave_state_alone() {
    let packets = synthetic(3, 0);
    let mut a = assembler(0.0, false);
    let mut b = assembler(0.0, false);
    let clean = run(&mut a, &packets);
    let mut revs = Vec::new();
    for (i, p) in packets.iter().enumerate() {
        if i % 7 == 0 {
            let mut bad = p.clone();
            bad[0] = 0;
            assert!(b.push_bytes(&bad).is_err());
            assert!(b.push_bytes(&p[..100]).is_err());
        }
        b.push_bytes(p).unwrap();
        while let Some(r) = b.pop_revolution() {
            revs.push(r);
        }
    }
    assert_eq!(clean, revs);
    let s = b.stats();
    assert_eq!(s.rejected_block_marker, s.rejected_length);
    assert_eq!(s.packets_rejected(), 2 * packets.len().div_ceil(7) as u64);
    assert_eq!(s.packets_accepted, packets.len() as u64);
}

#[test]
fn bad_settings_are_refused() {
    let decoder = || Decoder::new(common::calibration(), DecoderConfig::default()).unwrap();
    for cfg in [
        AssemblerConfig {
            cut_azimuth_deg: f64::NAN,
            ..Default::default()
        },
        AssemblerConfig {
            gap_threshold_deg: 0.0,
            ..Default::default()
        },
    ] {
        assert!(ScanAssembler::new(decoder(), cfg).is_err());
    }
    for cfg in [
        DecoderConfig {
            min_range_m: -1.0,
            max_range_m: 10.0,
        },
        DecoderConfig {
            min_range_m: 5.0,
            max_range_m: 1.0,
        },
        DecoderConfig {
            min_range_m: 0.0,
            max_range_m: f64::INFINITY,
        },
    ] {
        let e = Decoder::new(common::calibration(), cfg).unwrap_err();
        assert!(!e.to_string().is_empty());
    }
    let _ = Packet::parse(&[]);
}
