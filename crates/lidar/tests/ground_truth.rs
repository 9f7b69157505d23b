//! Decodes the real capture and compares it with the independent decoder's ground truth
//! (`1673400149711850138.pcd`: the revolution tier4/nebula published while reading the 4th
//! message of the bag, cut per point at spatial azimuth 0°).

mod common;

use std::collections::HashMap;

use octopath_lidar::{
    AssemblerConfig, Decoder, DecoderConfig, Packet, PointCloud, ReturnMode, ScanAssembler,
};

const GT: &str = "1673400149711850138.pcd";

fn assemble() -> (Vec<octopath_lidar::Revolution>, octopath_lidar::DecodeStats) {
    let decoder = Decoder::new(common::calibration(), DecoderConfig::default()).unwrap();
    let mut asm = ScanAssembler::new(decoder, AssemblerConfig::default()).unwrap();
    let mut revs = Vec::new();
    for p in common::fixture_packets() {
        asm.push_bytes(&p).expect("every real packet parses");
        while let Some(r) = asm.pop_revolution() {
            revs.push(r);
        }
    }
    (revs, *asm.stats())
}

/// Distances from every `truth` point to its nearest `decoded` point (2 cm hash grid; points
/// with no neighbour within one cell report infinity).
fn nearest_distances(truth: &[[f32; 3]], decoded: &PointCloud) -> Vec<f64> {
    const CELL: f64 = 0.02;
    let key = |x: f64, y: f64, z: f64| {
        (
            (x / CELL).floor() as i64,
            (y / CELL).floor() as i64,
            (z / CELL).floor() as i64,
        )
    };
    let mut grid: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    for i in 0..decoded.len() {
        let k = key(
            f64::from(decoded.x[i]),
            f64::from(decoded.y[i]),
            f64::from(decoded.z[i]),
        );
        grid.entry(k).or_default().push(i);
    }
    truth
        .iter()
        .map(|q| {
            let (qx, qy, qz) = (f64::from(q[0]), f64::from(q[1]), f64::from(q[2]));
            let k = key(qx, qy, qz);
            let mut best = f64::INFINITY;
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        for &i in grid
                            .get(&(k.0 + dx, k.1 + dy, k.2 + dz))
                            .into_iter()
                            .flatten()
                        {
                            let d = (f64::from(decoded.x[i]) - qx).powi(2)
                                + (f64::from(decoded.y[i]) - qy).powi(2)
                                + (f64::from(decoded.z[i]) - qz).powi(2);
                            best = best.min(d);
                        }
                    }
                }
            }
            best.sqrt()
        })
        .collect()
}

#[test]
fn revolution_matches_ground_truth() {
    let truth = common::read_pcd_xyz(GT);
    assert_eq!(truth.len(), 56_762);
    let (revs, stats) = assemble();
    assert_eq!(stats.packets_accepted, 384);
    assert_eq!(stats.packets_rejected(), 0);
    // The fixture starts 12 packets before the cut (a partial, dropped revolution) and ends 12
    // packets after it: exactly one complete revolution comes out.
    assert_eq!(revs.len(), 1, "{stats:?}");
    let rev = &revs[0];
    assert!(rev.complete);
    assert_eq!(rev.azimuth_gaps, 0);
    let cloud = &rev.points;
    assert!(cloud.is_consistent());

    let mut d = nearest_distances(&truth, cloud);
    d.sort_by(f64::total_cmp);
    let n = d.len() as f64;
    let max = d.last().copied().unwrap_or(0.0);
    let median = d[d.len() / 2];
    let within_1mm = d.iter().filter(|&&x| x <= 1e-3).count() as f64 / n;
    let count_ratio = cloud.len() as f64 / truth.len() as f64;
    println!(
        "ground truth: {} points, decoded: {} (ratio {count_ratio:.5}), packets in revolution {}; \
         nearest distance max {:.3e} m, median {:.3e} m, within 1 mm {:.4} %",
        truth.len(),
        cloud.len(),
        rev.packets,
        max,
        median,
        100.0 * within_1mm
    );
    println!("stats: {stats:?}");
    // And the other way round: every decoded point is a ground-truth point.
    let mut truth_cloud = PointCloud::new();
    for q in &truth {
        truth_cloud.push(q[0], q[1], q[2], 0, 0.0, 0);
    }
    let pts: Vec<[f32; 3]> = (0..cloud.len())
        .map(|i| [cloud.x[i], cloud.y[i], cloud.z[i]])
        .collect();
    let back = nearest_distances(&pts, &truth_cloud);
    let back_max = back.iter().copied().fold(0.0, f64::max);
    println!("decoded -> ground truth: max nearest distance {back_max:.3e} m");
    assert!(
        back_max <= 0.02,
        "a decoded point is {back_max} m from the ground truth"
    );
    assert!(
        max <= 0.02,
        "a ground-truth point is {max} m from any decoded point"
    );
    assert!(within_1mm >= 0.99, "only {within_1mm} within 1 mm");
    assert!(
        (count_ratio - 1.0).abs() <= 0.01,
        "count ratio {count_ratio}"
    );
}

#[test]
fn tail_fields_of_the_capture() {
    let packets = common::fixture_packets();
    let first = Packet::parse(&packets[0]).unwrap();
    assert_eq!(first.return_mode, ReturnMode::Dual);
    assert_eq!(first.motor_speed_rpm, 600);
    assert_eq!(first.sequence, None);
    assert!(!first.high_temperature_shutdown);
    // The sensor was not time-synchronised: it counts from a factory date in 2017.
    assert_eq!(first.date_time.year, 2017);
    let times: Vec<i64> = packets
        .iter()
        .map(|p| Packet::parse(p).unwrap().time_ns())
        .collect();
    let steps: Vec<i64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    // Strictly increasing; at 600 RPM a revolution (100 ms) takes 360 dual-return packets,
    // 277.8 us each.
    assert!(steps.iter().all(|&s| s > 0), "time goes backwards");
    let mean = steps.iter().sum::<i64>() as f64 / steps.len() as f64;
    println!("mean packet period {mean:.1} ns");
    assert!(
        (mean - 277_800.0).abs() < 2_000.0,
        "mean packet period {mean} ns"
    );
}

#[test]
fn point_times_lie_within_their_packet() {
    let decoder = Decoder::new(common::calibration(), DecoderConfig::default()).unwrap();
    for bytes in common::fixture_packets().iter().take(50) {
        let p = Packet::parse(bytes).unwrap();
        let mut cloud = PointCloud::new();
        decoder.decode_packet(&p, &mut cloud);
        let t = p.time_s();
        for &pt in &cloud.time {
            // Earliest: 4 firings back (dual) + 28.58 + 54.67 us.
            assert!(pt < t && pt > t - 400e-6, "{pt} vs packet {t}");
        }
    }
}

#[test]
fn one_point_ring_and_range() {
    let decoder = Decoder::new(common::calibration(), DecoderConfig::default()).unwrap();
    let mut cloud = PointCloud::new();
    for bytes in common::fixture_packets() {
        decoder.decode_bytes(&bytes, &mut cloud).unwrap();
    }
    assert!(cloud.is_consistent());
    assert!(cloud.ring.iter().all(|&r| r < 40));
    for i in 0..cloud.len() {
        let r = (cloud.x[i].powi(2) + cloud.y[i].powi(2) + cloud.z[i].powi(2)).sqrt();
        assert!((0.299..=200.001).contains(&r), "range {r}");
    }
    // Ranges can be narrowed.
    let near = Decoder::new(
        common::calibration(),
        DecoderConfig {
            min_range_m: 0.3,
            max_range_m: 5.0,
        },
    )
    .unwrap();
    let mut c2 = PointCloud::new();
    for bytes in common::fixture_packets() {
        near.decode_bytes(&bytes, &mut c2).unwrap();
    }
    assert!(c2.len() < cloud.len());
    for i in 0..c2.len() {
        let r = (c2.x[i].powi(2) + c2.y[i].powi(2) + c2.z[i].powi(2)).sqrt();
        assert!(r <= 5.001);
    }
}
