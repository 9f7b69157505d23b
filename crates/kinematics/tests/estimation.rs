//! Fitting and state estimation on simulated noisy logs (seeded).

use octopath_kinematics::{fit_icr, EkfConfig, Limits, OdometryEkf, Pose2, SkidSteer};
use rand::{rngs::StdRng, Rng, SeedableRng};
use rand_distr::{Distribution, Normal};

/// Smoothly varying controls: forward speed and turn rate as sums of sines.
fn controls(n: usize, dt: f64, seed: u64) -> Vec<(f64, f64)> {
    let mut rng = StdRng::seed_from_u64(seed);
    let phase: [f64; 4] = std::array::from_fn(|_| rng.random_range(0.0..std::f64::consts::TAU));
    (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            let v = 0.8 + 0.4 * (0.31 * t + phase[0]).sin() + 0.2 * (0.77 * t + phase[1]).sin();
            let w = 0.5 * (0.23 * t + phase[2]).sin() + 0.2 * (0.61 * t + phase[3]).sin();
            (v, w)
        })
        .collect()
}

#[test]
fn fit_recovers_a_known_expansion_factor() {
    let chi = 1.62;
    let (r, track) = (0.165, 0.583);
    let robot = SkidSteer::symmetric(r, track, 0.5 * chi * track, Limits::default()).unwrap();
    let mut rng = StdRng::seed_from_u64(7);
    let gyro = Normal::new(0.0, 0.02).unwrap();
    let enc = Normal::new(0.0, 0.05).unwrap();
    let (mut wl, mut wr, mut yaw) = (vec![], vec![], vec![]);
    for (v, w) in controls(3000, 0.05, 1) {
        let (l, rr) = robot.wheel_speeds(v, w);
        wl.push(l + enc.sample(&mut rng));
        wr.push(rr + enc.sample(&mut rng));
        yaw.push(w + gyro.sample(&mut rng));
    }
    let fit = fit_icr(r, track, &wl, &wr, &yaw, None).unwrap();
    assert!((fit.chi - chi).abs() / chi < 0.02, "fitted chi {}", fit.chi);
    assert!(fit.rms_yaw_rate < 0.05);

    // With forward speeds logged, a mis-set radius is corrected too.
    let vx: Vec<f64> = wl
        .iter()
        .zip(&wr)
        .map(|(l, rr)| r * 0.5 * (l + rr))
        .collect();
    let fit = fit_icr(0.2, track, &wl, &wr, &yaw, Some(&vx)).unwrap();
    assert!((fit.wheel_radius - r).abs() / r < 0.01);
    assert!((fit.chi - chi).abs() / chi < 0.02);
}

#[test]
fn fit_rejects_logs_without_turns() {
    let w = vec![3.0; 50];
    assert!(fit_icr(0.165, 0.583, &w, &w, &[0.0; 50], None).is_err());
    assert!(fit_icr(0.165, 0.583, &w, &w[..10], &[0.0; 50], None).is_err());
}

/// Ground truth with wheel slip, encoder noise and a gyro; the EKF must beat dead reckoning.
#[test]
fn ekf_beats_dead_reckoning_and_stays_bounded() {
    let robot = SkidSteer::scout2();
    let dt = 0.02;
    let n = 15_000; // 300 s
    let mut rng = StdRng::seed_from_u64(42);
    let slip = Normal::new(0.0, 0.05).unwrap();
    let enc = Normal::new(0.0, 0.05).unwrap();
    let gyro_noise = Normal::new(0.0, 0.01).unwrap();
    let bias = 0.003;
    // A systematic slip difference between the sides (uneven ground, tyre wear).
    let (side_l, side_r) = (1.0, 0.97);

    let mut truth = Pose2::default();
    let mut dead = Pose2::default();
    let mut ekf = OdometryEkf::new(
        robot,
        EkfConfig {
            sigma_wheel: 0.35,
            sigma_gyro: 0.01,
            gyro_bias: bias,
            ..EkfConfig::default()
        },
        Pose2::default(),
    )
    .unwrap();
    let (mut err_dead, mut err_ekf, mut max_ekf) = (0.0, 0.0, 0.0_f64);
    for (v, w) in controls(n, dt, 3) {
        truth = robot.step(truth, v, w, dt);
        let (l, r) = robot.wheel_speeds(v, w);
        // The encoders see the wheels spin; slip means the ground moved less (or more).
        let ml = l / side_l * (1.0 + slip.sample(&mut rng)) + enc.sample(&mut rng);
        let mr = r / side_r * (1.0 + slip.sample(&mut rng)) + enc.sample(&mut rng);
        let g = w + bias + gyro_noise.sample(&mut rng);

        let t = robot.body_twist(ml, mr);
        dead = robot.step(dead, t.v_x, t.omega_z, dt);

        ekf.predict(dt).unwrap();
        ekf.update_wheels(ml, mr).unwrap();
        ekf.update_gyro(g).unwrap();
        let s = ekf.state();
        let e = (s[0] - truth.x).hypot(s[1] - truth.y);
        err_ekf += e;
        max_ekf = max_ekf.max(e);
        err_dead += (dead.x - truth.x).hypot(dead.y - truth.y);
    }
    let (mean_dead, mean_ekf) = (err_dead / n as f64, err_ekf / n as f64);
    eprintln!("mean position error: EKF {mean_ekf:.3} m, dead reckoning {mean_dead:.3} m; EKF max {max_ekf:.3} m");
    assert!(
        mean_ekf < 0.5 * mean_dead,
        "EKF mean error {mean_ekf:.2} m vs dead reckoning {mean_dead:.2} m"
    );
    // About 240 m driven: the fused estimate stays within a few percent of the distance.
    assert!(max_ekf < 5.0, "EKF max error {max_ekf:.2} m");
    let cov = ekf.covariance();
    for (i, row) in cov.iter().enumerate() {
        assert!(row[i] >= 0.0 && row[i].is_finite());
    }
}

#[test]
fn batched_run_matches_single_steps() {
    let robot = SkidSteer::scout2();
    let wheels: Vec<[f64; 2]> = controls(200, 0.05, 9)
        .into_iter()
        .map(|(v, w)| {
            let (l, r) = robot.wheel_speeds(v, w);
            [l, r]
        })
        .collect();
    let gyro: Vec<f64> = controls(200, 0.05, 9).into_iter().map(|c| c.1).collect();
    let mut a = OdometryEkf::new(robot, EkfConfig::default(), Pose2::default()).unwrap();
    let mut b = a.clone();
    let states = a.run(&wheels, Some(&gyro), 0.05).unwrap();
    for (k, w) in wheels.iter().enumerate() {
        b.predict(0.05).unwrap();
        b.update_wheels(w[0], w[1]).unwrap();
        b.update_gyro(gyro[k]).unwrap();
    }
    assert_eq!(states.last().copied().unwrap(), b.state());
    let mut bad = wheels.clone();
    bad[17][1] = f64::NAN;
    let before = a.state();
    assert!(a.run(&bad, Some(&gyro), 0.05).is_err());
    assert_eq!(a.state(), before, "a rejected log must not move the filter");
}
