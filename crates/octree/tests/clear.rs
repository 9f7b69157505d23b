//! `clear_outside` against a brute-force truth: the leaf cubes of the tree
//! before, split into octants until each lies inside or outside the box.
//! The kept cubes must be exactly the leaves after (same log-odds), every
//! inner node their ancestors with the max below, and the removed count the
//! number of outside cubes.

use std::collections::{BTreeMap, HashSet};

use octopath_octree::{OcTreeKey, Octree, TREE_DEPTH};
use rand::{Rng, SeedableRng};

/// A cube of the tree: min-corner key and depth.
type Cube = ([u16; 3], u32);

fn span(d: u32) -> u32 {
    1 << (TREE_DEPTH - d)
}

fn corner(key: OcTreeKey, d: u32) -> [u16; 3] {
    let m = !((span(d) - 1) as u16);
    [key.0[0] & m, key.0[1] & m, key.0[2] & m]
}

/// -1 outside, 1 inside, 0 straddling the inclusive key box.
fn side((c, d): Cube, lo: [u16; 3], hi: [u16; 3]) -> i32 {
    let s = span(d);
    let mut inside = true;
    for a in 0..3 {
        let (c0, c1) = (c[a] as u32, c[a] as u32 + s - 1);
        if c0 > hi[a] as u32 || c1 < lo[a] as u32 {
            return -1;
        }
        inside &= c0 >= lo[a] as u32 && c1 <= hi[a] as u32;
    }
    i32::from(inside)
}

/// Split `cube` (value `v`) into kept and removed cubes.
fn split(cube: Cube, v: f32, lo: [u16; 3], hi: [u16; 3], kept: &mut Vec<(Cube, f32)>) -> usize {
    match side(cube, lo, hi) {
        1 => {
            kept.push((cube, v));
            0
        }
        -1 => 1,
        _ => {
            let (c, d) = cube;
            let h = (span(d) / 2) as u16;
            (0..8)
                .map(|i| {
                    let k = std::array::from_fn(|a| c[a] + if (i >> a) & 1 == 1 { h } else { 0 });
                    split((k, d + 1), v, lo, hi, kept)
                })
                .sum()
        }
    }
}

/// Log-odds per node `(depth, corner)` the cleared tree must have.
fn truth(t: &Octree, lo: [u16; 3], hi: [u16; 3]) -> (BTreeMap<Cube, (f32, bool)>, usize) {
    let mut kept = Vec::new();
    let mut removed = 0;
    for (key, d, v) in t.leaves() {
        removed += split((corner(key, d), d), v, lo, hi, &mut kept);
    }
    let leaves: HashSet<Cube> = kept.iter().map(|&(c, _)| c).collect();
    let mut nodes: BTreeMap<Cube, (f32, bool)> = BTreeMap::new();
    for &((c, d), v) in &kept {
        nodes.insert((c, d), (v, true));
        for up in 0..d {
            let k = corner(OcTreeKey(c), up);
            let e = nodes.entry((k, up)).or_insert((f32::MIN, false));
            assert!(!leaves.contains(&(k, up)));
            e.0 = e.0.max(v);
        }
    }
    (nodes, removed)
}

fn scans(t: &mut Octree, seed: u64, n: usize) {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    for s in 0..n {
        // dense, repeated scans: free space saturates at the clamp and prunes
        let o = [s as f32 * 0.05, 0.2, 0.4];
        let pts: Vec<[f32; 3]> = (0..1500)
            .map(|_| {
                let a: f32 = rng.random_range(0.0..std::f32::consts::TAU);
                let r: f32 = rng.random_range(3.0..5.0);
                [
                    o[0] + r * a.cos(),
                    o[1] + r * a.sin(),
                    rng.random_range(-1.0..2.0),
                ]
            })
            .collect();
        t.insert_point_cloud(&pts, o, -1.0, false, false).unwrap();
    }
}

fn key_box(t: &Octree, min: [f32; 3], max: [f32; 3]) -> ([u16; 3], [u16; 3]) {
    let k = |p: [f32; 3]| {
        std::array::from_fn(|a| {
            let s = (t.coder().factor * p[a] as f64).floor() + 32768.0;
            s.clamp(0.0, 65535.0) as u16
        })
    };
    (k(min), k(max))
}

#[test]
fn clear_outside_keeps_exactly_the_inside() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    for (seed, res) in [(1u64, 0.1), (2, 0.2)] {
        let mut t = Octree::new(res).unwrap();
        let mut pruned_straddling = 0;
        for i in 0..4 {
            // refill (also inserting into the compacted arena), then clear
            scans(&mut t, seed * 100 + i, 6);
            let c = [
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
                0.5,
            ];
            let h = [
                rng.random_range(0.5..5.0),
                rng.random_range(0.5..5.0),
                rng.random_range(0.3..1.5),
            ];
            let (min, max) = (
                std::array::from_fn(|a| c[a] - h[a]),
                std::array::from_fn(|a| c[a] + h[a]),
            );
            let (lo, hi) = key_box(&t, min, max);
            pruned_straddling += t
                .leaves()
                .iter()
                .filter(|&&(k, d, _)| d < TREE_DEPTH && side((corner(k, d), d), lo, hi) == 0)
                .count();
            let (want, removed) = truth(&t, lo, hi);
            let before = t.memory_bytes();
            assert_eq!(t.clear_outside(min, max).unwrap(), removed);
            let mut got = BTreeMap::new();
            t.for_each_node(|n| {
                got.insert((corner(n.key, n.depth), n.depth), (n.log_odds, n.is_leaf));
            });
            assert_eq!(t.num_nodes(), want.len());
            assert_eq!(t.num_leaves(), want.values().filter(|v| v.1).count());
            for (cube, (v, leaf)) in &want {
                let (gv, gl) = got[cube];
                assert_eq!((gv.to_bits(), gl), (v.to_bits(), *leaf), "{cube:?}");
            }
            if removed > 0 {
                assert!(t.memory_bytes() < before);
            }
            // a second clear with the same box changes nothing
            let n = t.num_nodes();
            assert_eq!(t.clear_outside(min, max).unwrap(), 0);
            assert_eq!(t.num_nodes(), n);
        }
        assert!(pruned_straddling > 0, "no pruned leaf crossed a box");
    }
}

#[test]
fn clear_outside_everything_or_nothing() {
    let mut t = Octree::new(0.2).unwrap();
    scans(&mut t, 9, 2);
    let (n, leaves) = (t.num_nodes(), t.num_leaves());
    let big = [1e30f32; 3];
    assert_eq!(t.clear_outside([-1e30; 3], big).unwrap(), 0);
    assert_eq!(t.num_nodes(), n);
    assert_eq!(t.clear_outside([500.0; 3], [600.0; 3]).unwrap(), leaves);
    assert_eq!(t.num_nodes(), 0);
    assert_eq!(t.log_odds_at([0.0; 3]), None);
    assert!(t.clear_outside([1.0; 3], [0.0; 3]).is_err());
    assert!(t.clear_outside([f32::NAN; 3], [0.0; 3]).is_err());
    scans(&mut t, 9, 1);
    assert!(t.num_nodes() > 1);
}
