//! Development aid: time of one full-resolution serial scan per family (best of several).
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
        for i in 0..15 {
            let t = Instant::now();
            n = lidar.scan(&scene, &pose, 0.1 * i as f64, 7).len();
            best = best.min(t.elapsed().as_secs_f64());
        }
        println!(
            "{:8}: {:.2} ms per scan, {n} points, {:.0} ns/beam",
            fam.name(),
            best * 1e3,
            best * 1e9 / 72000.0
        );
    }
    Ok(())
}
