//! The write path of a batch: sorted bricks applied to the tree in one
//! ordered depth-first pass, OctoMap's `updateNode` for every cell of the
//! batch with its early aborts, expansions and prune-or-max steps (see the
//! `insert` module docs for why one ordered pass equals OctoMap's order).
//!
//! Above depth 13 the sorted brick slices are split among the children;
//! below it each brick is applied with bit masks, and a subtree that does
//! not exist yet is written directly in its final, pruned form (every leaf
//! in it gets `apply(0, hit|miss)`, so prune-or-max only depends on which
//! leaves are present and of which kind).
//!
//! With threads the pass is cut into disjoint subtrees of about equal
//! numbers of bricks: the levels above them are opened serially, the
//! subtrees are written in parallel ([`Part`]: in place, new groups beside
//! the arena), stitched into the arena, and the levels above get their
//! prune-or-max step last, bottom-up. Each subtree's result depends only on
//! its own bricks and nodes, so the tree is the same for every thread count.

use rayon::prelude::*;

use crate::brick::Brick;
use crate::sensor::SensorModel;
use crate::slots::{shared_view, Part, Slots, Written};
use crate::tree::{Node, Octree, LEAF, MAX_SLOTS};
use crate::OctreeError;

/// Which update kinds may still change a subtree (see the early abort of
/// `updateNode`): inside a known leaf at a clamp one kind becomes a no-op.
#[derive(Clone, Copy, Debug)]
struct Filt {
    hit: bool,
    miss: bool,
}

impl Filt {
    const ALL: Filt = Filt {
        hit: true,
        miss: true,
    };
}

/// Values of freshly created leaves, for building new subtrees directly.
#[derive(Clone, Copy)]
struct Fresh {
    /// `apply(0, hit)`.
    vh: f32,
    /// `apply(0, miss)`.
    vm: f32,
    /// The larger of the two.
    vmax: f32,
    /// `vh == vm` (then also bit-identical).
    uni: bool,
    /// Lazy insertion: inner nodes keep 0 and nothing is pruned.
    lazy: bool,
}

impl Fresh {
    /// Max of the new leaves below a node, given which kinds occur.
    #[inline]
    fn val(&self, any_h: bool, any_m: bool) -> f32 {
        match (any_h, any_m) {
            (true, true) => self.vmax,
            (true, false) => self.vh,
            _ => self.vm,
        }
    }

    /// A new node whose leaves are the bits of (`h`, `m`) collapses iff all
    /// `full` leaves exist with one value.
    #[inline]
    fn pruned(&self, h: u64, m: u64, full: u64) -> bool {
        !self.lazy && (h | m) == full && (h == 0 || m == 0 || self.uni)
    }
}

/// The updates pending in the subtree of one node above depth 13.
#[derive(Clone, Copy)]
enum Pending<'a> {
    /// Bricks (sorted by code) below a node of depth < 13.
    Bricks(&'a [Brick]),
    /// The brick of one depth-13 node.
    Brick(&'a Brick),
}

/// Whether brick `b` holds an update of a kind that `f` lets through.
fn has(b: &Brick, f: Filt) -> bool {
    b.occ
        .iter()
        .zip(b.free.iter())
        .any(|(o, fr)| (f.hit && *o != 0) || (f.miss && *fr != 0))
}

impl<'a> Pending<'a> {
    /// Number of bricks pending.
    fn len(&self) -> usize {
        match *self {
            Pending::Bricks(bs) => bs.len(),
            Pending::Brick(_) => 1,
        }
    }

    /// Number of cells pending.
    fn cells(&self) -> usize {
        let bits = |b: &Brick| -> usize {
            (0..8)
                .map(|w| (b.occ[w] | b.free[w]).count_ones() as usize)
                .sum()
        };
        match *self {
            Pending::Bricks(bs) => bs.iter().map(bits).sum(),
            Pending::Brick(b) => bits(b),
        }
    }

    fn any(&self, f: Filt) -> bool {
        match *self {
            Pending::Bricks(bs) => bs.iter().any(|b| has(b, f)),
            Pending::Brick(b) => has(b, f),
        }
    }

    /// Split the bricks below a node at `depth` < 13 among its 8 children.
    fn children(&self, depth: u32, f: Filt) -> [Option<Pending<'a>>; 8] {
        let mut out = [None; 8];
        let filtered = !(f.hit && f.miss);
        if let Pending::Bricks(bs) = *self {
            let shift = 3 * (12 - depth);
            let mut i = 0;
            while i < bs.len() {
                let c = ((bs[i].code >> shift) & 7) as usize;
                let mut j = i + 1;
                while j < bs.len() && ((bs[j].code >> shift) & 7) as usize == c {
                    j += 1;
                }
                let p = if depth == 12 {
                    Pending::Brick(&bs[i])
                } else {
                    Pending::Bricks(&bs[i..j])
                };
                if !filtered || p.any(f) {
                    out[c] = Some(p);
                }
                i = j;
            }
        }
        out
    }
}

/// Batches with fewer bricks are written serially even with threads.
const PARALLEL_MIN_BRICKS: usize = 16;

/// A subtree written by one thread in a parallel pass.
struct Task<'p> {
    slot: usize,
    depth: u32,
    created: bool,
    p: Pending<'p>,
    f: Filt,
}

/// The levels above the tasks, in post-order, for the last, bottom-up step.
enum Step {
    /// The next task's subtree.
    Task,
    /// A subtree where nothing can change.
    Nothing,
    /// Node `slot`, after its `kids` pending children.
    Up { slot: usize, kids: usize },
}

impl Octree {
    /// Apply one batch of de-duplicated updates in a single depth-first pass.
    /// `bricks` must be sorted by code with unique codes.
    pub(crate) fn apply_bricks(&mut self, bricks: &[Brick], lazy: bool) -> Result<(), OctreeError> {
        if bricks.is_empty() {
            return Ok(());
        }
        // each brick can add at most 13 + 1 + 8 + 64 groups of <= 9 slots (x2 for moves)
        let worst = bricks.len().saturating_mul(86 * 9 * 2);
        if self.nodes.len().saturating_add(worst) > MAX_SLOTS {
            return Err(OctreeError::CapacityExceeded);
        }
        let mut created = false;
        if !self.has_root() {
            self.nodes[0] = Node {
                val: 0.0,
                child: LEAF,
            };
            self.root_exists = true;
            self.num_nodes += 1;
            created = true;
        }
        let (model, fresh) = (self.model, self.fresh(lazy));
        let all = Pending::Bricks(bricks);
        match self.pool.clone() {
            Some(pool) if bricks.len() >= PARALLEL_MIN_BRICKS => {
                let grain = bricks.len().div_ceil(8 * self.threads);
                let mut tasks = Vec::new();
                let mut steps = Vec::new();
                let mut w = Writer::new(self, model, fresh, lazy);
                w.plan(0, 0, created, all, Filt::ALL, grain, &mut tasks, &mut steps);
                let touched = self.write_parts(&pool, &tasks, model, fresh, lazy);
                self.finish_upper(&steps, touched, lazy);
            }
            _ => {
                Writer::new(self, model, fresh, lazy).apply_rec(0, 0, created, all, Filt::ALL);
            }
        }
        Ok(())
    }

    /// Write the tasks' subtrees in parallel, then stitch what they made
    /// into the arena; returns whether each task changed anything.
    fn write_parts(
        &mut self,
        pool: &rayon::ThreadPool,
        tasks: &[Task<'_>],
        model: SensorModel,
        fresh: Option<Fresh>,
        lazy: bool,
    ) -> Vec<bool> {
        // free groups are shared out by brick count, so parts reuse them
        let total: usize = tasks.iter().map(|t| t.p.len()).sum::<usize>().max(1);
        let counts = self.free_count;
        let gifts: Vec<[Vec<u32>; 9]> = tasks
            .iter()
            .map(|t| {
                let want = std::array::from_fn(|k| counts[k] * t.p.len() / total);
                self.take_free(&want)
            })
            .collect();
        let view = shared_view(&mut self.nodes);
        let done: Vec<(bool, Written)> = pool.install(|| {
            tasks
                .par_iter()
                .zip(gifts)
                .map(|(t, free)| {
                    // room for the groups a subtree makes, to spare the reallocations
                    let cells = t.p.cells();
                    let room = if t.created {
                        cells + cells / 4
                    } else {
                        cells / 8
                    };
                    let mut part = Part::new(view, free, room);
                    let touched = Writer::new(&mut part, model, fresh, lazy)
                        .apply_rec(t.slot, t.depth, t.created, t.p, t.f);
                    (touched, part.finish())
                })
                .collect()
        });
        let (touched, parts): (Vec<bool>, Vec<Written>) = done.into_iter().unzip();
        self.stitch(parts);
        touched
    }

    /// The prune-or-max step of the levels above the tasks, bottom-up.
    fn finish_upper(&mut self, steps: &[Step], touched: Vec<bool>, lazy: bool) {
        let mut results = touched.into_iter();
        let mut stack: Vec<bool> = Vec::new();
        for step in steps {
            let t = match *step {
                Step::Task => results.next().unwrap_or(false),
                Step::Nothing => false,
                Step::Up { slot, kids } => {
                    let at = stack.len().saturating_sub(kids);
                    let t = stack.drain(at..).fold(false, |a, b| a | b);
                    if t && !lazy {
                        self.prune_or_max(slot);
                    }
                    t
                }
            };
            stack.push(t);
        }
    }

    /// Leaf values for the build path of fresh subtrees, or `None` for
    /// sensor models where `apply(0, hit)` and `apply(0, miss)` compare
    /// equal with different bits (or are NaN); the general path handles those.
    fn fresh(&self, lazy: bool) -> Option<Fresh> {
        let vh = self.model.apply(0.0, self.model.hit);
        let vm = self.model.apply(0.0, self.model.miss);
        if vh.is_nan() || vm.is_nan() || (vh == vm && vh.to_bits() != vm.to_bits()) {
            return None;
        }
        Some(Fresh {
            vh,
            vm,
            vmax: if vm > vh { vm } else { vh },
            uni: vh == vm,
            lazy,
        })
    }
}

/// The write path over any [`Slots`]: the tree itself, or one [`Part`].
struct Writer<'s, S: Slots> {
    s: &'s mut S,
    model: SensorModel,
    fresh: Option<Fresh>,
    lazy: bool,
}

impl<'s, S: Slots> Writer<'s, S> {
    fn new(s: &'s mut S, model: SensorModel, fresh: Option<Fresh>, lazy: bool) -> Self {
        Writer {
            s,
            model,
            fresh,
            lazy,
        }
    }

    /// Apply the updates `p` below node `n` at `depth` (`created`: `n` was
    /// just made); true if anything below changed.
    fn apply_rec(&mut self, n: usize, depth: u32, created: bool, p: Pending<'_>, f: Filt) -> bool {
        if let Pending::Brick(b) = p {
            return self.update_brick(n, created, b, f);
        }
        let Some((kids, f)) = self.open_upper(n, created, p, depth, f) else {
            return false;
        };
        let (g, mask, new) = self.open_children(n, want_of(&kids));
        let mut touched = false;
        for (c, sub) in kids.into_iter().enumerate() {
            let Some(sub) = sub else { continue };
            let ci = g + 1 + (mask & ((1u8 << c) - 1)).count_ones() as usize;
            touched |= self.apply_rec(ci, depth + 1, (new >> c) & 1 == 1, sub, f);
        }
        if touched && !self.lazy {
            self.s.prune_or_max(n);
        }
        touched
    }

    /// `apply_rec` for the levels above subtrees of at most `grain` bricks:
    /// those become `tasks`, and `steps` records the levels above them.
    #[allow(clippy::too_many_arguments)]
    fn plan<'p>(
        &mut self,
        n: usize,
        depth: u32,
        created: bool,
        p: Pending<'p>,
        f: Filt,
        grain: usize,
        tasks: &mut Vec<Task<'p>>,
        steps: &mut Vec<Step>,
    ) {
        if matches!(p, Pending::Brick(_)) || p.len() <= grain {
            tasks.push(Task {
                slot: n,
                depth,
                created,
                p,
                f,
            });
            steps.push(Step::Task);
            return;
        }
        let Some((kids, f)) = self.open_upper(n, created, p, depth, f) else {
            steps.push(Step::Nothing);
            return;
        };
        let (g, mask, new) = self.open_children(n, want_of(&kids));
        let mut count = 0;
        for (c, sub) in kids.into_iter().enumerate() {
            let Some(sub) = sub else { continue };
            let ci = g + 1 + (mask & ((1u8 << c) - 1)).count_ones() as usize;
            self.plan(
                ci,
                depth + 1,
                (new >> c) & 1 == 1,
                sub,
                f,
                grain,
                tasks,
                steps,
            );
            count += 1;
        }
        steps.push(Step::Up {
            slot: n,
            kids: count,
        });
    }

    /// The known-leaf step of `updateNode` above depth 13 (see
    /// `open_node`), then the split of `p` among the children; `None`:
    /// nothing below can change.
    #[allow(clippy::type_complexity)]
    fn open_upper<'p>(
        &mut self,
        n: usize,
        created: bool,
        p: Pending<'p>,
        depth: u32,
        mut f: Filt,
    ) -> Option<([Option<Pending<'p>>; 8], Filt)> {
        let node = self.s.get(n);
        if node.child == LEAF && !created {
            // known (possibly pruned) leaf: updates at its clamp are no-ops;
            // expand only if something would really change (updateNode + expandNode)
            let f2 = self.unsaturated(node.val, f);
            if !p.any(f2) {
                return None;
            }
            f = f2;
            self.s.expand_node(n);
        }
        Some((p.children(depth, f), f))
    }

    /// `f` without the update kinds a known leaf of value `v` is saturated
    /// for (the early abort of `updateNode`).
    #[inline]
    fn unsaturated(&self, v: f32, f: Filt) -> Filt {
        Filt {
            hit: f.hit && !self.model.saturated(v, self.model.hit),
            miss: f.miss && !self.model.saturated(v, self.model.miss),
        }
    }

    #[inline]
    fn set_val(&mut self, n: usize, val: f32) {
        let child = self.s.get(n).child;
        self.s.put(n, Node { val, child });
    }

    #[inline]
    fn set_child(&mut self, n: usize, child: u32) {
        let val = self.s.get(n).val;
        self.s.put(n, Node { val, child });
    }

    /// The known-leaf step of `updateNode` for an inner level: a known
    /// (possibly pruned) leaf drops the update kinds it is saturated for and
    /// is expanded only if a remaining kind is pending below it. `None`:
    /// nothing below can change.
    #[inline]
    fn open_node(
        &mut self,
        n: usize,
        created: bool,
        any_h: bool,
        any_m: bool,
        f: Filt,
    ) -> Option<Filt> {
        let node = self.s.get(n);
        if created || node.child != LEAF {
            return Some(f);
        }
        let f2 = self.unsaturated(node.val, f);
        if !((f2.hit && any_h) || (f2.miss && any_m)) {
            return None;
        }
        self.s.expand_node(n);
        Some(f2)
    }

    /// Make the children in `want` exist (new ones as unknown leaves);
    /// returns (group, child mask, newly created children).
    #[inline]
    fn open_children(&mut self, n: usize, want: u8) -> (usize, u8, u8) {
        let new = self.s.ensure_children(
            n,
            want,
            Node {
                val: 0.0,
                child: LEAF,
            },
        );
        self.s.count((new.count_ones() as usize) as isize);
        let g = self.s.get(n).child as usize;
        (g, self.s.get(g).child as u8, new)
    }

    /// Apply a brick's updates below depth-13 node `n` (the three lowest
    /// levels without the generic recursion; same steps as `apply_rec`).
    fn update_brick(&mut self, n: usize, created: bool, b: &Brick, f: Filt) -> bool {
        if created {
            if let Some(fr) = self.fresh {
                if self.build_brick(n, b, f, fr) {
                    return true;
                }
            }
        }
        let any_h = b.occ.iter().any(|&x| x != 0);
        let any_m = b.free.iter().any(|&x| x != 0);
        let Some(f) = self.open_node(n, created, any_h, any_m, f) else {
            return false;
        };
        let mut h = [0u64; 8];
        let mut m = [0u64; 8];
        let mut want = 0u8;
        for w in 0..8 {
            h[w] = if f.hit { b.occ[w] } else { 0 };
            m[w] = if f.miss { b.free[w] } else { 0 };
            if h[w] | m[w] != 0 {
                want |= 1 << w;
            }
        }
        let (g, mask, new) = self.open_children(n, want);
        let mut touched = false;
        for w in 0..8 {
            if (want >> w) & 1 == 0 {
                continue;
            }
            let ci = g + 1 + (mask & ((1u8 << w) - 1)).count_ones() as usize;
            touched |= self.update_word(ci, (new >> w) & 1 == 1, h[w], m[w], f);
        }
        if touched && !self.lazy {
            self.s.prune_or_max(n);
        }
        touched
    }

    /// Depth-14 node `n`: leaves `h` (hits) and `m` (misses), bit `8 j + c`
    /// = grandchild `j`, leaf `c`. Like `Pending::Word`, not filtered by `f`.
    fn update_word(&mut self, n: usize, created: bool, h: u64, m: u64, f: Filt) -> bool {
        if created {
            if let Some(fr) = self.fresh {
                let added = self.build_word(n, h, m, fr);
                self.s.count(added as isize);
                return true;
            }
        }
        let Some(f) = self.open_node(n, created, h != 0, m != 0, f) else {
            return false;
        };
        let mut want = 0u8;
        for j in 0..8 {
            if ((h | m) >> (8 * j)) & 0xff != 0 {
                want |= 1 << j;
            }
        }
        let (g, mask, new) = self.open_children(n, want);
        let mut touched = false;
        for j in 0..8 {
            if (want >> j) & 1 == 0 {
                continue;
            }
            let ci = g + 1 + (mask & ((1u8 << j) - 1)).count_ones() as usize;
            let (hb, mb) = ((h >> (8 * j)) as u8, (m >> (8 * j)) as u8);
            touched |= self.update_byte(ci, (new >> j) & 1 == 1, hb, mb, f);
        }
        if touched && !self.lazy {
            self.s.prune_or_max(n);
        }
        touched
    }

    /// Depth-15 node `n` with leaf bits `h` (hits) and `m` (misses); the
    /// leaves get `updateNodeLogOdds` unless a known leaf is saturated.
    fn update_byte(&mut self, n: usize, created: bool, h: u8, m: u8, f: Filt) -> bool {
        if created {
            if let Some(fr) = self.fresh {
                let added = self.build_byte(n, h, m, fr);
                self.s.count(added as isize);
                return true;
            }
        }
        if self.open_node(n, created, h != 0, m != 0, f).is_none() {
            return false;
        }
        let want = h | m;
        let (g, mask, new) = self.open_children(n, want);
        let mut touched = false;
        for c in 0..8 {
            if (want >> c) & 1 == 0 {
                continue;
            }
            let ci = g + 1 + (mask & ((1u8 << c) - 1)).count_ones() as usize;
            let u = if (h >> c) & 1 == 1 {
                self.model.hit
            } else {
                self.model.miss
            };
            let v = self.s.get(ci).val;
            if (new >> c) & 1 == 0 && self.model.saturated(v, u) {
                continue;
            }
            self.set_val(ci, self.model.apply(v, u));
            touched = true;
        }
        if touched && !self.lazy {
            self.s.prune_or_max(n);
        }
        touched
    }

    /// Build the subtree of a freshly created depth-13 node `n` from its
    /// brick (filtered by `f`). Every node below is new, so each leaf gets
    /// `apply(0, hit|miss)` and an inner node is pruned exactly when all
    /// leaves below it exist with one value; otherwise it holds their max.
    /// Returns false (nothing done) if no update passes `f`.
    fn build_brick(&mut self, n: usize, b: &Brick, f: Filt, fr: Fresh) -> bool {
        let mut occ = [0u64; 8];
        let mut free = [0u64; 8];
        for w in 0..8 {
            occ[w] = if f.hit { b.occ[w] } else { 0 };
            free[w] = if f.miss { b.free[w] } else { 0 };
        }
        let any_h = occ.iter().any(|&x| x != 0);
        let any_m = free.iter().any(|&x| x != 0);
        if !any_h && !any_m {
            return false;
        }
        let all_full = occ.iter().zip(&free).all(|(h, m)| (h | m) == u64::MAX);
        if !fr.lazy {
            self.set_val(n, fr.val(any_h, any_m));
            if all_full && (!any_h || !any_m || fr.uni) {
                return true;
            }
        }
        let mut wmask = 0u8;
        for w in 0..8 {
            if occ[w] | free[w] != 0 {
                wmask |= 1 << w;
            }
        }
        let mut added = wmask.count_ones() as usize;
        let g = self.s.alloc(wmask);
        self.set_child(n, g as u32);
        let mut slot = g + 1;
        for w in 0..8 {
            if occ[w] | free[w] != 0 {
                added += self.build_word(slot, occ[w], free[w], fr);
                slot += 1;
            }
        }
        self.s.count((added) as isize);
        true
    }

    /// Fill the fresh depth-14 slot `n` for leaves (`h`, `m`) != 0; returns
    /// the number of nodes created below it.
    fn build_word(&mut self, n: usize, h: u64, m: u64, fr: Fresh) -> usize {
        let val = if fr.lazy { 0.0 } else { fr.val(h != 0, m != 0) };
        if fr.pruned(h, m, u64::MAX) {
            self.s.put(n, Node { val, child: LEAF });
            return 0;
        }
        let mut bmask = 0u8;
        for j in 0..8 {
            if ((h | m) >> (8 * j)) & 0xff != 0 {
                bmask |= 1 << j;
            }
        }
        let mut added = bmask.count_ones() as usize;
        let g = self.s.alloc(bmask);
        self.s.put(
            n,
            Node {
                val,
                child: g as u32,
            },
        );
        let mut slot = g + 1;
        for j in 0..8 {
            let (hb, mb) = ((h >> (8 * j)) as u8, (m >> (8 * j)) as u8);
            if hb | mb != 0 {
                added += self.build_byte(slot, hb, mb, fr);
                slot += 1;
            }
        }
        added
    }

    /// Fill the fresh depth-15 slot `n` for leaf bits (`h`, `m`) != 0;
    /// returns the number of nodes created below it.
    fn build_byte(&mut self, n: usize, h: u8, m: u8, fr: Fresh) -> usize {
        let val = if fr.lazy { 0.0 } else { fr.val(h != 0, m != 0) };
        if fr.pruned(h as u64, m as u64, 0xff) {
            self.s.put(n, Node { val, child: LEAF });
            return 0;
        }
        let lmask = h | m;
        let g = self.s.alloc(lmask);
        self.s.put(
            n,
            Node {
                val,
                child: g as u32,
            },
        );
        let mut slot = g + 1;
        for c in 0..8 {
            if (lmask >> c) & 1 == 1 {
                self.s.put(
                    slot,
                    Node {
                        val: if (h >> c) & 1 == 1 { fr.vh } else { fr.vm },
                        child: LEAF,
                    },
                );
                slot += 1;
            }
        }
        lmask.count_ones() as usize
    }
}

/// The child mask of the children that have updates pending.
fn want_of(kids: &[Option<Pending<'_>>; 8]) -> u8 {
    let mut want = 0u8;
    for (c, k) in kids.iter().enumerate() {
        if k.is_some() {
            want |= 1 << c;
        }
    }
    want
}
