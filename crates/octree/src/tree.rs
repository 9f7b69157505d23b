//! Arena storage and the structural operations of the tree (search, batched
//! update, prune, expand, inner-occupancy update), each matching OctoMap.

use std::sync::Arc;

use crate::key::{KeyCoder, OcTreeKey, TREE_DEPTH};
use crate::sensor::SensorModel;
use crate::OctreeError;

/// One node: log-odds plus the arena offset of its child group. 8 bytes.
///
/// A child group is a header slot (whose `child` field holds the 8-bit
/// child mask) followed by one slot per existing child in index order, so a
/// node with `k` children costs `k + 1` slots. Freed groups go to one free
/// list per size and are reused.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub(crate) struct Node {
    pub val: f32,
    /// `LEAF` or the offset of the child group header.
    pub child: u32,
}

/// Node exists and has no children.
pub(crate) const LEAF: u32 = u32::MAX;
/// Empty free list.
const NONE: u32 = u32::MAX;
/// Arena limit in slots (32 GiB of nodes).
pub(crate) const MAX_SLOTS: usize = (u32::MAX - 16) as usize;

/// Iterator over `(child index, slot)` of a node's existing children.
pub(crate) struct Kids {
    mask: u8,
    next: usize,
}

impl Iterator for Kids {
    type Item = (usize, usize);
    #[inline]
    fn next(&mut self) -> Option<(usize, usize)> {
        if self.mask == 0 {
            return None;
        }
        let c = self.mask.trailing_zeros() as usize;
        self.mask &= self.mask - 1;
        let slot = self.next;
        self.next += 1;
        Some((c, slot))
    }
}

/// Pending updates below a brick (a depth-13 node): bit `b` of word `w` is
/// leaf `w * 64 + b` in depth-first order. `free` never overlaps `occ`.
#[derive(Clone, Debug)]
pub(crate) struct Brick {
    pub code: u64,
    pub occ: [u64; 8],
    pub free: [u64; 8],
}

impl Brick {
    pub(crate) fn new(code: u64) -> Self {
        Brick {
            code,
            occ: [0; 8],
            free: [0; 8],
        }
    }
    fn has(&self, f: Filt) -> bool {
        self.occ
            .iter()
            .zip(self.free.iter())
            .any(|(o, fr)| (f.hit && *o != 0) || (f.miss && *fr != 0))
    }
}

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

impl<'a> Pending<'a> {
    fn any(&self, f: Filt) -> bool {
        match *self {
            Pending::Bricks(bs) => bs.iter().any(|b| b.has(f)),
            Pending::Brick(b) => b.has(f),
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

/// What a query found: a node of the tree (possibly a pruned, coarse leaf).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeInfo {
    /// Key of the node's centre cell at its depth (`adjustKeyAtDepth`).
    pub key: OcTreeKey,
    /// Depth of the node, 0 (root) ..= 16 (finest leaf).
    pub depth: u32,
    /// Stored log-odds.
    pub log_odds: f32,
    /// True if the node has no children.
    pub is_leaf: bool,
}

/// A sparse probabilistic octree with OctoMap 1.10 semantics.
///
/// Nodes (8 bytes each) live in one arena; the children of a node form a
/// compact group (mask header + existing children). The root is slot 0.
#[derive(Clone)]
pub struct Octree {
    pub(crate) coder: KeyCoder,
    pub(crate) model: SensorModel,
    pub(crate) nodes: Vec<Node>,
    pub(crate) free_heads: [u32; 9],
    pub(crate) root_exists: bool,
    pub(crate) num_nodes: usize,
    pub(crate) threads: usize,
    pub(crate) pool: Option<Arc<rayon::ThreadPool>>,
    pub(crate) decay_per_insert: Option<f32>,
}

impl std::fmt::Debug for Octree {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Octree")
            .field("resolution", &self.coder.resolution)
            .field("num_nodes", &self.num_nodes)
            .field("threads", &self.threads)
            .finish()
    }
}

impl Octree {
    /// Empty tree with leaf size `resolution` metres and OctoMap's default
    /// sensor model. Fails unless the resolution is finite and > 0.
    pub fn new(resolution: f64) -> Result<Self, OctreeError> {
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(OctreeError::InvalidResolution(resolution));
        }
        Ok(Octree {
            coder: KeyCoder::new(resolution),
            model: SensorModel::default(),
            nodes: vec![Node {
                val: 0.0,
                child: LEAF,
            }],
            free_heads: [NONE; 9],
            root_exists: false,
            num_nodes: 0,
            threads: 1,
            pool: None,
            decay_per_insert: None,
        })
    }

    /// Leaf edge length in metres.
    pub fn resolution(&self) -> f64 {
        self.coder.resolution
    }

    /// Coordinate/key conversions of this tree.
    pub fn coder(&self) -> &KeyCoder {
        &self.coder
    }

    /// Current sensor model.
    pub fn sensor_model(&self) -> &SensorModel {
        &self.model
    }

    /// Replace the sensor model (affects later updates and queries only).
    pub fn set_sensor_model(&mut self, model: SensorModel) {
        self.model = model;
    }

    /// Number of worker threads used by insertion and batched queries
    /// (1 = serial). Results are identical for every thread count.
    pub fn set_threads(&mut self, threads: usize) -> Result<(), OctreeError> {
        let threads = threads.max(1);
        if threads == 1 {
            self.pool = None;
        } else {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map_err(|e| OctreeError::InvalidArgument(format!("thread pool: {e}")))?;
            self.pool = Some(Arc::new(pool));
        }
        self.threads = threads;
        Ok(())
    }

    /// Worker thread count (see [`Octree::set_threads`]).
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Number of nodes including the root (OctoMap `size()`).
    pub fn num_nodes(&self) -> usize {
        self.num_nodes
    }

    /// Number of leaves (nodes without children), OctoMap `getNumLeafNodes()`.
    pub fn num_leaves(&self) -> usize {
        if !self.has_root() {
            return 0;
        }
        let mut n = 0;
        self.walk(0, 0, OcTreeKey([0; 3]), &mut |_, _, _, leaf| {
            if leaf {
                n += 1
            }
        });
        n
    }

    /// Bytes of node storage actually allocated (arena capacity, including
    /// group headers and freed groups kept for reuse, plus the tree header).
    pub fn memory_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<Node>() + std::mem::size_of::<Self>()
    }

    /// Remove every node (keeps sensor model, resolution and threads).
    pub fn clear(&mut self) {
        self.nodes = vec![Node {
            val: 0.0,
            child: LEAF,
        }];
        self.free_heads = [NONE; 9];
        self.root_exists = false;
        self.num_nodes = 0;
    }

    #[inline]
    pub(crate) fn has_root(&self) -> bool {
        self.root_exists
    }

    /// Existing children of node `n`.
    #[inline]
    pub(crate) fn kids(&self, n: usize) -> Kids {
        let c = self.nodes[n].child;
        if c == LEAF {
            Kids { mask: 0, next: 0 }
        } else {
            Kids {
                mask: self.nodes[c as usize].child as u8,
                next: c as usize + 1,
            }
        }
    }

    /// Child mask of node `n` (0 for a leaf).
    #[inline]
    pub(crate) fn mask_of(&self, n: usize) -> u8 {
        let c = self.nodes[n].child;
        if c == LEAF {
            0
        } else {
            self.nodes[c as usize].child as u8
        }
    }

    /// Slot of child `c` of node `n`, if it exists.
    #[inline]
    pub(crate) fn child_slot(&self, n: usize, c: usize) -> Option<usize> {
        let g = self.nodes[n].child;
        if g == LEAF {
            return None;
        }
        let m = self.nodes[g as usize].child as u8;
        if (m >> c) & 1 == 0 {
            return None;
        }
        Some(g as usize + 1 + (m & ((1u8 << c) - 1)).count_ones() as usize)
    }

    /// Allocate a group for `mask`; the caller fills the child slots.
    pub(crate) fn alloc_group(&mut self, mask: u8) -> usize {
        let k = mask.count_ones() as usize;
        let head = self.free_heads[k];
        let g = if head != NONE {
            self.free_heads[k] = self.nodes[head as usize].child;
            head as usize
        } else {
            let g = self.nodes.len();
            if g + k + 1 > self.nodes.capacity() {
                // grow by 1/4 instead of doubling to bound the slack
                let add = (self.nodes.capacity() / 4).max(k + 1).max(64);
                self.nodes.reserve_exact(add);
            }
            self.nodes.resize(
                g + k + 1,
                Node {
                    val: 0.0,
                    child: LEAF,
                },
            );
            g
        };
        self.nodes[g] = Node {
            val: 0.0,
            child: mask as u32,
        };
        g
    }

    pub(crate) fn free_group(&mut self, g: usize) {
        let k = (self.nodes[g].child as u8).count_ones() as usize;
        self.nodes[g].child = self.free_heads[k];
        self.free_heads[k] = g as u32;
    }

    /// Make node `n` have at least the children in `want` (new ones get
    /// `fill`), moving its group if it must grow. Returns the new children.
    pub(crate) fn ensure_children(&mut self, n: usize, want: u8, fill: Node) -> u8 {
        let old_g = self.nodes[n].child;
        let old = self.mask_of(n);
        let new = old | want;
        if new == old {
            return 0;
        }
        let g = self.alloc_group(new);
        let mut src = old_g as usize + 1;
        let mut dst = g + 1;
        for c in 0..8 {
            if (new >> c) & 1 == 0 {
                continue;
            }
            self.nodes[dst] = if (old >> c) & 1 == 1 {
                src += 1;
                self.nodes[src - 1]
            } else {
                fill
            };
            dst += 1;
        }
        if old_g != LEAF {
            self.free_group(old_g as usize);
        }
        self.nodes[n].child = g as u32;
        new & !old
    }

    /// Give leaf `n` 8 children carrying its value (OctoMap `expandNode`).
    pub(crate) fn expand_node(&mut self, n: usize) {
        let v = self.nodes[n].val;
        let g = self.alloc_group(0xff);
        self.nodes[g + 1..g + 9].fill(Node {
            val: v,
            child: LEAF,
        });
        self.nodes[n].child = g as u32;
        self.num_nodes += 8;
    }

    /// Visit every node in pre-order (children 0..7): `(key_of_min_corner, depth, node, is_leaf)`.
    pub(crate) fn walk<F: FnMut(OcTreeKey, u32, &Node, bool)>(
        &self,
        n: usize,
        depth: u32,
        key: OcTreeKey,
        f: &mut F,
    ) {
        let node = &self.nodes[n];
        let leaf = node.child == LEAF || depth >= TREE_DEPTH;
        f(key, depth, node, leaf);
        if leaf {
            return;
        }
        let half = 1u16 << (TREE_DEPTH - 1 - depth);
        for (c, slot) in self.kids(n) {
            let mut k = key;
            for (a, kk) in k.0.iter_mut().enumerate() {
                if (c >> a) & 1 == 1 {
                    *kk += half;
                }
            }
            self.walk(slot, depth + 1, k, f);
        }
    }

    /// Visit every node in pre-order with its OctoMap-style key, depth,
    /// log-odds and leaf flag (for inspection, tests and exporters).
    pub fn for_each_node<F: FnMut(NodeInfo)>(&self, mut f: F) {
        if !self.has_root() {
            return;
        }
        self.walk(0, 0, OcTreeKey([0; 3]), &mut |k, d, n, leaf| {
            f(NodeInfo {
                key: corner_to_centre_key(k, d),
                depth: d,
                log_odds: n.val,
                is_leaf: leaf,
            })
        });
    }

    /// OctoMap `search(key, depth)`: the node at `depth` (0 or 16 = finest)
    /// containing `key`, or the pruned leaf above it; `None` if unknown.
    pub(crate) fn search_index(&self, key: OcTreeKey, depth: u32) -> Option<(usize, u32)> {
        if !self.has_root() {
            return None;
        }
        let depth = if depth == 0 || depth > TREE_DEPTH {
            TREE_DEPTH
        } else {
            depth
        };
        let k = if depth != TREE_DEPTH {
            key.at_depth(depth)
        } else {
            key
        };
        let mut n = 0usize;
        let diff = TREE_DEPTH - depth;
        let mut d = 0;
        for level in (diff..TREE_DEPTH).rev() {
            if self.nodes[n].child == LEAF {
                return Some((n, d));
            }
            n = self.child_slot(n, k.child_index(level))?;
            d += 1;
        }
        Some((n, d))
    }

    /// OctoMap `search(key, depth)` returning the found node's details.
    pub fn search_key(&self, key: OcTreeKey, depth: u32) -> Option<NodeInfo> {
        let (n, d) = self.search_index(key, depth)?;
        let node = self.nodes[n];
        Some(NodeInfo {
            key: key.at_depth(d),
            depth: d,
            log_odds: node.val,
            is_leaf: node.child == LEAF || d == TREE_DEPTH,
        })
    }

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
        let mask = self.nodes[g].child as u8;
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
    /// `pruneNode` if collapsible, else `updateOccupancyChildren` (max of children).
    fn prune_or_max(&mut self, n: usize) {
        if !self.try_prune(n) {
            self.set_max_child(n);
        }
    }

    #[inline]
    pub(crate) fn set_max_child(&mut self, n: usize) {
        let mut m = -f32::MAX;
        for (_, slot) in self.kids(n) {
            let v = self.nodes[slot].val;
            if v > m {
                m = v;
            }
        }
        self.nodes[n].val = m;
    }

    /// OctoMap `pruneNode`: collapse 8 existing, childless, equal children.
    fn try_prune(&mut self, n: usize) -> bool {
        let g = self.nodes[n].child;
        if g == LEAF || self.nodes[g as usize].child as u8 != 0xff {
            return false;
        }
        let base = g as usize + 1;
        let first = self.nodes[base];
        if first.child != LEAF {
            return false;
        }
        if self.nodes[base + 1..base + 8]
            .iter()
            .any(|c| c.child != LEAF || c.val != first.val)
        {
            return false;
        }
        self.nodes[n].val = first.val;
        self.free_group(g as usize);
        self.nodes[n].child = LEAF;
        self.num_nodes -= 8;
        true
    }

    /// OctoMap `prune()`: passes from depth 15 up to 1, stopping after the
    /// first pass that prunes nothing (the root itself is never pruned here).
    pub fn prune(&mut self) {
        if !self.has_root() {
            return;
        }
        for depth in (1..TREE_DEPTH).rev() {
            if self.prune_rec(0, 0, depth) == 0 {
                break;
            }
        }
    }

    fn prune_rec(&mut self, n: usize, depth: u32, max_depth: u32) -> usize {
        if self.nodes[n].child == LEAF {
            return 0;
        }
        if depth < max_depth {
            let mut k = 0;
            for (_, slot) in self.kids(n) {
                k += self.prune_rec(slot, depth + 1, max_depth);
            }
            k
        } else {
            usize::from(self.try_prune(n))
        }
    }

    /// OctoMap `expand()`: undo all pruning so every leaf is at depth 16.
    /// Fails (tree unchanged) if the result would not fit the arena.
    pub fn expand(&mut self) -> Result<(), OctreeError> {
        if !self.has_root() {
            return Ok(());
        }
        let mut groups: u128 = 0;
        self.walk(0, 0, OcTreeKey([0; 3]), &mut |_, d, _, leaf| {
            if leaf && d < TREE_DEPTH {
                // inner nodes of a full subtree of height 16 - d
                let h = TREE_DEPTH - d;
                groups += ((1u128 << (3 * h)) - 1) / 7;
            }
        });
        if groups * 9 + self.nodes.len() as u128 > MAX_SLOTS as u128 {
            return Err(OctreeError::CapacityExceeded);
        }
        self.expand_rec(0, 0);
        Ok(())
    }

    fn expand_rec(&mut self, n: usize, depth: u32) {
        if depth >= TREE_DEPTH {
            return;
        }
        if self.nodes[n].child == LEAF {
            self.expand_node(n);
        }
        let g = self.nodes[n].child as usize;
        let k = (self.nodes[g].child as u8).count_ones() as usize;
        for slot in g + 1..g + 1 + k {
            self.expand_rec(slot, depth + 1);
        }
    }

    /// OctoMap `updateInnerOccupancy()`: set every inner node to the max of
    /// its children (needed after lazy insertions).
    pub fn update_inner_occupancy(&mut self) {
        if self.has_root() {
            self.inner_rec(0, 0);
        }
    }

    fn inner_rec(&mut self, n: usize, depth: u32) {
        if self.nodes[n].child == LEAF {
            return;
        }
        if depth < TREE_DEPTH {
            let g = self.nodes[n].child as usize;
            let k = (self.nodes[g].child as u8).count_ones() as usize;
            for slot in g + 1..g + 1 + k {
                self.inner_rec(slot, depth + 1);
            }
        }
        self.set_max_child(n);
    }

    /// Lower every occupied leaf by `amount` log-odds, but never below the
    /// largest value that counts as free; inner nodes are then recomputed.
    /// An OctoPath extension (OctoMap has no decay); no pruning is done.
    pub fn decay_occupied(&mut self, amount: f32) -> Result<(), OctreeError> {
        if !(amount.is_finite() && amount >= 0.0) {
            return Err(OctreeError::InvalidArgument(
                "decay amount must be finite and >= 0".into(),
            ));
        }
        if !self.has_root() || amount == 0.0 {
            return Ok(());
        }
        let thr = self.model.occ_threshold;
        let floor = prev_f32(thr);
        let mut leaves = Vec::new();
        self.collect_leaf_slots(0, 0, &mut leaves);
        for i in leaves {
            let v = self.nodes[i].val;
            if v >= thr {
                let nv = v - amount;
                self.nodes[i].val = if nv < floor { floor } else { nv };
            }
        }
        self.update_inner_occupancy();
        Ok(())
    }

    /// Automatic decay applied at the start of every `insert_point_cloud`
    /// (`None`, the default, disables it).
    pub fn set_decay_per_insert(&mut self, amount: Option<f32>) -> Result<(), OctreeError> {
        if let Some(a) = amount {
            if !(a.is_finite() && a >= 0.0) {
                return Err(OctreeError::InvalidArgument(
                    "decay amount must be finite and >= 0".into(),
                ));
            }
        }
        self.decay_per_insert = amount;
        Ok(())
    }

    fn collect_leaf_slots(&self, n: usize, depth: u32, out: &mut Vec<usize>) {
        if self.nodes[n].child == LEAF || depth >= TREE_DEPTH {
            out.push(n);
            return;
        }
        for (_, slot) in self.kids(n) {
            self.collect_leaf_slots(slot, depth + 1, out);
        }
    }
}

/// Largest `f32` strictly below `x` (finite `x`).
fn prev_f32(x: f32) -> f32 {
    if x == 0.0 {
        -f32::from_bits(1)
    } else if x > 0.0 {
        f32::from_bits(x.to_bits() - 1)
    } else {
        f32::from_bits(x.to_bits() + 1)
    }
}

/// Convert a node's min-corner key to OctoMap's centre key at `depth`.
pub(crate) fn corner_to_centre_key(k: OcTreeKey, depth: u32) -> OcTreeKey {
    if depth >= TREE_DEPTH {
        k
    } else {
        let h = 1u16 << (TREE_DEPTH - 1 - depth);
        OcTreeKey([k.0[0] | h, k.0[1] | h, k.0[2] | h])
    }
}
