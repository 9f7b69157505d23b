//! One hybrid A* query repeated, for `perf record` (run with `--release`).
//!
//! `cargo run --release -p octopath-planner --example profile_hastar [fraction] [seed] [weight]`
//!
//! The bench's car (4.3 × 2 m centred, 4.39 m radius, no margin) on `random_boxes`; prints
//! expansions, wall and CPU time, and expansions per ms of search (per CPU-ms where Linux
//! reports the thread's CPU time: on a shared machine that is the figure to compare).

use std::time::Instant;

use octopath_planner::maps;
use octopath_planner::{Footprint, HybridAStar, HybridAStarConfig};

/// This thread's CPU time (ms) from `/proc/thread-self/schedstat`, if readable.
fn cpu_ms() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-6)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let frac: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0.2);
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0);
    let weight: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1.0);
    let repeats: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(3);
    let fp = Footprint {
        length: 4.3,
        width: 2.0,
        center_offset: [0.0, 0.0],
    };
    let mut cfg = HybridAStarConfig::car(fp, 4.39);
    cfg.collision.safety_margin = 0.0;
    cfg.heuristic_weight = weight;
    cfg.time_budget = std::time::Duration::from_secs(30);
    cfg.max_expansions = 2_000_000;
    let Ok(planner) = HybridAStar::new(cfg) else {
        eprintln!("bad config");
        return;
    };
    let m = maps::random_boxes(frac, seed);
    for _ in 0..repeats {
        planner.clear_heuristic_cache();
        let c0 = cpu_ms();
        let t = Instant::now();
        let r = planner.plan(m.grid.clone(), m.start, m.goal);
        let ms = t.elapsed().as_secs_f64() * 1e3;
        let cpu = c0.and_then(|c0| Some(cpu_ms()? - c0)).unwrap_or(f64::NAN);
        match r {
            Ok(Ok(p)) => {
                let s = p.stats;
                let search = (s.elapsed - s.setup).as_secs_f64() * 1e3;
                println!(
                    "found len={:.1} exp={} nodes={} shots={} {:.1} ms (setup {:.1}) {:.0} exp/ms; \
                     {:.1} CPU-ms, {:.0} exp/CPU-ms",
                    p.length,
                    s.expansions,
                    s.nodes,
                    s.analytic_attempts,
                    ms,
                    s.setup.as_secs_f64() * 1e3,
                    s.expansions as f64 / search,
                    cpu,
                    s.expansions as f64 / cpu
                );
            }
            Ok(Err(np)) => println!("{:?} exp={} {:.1} ms", np.reason, np.stats.expansions, ms),
            Err(e) => println!("error {e}"),
        }
    }
}
