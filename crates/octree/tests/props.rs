//! Property tests: key maths, prune/expand, parallel == serial, atomic
//! failure on bad input, file round trips and hostile file input.

use octopath_octree::{format_g, OcTreeKey, Octree, OctreeError};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};

fn scan(seed: u64, n: usize) -> ([f32; 3], Vec<[f32; 3]>) {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let origin = [
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        0.3,
    ];
    let pts = (0..n)
        .map(|_| match rng.random_range(0..2) {
            0 => [
                rng.random_range(-6.0..6.0),
                rng.random_range(-6.0..6.0),
                -1.0,
            ],
            _ => [
                rng.random_range(-6.0..6.0),
                rng.random_range(-6.0..6.0),
                rng.random_range(-1.0..3.0),
            ],
        })
        .collect();
    (origin, pts)
}

fn tree(seed: u64, res: f64, scans: usize) -> Octree {
    let mut t = Octree::new(res).unwrap();
    for s in 0..scans {
        let (o, p) = scan(seed.wrapping_add(s as u64), 300);
        t.insert_point_cloud(&p, o, 8.0, false, false).unwrap();
    }
    t
}

fn nodes(t: &Octree) -> Vec<(u32, OcTreeKey, u32, bool)> {
    let mut v = Vec::new();
    t.for_each_node(|n| v.push((n.depth, n.key, n.log_odds.to_bits(), n.is_leaf)));
    v
}

fn probe(t: &Octree, seed: u64) -> Vec<Option<u32>> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    (0..2000)
        .map(|_| {
            let p = [
                rng.random_range(-7.0..7.0),
                rng.random_range(-7.0..7.0),
                rng.random_range(-2.0..4.0),
            ];
            t.log_odds_at(p).map(f32::to_bits)
        })
        .collect()
}

fn bt_bytes(t: &Octree) -> Vec<u8> {
    let mut v = Vec::new();
    t.write_bt(&mut v).unwrap();
    v
}

fn ot_bytes(t: &Octree) -> Vec<u8> {
    let mut v = Vec::new();
    t.write_ot(&mut v).unwrap();
    v
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn key_coord_round_trip(k in any::<[u16; 3]>(), res in 0.01f64..1.0) {
        let t = Octree::new(res).unwrap();
        let key = OcTreeKey(k);
        let c = t.coder();
        for ki in k {
            prop_assert_eq!(c.coord_to_key_checked(c.key_to_coord(ki)), Some(ki));
        }
        prop_assert_eq!(c.point_to_key(c.key_to_point(key)), Some(key));
        prop_assert_eq!(OcTreeKey::from_morton(key.morton()), key);
    }

    #[test]
    fn prune_then_expand_keeps_queries(seed in any::<u64>()) {
        let mut t = tree(seed, 0.5, 2);
        let before = probe(&t, seed);
        t.prune();
        prop_assert_eq!(probe(&t, seed), before.clone());
        let n = t.num_nodes();
        t.expand().unwrap();
        prop_assert!(t.num_nodes() >= n);
        prop_assert_eq!(probe(&t, seed), before.clone());
        t.for_each_node(|n| assert!(!n.is_leaf || n.depth == 16));
        t.prune();
        prop_assert_eq!(probe(&t, seed), before);
    }

    #[test]
    fn parallel_equals_serial(seed in any::<u64>(), threads in 2usize..5, discretize in any::<bool>(), lazy in any::<bool>()) {
        let mut a = Octree::new(0.2).unwrap();
        let mut b = Octree::new(0.2).unwrap();
        b.set_threads(threads).unwrap();
        for s in 0..2 {
            let (o, p) = scan(seed.wrapping_add(s), 3000);
            let sa = a.insert_point_cloud(&p, o, -1.0, discretize, lazy).unwrap();
            let sb = b.insert_point_cloud(&p, o, -1.0, discretize, lazy).unwrap();
            prop_assert_eq!(sa, sb);
        }
        prop_assert_eq!(nodes(&a), nodes(&b));
        let pts: Vec<[f32; 3]> = scan(seed ^ 7, 10000).1;
        let qa = a.occupancy_batch(&pts, 16).unwrap();
        let qb = b.occupancy_batch(&pts, 16).unwrap();
        prop_assert_eq!(qa.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), qb.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
    }

    #[test]
    fn bad_input_leaves_tree_unchanged(seed in any::<u64>(), bad in 0usize..300, kind in 0u8..4, threads in 1usize..3) {
        let mut t = tree(seed, 0.2, 1);
        t.set_threads(threads).unwrap();
        let before = nodes(&t);
        let (o, mut p) = scan(seed ^ 99, 300);
        p[bad] = match kind {
            0 => [f32::NAN, 0.0, 0.0],
            1 => [0.0, f32::INFINITY, 0.0],
            2 => [1e7, 0.0, 0.0],
            _ => [0.0, 0.0, -1e9],
        };
        // a later bad point must not be reported first
        if bad + 1 < p.len() { p[bad + 1] = [f32::NAN; 3]; }
        for disc in [false, true] {
            match t.insert_point_cloud(&p, o, -1.0, disc, false) {
                Err(OctreeError::InvalidPoint { index, .. }) => prop_assert_eq!(index, bad),
                other => prop_assert!(false, "unexpected {:?}", other),
            }
            prop_assert_eq!(&nodes(&t), &before);
        }
        prop_assert!(t.insert_point_cloud(&p[..1], [f32::NAN, 0.0, 0.0], -1.0, false, false).is_err());
        prop_assert!(t.insert_point_cloud(&p[..1], [0.0, 0.0, 1e8], -1.0, false, false).is_err());
        prop_assert_eq!(nodes(&t), before);
    }

    #[test]
    fn file_round_trips(seed in any::<u64>(), res in prop::sample::select(vec![0.05f64, 0.1, 0.2, 0.333])) {
        let t = tree(seed, res, 2);
        let ot = ot_bytes(&t);
        let back = Octree::read_ot(&ot[..]).unwrap();
        prop_assert_eq!(nodes(&back), nodes(&t));
        prop_assert_eq!(ot_bytes(&back), ot.clone());
        let before = nodes(&t);
        let bt = bt_bytes(&t);
        prop_assert_eq!(nodes(&t), before); // writing .bt does not mutate
        let b = Octree::read_bt(&bt[..]).unwrap();
        prop_assert_eq!(b.num_nodes(), t.bt_num_nodes());
        prop_assert_eq!(bt_bytes(&b), bt);
        // the .bt view equals OctoMap's in-place toMaxLikelihood + prune
        let mut ml = Octree::read_ot(&ot[..]).unwrap();
        ml.prune();
        prop_assert!(ml.num_nodes() >= t.bt_num_nodes() || t.bt_num_nodes() == 0);
    }

    #[test]
    fn truncated_files_error(seed in any::<u64>(), cut in 0.0f64..1.0) {
        let t = tree(seed, 0.25, 1);
        for bytes in [bt_bytes(&t), ot_bytes(&t)] {
            let n = ((bytes.len() as f64) * cut) as usize;
            let n = n.min(bytes.len() - 1);
            let r1 = Octree::read_bt(&bytes[..n]);
            let r2 = Octree::read_ot(&bytes[..n]);
            prop_assert!(r1.is_err() && r2.is_err());
        }
    }

    #[test]
    fn random_bytes_never_panic(data in prop::collection::vec(any::<u8>(), 0..400), hdr in 0u8..3, flips in prop::collection::vec((any::<usize>(), any::<u8>()), 0..6)) {
        let mut v = match hdr {
            0 => b"# Octomap OcTree binary file\nid OcTree\nsize 99999999999\nres 0.1\ndata\n".to_vec(),
            1 => b"# Octomap OcTree file\nres 0.1\nsize 4000000000\nid OcTree\ndata\n".to_vec(),
            _ => Vec::new(),
        };
        v.extend_from_slice(&data);
        for (i, b) in flips {
            if !v.is_empty() {
                let l = v.len();
                v[i % l] ^= b;
            }
        }
        let _ = Octree::read_bt(&v[..]);
        let _ = Octree::read_ot(&v[..]);
    }
}

#[test]
fn header_any_order_and_comments() {
    let t = tree(5, 0.2, 1);
    let ot = ot_bytes(&t);
    let pos = ot.windows(5).position(|w| w == b"data\n").unwrap() + 5;
    let mut v = b"# Octomap OcTree file\n# hello\nres 0.2 \nunknown key here\n#\nsize ".to_vec();
    v.extend_from_slice(t.num_nodes().to_string().as_bytes());
    v.extend_from_slice(b"\nid OcTree\ndata\n");
    v.extend_from_slice(&ot[pos..]);
    let back = Octree::read_ot(&v[..]).unwrap();
    assert_eq!(nodes(&back), nodes(&t));
    assert!(Octree::read_ot(
        &b"# Octomap OcTree file\nid ColorOcTree\nsize 0\nres 0.1\ndata\n"[..]
    )
    .is_err());
    assert!(Octree::read_bt(
        &b"# Octomap OcTree binary file\nid OcTree\nsize 0\nres 0\ndata\n"[..]
    )
    .is_err());
    let e =
        Octree::read_bt(&b"# Octomap OcTree binary file\nid OcTree\nsize 0\nres 0.1\ndata\n"[..])
            .unwrap();
    assert_eq!(e.num_nodes(), 0);
}

#[test]
fn header_format_matches_cpp() {
    assert_eq!(format_g(0.1), "0.1");
    assert_eq!(format_g(0.05), "0.05");
    assert_eq!(format_g(0.2), "0.2");
    assert_eq!(format_g(0.03333), "0.03333");
    assert_eq!(format_g(1.0), "1");
    assert_eq!(format_g(0.0001), "0.0001");
    assert_eq!(format_g(0.00001), "1e-05");
    assert_eq!(format_g(1234567.0), "1.23457e+06");
    assert_eq!(format_g(0.123456789), "0.123457");
    let t = Octree::new(0.1).unwrap();
    let v = bt_bytes(&t);
    assert_eq!(
        String::from_utf8(v).unwrap(),
        "# Octomap OcTree binary file\n# (feel free to add / change comments, but leave the first line as it is!)\n#\nid OcTree\nsize 0\nres 0.1\ndata\n"
    );
}

#[test]
fn queries_work() {
    let mut t = Octree::new(0.1).unwrap();
    let wall: Vec<[f32; 3]> = (0..40)
        .flat_map(|i| (0..20).map(move |j| [3.01, -1.995 + i as f32 * 0.1, 0.005 + j as f32 * 0.1]))
        .collect();
    t.insert_point_cloud(&wall, [0.0, 0.0, 0.5], -1.0, false, false)
        .unwrap();
    let hit = t
        .cast_ray([0.0, 0.0, 0.5], [1.0, 0.0, 0.0], 10.0, false)
        .unwrap()
        .unwrap();
    assert!((hit[0] - 3.05).abs() < 1e-4, "{hit:?}");
    assert!(t
        .cast_ray([0.0, 0.0, 0.5], [-1.0, 0.0, 0.0], 10.0, false)
        .unwrap()
        .is_none());
    assert!(t
        .cast_ray([0.0, 0.0, 0.5], [0.0, 0.0, 0.0], 10.0, false)
        .is_err());
    let b = t.leaves_in_bbx([2.9, -0.5, 0.0], [3.2, 0.5, 1.0]).unwrap();
    assert!(
        !b.centers.is_empty()
            && b.centers.len() == b.sizes.len()
            && b.sizes.len() == b.log_odds.len()
    );
    assert!(b.log_odds.iter().any(|l| *l > 0.0));
    // ego window: facing +x, the wall is 3 m ahead; row 0 is the front
    let w = t
        .dense_window([0.0, 0.0], 0.0, &[80, 40], 0.1, (0.3, 0.7))
        .unwrap();
    assert_eq!(w.len(), 80 * 40);
    assert!(w.iter().all(|v| (-1.0..=1.0).contains(v)));
    let at = |r: usize, c: usize| w[r * 40 + c];
    assert!(at(9, 20) > 0.0, "wall cell should be occupied");
    assert!(at(30, 20) < 0.0, "between sensor and wall should be free");
    assert_eq!(at(79, 20), 0.0, "behind the sensor is unknown");
    let w3 = t
        .dense_window(
            [0.0, 0.0],
            std::f32::consts::FRAC_PI_2,
            &[80, 40, 4],
            0.1,
            (0.0, 2.0),
        )
        .unwrap();
    assert_eq!(w3.len(), 80 * 40 * 4);
    let p = t.projection_2d(0.3, 0.7).unwrap();
    assert_eq!(p.cells.len(), p.width * p.height);
    assert!(p.cells.contains(&1) && p.cells.contains(&0) && p.cells.contains(&-1));
    assert!(t.occupancy_at_depth([3.05, 0.0, 0.5], 0).is_err());
    let coarse = t
        .occupancy_at_depth([3.05, 0.05, 0.5], 12)
        .unwrap()
        .unwrap();
    assert!(coarse > 0.5);
    t.decay_occupied(10.0).unwrap();
    assert!(t.log_odds_at([3.05, 0.05, 0.55]).unwrap() < t.sensor_model().occ_threshold);
}
