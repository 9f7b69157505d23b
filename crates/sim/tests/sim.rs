//! Integration tests of the simulator: analytic ray casting, beam geometry against the real
//! Pandar40P calibration, determinism, the expert's safety and route keeping, bad parameters.

use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};
use std::sync::Arc;

use octopath_lidar::{Calibration, LASER_COUNT};
use octopath_sim::{
    Family, Lidar, LidarConfig, Mode, ObstacleKind, OrientedBox, Piece, Pose2, Route, RouteShape,
    Scene, SceneParams, Shape, SimConfig, SimError, Simulator, StaticObstacle, SweepMotion,
};
use rayon::prelude::*;

fn calibration() -> Calibration {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/lidar/pandar40p/Pandar40P.csv"
    );
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| {
        panic!(
            "the Pandar40P calibration is missing at {path} ({e}); these tests need the \
             repository's sibling `shared/` folder with data/lidar/pandar40p/Pandar40P.csv"
        )
    });
    Calibration::from_csv(&text).expect("the shipped calibration parses")
}

fn exact_lidar(cal: Calibration) -> LidarConfig {
    let mut c = LidarConfig::pandar40p(cal);
    c.range_noise = 0.0;
    c.dropout = 0.0;
    c.range_unit = 0.0;
    c.mount.translation = [0.0, 0.0, 1.0];
    c
}

fn straight_route() -> Route {
    Route::from_pieces([0.0, 0.0, 0.0], &[Piece::Straight(20.0)], false, 1.0)
}

fn empty_scene(ceiling: Option<f64>) -> Scene {
    Scene::from_parts(
        Vec::new(),
        Vec::new(),
        straight_route(),
        ceiling,
        [-1.0, 1.0],
    )
    .unwrap()
}

fn range(p: &[f32; 3]) -> f64 {
    let (x, y, z) = (p[0] as f64, p[1] as f64, p[2] as f64);
    (x * x + y * y + z * z).sqrt()
}

#[test]
fn ground_and_ceiling_ranges_are_exact() {
    let cal = calibration();
    let lidar = Lidar::new(exact_lidar(cal.clone())).unwrap();
    // Ground only: every downward beam returns h / sin(−e), no upward beam returns.
    let scan = lidar.scan(&empty_scene(None), &Pose2::new(1.0, 2.0, 0.7), 0.0, 1);
    // (Beams that would meet the ground beyond the 200 m maximum range return nothing.)
    let down = cal
        .lasers()
        .iter()
        .filter(|l| l.elevation_deg < 0.0 && 1.0 / (-l.elevation_deg.to_radians()).sin() <= 200.0)
        .count();
    assert_eq!(scan.len(), down * lidar.columns());
    for (p, &ring) in scan.points.iter().zip(&scan.ring) {
        let e = cal.lasers()[ring as usize].elevation_deg.to_radians();
        let want = 1.0 / (-e).sin();
        assert!(
            (range(p) - want).abs() < 2e-6 * want.max(1.0),
            "ring {ring}"
        );
        assert!(
            (p[2] as f64 + 1.0).abs() < 1e-5,
            "ground point at sensor height −1 m"
        );
    }
    // With a ceiling at 3 m every beam returns, except those reaching past 200 m.
    let scan = lidar.scan(&empty_scene(Some(3.0)), &Pose2::default(), 0.0, 1);
    let within = cal
        .lasers()
        .iter()
        .filter(|l| {
            let e = l.elevation_deg.to_radians();
            (if e < 0.0 {
                1.0 / (-e).sin()
            } else {
                2.0 / e.sin()
            }) <= 200.0
        })
        .count();
    assert_eq!(scan.len(), within * lidar.columns());
    for (p, &ring) in scan.points.iter().zip(&scan.ring) {
        let e = cal.lasers()[ring as usize].elevation_deg.to_radians();
        let want = if e < 0.0 {
            1.0 / (-e).sin()
        } else {
            2.0 / e.sin()
        };
        if want <= 200.0 {
            assert!(
                (range(p) - want).abs() < 2e-6 * want.max(1.0),
                "ring {ring}"
            );
        }
    }
}

fn wall_box_scene() -> Scene {
    // A wide box whose near face is the plane x = 10, from the ground to 30 m.
    let obstacle = StaticObstacle {
        shape: Shape::Box(OrientedBox {
            center: [10.5, 0.0],
            half_extents: [0.5, 20.0],
            yaw: 0.0,
            z_min: 0.0,
            z_max: 30.0,
        }),
        kind: ObstacleKind::Box,
        on_route: false,
    };
    Scene::from_parts(
        vec![obstacle],
        Vec::new(),
        straight_route(),
        None,
        [-1.0, 1.0],
    )
    .unwrap()
}

#[test]
fn box_face_at_known_distance() {
    let cal = calibration();
    let scene = wall_box_scene();
    let lidar = Lidar::new(exact_lidar(cal.clone())).unwrap();
    let scan = lidar.scan(&scene, &Pose2::default(), 0.0, 1);
    let mut on_face = 0;
    for (p, &k) in scan.points.iter().zip(&scan.column) {
        let (x, y, z) = (p[0] as f64, p[1] as f64, p[2] as f64);
        // Beams well inside the face's angular extent and above the ground hit x = 10 exactly.
        let near_forward = (k as usize) < 50 || (k as usize) > lidar.columns() - 50;
        if near_forward && z > -0.99 {
            assert!((x - 10.0).abs() < 1e-4, "column {k}: x = {x}");
            assert!(y.abs() < 20.0);
            on_face += 1;
        }
    }
    assert!(on_face > 2000, "{on_face} face points");
    // Noise on: range errors have the configured spread.
    let sigma = 0.03;
    let mut noisy = exact_lidar(cal);
    noisy.range_noise = sigma;
    let noisy_scan = Lidar::new(noisy)
        .unwrap()
        .scan(&scene, &Pose2::default(), 0.0, 9);
    assert_eq!(noisy_scan.len(), scan.len());
    let errs: Vec<f64> = noisy_scan
        .points
        .iter()
        .zip(&scan.points)
        .map(|(a, b)| range(a) - range(b))
        .collect();
    let n = errs.len() as f64;
    let mean = errs.iter().sum::<f64>() / n;
    let std = (errs.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
    assert!(mean.abs() < 0.002, "mean error {mean}");
    assert!((std / sigma - 1.0).abs() < 0.05, "std {std} vs {sigma}");
    assert!(errs.iter().all(|e| e.abs() < 6.0 * sigma));
}

#[test]
fn beam_directions_equal_the_calibration() {
    let cal = calibration();
    let lidar = Lidar::new(exact_lidar(cal.clone())).unwrap();
    let step = lidar.config().azimuth_step_deg;
    let scan = lidar.scan(&empty_scene(Some(3.0)), &Pose2::new(-3.0, 1.0, 2.0), 0.0, 1);
    assert!(scan.len() > 1800 * (LASER_COUNT - 3));
    for ((p, &ring), &k) in scan.points.iter().zip(&scan.ring).zip(&scan.column) {
        let laser = cal.lasers()[ring as usize];
        let r = range(p);
        let el = (p[2] as f64 / r).asin().to_degrees();
        assert!((el - laser.elevation_deg).abs() < 1e-4, "ring {ring}: {el}");
        // REP-103 sensor frame: Hesai azimuth = atan2(−y, x).
        let az = (-(p[1] as f64)).atan2(p[0] as f64).to_degrees();
        let want = k as f64 * step + laser.azimuth_offset_deg;
        let diff = (az - want).rem_euclid(360.0);
        assert!(
            diff.min(360.0 - diff) < 1e-4,
            "ring {ring} column {k}: {az} vs {want}"
        );
    }
    // The beam table itself, and the Hesai frame: (x_h, y_h) = (−y, x).
    let d = lidar.beam_direction(450, 0).unwrap(); // azimuth 90° − 1.042°: to the right
    let l = cal.lasers()[0];
    let (e, a) = (
        l.elevation_deg.to_radians(),
        (90.0 + l.azimuth_offset_deg).to_radians(),
    );
    assert!((d[0] - e.cos() * a.cos()).abs() < 1e-12);
    assert!((d[1] + e.cos() * a.sin()).abs() < 1e-12);
    assert!(d[1] < -0.9, "azimuth 90° points to the sensor's right (−y)");
    assert!(lidar.beam_direction(1800, 0).is_none());
}

#[test]
fn handed_over_units_are_the_points_ranges() {
    let cal = calibration();
    let scene = empty_scene(Some(3.0));
    let pose = Pose2::new(-3.0, 1.0, 2.0);
    let lidar = Lidar::new(LidarConfig::pandar40p(cal.clone())).unwrap();
    let scan = lidar.scan(&scene, &pose, 0.0, 4);
    assert_eq!(scan.units.len(), scan.len());
    for (((p, &l), &k), &u) in scan
        .points
        .iter()
        .zip(&scan.ring)
        .zip(&scan.column)
        .zip(&scan.units)
    {
        // The cell a recording stores rebuilds the point to the bit.
        let d = lidar.beam_direction(k as usize, l as usize).unwrap();
        let r = f64::from(u) * octopath_lidar::RANGE_UNIT_M;
        let back = [(r * d[0]) as f32, (r * d[1]) as f32, (r * d[2]) as f32];
        assert_eq!(back.map(f32::to_bits), p.map(f32::to_bits));
    }
    // Exact ranges, or ranges too long for 16 bits of 4 mm: nothing handed over.
    assert!(Lidar::new(exact_lidar(cal.clone()))
        .unwrap()
        .scan(&scene, &pose, 0.0, 4)
        .units
        .is_empty());
    let mut far = LidarConfig::pandar40p(cal);
    far.max_range = 300.0;
    assert!(Lidar::new(far)
        .unwrap()
        .scan(&scene, &pose, 0.0, 4)
        .units
        .is_empty());
}

fn hash_scan(h: &mut DefaultHasher, s: &octopath_sim::Scan) {
    s.t0.to_bits().hash(h);
    for p in &s.points {
        for v in p {
            v.to_bits().hash(h);
        }
    }
    s.ring.hash(h);
    s.column.hash(h);
    for t in &s.time {
        t.to_bits().hash(h);
    }
}

#[test]
fn serial_and_parallel_scans_are_identical() {
    let cal = calibration();
    let mut p = SceneParams::new(Family::Outdoor);
    p.actor_count = 30;
    let scene = Scene::generate(&p, 5).unwrap();
    let (pt, h) = scene.route.at(scene.start_s);
    let track = octopath_sim::PoseTrack {
        times: vec![0.0, 0.1],
        poses: vec![
            Pose2::new(pt[0], pt[1], h),
            Pose2::new(pt[0] + 0.15, pt[1], h + 0.05),
        ],
    };
    for motion in [SweepMotion::Frozen, SweepMotion::Sweep] {
        let mut c = LidarConfig::pandar40p(cal.clone());
        c.dropout = 0.05;
        c.motion = motion;
        c.parallel = false;
        let serial = Lidar::new(c.clone()).unwrap().scan(&scene, &track, 0.0, 77);
        c.parallel = true;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let parallel = pool.install(|| Lidar::new(c).unwrap().scan(&scene, &track, 0.0, 77));
        assert_eq!(serial, parallel);
        assert!(serial.len() > 50_000 && serial.len() < 72_000);
    }
}

#[test]
fn dropouts_happen_at_the_configured_rate_and_differ_by_seed() {
    // Ground and a ceiling: without dropouts all but the near-horizontal beams return. With
    // p = 0.1 the kept fraction of those is binomial (σ ≈ 0.0012): within 5σ of 0.9; two
    // seeds drop other beams.
    let cal = calibration();
    let scene = empty_scene(Some(3.0));
    let mut c = LidarConfig::pandar40p(cal);
    c.parallel = false;
    let all = Lidar::new(c.clone())
        .unwrap()
        .scan(&scene, &Pose2::default(), 0.0, 5);
    let beams = all.len();
    assert!(beams > 1800 * 30, "{beams} returns");
    c.dropout = 0.1;
    let lidar = Lidar::new(c).unwrap();
    let a = lidar.scan(&scene, &Pose2::default(), 0.0, 5);
    let b = lidar.scan(&scene, &Pose2::default(), 0.0, 6);
    for s in [&a, &b] {
        let kept = s.len() as f64 / beams as f64;
        assert!(
            (kept - 0.9).abs() < 5.0 * (0.09 / beams as f64).sqrt(),
            "kept {kept}"
        );
    }
    assert_ne!(a.column, b.column);
}

fn episode_hash(sim: &Simulator, seed: u64) -> (u64, usize) {
    let mut ep = sim.episode(seed, Mode::Record).unwrap();
    let mut h = DefaultHasher::new();
    let mut frames = 0;
    while let Some(f) = ep.next_frame().unwrap() {
        frames += 1;
        f.time.to_bits().hash(&mut h);
        for v in [
            f.pose.x,
            f.pose.y,
            f.pose.theta,
            f.gyro,
            f.wheels[0],
            f.wheels[1],
        ]
        .into_iter()
        .chain(f.estimate)
        {
            v.to_bits().hash(&mut h);
        }
        if let Some(s) = &f.scan {
            hash_scan(&mut h, s);
        }
    }
    for s in ep.log() {
        for v in [
            s.pose.x,
            s.pose.y,
            s.pose.theta,
            s.command.0,
            s.command.1,
            s.gyro,
        ] {
            v.to_bits().hash(&mut h);
        }
    }
    (h.finish(), frames)
}

#[test]
fn same_seed_same_episode() {
    let mut lidar = LidarConfig::pandar40p(calibration());
    lidar.azimuth_step_deg = 2.0; // 7 200 beams: enough to hash, quick to run
    lidar.dropout = 0.02;
    lidar.motion = SweepMotion::Sweep;
    let mut cfg = SimConfig::new(SceneParams::new(Family::Streets), Some(lidar));
    cfg.duration = 4.0;
    let sim = Simulator::new(cfg).unwrap();
    let a = episode_hash(&sim, 11);
    let b = std::thread::spawn({
        let sim = sim.clone();
        move || episode_hash(&sim, 11)
    })
    .join()
    .unwrap();
    assert_eq!(a, b);
    assert_eq!(a.1, 40);
    assert_ne!(a.0, episode_hash(&sim, 12).0);
}

#[test]
fn replay_rederives_the_recorded_scan() {
    let mut lidar = LidarConfig::pandar40p(calibration());
    lidar.azimuth_step_deg = 1.0;
    let mut cfg = SimConfig::new(SceneParams::new(Family::Indoor), Some(lidar));
    cfg.duration = 2.0;
    let sim = Simulator::new(cfg).unwrap();
    let mut ep = sim.episode(3, Mode::Record).unwrap();
    let mut last = None;
    while let Some(f) = ep.next_frame().unwrap() {
        last = Some(f);
    }
    let f = last.unwrap();
    let replayed = sim
        .scan_at(ep.scene(), f.pose, f.time, f.scan_seed)
        .unwrap();
    assert_eq!(Some(replayed), f.scan);
}

/// Runs `n` expert episodes (no LiDAR) of `duration` seconds per parameter set; returns
/// (episodes with a collision, episodes, total distance).
fn expert_runs(params: &[SceneParams], n: u64, duration: f64) -> Vec<(u64, u64, f64, f64)> {
    params
        .iter()
        .map(|p| {
            let mut cfg = SimConfig::new(*p, None);
            cfg.duration = duration;
            let sim = Simulator::new(cfg).unwrap();
            let results: Vec<(bool, f64, f64)> = (0..n)
                .into_par_iter()
                .map(|seed| {
                    let mut ep = sim.episode(1000 + seed, Mode::Record).unwrap();
                    ep.run(|_| {}).unwrap();
                    let s = ep.stats();
                    (!s.collisions.is_empty(), s.distance, s.max_route_deviation)
                })
                .collect();
            let collided = results.iter().filter(|r| r.0).count() as u64;
            let dist = results.iter().map(|r| r.1).sum::<f64>();
            let dev = results.iter().map(|r| r.2).fold(0.0, f64::max);
            (collided, n, dist, dev)
        })
        .collect()
}

#[test]
fn expert_collisions_are_rare() {
    // 50 episodes per family, 25 s each; the shapes of a family share its 50.
    let families: [(Family, &[RouteShape]); 3] = [
        (Family::Streets, &[RouteShape::City, RouteShape::Highway]),
        (
            Family::Indoor,
            &[
                RouteShape::Straight,
                RouteShape::SCurve,
                RouteShape::Circle,
                RouteShape::Loop,
            ],
        ),
        (Family::Outdoor, &[RouteShape::Loop]),
    ];
    for (family, shapes) in families {
        let per = 50u64.div_ceil(shapes.len() as u64);
        let params: Vec<SceneParams> = shapes
            .iter()
            .map(|&s| SceneParams {
                route_shape: s,
                ..SceneParams::new(family)
            })
            .collect();
        let runs = expert_runs(&params, per, 25.0);
        let collided: u64 = runs.iter().map(|r| r.0).sum();
        let episodes: u64 = runs.iter().map(|r| r.1).sum();
        let km: f64 = runs.iter().map(|r| r.2).sum::<f64>() / 1000.0;
        let rate = collided as f64 / episodes as f64;
        println!(
            "{}: {collided}/{episodes} episodes with a collision ({:.1} %), {km:.2} km driven",
            family.name(),
            100.0 * rate
        );
        assert!(rate < 0.01, "{}: collision rate {rate}", family.name());
        // The expert gets somewhere: at least 0.5 m/s on average.
        assert!(
            km * 1000.0 / episodes as f64 > 12.5,
            "{}: {km} km",
            family.name()
        );
    }
}

#[test]
fn expert_keeps_to_a_free_route() {
    for (family, shape) in [
        (Family::Indoor, RouteShape::Straight),
        (Family::Indoor, RouteShape::SCurve),
        (Family::Indoor, RouteShape::Circle),
        (Family::Indoor, RouteShape::Loop),
        (Family::Streets, RouteShape::City),
        (Family::Streets, RouteShape::Highway),
        (Family::Outdoor, RouteShape::Loop),
    ] {
        let p = SceneParams {
            route_shape: shape,
            obstacle_density: 0.0,
            actor_count: 0,
            ..SceneParams::new(family)
        };
        let runs = expert_runs(&[p], 4, 25.0);
        let (collided, _, dist, dev) = runs[0];
        assert_eq!(collided, 0);
        assert!(dev < 0.2, "{family:?}/{shape:?}: max deviation {dev}");
        assert!(dist / 4.0 > 15.0, "{family:?}/{shape:?}: {dist} m");
    }
}

#[test]
fn drive_mode_follows_outside_commands() {
    let mut cfg = SimConfig::new(
        SceneParams {
            obstacle_density: 0.0,
            actor_count: 0,
            ..SceneParams::new(Family::Indoor)
        },
        None,
    );
    cfg.duration = 3.0;
    let sim = Simulator::new(cfg).unwrap();
    let mut ep = sim.episode(1, Mode::Drive).unwrap();
    assert!(matches!(ep.step(), Err(SimError::WrongMode(_))));
    let mut frames = 0;
    while !ep.done() {
        if ep.step_with(1.0, 0.0).unwrap().is_some() {
            frames += 1;
        }
    }
    assert_eq!(frames, 30);
    let r = ep.robot();
    // About 3 m minus the acceleration phase, near y = 0; the estimate close to the truth.
    assert!(r.pose.x > 2.4 && r.pose.x < 3.0, "x = {}", r.pose.x);
    assert!(r.pose.y.abs() < 0.3);
    let est = r.estimated_pose();
    assert!((est.x - r.pose.x).abs() < 0.2 && (est.y - r.pose.y).abs() < 0.2);
    assert!(matches!(
        ep.step_with(f64::NAN, 0.0),
        Err(SimError::NonFinite(_))
    ));
    let mut rec = sim.episode(1, Mode::Record).unwrap();
    assert!(matches!(
        rec.step_with(1.0, 0.0),
        Err(SimError::WrongMode(_))
    ));
}

#[test]
fn bad_parameters_are_rejected() {
    let bad = |p: SceneParams| Scene::generate(&p, 1).unwrap_err();
    let base = SceneParams::new(Family::Indoor);
    for e in [
        bad(SceneParams { size: -1.0, ..base }),
        bad(SceneParams { size: 0.0, ..base }),
        bad(SceneParams {
            obstacle_density: 50.0,
            ..base
        }),
        bad(SceneParams {
            obstacle_density: -1.0,
            ..base
        }),
        bad(SceneParams {
            on_route_fraction: 1.5,
            ..base
        }),
        bad(SceneParams {
            actor_speed_scale: f64::NAN,
            ..base
        }),
        bad(SceneParams {
            actor_count: 10_000,
            ..base
        }),
    ] {
        assert!(matches!(e, SimError::InvalidParameter { .. }), "{e}");
    }
    assert!(matches!(
        bad(SceneParams {
            route_shape: RouteShape::Highway,
            ..base
        }),
        SimError::ShapeNotInFamily { .. }
    ));
    let e = "forest".parse::<Family>().unwrap_err();
    assert_eq!(e, SimError::UnknownFamily("forest".into()));
    assert!(e.to_string().contains("streets, indoor, outdoor"));
    assert!("zigzag".parse::<RouteShape>().is_err());
    assert_eq!("s-curve".parse::<RouteShape>().unwrap(), RouteShape::SCurve);

    let cal = calibration();
    for edit in [
        (|c: &mut LidarConfig| c.azimuth_step_deg = 0.7) as fn(&mut LidarConfig),
        |c| c.azimuth_step_deg = -0.2,
        |c| c.range_noise = -0.1,
        |c| c.dropout = 1.5,
        |c| c.max_range = 0.1,
        |c| c.rate_hz = 0.0,
        |c| c.mount.rpy[0] = f64::INFINITY,
    ] {
        let mut c = LidarConfig::pandar40p(cal.clone());
        edit(&mut c);
        assert!(Lidar::new(c).is_err());
    }
    let mut cfg = SimConfig::new(base, Some(LidarConfig::pandar40p(cal)));
    cfg.robot.physics_hz = 105.0;
    assert!(Simulator::new(cfg.clone()).is_err());
    cfg.robot.physics_hz = 100.0;
    cfg.duration = -1.0;
    assert!(Simulator::new(cfg.clone()).is_err());
    cfg.duration = 10.0;
    cfg.robot.slip_noise = -0.1;
    assert!(Simulator::new(cfg.clone()).is_err());
    cfg.robot.slip_noise = 0.03;
    cfg.expert.clearance = [0.8, 0.2];
    assert!(Simulator::new(cfg.clone()).is_err());
    cfg.expert = Default::default();
    assert!(Simulator::new(cfg).is_ok());
    // Hand-built scenes check their inputs too.
    let one = Route::from_pieces([0.0; 3], &[], false, 1.0);
    assert!(Scene::from_parts(Vec::new(), Vec::new(), one, None, [-1.0, 1.0]).is_err());
    let _ = Arc::new(empty_scene(None));
}

#[test]
fn tilted_mount_points_land_on_the_ground() {
    // Roll, pitch and yaw on the mount: every return of a ground-only scene, taken back through
    // the mount transform, lies on z = 0 (and the per-beam path agrees with the frame docs).
    let mut c = exact_lidar(calibration());
    c.azimuth_step_deg = 1.0;
    c.mount = octopath_sim::Mount {
        translation: [0.2, -0.1, 1.2],
        rpy: [0.05, 0.1, 0.3],
    };
    let lidar = Lidar::new(c.clone()).unwrap();
    let scan = lidar.scan(&empty_scene(None), &Pose2::new(2.0, 1.0, 0.4), 0.0, 1);
    assert!(scan.len() > 5000);
    let r = c.mount.rotation();
    for p in &scan.points {
        let p = [p[0] as f64, p[1] as f64, p[2] as f64];
        let z = r[2][0] * p[0] + r[2][1] * p[1] + r[2][2] * p[2] + c.mount.translation[2];
        assert!(z.abs() < 1e-4, "z = {z}");
    }
}

#[test]
fn default_scans_are_lossless_range_images() {
    // With the default 4 mm range unit (and noise on) a scan is exactly a grid range image:
    // encoding it and decoding the image gives back every point to the bit, in order.
    let cal = calibration();
    let mut c = LidarConfig::pandar40p(cal.clone());
    c.azimuth_step_deg = 1.0;
    let lidar = Lidar::new(c).unwrap();
    let scan = lidar.scan(&wall_box_scene(), &Pose2::new(0.3, -0.2, 0.4), 0.0, 7);
    assert!(scan.len() > 1000);
    let codec = octopath_lidar::RangeCodec::grid(cal, 1.0).unwrap();
    let ring: Vec<u16> = scan.ring.iter().map(|&r| u16::from(r)).collect();
    for column in [Some(scan.column.as_slice()), None] {
        let image = codec
            .encode(&scan.points, &ring, column)
            .expect("an exact image");
        let (mut xyz, mut back_ring) = (Vec::new(), Vec::new());
        codec.decode(&image, &mut xyz, &mut back_ring).unwrap();
        assert_eq!(xyz, scan.points);
        assert_eq!(back_ring, ring);
    }
}
