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

use crate::brick::Brick;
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
        let fresh = self.fresh(lazy);
        self.apply_rec(
            0,
            0,
            created,
            Pending::Bricks(bricks),
            Filt::ALL,
            fresh,
            lazy,
        );
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn apply_rec(
        &mut self,
        n: usize,
        depth: u32,
        created: bool,
        p: Pending<'_>,
        mut f: Filt,
        fresh: Option<Fresh>,
        lazy: bool,
    ) -> bool {
        if let Pending::Brick(b) = p {
            return self.update_brick(n, created, b, f, fresh, lazy);
        }
        if self.nodes[n].child == LEAF && !created {
            // known (possibly pruned) leaf: updates at its clamp are no-ops;
            // expand only if something would really change (updateNode + expandNode)
            let v = self.nodes[n].val;
            let f2 = Filt {
                hit: f.hit && !self.model.saturated(v, self.model.hit),
                miss: f.miss && !self.model.saturated(v, self.model.miss),
            };
            if !p.any(f2) {
                return false;
            }
            f = f2;
            self.expand_node(n);
        }
        let kids = p.children(depth, f);
        let mut want = 0u8;
        for (c, k) in kids.iter().enumerate() {
            if k.is_some() {
                want |= 1 << c;
            }
        }
        let (g, mask, new) = self.open_children(n, want);
        let mut touched = false;
        for (c, sub) in kids.into_iter().enumerate() {
            let Some(sub) = sub else { continue };
            let ci = g + 1 + (mask & ((1u8 << c) - 1)).count_ones() as usize;
            let cc = (new >> c) & 1 == 1;
            touched |= self.apply_rec(ci, depth + 1, cc, sub, f, fresh, lazy);
        }
        if touched && !lazy {
            self.prune_or_max(n);
        }
        touched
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
        if created || self.nodes[n].child != LEAF {
            return Some(f);
        }
        let v = self.nodes[n].val;
        let f2 = Filt {
            hit: f.hit && !self.model.saturated(v, self.model.hit),
            miss: f.miss && !self.model.saturated(v, self.model.miss),
        };
        if !((f2.hit && any_h) || (f2.miss && any_m)) {
            return None;
        }
        self.expand_node(n);
        Some(f2)
    }

    /// Make the children in `want` exist (new ones as unknown leaves);
    /// returns (group, child mask, newly created children).
    #[inline]
    fn open_children(&mut self, n: usize, want: u8) -> (usize, u8, u8) {
        let new = self.ensure_children(
            n,
            want,
            Node {
                val: 0.0,
                child: LEAF,
            },
        );
        self.num_nodes += new.count_ones() as usize;
        let g = self.nodes[n].child as usize;
        (g, self.nodes[g].child as u8, new)
    }

    /// Apply a brick's updates below depth-13 node `n` (the three lowest
    /// levels without the generic recursion; same steps as `apply_rec`).
    fn update_brick(
        &mut self,
        n: usize,
        created: bool,
        b: &Brick,
        f: Filt,
        fresh: Option<Fresh>,
        lazy: bool,
    ) -> bool {
        if created {
            if let Some(fr) = fresh {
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
            touched |= self.update_word(ci, (new >> w) & 1 == 1, h[w], m[w], f, fresh, lazy);
        }
        if touched && !lazy {
            self.prune_or_max(n);
        }
        touched
    }

    /// Depth-14 node `n`: leaves `h` (hits) and `m` (misses), bit `8 j + c`
    /// = grandchild `j`, leaf `c`. Like `Pending::Word`, not filtered by `f`.
    #[allow(clippy::too_many_arguments)]
    fn update_word(
        &mut self,
        n: usize,
        created: bool,
        h: u64,
        m: u64,
        f: Filt,
        fresh: Option<Fresh>,
        lazy: bool,
    ) -> bool {
        if created {
            if let Some(fr) = fresh {
                self.num_nodes += self.build_word(n, h, m, fr);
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
            touched |= self.update_byte(ci, (new >> j) & 1 == 1, hb, mb, f, fresh, lazy);
        }
        if touched && !lazy {
            self.prune_or_max(n);
        }
        touched
    }

    /// Depth-15 node `n` with leaf bits `h` (hits) and `m` (misses); the
    /// leaves get `updateNodeLogOdds` unless a known leaf is saturated.
    #[allow(clippy::too_many_arguments)]
    fn update_byte(
        &mut self,
        n: usize,
        created: bool,
        h: u8,
        m: u8,
        f: Filt,
        fresh: Option<Fresh>,
        lazy: bool,
    ) -> bool {
        if created {
            if let Some(fr) = fresh {
                self.num_nodes += self.build_byte(n, h, m, fr);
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
            let v = self.nodes[ci].val;
            if (new >> c) & 1 == 0 && self.model.saturated(v, u) {
                continue;
            }
            self.nodes[ci].val = self.model.apply(v, u);
            touched = true;
        }
        if touched && !lazy {
            self.prune_or_max(n);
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
            self.nodes[n].val = fr.val(any_h, any_m);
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
        let g = self.alloc_group(wmask);
        self.nodes[n].child = g as u32;
        let mut slot = g + 1;
        for w in 0..8 {
            if occ[w] | free[w] != 0 {
                added += self.build_word(slot, occ[w], free[w], fr);
                slot += 1;
            }
        }
        self.num_nodes += added;
        true
    }

    /// Fill the fresh depth-14 slot `n` for leaves (`h`, `m`) != 0; returns
    /// the number of nodes created below it.
    fn build_word(&mut self, n: usize, h: u64, m: u64, fr: Fresh) -> usize {
        let val = if fr.lazy { 0.0 } else { fr.val(h != 0, m != 0) };
        if fr.pruned(h, m, u64::MAX) {
            self.nodes[n] = Node { val, child: LEAF };
            return 0;
        }
        let mut bmask = 0u8;
        for j in 0..8 {
            if ((h | m) >> (8 * j)) & 0xff != 0 {
                bmask |= 1 << j;
            }
        }
        let mut added = bmask.count_ones() as usize;
        let g = self.alloc_group(bmask);
        self.nodes[n] = Node {
            val,
            child: g as u32,
        };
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
            self.nodes[n] = Node { val, child: LEAF };
            return 0;
        }
        let lmask = h | m;
        let g = self.alloc_group(lmask);
        self.nodes[n] = Node {
            val,
            child: g as u32,
        };
        let mut slot = g + 1;
        for c in 0..8 {
            if (lmask >> c) & 1 == 1 {
                self.nodes[slot] = Node {
                    val: if (h >> c) & 1 == 1 { fr.vh } else { fr.vm },
                    child: LEAF,
                };
                slot += 1;
            }
        }
        lmask.count_ones() as usize
    }
}
