//! Golden values from OctoMap 1.10's own unit tests (`unit_tests.cpp`,
//! `test_pruning.cpp`, `test_raycasting.cpp`).

use octopath_octree::{rotate_ip, OcTreeKey, Octree};

/// `DEG2RAD(1.)` = 0.01745329251994329575 in OctoMap (same f64).
const DEG: f64 = 0.017_453_292_519_943_295;

/// The 360 x 360 sphere of `unit_tests.cpp` (InsertRay / InsertScan).
fn sphere_360() -> ([f32; 3], Vec<[f32; 3]>) {
    let origin = [0.01f32, 0.01, 0.02];
    let mut s = [2.01f32, 0.01, 0.01];
    let mut pts = Vec::with_capacity(360 * 360);
    for _ in 0..360 {
        for _ in 0..360 {
            pts.push([origin[0] + s[0], origin[1] + s[1], origin[2] + s[2]]);
            s = rotate_ip(s, 0.0, 0.0, DEG);
        }
        s = rotate_ip(s, 0.0, DEG, 0.0);
    }
    (origin, pts)
}

#[test]
fn insert_ray_sphere_50615() {
    let (origin, pts) = sphere_360();
    let mut t = Octree::new(0.05).unwrap();
    for p in &pts {
        t.insert_ray(origin, *p, -1.0, false).unwrap();
    }
    // unit_tests.cpp checks size() *after* writeBinary (max-likelihood + prune)
    assert_eq!(t.bt_num_nodes(), 50615);
    let mut bytes = Vec::new();
    t.write_bt(&mut bytes).unwrap();
    let back = Octree::read_bt(&bytes[..]).unwrap();
    assert_eq!(back.num_nodes(), 50615);
}

#[test]
fn insert_scan_sphere_53959() {
    let (origin, pts) = sphere_360();
    for threads in [1, 3] {
        let mut t = Octree::new(0.05).unwrap();
        t.set_threads(threads).unwrap();
        t.insert_point_cloud(&pts, origin, -1.0, false, false)
            .unwrap();
        assert_eq!(t.num_nodes(), 53959);
        assert_eq!(t.num_leaves(), 44479);
    }
}

#[test]
fn single_point_17_nodes() {
    // test_pruning.cpp: one updateNode at 0.01 m -> root + branch of 16
    let mut t = Octree::new(0.01).unwrap();
    t.update_node([-0.05, -0.02, 1.0], true, false).unwrap();
    assert_eq!(t.num_nodes(), 17);
    t.prune();
    assert_eq!(t.num_nodes(), 17);
    let k = t.coder().point_to_key([-0.05, -0.02, 1.0]).unwrap();
    let k2 = OcTreeKey([k.0[0] + 1, k.0[1] + 1, k.0[2] + 1]);
    t.update_keys(&[(k2, true)], false).unwrap();
    assert_eq!(t.num_nodes(), 18);
}

#[test]
fn key_of_origin() {
    let t = Octree::new(0.05).unwrap();
    let k = t.coder().point_to_key([0.0, 0.0, 0.0]).unwrap();
    assert_eq!(k, OcTreeKey([32768, 32768, 32768]));
    let c = t.coder().key_to_point(k);
    assert_eq!(c, [0.025f32, 0.025, 0.025]);
}

#[test]
fn raycasting_sphere_all_hits() {
    // test_raycasting.cpp: 500 x 500 beams, every castRay must hit the sphere
    let origin = [0.01f32, 0.01, 0.02];
    let mut s = [2.01f32, 0.01, 0.01];
    let n = 500;
    let angle = 2.0 * std::f64::consts::PI / n as f64;
    let mut pts = Vec::new();
    for _ in 0..n {
        for _ in 0..n {
            pts.push([origin[0] + s[0], origin[1] + s[1], origin[2] + s[2]]);
            s = rotate_ip(s, 0.0, 0.0, angle);
        }
        s = rotate_ip(s, 0.0, angle, 0.0);
    }
    let mut t = Octree::new(0.05).unwrap();
    t.insert_point_cloud(&pts, origin, -1.0, false, false)
        .unwrap();
    let mut dir = [1.0f32, 0.0, 0.0];
    let mut hits = 0;
    let mut mean = 0.0f64;
    for _ in 0..n {
        for _ in 0..n {
            if let Some(e) = t.cast_ray(origin, dir, 3.0, false).unwrap() {
                hits += 1;
                let d = [e[0] - origin[0], e[1] - origin[1], e[2] - origin[2]];
                mean += ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) as f64).sqrt();
            }
            dir = rotate_ip(dir, 0.0, 0.0, angle);
        }
        dir = rotate_ip(dir, 0.0, angle, 0.0);
    }
    assert_eq!(hits, n * n);
    assert!((mean / hits as f64 - 2.0).abs() < 0.05);
}
