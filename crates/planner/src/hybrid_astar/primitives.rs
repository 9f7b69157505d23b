//! Motion primitives: arcs (and turns on the spot) in the body frame, with the sub-poses at
//! which they are collision-checked and the poses they add to the output.
use super::HybridAStarConfig;
use crate::curves::{advance, Steer};

#[derive(Debug, Clone)]
pub(super) struct Primitive {
    /// +1, −1 or 0 (on the spot).
    pub(super) dir: i8,
    /// Signed curvature (1/m); 0 for straight and on-the-spot turns.
    pub(super) kappa: f64,
    /// Translation length (m).
    pub(super) length: f64,
    /// Intermediate and final relative poses at the collision-check spacing.
    pub(super) sub: Vec<[f64; 3]>,
    /// `(sin, cos)` of each `sub` pose's heading change.
    pub(super) sub_sc: Vec<(f64, f64)>,
    /// Intermediate and final relative poses at the output spacing.
    pub(super) out: Vec<[f64; 3]>,
    /// Base cost (length, reverse, steering, turn); switch and steering change are added later.
    pub(super) cost: f64,
    /// Runs of `sub`, in order and tiling it, each with discs that hold the footprint's cover
    /// discs at every pose of the run ([`Cover`]); empty for a single-pose primitive.
    pub(super) covers: Vec<Cover>,
}

/// The cover discs of a checker's footprint ([`crate::CollisionChecker::cover_discs`]):
/// centres in the body frame and their radius (m).
#[derive(Debug, Clone)]
pub(super) struct DiscSet {
    pub(super) centres: Vec<[f64; 2]>,
    pub(super) radius: f64,
}

/// A run of a primitive's checked poses, `sub[..end]` after the previous run, and per cover
/// disc `[x, y, reach]` in the primitive's start frame: at every pose of the run that disc lies
/// within `reach` of `(x, y)`. When the grid is clear within `reach` of every such point, every
/// pose of the run is free, decided from a few distance-transform look-ups instead of a check
/// per pose.
#[derive(Debug, Clone)]
pub(super) struct Cover {
    pub(super) end: usize,
    pub(super) discs: Vec<[f64; 3]>,
}

/// Largest spread (m) of one disc's centres over a run, as a multiple of the disc radius:
/// longer runs need more clearance to pass, shorter ones more look-ups.
const RUN_SPREAD: f64 = 1.0;

/// Splits the poses `sub` into runs whose cover discs each stay within [`RUN_SPREAD`] radii of
/// a point, and bounds them ([`Cover`]): per disc, the centre of the run's bounding box and its
/// half diagonal (every centre of the run lies that close). Linear in the poses: the search
/// builds its primitives afresh, so a replan pays for this.
pub(super) fn covers(sub: &[[f64; 3]], discs: &DiscSet) -> Vec<Cover> {
    if sub.len() < 2 {
        return Vec::new();
    }
    // where each disc is at each pose, in the primitive's start frame
    let at: Vec<Vec<[f64; 2]>> = sub
        .iter()
        .map(|&[x, y, th]| {
            let (s, c) = th.sin_cos();
            discs
                .centres
                .iter()
                .map(|&[bx, by]| [x + c * bx - s * by, y + s * bx + c * by])
                .collect()
        })
        .collect();
    let half_diag = |b: &[[f64; 4]]| {
        b.iter()
            .map(|&[x0, y0, x1, y1]| 0.5 * (x1 - x0).hypot(y1 - y0))
            .fold(0.0, f64::max)
    };
    let grow = |b: &mut [[f64; 4]], k: usize| {
        for (bb, p) in b.iter_mut().zip(&at[k]) {
            *bb = [
                bb[0].min(p[0]),
                bb[1].min(p[1]),
                bb[2].max(p[0]),
                bb[3].max(p[1]),
            ];
        }
    };
    let limit = RUN_SPREAD * discs.radius;
    let mut out = Vec::new();
    let mut k0 = 0;
    while k0 < sub.len() {
        let mut boxes: Vec<[f64; 4]> = at[k0].iter().map(|p| [p[0], p[1], p[0], p[1]]).collect();
        let mut k1 = k0 + 1;
        while k1 < sub.len() {
            let mut wider = boxes.clone();
            grow(&mut wider, k1);
            if half_diag(&wider) > limit {
                break;
            }
            boxes = wider;
            k1 += 1;
        }
        out.push(Cover {
            end: k1,
            discs: boxes
                .iter()
                .map(|&[x0, y0, x1, y1]| {
                    let spread = 0.5 * (x1 - x0).hypot(y1 - y0);
                    // a little slack for the rounding of the transform at run time
                    [
                        0.5 * (x0 + x1),
                        0.5 * (y0 + y1),
                        discs.radius + spread + 1e-9,
                    ]
                })
                .collect(),
        });
        k0 = k1;
    }
    out
}

/// `p ⊕ d`: a relative pose applied to a world pose.
#[inline]
pub(super) fn compose(p: [f64; 3], d: [f64; 3]) -> [f64; 3] {
    compose_sc(p, p[2].sin_cos(), d)
}

/// [`compose`] with `(sin, cos)` of `p`'s heading already known.
#[inline]
pub(super) fn compose_sc(p: [f64; 3], (s, c): (f64, f64), d: [f64; 3]) -> [f64; 3] {
    [
        p[0] + c * d[0] - s * d[1],
        p[1] + s * d[0] + c * d[1],
        p[2] + d[2],
    ]
}

/// Lengths of each motion's primitives relative to the nominal step, shortest first: longer
/// ones are used where the nominal one ends in its own bin, shorter ones where it collides.
const LENGTH_SCALES: [f64; 5] = [0.25, 0.5, 1.0, 2.0, 4.0];

/// Every motion's primitives: per motion (direction and curvature, or a turn on the spot) one
/// family of [`LENGTH_SCALES`] × `step` long primitives, shortest first (those shorter than the
/// check spacing left out); returns the primitives and the families' indices into them.
/// `swept` and `straight`: the cover discs of the checkers that check turning and straight
/// motions.
pub(super) fn primitive_set(
    cfg: &HybridAStarConfig,
    step: f64,
    check_step: f64,
    spacing: &Spacing,
    (swept, straight): (&DiscSet, &DiscSet),
) -> (Vec<Primitive>, Vec<Vec<usize>>) {
    let kappa_max = cfg.model.max_curvature();
    let mut prims = Vec::new();
    let mut families = Vec::new();
    let dirs: &[i8] = if cfg.allow_reverse { &[1, -1] } else { &[1] };
    let k = cfg.curvature_steps as i32;
    for &dir in dirs {
        for i in -k..=k {
            let kappa = kappa_max * i as f64 / k as f64;
            let mut family = Vec::new();
            for v in LENGTH_SCALES {
                let len = step * v;
                if v < 1.0 && len < check_step {
                    continue;
                }
                family.push(prims.len());
                let discs = if kappa == 0.0 { straight } else { swept };
                let mut p = Primitive::arc(cfg, dir, kappa, kappa_max, len, spacing);
                p.covers = covers(&p.sub, discs);
                prims.push(p);
            }
            families.push(family);
        }
    }
    if cfg.model.turns_in_place() {
        for sign in [1.0, -1.0] {
            let mut family = Vec::new();
            for v in LENGTH_SCALES {
                let turn = sign * cfg.turn_in_place_step * v;
                let n = spacing.turn_steps(turn);
                let sub: Vec<[f64; 3]> = (1..=n)
                    .map(|j| [0.0, 0.0, turn * j as f64 / n as f64])
                    .collect();
                family.push(prims.len());
                prims.push(Primitive {
                    dir: 0,
                    kappa: 0.0,
                    length: 0.0,
                    out: sub.clone(),
                    sub_sc: sub.iter().map(|d| d[2].sin_cos()).collect(),
                    covers: covers(&sub, swept),
                    sub,
                    cost: cfg.costs.turn_in_place * turn.abs(),
                });
            }
            families.push(family);
        }
    }
    (prims, families)
}

/// How densely a motion must be collision-checked for the planner's sweep margin to cover it
/// (see [`super::HybridAStar::sweep_margin`]): the margin covers a footprint point moving up to
/// `budget` metres between two checked poses. On an arc of curvature `κ` a point at distance
/// `ρ` from the rotation centre moves `Δs·(1 + ρ|κ|)` while the centre moves `Δs`; on the spot
/// it moves `ρ·Δθ`. A straight motion shorter than the footprint sweeps exactly the union of
/// its two end rectangles, so it needs its end pose only (with the nominal footprint).
#[derive(Debug, Clone, Copy)]
pub(super) struct Spacing {
    /// Largest displacement of a footprint point between checked poses (m).
    pub(super) budget: f64,
    /// Circumscribed radius of the nominal footprint about the rotation centre (m).
    pub(super) radius: f64,
    /// Longest straight step between checked poses (m): just under the footprint's length.
    pub(super) straight: f64,
}

impl Spacing {
    /// Checked steps for `len` metres at curvature `kappa` (straight for `0`).
    pub(super) fn steps(&self, len: f64, kappa: f64) -> usize {
        let n = if kappa == 0.0 {
            len / self.straight
        } else {
            len * (1.0 + self.radius * kappa.abs()) / self.budget
        };
        (n.ceil() as usize).max(1)
    }

    /// Checked steps for turning `turn` radians on the spot.
    pub(super) fn turn_steps(&self, turn: f64) -> usize {
        ((turn.abs() * self.radius / self.budget).ceil() as usize).max(1)
    }
}

impl Primitive {
    /// An arc (straight for `kappa = 0`) of `len` metres driven in direction `dir`.
    pub(super) fn arc(
        cfg: &HybridAStarConfig,
        dir: i8,
        kappa: f64,
        kappa_max: f64,
        len: f64,
        spacing: &Spacing,
    ) -> Self {
        let at = |s: f64| {
            if kappa.abs() < 1e-12 {
                advance([0.0; 3], Steer::Straight, s, 1.0)
            } else {
                let r = 1.0 / kappa.abs();
                let steer = if kappa > 0.0 {
                    Steer::Left
                } else {
                    Steer::Right
                };
                advance([0.0; 3], steer, s, r)
            }
        };
        let n = spacing.steps(len, if kappa.abs() < 1e-12 { 0.0 } else { kappa });
        let sub: Vec<[f64; 3]> = (1..=n)
            .map(|j| at(len * j as f64 / n as f64 * dir as f64))
            .collect();
        let m = ((len / cfg.output_step).ceil() as usize)
            .max((len * kappa.abs() / 5f64.to_radians()).ceil() as usize)
            .max(1);
        let out = (1..=m)
            .map(|j| at(len * j as f64 / m as f64 * dir as f64))
            .collect();
        let mut cost = len * if dir < 0 { cfg.costs.reverse } else { 1.0 };
        cost += cfg.costs.steering * len * kappa.abs() / kappa_max;
        Self {
            dir,
            kappa,
            length: len,
            sub_sc: sub.iter().map(|d| d[2].sin_cos()).collect(),
            sub,
            out,
            cost,
            covers: Vec::new(),
        }
    }
}
