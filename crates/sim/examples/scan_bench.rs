//! Development aid: time of one full-resolution serial scan per family (best of several), and
//! a checksum of the scans (FNV-1a of every point's bits, ring and unit), which a change that
//! keeps the bytes must leave alone.
use std::time::Instant;

use octopath_lidar::Calibration;
use octopath_sim::{Family, Lidar, LidarConfig, Pose2, Scene, SceneParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/lidar/pandar40p/Pandar40P.csv"
    );
    let cal = Calibration::from_csv(&std::fs::read_to_string(path)?)?;
    let mut cfg = LidarConfig::pandar40p(cal);
    cfg.parallel = std::env::var("PAR").is_ok();
    let lidar = Lidar::new(cfg)?;
    for fam in [Family::Streets, Family::Indoor, Family::Outdoor] {
        let scene = Scene::generate(&SceneParams::new(fam), 1)?;
        let (p, h) = scene.route.at(scene.start_s + 10.0);
        let pose = Pose2::new(p[0], p[1], h);
        let mut best = f64::INFINITY;
        let mut n = 0;
        let mut sum = 0xcbf2_9ce4_8422_2325u64;
        let reps: u64 = std::env::var("REPS")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(15);
        for i in 0..reps {
            let t = Instant::now();
            let scan = lidar.scan(&scene, &pose, 0.1 * i as f64, 7 + i);
            best = best.min(t.elapsed().as_secs_f64());
            n = scan.len();
            let words = scan
                .points
                .iter()
                .flat_map(|p| p.map(|v| u64::from(v.to_bits())));
            let cells = scan.ring.iter().zip(&scan.units);
            for w in words.chain(cells.map(|(&r, &u)| u64::from(r) << 16 | u64::from(u))) {
                sum = (sum ^ w).wrapping_mul(0x100_0000_01b3);
            }
        }
        println!(
            "{:8}: {:.2} ms per scan, {n} points, {:.0} ns/beam, checksum {sum:016x}",
            fam.name(),
            best * 1e3,
            best * 1e9 / 72000.0
        );
    }
    Ok(())
}
