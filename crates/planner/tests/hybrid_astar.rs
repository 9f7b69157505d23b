//! Hybrid A* on the seeded maps: collision-free, curvature-limited, correct verdicts, limits.

use std::time::Duration;

use octopath_kinematics::SkidSteer;
use octopath_planner::maps::{self, BenchMap};
use octopath_planner::{
    CollisionChecker, Footprint, GridGeometry, HybridAStar, HybridAStarConfig, NoPathReason,
    OccupancyGrid, Plan, PlannerError,
};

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

fn plan_ok(cfg: &HybridAStarConfig, m: &BenchMap) -> (Plan, CollisionChecker) {
    let planner = HybridAStar::new(cfg.clone()).unwrap();
    let checker = planner.checker(m.grid.clone()).unwrap();
    let plan = planner
        .plan_with_checker(&checker, m.start, m.goal)
        .unwrap()
        .unwrap_or_else(|np| panic!("{}: no path: {:?}", m.name, np));
    (plan, checker)
}

/// Dense collision check, goal reached, curvature ≤ limit on every moving piece.
fn validate(cfg: &HybridAStarConfig, m: &BenchMap, plan: &Plan, checker: &CollisionChecker) {
    assert_eq!(plan.poses.len(), plan.directions.len());
    assert_eq!(plan.poses[0], m.start);
    let last = *plan.poses.last().unwrap();
    assert!((last[0] - m.goal[0]).hypot(last[1] - m.goal[1]) <= cfg.goal_tolerance_xy + 1e-9);
    let dth = (last[2] - m.goal[2]).sin().abs();
    assert!(dth <= cfg.goal_tolerance_theta.sin() + 1e-9);
    // densely sampled: 1 cm and 1° between neighbours
    assert_eq!(
        checker.check_path(&plan.poses, 0.01),
        None,
        "{} collides",
        m.name
    );
    let kmax = cfg.model.max_curvature();
    for i in 1..plan.poses.len() {
        let (a, b) = (plan.poses[i - 1], plan.poses[i]);
        let ds = (b[0] - a[0]).hypot(b[1] - a[1]);
        let dth = (b[2] - a[2]).abs();
        if plan.directions[i] == 0 {
            assert!(cfg.model.turns_in_place(), "on-the-spot turn for a car");
            assert!(ds < 1e-9);
            continue;
        }
        assert!(ds > 0.0 || dth < 1e-12);
        if ds > 1e-9 {
            // an arc of turn Δθ has chord 2 sin(Δθ/2)/κ
            let kappa = 2.0 * (0.5 * dth).sin() / ds;
            assert!(
                kappa <= kmax * (1.0 + 1e-9),
                "{}: curvature {kappa} > {kmax}",
                m.name
            );
        }
        assert!(ds <= cfg.output_step + 1e-9, "spacing {ds}");
    }
}

#[test]
fn random_maps_car_and_skid() {
    for frac in [0.10, 0.15, 0.20] {
        for seed in 0..4 {
            let m = maps::random_obstacles(frac, seed);
            for cfg in [car(), skid()] {
                let (plan, checker) = plan_ok(&cfg, &m);
                validate(&cfg, &m, &plan, &checker);
            }
        }
    }
}

#[test]
fn corridor_and_s_wall() {
    for m in [maps::narrow_corridor(2.0), maps::s_wall()] {
        for cfg in [car(), skid()] {
            let (plan, checker) = plan_ok(&cfg, &m);
            validate(&cfg, &m, &plan, &checker);
            assert!(plan.length > 100.0);
        }
    }
}

#[test]
fn no_path_verdicts() {
    // goal sealed in a box: decided by the 2-D field before any expansion
    let m = maps::dead_end_box();
    for cfg in [car(), skid()] {
        let p = HybridAStar::new(cfg).unwrap();
        let np = p
            .plan(m.grid.clone(), m.start, m.goal)
            .unwrap()
            .unwrap_err();
        assert_eq!(np.reason, NoPathReason::Disconnected);
        assert_eq!(np.stats.expansions, 0);
    }
    // corridor narrower than the robot: disconnected after inflation
    let m = maps::narrow_corridor(0.5);
    let np = HybridAStar::new(skid())
        .unwrap()
        .plan(m.grid.clone(), m.start, m.goal)
        .unwrap()
        .unwrap_err();
    assert_eq!(np.reason, NoPathReason::Disconnected);
    // forward-only car in a dead-end corridor: 2-D connected, the search must exhaust
    let m = maps::dead_end_corridor();
    let mut cfg = car();
    cfg.allow_reverse = false;
    // the verdict comes after the refined searches too: time enough for them in a debug build
    cfg.time_budget = Duration::from_secs(120);
    let np = HybridAStar::new(cfg.clone())
        .unwrap()
        .plan(m.grid.clone(), m.start, m.goal)
        .unwrap()
        .unwrap_err();
    assert_eq!(np.reason, NoPathReason::SearchExhausted, "{np:?}");
    // …and with reverse allowed it backs out
    cfg.allow_reverse = true;
    let (plan, checker) = plan_ok(&cfg, &m);
    validate(&cfg, &m, &plan, &checker);
    assert!(plan.directions.contains(&-1));
}

#[test]
fn limits_terminate() {
    let m = maps::random_obstacles(0.2, 1);
    let mut cfg = car();
    cfg.max_expansions = 5;
    let np = HybridAStar::new(cfg.clone())
        .unwrap()
        .plan(m.grid.clone(), m.start, m.goal)
        .unwrap()
        .unwrap_err();
    assert_eq!(np.reason, NoPathReason::ExpansionLimit);
    assert!(np.stats.expansions <= 5);
    cfg.max_expansions = usize::MAX;
    cfg.time_budget = Duration::from_micros(1);
    let np = HybridAStar::new(cfg)
        .unwrap()
        .plan(m.grid.clone(), m.start, m.goal)
        .unwrap()
        .unwrap_err();
    assert_eq!(np.reason, NoPathReason::TimeLimit);
}

#[test]
fn deterministic() {
    let m = maps::random_obstacles(0.15, 3);
    let a = plan_ok(&car(), &m).0;
    let b = plan_ok(&car(), &m).0;
    assert_eq!(a.poses, b.poses);
    assert_eq!(a.directions, b.directions);
}

#[test]
fn bad_inputs() {
    let m = maps::s_wall();
    let p = HybridAStar::new(car()).unwrap();
    assert!(matches!(
        p.plan(m.grid.clone(), [-1.0, 5.0, 0.0], m.goal),
        Err(PlannerError::OutsideGrid { name: "start", .. })
    ));
    assert!(matches!(
        p.plan(m.grid.clone(), m.start, [50.0, 33.5, 0.0]),
        Err(PlannerError::InCollision { name: "goal", .. })
    ));
    assert!(matches!(
        p.plan(m.grid.clone(), [f64::NAN, 5.0, 0.0], m.goal),
        Err(PlannerError::NonFinite { name: "start", .. })
    ));
    let g = GridGeometry::new(2, 2, [0.0, 0.0], 0.5).unwrap();
    assert!(OccupancyGrid::from_f32(&[0.0, f32::NAN, 0.0, 0.0], g, 0.5).is_err());
    let mut bad = car();
    bad.heading_bins = 0;
    assert!(HybridAStar::new(bad).is_err());
}
