//! Arena storage and the structural operations of the tree (search, prune,
//! expand, inner-occupancy update), each matching OctoMap. The batched
//! update that inserts write through is in `update`.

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
    #[inline]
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

    /// `pruneNode` if collapsible, else `updateOccupancyChildren` (max of children).
    pub(crate) fn prune_or_max(&mut self, n: usize) {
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
