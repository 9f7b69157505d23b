//! Development aid: prints the robot and the nearest actors around an episode's first collision.
use octopath_sim::{Family, Mode, RouteShape, SceneParams, SimConfig, Simulator};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().collect();
    let usage = "usage: debug_episode FAMILY SHAPE SEED [DURATION]";
    let fam: Family = a.get(1).ok_or(usage)?.parse()?;
    let shape: RouteShape = a.get(2).ok_or(usage)?.parse()?;
    let seed: u64 = a.get(3).ok_or(usage)?.parse()?;
    let mut p = SceneParams::new(fam);
    p.route_shape = shape;
    let mut cfg = SimConfig::new(p, None);
    cfg.duration = a.get(4).and_then(|s| s.parse().ok()).unwrap_or(25.0);
    let sim = Simulator::new(cfg)?;
    let mut ep = sim.episode(seed, Mode::Record)?;
    ep.run(|_| {})?;
    let Some(c) = ep.stats().collisions.first().copied() else {
        println!("no collision");
        return Ok(());
    };
    println!("{c:?}");
    let scene = ep.scene().clone();
    for (i, a) in scene.actors.iter().enumerate() {
        println!(
            "actor {i}: {:?} {:?} v {:.2} path {:?}",
            a.kind,
            a.mode,
            a.speed,
            &a.path[..a.path.len().min(3)]
        );
    }
    for s in ep
        .log()
        .iter()
        .filter(|s| s.time > c.time - 4.0 && s.time < c.time + 0.5)
        .step_by(20)
    {
        let pr = scene.route.project([s.pose.x, s.pose.y], None, 0.0);
        let mut near = String::new();
        for (i, a) in scene.actors.iter().enumerate() {
            let q = a.pose_at(s.time);
            let d = (q.x - s.pose.x).hypot(q.y - s.pose.y);
            if d < 4.0 {
                near += &format!(" a{i}@({:.2},{:.2}) d={d:.2}", q.x, q.y);
            }
        }
        println!(
            "t {:.2} pose ({:.2},{:.2},{:.2}) s {:.2} d {:.2} cmd ({:.2},{:.2}) ctl ({:.2},{:.2}) clr {:.2}{near}",
            s.time, s.pose.x, s.pose.y, s.pose.theta, pr.s, pr.d, s.command.0, s.command.1, s.control.0, s.control.1,
            scene.static_clearance([s.pose.x, s.pose.y])
        );
    }
    Ok(())
}
