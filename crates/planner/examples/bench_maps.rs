//! Planning time of hybrid A* on the seeded benchmark maps (run with `--release`).
//!
//! `cargo run --release -p octopath-planner --example bench_maps [queries]`
//!
//! One planner per configuration is reused, as the evaluation does, so its footprint table is
//! built once; every query still builds its checker (distance transform) and, with the cache
//! cleared, its Dijkstra field, so the times include all per-grid work. The process-wide
//! Reeds-Shepp/Dubins tables are built before timing.

use std::time::{Duration, Instant};

use octopath_kinematics::SkidSteer;
use octopath_planner::maps::{self, BenchMap};
use octopath_planner::{Footprint, HybridAStar, HybridAStarConfig};

/// The car used on the large maps: 1.2 × 0.8 m, poses at the rear axle, 2 m turning radius.
fn car() -> HybridAStarConfig {
    let fp = Footprint {
        length: 1.2,
        width: 0.8,
        center_offset: [0.3, 0.0],
    };
    let mut c = HybridAStarConfig::car(fp, 2.0);
    c.collision.safety_margin = 0.1;
    c
}

fn skid() -> HybridAStarConfig {
    HybridAStarConfig::skid_steer(&SkidSteer::scout2(), Footprint::scout2())
}

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    if v.is_empty() {
        return f64::NAN;
    }
    v[((v.len() - 1) as f64 * p).round() as usize]
}

fn run(label: &str, cfg: &HybridAStarConfig, maps: &[BenchMap], repeats: usize) {
    let mut times = Vec::new();
    let mut ok = 0;
    let mut lens = Vec::new();
    let mut exp = Vec::new();
    let mut reasons = Vec::new();
    let planner = match HybridAStar::new(cfg.clone()) {
        Ok(p) => p,
        Err(e) => {
            println!("{label}: bad config: {e}");
            return;
        }
    };
    // build the footprint table outside the timing
    if let Some(m) = maps.first() {
        let _ = planner.checker(m.grid.clone());
    }
    for m in maps {
        for _ in 0..repeats {
            planner.clear_heuristic_cache();
            let t = Instant::now();
            let res = planner.plan(m.grid.clone(), m.start, m.goal);
            let dt = t.elapsed().as_secs_f64() * 1e3;
            times.push(dt);
            match res {
                Ok(Ok(plan)) => {
                    ok += 1;
                    lens.push(plan.length);
                    exp.push(plan.stats.expansions as f64);
                }
                Ok(Err(np)) => reasons.push(format!("{:?}", np.reason)),
                Err(e) => reasons.push(format!("error: {e}")),
            }
        }
    }
    let n = times.len();
    println!(
        "{label:<28} n={n:<3} success={ok}/{n}  median={:8.2} ms  p95={:8.2} ms  len(median)={:6.1} m  expansions(median)={:6.0}  {}",
        pct(&mut times, 0.5),
        pct(&mut times, 0.95),
        pct(&mut lens, 0.5),
        pct(&mut exp, 0.5),
        if reasons.is_empty() { String::new() } else { format!("no path: {reasons:?}") }
    );
}

fn main() {
    let queries: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    // warm the process-wide tables
    let t = Instant::now();
    let _ = octopath_planner::lut::LengthTable::get(octopath_planner::lut::CurveKind::ReedsShepp);
    let _ = octopath_planner::lut::LengthTable::get(octopath_planner::lut::CurveKind::Dubins);
    println!(
        "length tables built in {:.0} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
    // Optional knob for experiments: HEURISTIC_WEIGHT overrides the configs' weight.
    let weight: Option<f64> = std::env::var("HEURISTIC_WEIGHT")
        .ok()
        .and_then(|s| s.parse().ok());
    let mut car = car();
    if let Some(w) = weight {
        car.heuristic_weight = w;
    }
    car.time_budget = Duration::from_secs(5);
    let mut skid = skid();
    if let Some(w) = weight {
        skid.heuristic_weight = w;
    }
    skid.time_budget = Duration::from_secs(5);
    for (cfg, name) in [(&car, "car r=2m"), (&skid, "scout2 skid")] {
        for frac in [0.10, 0.15, 0.20] {
            let ms: Vec<BenchMap> = (0..queries)
                .map(|s| maps::random_obstacles(frac, s))
                .collect();
            run(&format!("{name} random{:.0}%", frac * 100.0), cfg, &ms, 1);
        }
        run(
            &format!("{name} corridor 2m"),
            cfg,
            &[maps::narrow_corridor(2.0)],
            5,
        );
        run(&format!("{name} s_wall"), cfg, &[maps::s_wall()], 5);
        run(
            &format!("{name} dead_end (no path)"),
            cfg,
            &[maps::dead_end_box()],
            5,
        );
    }
    let ms: Vec<BenchMap> = (0..queries).map(|s| maps::local_window(25, s)).collect();
    let mut local = skid.clone();
    local.time_budget = Duration::from_millis(50);
    run("scout2 local 16m@0.25", &local, &ms, 3);
    let mut local_car = car.clone();
    local_car.time_budget = Duration::from_millis(50);
    run("car local 16m@0.25", &local_car, &ms, 3);
}
