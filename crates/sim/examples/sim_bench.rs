//! Benchmark: simulated seconds per wall-clock second in record mode at full Pandar40P
//! resolution (0.2° × 40 lasers = 72 000 beams per revolution, 10 Hz), on 1 and on 2 threads,
//! and km of driving recorded per minute. Run with
//! `cargo run --release -p octopath-sim --example sim_bench [seconds] [family]`.
//!
//! Needs the Pandar40P calibration at `../shared/data/lidar/pandar40p/Pandar40P.csv` (the
//! repository's sibling `shared/` folder).

use std::time::Instant;

use octopath_lidar::Calibration;
use octopath_sim::{Family, LidarConfig, Mode, SceneParams, SimConfig, Simulator};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let seconds: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(20.0);
    let families: Vec<Family> = match args.get(2) {
        Some(f) => vec![f.parse()?],
        None => vec![Family::Streets, Family::Indoor, Family::Outdoor],
    };
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/lidar/pandar40p/Pandar40P.csv"
    );
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read the Pandar40P calibration at {path}: {e}"))?;
    let cal = Calibration::from_csv(&text)?;
    println!("full resolution: 1800 columns x 40 lasers = 72000 beams per revolution, 10 Hz");
    for family in families {
        for threads in [1usize, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()?;
            let mut lidar = LidarConfig::pandar40p(cal.clone());
            lidar.parallel = threads > 1;
            let mut cfg = SimConfig::new(SceneParams::new(family), Some(lidar));
            cfg.duration = seconds;
            let sim = Simulator::new(cfg)?;
            let (mut points, mut frames) = (0usize, 0usize);
            let start = Instant::now();
            let stats = pool.install(|| -> Result<_, octopath_sim::SimError> {
                let mut ep = sim.episode(1, Mode::Record)?;
                ep.run(|f| {
                    frames += 1;
                    points += f.scan.map_or(0, |s| s.len());
                })?;
                Ok(ep.stats().clone())
            })?;
            let wall = start.elapsed().as_secs_f64();
            println!(
                "{:8} {} thread(s): {:.1} s simulated in {:.2} s wall = {:.1}x real time; {} frames, {:.0} points/frame; {:.2} km driven per wall-clock minute ({:.1} m driven)",
                family.name(),
                threads,
                seconds,
                wall,
                seconds / wall,
                frames,
                points as f64 / frames.max(1) as f64,
                stats.distance / 1000.0 / (wall / 60.0),
                stats.distance
            );
        }
    }
    Ok(())
}
