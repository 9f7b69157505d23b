//! Smoothing, time parameterisation, the local entry point and RRT/RRT*.

use octopath_kinematics::SkidSteer;
use octopath_planner::local::{plan_local, LocalConfig};
use octopath_planner::maps;
use octopath_planner::rrt::{HeatmapSampler, Rrt, RrtConfig, UniformSampler};
use octopath_planner::smooth::{smooth_path, SmoothConfig};
use octopath_planner::timing::{time_parameterise, VelocityLimits};
use octopath_planner::{Footprint, HybridAStar, HybridAStarConfig};

fn skid_planner() -> HybridAStar {
    HybridAStar::new(HybridAStarConfig::skid_steer(
        &SkidSteer::scout2(),
        Footprint::scout2(),
    ))
    .unwrap()
}

fn limits() -> VelocityLimits {
    let mut l = VelocityLimits::from_limits(&SkidSteer::scout2().limits());
    l.accel_max = 1.0;
    l.alpha_max = 2.0;
    l
}

#[test]
fn smoothing_keeps_paths_free_and_shortens_them() {
    for (m, w_voronoi) in [
        (maps::random_obstacles(0.15, 2), 0.0),
        (maps::s_wall(), 0.2),
    ] {
        let p = skid_planner();
        let checker = p.checker(m.grid.clone()).unwrap();
        let plan = p
            .plan_with_checker(&checker, m.start, m.goal)
            .unwrap()
            .unwrap();
        let cfg = SmoothConfig {
            w_voronoi,
            ..SmoothConfig::default()
        };
        let s = smooth_path(&checker, &plan.poses, &plan.directions, &cfg).unwrap();
        assert_eq!(s.poses.len(), plan.poses.len());
        assert_eq!(checker.check_path(&s.poses, 0.02), None);
        assert!(s.smoothed_pieces + s.fallback_pieces > 0);
        assert_eq!(s.poses[0], plan.poses[0]);
        assert_eq!(s.poses.last(), plan.poses.last());
        let tv =
            |ps: &[[f64; 3]]| -> f64 { ps.windows(2).map(|w| (w[1][2] - w[0][2]).abs()).sum() };
        // smoothing reduces the total turning of the wiggly search path
        if s.smoothed_pieces > 0 {
            assert!(tv(&s.poses) <= tv(&plan.poses) + 1e-9);
        }
    }
}

#[test]
fn trajectory_respects_limits() {
    let m = maps::s_wall();
    let p = skid_planner();
    let plan = p.plan(m.grid.clone(), m.start, m.goal).unwrap().unwrap();
    let l = limits();
    let tr = time_parameterise(&plan.poses, &plan.directions, &l).unwrap();
    assert!(tr.duration() > plan.length / l.v_forward);
    for k in 1..tr.t.len() {
        let dt = tr.t[k] - tr.t[k - 1];
        let (a, b) = (tr.poses[k - 1], tr.poses[k]);
        let ds = (b[0] - a[0]).hypot(b[1] - a[1]);
        if ds > 0.0 {
            assert!(dt > 0.0);
            assert!(ds / dt <= l.v_forward * (1.0 + 1e-9));
            assert!((b[2] - a[2]).abs() / dt <= l.omega_max * 1.05 + 1e-9);
        }
    }
    let samples = tr.sample(&[0.0, 0.5 * tr.duration(), 2.0 * tr.duration()]);
    assert_eq!(samples[0], plan.poses[0]);
    assert_eq!(samples[2], *plan.poses.last().unwrap());
}

#[test]
fn local_entry_returns_horizon_points() {
    let m = maps::local_window(12, 4);
    let p = skid_planner();
    let route: Vec<[f64; 2]> = (0..40)
        .map(|i| [-2.0 + 0.5 * i as f64, 0.1 * i as f64])
        .collect();
    let cfg = LocalConfig {
        speed: 1.0,
        goal_search_radius: 2.0,
        limits: limits(),
    };
    let out = plan_local(&p, m.grid.clone(), &route, 30, 0.2, &cfg).unwrap();
    assert_eq!(out.points.len(), 30);
    assert!(out.failure.is_none(), "{:?}", out.failure);
    let checker = p.checker(m.grid.clone()).unwrap();
    assert_eq!(checker.check_path(&out.points, 0.02), None);
    // the robot moves forward along the route
    assert!(out.points[29][0] > 1.0);
    // an occupied goal is moved to a free pose
    let mut grid = m.grid.clone();
    let g = out.goal.unwrap();
    maps::fill_rect(&mut grid, g[0] - 0.3, g[1] - 0.3, g[0] + 0.3, g[1] + 0.3);
    let out2 = plan_local(&p, grid.clone(), &route, 30, 0.2, &cfg).unwrap();
    let g2 = out2.goal.unwrap();
    assert!(p.checker(grid).unwrap().check_pose(g2[0], g2[1], g2[2]));
    assert!(plan_local(&p, m.grid.clone(), &[], 30, 0.2, &cfg).is_err());
}

#[test]
fn rrt_and_rrt_star() {
    let m = maps::random_obstacles(0.10, 5);
    let mut cfg = RrtConfig {
        collision: HybridAStarConfig::skid_steer(&SkidSteer::scout2(), Footprint::scout2())
            .collision,
        turning_radius: 1.0,
        step_size: 3.0,
        connect_radius: 8.0,
        max_iterations: 20000,
        time_budget: std::time::Duration::from_secs(20),
        seed: 42,
        star: false,
        ..RrtConfig::default()
    };
    let p = skid_planner();
    let checker = p.checker(m.grid.clone()).unwrap();
    let rrt = Rrt::new(cfg.clone()).unwrap();
    let a = rrt
        .plan(&checker, m.start, m.goal, &mut UniformSampler)
        .unwrap()
        .unwrap();
    assert_eq!(checker.check_path(&a.poses, 0.02), None);
    let end = *a.poses.last().unwrap();
    assert!((end[0] - m.goal[0]).abs() < 1e-9 && (end[1] - m.goal[1]).abs() < 1e-9);
    // deterministic for a seed
    let b = rrt
        .plan(&checker, m.start, m.goal, &mut UniformSampler)
        .unwrap()
        .unwrap();
    assert_eq!(a.poses, b.poses);
    // RRT* with a heat map along the diagonal, mixed half-and-half with uniform
    let g = *m.grid.geometry();
    let heat: Vec<f32> = (0..g.rows * g.cols)
        .map(|i| {
            let (r, c) = ((i / g.cols) as f64, (i % g.cols) as f64);
            (-((r - c).powi(2)) / 200.0).exp() as f32
        })
        .collect();
    let mut hs = HeatmapSampler::new(&heat, g.rows, g.cols, 0.5).unwrap();
    cfg.star = true;
    cfg.max_iterations = 3000;
    let star = Rrt::new(cfg)
        .unwrap()
        .plan(&checker, m.start, m.goal, &mut hs)
        .unwrap()
        .unwrap();
    assert_eq!(checker.check_path(&star.poses, 0.02), None);
    assert!(
        star.length < 1.6 * a.length.max(130.0),
        "{} vs {}",
        star.length,
        a.length
    );
    assert!(HeatmapSampler::new(&heat[1..], g.rows, g.cols, 0.5).is_err());
}
