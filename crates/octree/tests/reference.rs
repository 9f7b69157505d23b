//! A naive reference: OctoMap's `computeUpdate` with hash sets and its
//! per-key recursive `updateNode` on a pointer tree, transcribed from
//! `OccupancyOcTreeBase.hxx`. The fast batched path must produce exactly
//! the same tree (every node, depth, key and log-odds) on random scans.

use std::collections::HashSet;

use octopath_octree::{OcTreeKey, Octree, SensorModel};
use proptest::prelude::*;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};

type Children = Box<[Option<Box<RNode>>; 8]>;

#[derive(Default)]
struct RNode {
    v: f32,
    ch: Option<Children>,
}

impl RNode {
    fn has_children(&self) -> bool {
        self.ch
            .as_ref()
            .is_some_and(|c| c.iter().any(|x| x.is_some()))
    }
    fn child_exists(&self, i: usize) -> bool {
        self.ch.as_ref().is_some_and(|c| c[i].is_some())
    }
}

struct RefTree {
    root: Option<Box<RNode>>,
    size: usize,
    m: SensorModel,
}

impl RefTree {
    fn search(&self, key: OcTreeKey) -> Option<&RNode> {
        let mut n = self.root.as_deref()?;
        for level in (0..16).rev() {
            let pos = key.child_index(level);
            if n.child_exists(pos) {
                n = n.ch.as_ref().unwrap()[pos].as_deref().unwrap();
            } else if !n.has_children() {
                return Some(n);
            } else {
                return None;
            }
        }
        Some(n)
    }

    fn update_node(&mut self, key: OcTreeKey, u: f32, lazy: bool) {
        if let Some(leaf) = self.search(key) {
            if (u >= 0.0 && leaf.v >= self.m.clamp_max) || (u <= 0.0 && leaf.v <= self.m.clamp_min)
            {
                return;
            }
        }
        let mut created = false;
        if self.root.is_none() {
            self.root = Some(Box::default());
            self.size += 1;
            created = true;
        }
        let m = self.m;
        let mut size = self.size;
        rec(
            self.root.as_mut().unwrap(),
            created,
            key,
            0,
            u,
            lazy,
            &mut size,
            &m,
        );
        self.size = size;
    }
}

#[allow(clippy::too_many_arguments)]
fn rec(
    node: &mut RNode,
    just_created: bool,
    key: OcTreeKey,
    depth: u32,
    u: f32,
    lazy: bool,
    size: &mut usize,
    m: &SensorModel,
) {
    if depth < 16 {
        let pos = key.child_index(15 - depth);
        let mut created = false;
        if !node.child_exists(pos) {
            if !node.has_children() && !just_created {
                // expandNode
                let v = node.v;
                let mut c: Children = Box::default();
                for x in c.iter_mut() {
                    *x = Some(Box::new(RNode { v, ch: None }));
                }
                node.ch = Some(c);
                *size += 8;
            } else {
                let c = node.ch.get_or_insert_with(Box::default);
                c[pos] = Some(Box::default());
                *size += 1;
                created = true;
            }
        }
        rec(
            node.ch.as_mut().unwrap()[pos].as_mut().unwrap(),
            created,
            key,
            depth + 1,
            u,
            lazy,
            size,
            m,
        );
        if !lazy {
            // pruneNode or updateOccupancyChildren
            let c = node.ch.as_ref().unwrap();
            let collapsible = c
                .iter()
                .all(|x| x.as_ref().is_some_and(|n| !n.has_children()))
                && c.iter()
                    .all(|x| x.as_ref().unwrap().v == c[0].as_ref().unwrap().v);
            if collapsible {
                node.v = c[0].as_ref().unwrap().v;
                node.ch = None;
                *size -= 8;
            } else {
                let mut mx = -f32::MAX;
                for n in c.iter().flatten() {
                    if n.v > mx {
                        mx = n.v;
                    }
                }
                node.v = mx;
            }
        }
    } else {
        node.v = m.apply(node.v, u);
    }
}

/// Pre-order (depth, centre key, log-odds, leaf) of the reference tree.
fn ref_nodes(t: &RefTree) -> Vec<(u32, OcTreeKey, u32, bool)> {
    fn walk(n: &RNode, d: u32, k: [u16; 3], out: &mut Vec<(u32, OcTreeKey, u32, bool)>) {
        let leaf = !n.has_children();
        let ck = if d >= 16 {
            OcTreeKey(k)
        } else {
            let h = 1u16 << (15 - d);
            OcTreeKey([k[0] | h, k[1] | h, k[2] | h])
        };
        out.push((d, ck, n.v.to_bits(), leaf));
        if let Some(c) = &n.ch {
            for (i, x) in c.iter().enumerate() {
                if let Some(x) = x {
                    let half = 1u16 << (15 - d);
                    let mut kk = k;
                    for (a, v) in kk.iter_mut().enumerate() {
                        if (i >> a) & 1 == 1 {
                            *v += half;
                        }
                    }
                    walk(x, d + 1, kk, out);
                }
            }
        }
    }
    let mut out = Vec::new();
    if let Some(r) = &t.root {
        walk(r, 0, [0; 3], &mut out);
    }
    out
}

fn fast_nodes(t: &Octree) -> Vec<(u32, OcTreeKey, u32, bool)> {
    let mut v = Vec::new();
    t.for_each_node(|n| {
        let key = if n.depth == 0 {
            OcTreeKey([32768; 3])
        } else {
            n.key
        };
        v.push((n.depth, key, n.log_odds.to_bits(), n.is_leaf))
    });
    v
}

fn fix_root(mut v: Vec<(u32, OcTreeKey, u32, bool)>) -> Vec<(u32, OcTreeKey, u32, bool)> {
    if let Some(r) = v.first_mut() {
        r.1 = OcTreeKey([32768; 3]);
    }
    v
}

/// OctoMap `insertPointCloud` on the reference tree (hash sets, shuffled order).
#[allow(clippy::too_many_arguments)]
fn ref_insert(
    t: &mut RefTree,
    helper: &Octree,
    pts: &[[f32; 3]],
    origin: [f32; 3],
    maxrange: f64,
    discretize: bool,
    lazy: bool,
    seed: u64,
) {
    let coder = helper.coder();
    let mut scan: Vec<[f32; 3]> = pts.to_vec();
    if discretize {
        let mut seen = HashSet::new();
        scan.clear();
        for p in pts {
            let k = coder.point_to_key(*p).unwrap();
            if seen.insert(k) {
                scan.push(coder.key_to_point(k));
            }
        }
    }
    let mut free = HashSet::new();
    let mut occ = HashSet::new();
    for p in &scan {
        let d = [p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]];
        let norm = ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) as f64).sqrt();
        if maxrange < 0.0 || norm <= maxrange {
            free.extend(helper.compute_ray_keys(origin, *p).unwrap());
            occ.insert(coder.point_to_key(*p).unwrap());
        } else {
            let l = norm as f32;
            let dir = [d[0] / l, d[1] / l, d[2] / l];
            let mr = maxrange as f32;
            let e = [
                origin[0] + dir[0] * mr,
                origin[1] + dir[1] * mr,
                origin[2] + dir[2] * mr,
            ];
            free.extend(helper.compute_ray_keys(origin, e).unwrap());
        }
    }
    let mut free: Vec<OcTreeKey> = free.into_iter().filter(|k| !occ.contains(k)).collect();
    let mut occ: Vec<OcTreeKey> = occ.into_iter().collect();
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    free.shuffle(&mut rng);
    occ.shuffle(&mut rng);
    for k in free {
        t.update_node(k, t.m.miss, lazy);
    }
    for k in occ {
        t.update_node(k, t.m.hit, lazy);
    }
}

fn random_scan(rng: &mut rand::rngs::StdRng, n: usize, extent: f32) -> ([f32; 3], Vec<[f32; 3]>) {
    let origin = [
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-0.5..0.5),
    ];
    let mut pts = Vec::with_capacity(n);
    for _ in 0..n {
        // mix of a "wall", a "floor" and scattered points so regions saturate and prune
        let p = match rng.random_range(0..3) {
            0 => [
                extent,
                rng.random_range(-extent..extent),
                rng.random_range(-1.0..2.0),
            ],
            1 => [
                rng.random_range(-extent..extent),
                rng.random_range(-extent..extent),
                -1.0,
            ],
            _ => [
                rng.random_range(-extent..extent),
                rng.random_range(-extent..extent),
                rng.random_range(-2.0..2.0),
            ],
        };
        pts.push(p);
    }
    (origin, pts)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn fast_path_equals_reference(
        seed in any::<u64>(),
        res in prop::sample::select(vec![0.1f64, 0.25, 0.5]),
        scans in 1usize..4,
        lazy in any::<bool>(),
        discretize in any::<bool>(),
        maxrange in prop::sample::select(vec![-1.0f64, 3.0, 6.5]),
        model_kind in 0u8..4,
        threads in prop::sample::select(vec![1usize, 2, 4]),
    ) {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let mut fast = Octree::new(res).unwrap();
        // with threads the batch is written as subtrees in parallel
        fast.set_threads(threads).unwrap();
        let model = match model_kind {
            // saturates after one or two updates: many aborts and prunes
            0 => SensorModel::from_probabilities(0.97, 0.12, 0.12, 0.97, 0.5).unwrap(),
            // hits and misses both clamp to 0: mixed bricks collapse
            1 => SensorModel::from_probabilities(0.7, 0.4, 0.5, 0.5, 0.5).unwrap(),
            // apply(0, hit) = -0.0 and apply(0, miss) = +0.0 compare equal
            // with different bits: the general path must build fresh nodes
            2 => SensorModel {
                hit: 0.85,
                miss: 0.0,
                clamp_min: -2.0,
                clamp_max: -0.0,
                occ_threshold: -1.0,
            },
            _ => SensorModel::default(),
        };
        fast.set_sensor_model(model);
        let mut reference = RefTree { root: None, size: 0, m: model };
        for s in 0..scans {
            // mix lazy and eager scans: untouched lazy inner nodes must stay as they are
            let lazy = if s == 0 { lazy } else { rng.random_bool(0.5) };
            let (origin, pts) = random_scan(&mut rng, 150, 5.0);
            fast.insert_point_cloud(&pts, origin, maxrange, discretize, lazy).unwrap();
            ref_insert(&mut reference, &fast, &pts, origin, maxrange, discretize, lazy, seed ^ s as u64);
            prop_assert_eq!(fast.num_nodes(), reference.size);
            prop_assert_eq!(fix_root(fast_nodes(&fast)), fix_root(ref_nodes(&reference)));
        }
    }

    #[test]
    fn insert_ray_equals_reference(seed in any::<u64>(), res in prop::sample::select(vec![0.1f64, 0.3])) {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let model = SensorModel::from_probabilities(0.97, 0.12, 0.12, 0.97, 0.5).unwrap();
        let mut fast = Octree::new(res).unwrap();
        fast.set_sensor_model(model);
        let mut reference = RefTree { root: None, size: 0, m: model };
        let (origin, pts) = random_scan(&mut rng, 200, 3.0);
        for p in &pts {
            fast.insert_ray(origin, *p, -1.0, false).unwrap();
            for k in fast.compute_ray_keys(origin, *p).unwrap() {
                reference.update_node(k, model.miss, false);
            }
            reference.update_node(fast.coder().point_to_key(*p).unwrap(), model.hit, false);
        }
        prop_assert_eq!(fast.num_nodes(), reference.size);
        prop_assert_eq!(fix_root(fast_nodes(&fast)), fix_root(ref_nodes(&reference)));
    }
}
