//! Development aid: runs seeded expert episodes per family and prints collision statistics.
use octopath_sim::{Family, Mode, RouteShape, SceneParams, SimConfig, Simulator};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let n: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(20);
    let dur: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(25.0);
    for (fam, shape) in [
        (Family::Indoor, RouteShape::Straight),
        (Family::Indoor, RouteShape::SCurve),
        (Family::Indoor, RouteShape::Circle),
        (Family::Indoor, RouteShape::Loop),
        (Family::Streets, RouteShape::City),
        (Family::Streets, RouteShape::Highway),
        (Family::Outdoor, RouteShape::Loop),
    ] {
        let mut p = SceneParams::new(fam);
        p.route_shape = shape;
        let mut cfg = SimConfig::new(p, None);
        cfg.duration = dur;
        let sim = Simulator::new(cfg)?;
        let t = Instant::now();
        let (mut coll, mut dist, mut infeas, mut gen) = (0, 0.0, 0, 0.0);
        for seed in 0..n {
            let tg = Instant::now();
            let mut ep = sim.episode(seed, Mode::Record)?;
            gen += tg.elapsed().as_secs_f64();
            ep.run(|_| {})?;
            let st = ep.stats();
            if !st.collisions.is_empty() {
                coll += 1;
                println!(
                    "  seed {seed}: {:?} style {:?}",
                    st.collisions[0],
                    ep.style()
                );
            }
            dist += st.distance;
            infeas += st.infeasible_plans;
        }
        println!(
            "{:?}/{:?}: {coll}/{n} collided, {:.1} m/ep, infeasible plans {infeas}, {:.2} s wall ({:.2} s gen)",
            fam, shape, dist / n as f64, t.elapsed().as_secs_f64(), gen
        );
    }
    Ok(())
}
