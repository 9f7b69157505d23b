//! Arena storage and the structural operations of the tree (search, batched
//! update, prune, expand, inner-occupancy update), each matching OctoMap.

use std::sync::Arc;

use crate::key::{KeyCoder, OcTreeKey, TREE_DEPTH};
use crate::sensor::SensorModel;
use crate::OctreeError;

/// One node: log-odds plus the index of its block of 8 children.
/// 8 bytes; the children of a node live together in one 64-byte block.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub(crate) struct Node {
    pub val: f32,
    /// `ABSENT`, `LEAF` or the index of the child block.
    pub child: u32,
}

/// Slot of a block that holds no node.
pub(crate) const ABSENT: u32 = u32::MAX;
/// Node exists and has no children.
pub(crate) const LEAF: u32 = u32::MAX - 1;
/// Arena limit in blocks (2^29 blocks = 2^32 node slots, 32 GiB).
pub(crate) const MAX_BLOCKS: usize = 1 << 29;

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

/// The updates pending in the subtree of one node.
#[derive(Clone, Copy)]
enum Pending<'a> {
    Bricks(&'a [Brick]),
    Brick(&'a Brick),
    Word(u64, u64),
    Byte(u8, u8),
    Cell(bool),
}

impl<'a> Pending<'a> {
    fn any(&self, f: Filt) -> bool {
        match *self {
            Pending::Bricks(bs) => bs.iter().any(|b| b.has(f)),
            Pending::Brick(b) => b.has(f),
            Pending::Word(h, m) => (f.hit && h != 0) || (f.miss && m != 0),
            Pending::Byte(h, m) => (f.hit && h != 0) || (f.miss && m != 0),
            Pending::Cell(hit) => (hit && f.hit) || (!hit && f.miss),
        }
    }

    /// Split into the pending sets of the 8 children of a node at `depth`.
    fn children(&self, depth: u32, f: Filt) -> [Option<Pending<'a>>; 8] {
        let mut out = [None; 8];
        let filtered = !(f.hit && f.miss);
        match *self {
            Pending::Bricks(bs) => {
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
            Pending::Brick(b) => {
                for c in 0..8 {
                    let h = if f.hit { b.occ[c] } else { 0 };
                    let m = if f.miss { b.free[c] } else { 0 };
                    if h | m != 0 {
                        out[c] = Some(Pending::Word(h, m));
                    }
                }
            }
            Pending::Word(h, m) => {
                for (c, o) in out.iter_mut().enumerate() {
                    let hb = (h >> (8 * c)) as u8;
                    let mb = (m >> (8 * c)) as u8;
                    if hb | mb != 0 {
                        *o = Some(Pending::Byte(hb, mb));
                    }
                }
            }
            Pending::Byte(h, m) => {
                for (c, o) in out.iter_mut().enumerate() {
                    if (h >> c) & 1 == 1 {
                        *o = Some(Pending::Cell(true));
                    } else if (m >> c) & 1 == 1 {
                        *o = Some(Pending::Cell(false));
                    }
                }
            }
            Pending::Cell(_) => {}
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
/// Nodes live in an arena of 8-node blocks (8 bytes per node); the root is
/// slot 0 of block 0. Freed blocks are kept on an intrusive free list.
#[derive(Clone)]
pub struct Octree {
    pub(crate) coder: KeyCoder,
    pub(crate) model: SensorModel,
    pub(crate) nodes: Vec<Node>,
    pub(crate) free_head: u32,
    pub(crate) free_blocks: usize,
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
            nodes: vec![
                Node {
                    val: 0.0,
                    child: ABSENT
                };
                8
            ],
            free_head: ABSENT,
            free_blocks: 0,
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

    /// Bytes of node storage actually allocated (arena capacity plus the
    /// tree header). Freed blocks stay allocated for reuse and are counted.
    pub fn memory_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<Node>() + std::mem::size_of::<Self>()
    }

    /// Remove every node (keeps sensor model, resolution and threads).
    pub fn clear(&mut self) {
        self.nodes = vec![
            Node {
                val: 0.0,
                child: ABSENT
            };
            8
        ];
        self.free_head = ABSENT;
        self.free_blocks = 0;
        self.num_nodes = 0;
    }

    #[inline]
    pub(crate) fn has_root(&self) -> bool {
        self.nodes[0].child != ABSENT
    }

    pub(crate) fn blocks_in_use(&self) -> usize {
        self.nodes.len() / 8 - self.free_blocks
    }

    pub(crate) fn alloc_block(&mut self, fill: Node) -> u32 {
        if self.free_head != ABSENT {
            let b = self.free_head;
            let base = b as usize * 8;
            self.free_head = self.nodes[base].child;
            self.free_blocks -= 1;
            self.nodes[base..base + 8].fill(fill);
            b
        } else {
            let b = (self.nodes.len() / 8) as u32;
            self.nodes.extend_from_slice(&[fill; 8]);
            b
        }
    }

    pub(crate) fn free_block(&mut self, b: u32) {
        let base = b as usize * 8;
        self.nodes[base].child = self.free_head;
        self.free_head = b;
        self.free_blocks += 1;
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
        let b = node.child as usize * 8;
        let half = 1u16 << (TREE_DEPTH - 1 - depth);
        for c in 0..8 {
            if self.nodes[b + c].child != ABSENT {
                let mut k = key;
                for (a, kk) in k.0.iter_mut().enumerate() {
                    if (c >> a) & 1 == 1 {
                        *kk += half;
                    }
                }
                self.walk(b + c, depth + 1, k, f);
            }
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
            let c = self.nodes[n].child;
            if c == LEAF {
                return Some((n, d));
            }
            let ci = c as usize * 8 + k.child_index(level);
            if self.nodes[ci].child == ABSENT {
                return None;
            }
            n = ci;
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
        // each brick can add at most 13 + 1 + 8 + 64 blocks (expansions on its path)
        let worst = bricks.len().saturating_mul(86);
        if self.blocks_in_use().saturating_add(worst) > MAX_BLOCKS {
            return Err(OctreeError::CapacityExceeded);
        }
        let mut created = false;
        if !self.has_root() {
            self.nodes[0] = Node {
                val: 0.0,
                child: LEAF,
            };
            self.num_nodes += 1;
            created = true;
        }
        self.apply_rec(0, 0, created, Pending::Bricks(bricks), Filt::ALL, lazy);
        Ok(())
    }

    fn apply_rec(
        &mut self,
        n: usize,
        depth: u32,
        created: bool,
        p: Pending<'_>,
        mut f: Filt,
        lazy: bool,
    ) -> bool {
        if depth == TREE_DEPTH {
            let hit = matches!(p, Pending::Cell(true));
            let u = if hit { self.model.hit } else { self.model.miss };
            let v = self.nodes[n].val;
            if !created && self.model.saturated(v, u) {
                return false;
            }
            self.nodes[n].val = self.model.apply(v, u);
            return true;
        }
        let node = self.nodes[n];
        if node.child == LEAF {
            if !created {
                // known (possibly pruned) leaf: updates at its clamp are no-ops;
                // expand only if something would really change (updateNode + expandNode)
                let v = node.val;
                let f2 = Filt {
                    hit: f.hit && !self.model.saturated(v, self.model.hit),
                    miss: f.miss && !self.model.saturated(v, self.model.miss),
                };
                if !p.any(f2) {
                    return false;
                }
                f = f2;
                let b = self.alloc_block(Node {
                    val: v,
                    child: LEAF,
                });
                self.num_nodes += 8;
                self.nodes[n].child = b;
            } else {
                let b = self.alloc_block(Node {
                    val: 0.0,
                    child: ABSENT,
                });
                self.nodes[n].child = b;
            }
        }
        let base = self.nodes[n].child as usize * 8;
        let mut touched = false;
        for (c, sub) in p.children(depth, f).into_iter().enumerate() {
            let Some(sub) = sub else { continue };
            let ci = base + c;
            let mut cc = false;
            if self.nodes[ci].child == ABSENT {
                self.nodes[ci] = Node {
                    val: 0.0,
                    child: LEAF,
                };
                self.num_nodes += 1;
                cc = true;
            }
            touched |= self.apply_rec(ci, depth + 1, cc, sub, f, lazy);
        }
        if touched && !lazy {
            self.prune_or_max(n);
        }
        touched
    }

    /// `pruneNode` if collapsible, else `updateOccupancyChildren` (max of children).
    fn prune_or_max(&mut self, n: usize) {
        if !self.try_prune(n) {
            self.set_max_child(n);
        }
    }

    #[inline]
    fn set_max_child(&mut self, n: usize) {
        let base = self.nodes[n].child as usize * 8;
        let mut m = -f32::MAX;
        for c in &self.nodes[base..base + 8] {
            if c.child != ABSENT && c.val > m {
                m = c.val;
            }
        }
        self.nodes[n].val = m;
    }

    /// OctoMap `pruneNode`: collapse 8 existing, childless, equal children.
    fn try_prune(&mut self, n: usize) -> bool {
        let b = self.nodes[n].child;
        if b == LEAF || b == ABSENT {
            return false;
        }
        let base = b as usize * 8;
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
        self.free_block(b);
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
        let c = self.nodes[n].child;
        if c == LEAF {
            return 0;
        }
        if depth < max_depth {
            let base = c as usize * 8;
            let mut k = 0;
            for i in 0..8 {
                if self.nodes[base + i].child != ABSENT {
                    k += self.prune_rec(base + i, depth + 1, max_depth);
                }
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
        let mut blocks: u128 = 0;
        self.walk(0, 0, OcTreeKey([0; 3]), &mut |_, d, _, leaf| {
            if leaf && d < TREE_DEPTH {
                // inner nodes of a full subtree of height 16 - d
                let h = TREE_DEPTH - d;
                blocks += ((1u128 << (3 * h)) - 1) / 7;
            }
        });
        if blocks + self.blocks_in_use() as u128 > MAX_BLOCKS as u128 {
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
            let v = self.nodes[n].val;
            let b = self.alloc_block(Node {
                val: v,
                child: LEAF,
            });
            self.nodes[n].child = b;
            self.num_nodes += 8;
        }
        let base = self.nodes[n].child as usize * 8;
        for i in 0..8 {
            if self.nodes[base + i].child != ABSENT {
                self.expand_rec(base + i, depth + 1);
            }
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
        let c = self.nodes[n].child;
        if c == LEAF {
            return;
        }
        if depth < TREE_DEPTH {
            let base = c as usize * 8;
            for i in 0..8 {
                if self.nodes[base + i].child != ABSENT {
                    self.inner_rec(base + i, depth + 1);
                }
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
        let c = self.nodes[n].child;
        if c == LEAF || depth >= TREE_DEPTH {
            out.push(n);
            return;
        }
        let base = c as usize * 8;
        for i in 0..8 {
            if self.nodes[base + i].child != ABSENT {
                self.collect_leaf_slots(base + i, depth + 1, out);
            }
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
