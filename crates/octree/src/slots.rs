//! Slot access for writers of the tree, so that one write path runs on the
//! whole arena (the tree itself, serially) or on one subtree of it while
//! other threads write the others ([`Part`]); and the structural steps
//! every writer shares (OctoMap's `expandNode`, `pruneNode`,
//! `updateOccupancyChildren`, making children exist), written once over it.

use std::sync::atomic::{AtomicU64, Ordering};

use crate::tree::{Node, Octree, LEAF};

/// Read and write node slots and allocate child groups (see [`Node`] for
/// the group layout).
pub(crate) trait Slots {
    /// The node in slot `i`.
    fn get(&self, i: usize) -> Node;
    /// Overwrite the node in slot `i` (a child slot, never a group header).
    fn put(&mut self, i: usize, n: Node);
    /// A group with child mask `mask`; its child slots hold garbage.
    fn alloc(&mut self, mask: u8) -> usize;
    /// Give back group `g` (its header still holds its mask).
    fn release(&mut self, g: usize);
    /// Record `delta` nodes created (> 0) or removed (< 0).
    fn count(&mut self, delta: isize);

    /// Child mask of node `n` (0 for a leaf).
    #[inline]
    fn child_mask(&self, n: usize) -> u8 {
        let c = self.get(n).child;
        if c == LEAF {
            0
        } else {
            self.get(c as usize).child as u8
        }
    }

    /// Make node `n` have at least the children in `want` (new ones get
    /// `fill`), moving its group if it must grow. Returns the new children.
    fn ensure_children(&mut self, n: usize, want: u8, fill: Node) -> u8 {
        let node = self.get(n);
        let old = self.child_mask(n);
        let new = old | want;
        if new == old {
            return 0;
        }
        let g = self.alloc(new);
        let mut src = node.child as usize + 1;
        let mut dst = g + 1;
        for c in 0..8 {
            if (new >> c) & 1 == 0 {
                continue;
            }
            let v = if (old >> c) & 1 == 1 {
                src += 1;
                self.get(src - 1)
            } else {
                fill
            };
            self.put(dst, v);
            dst += 1;
        }
        if node.child != LEAF {
            self.release(node.child as usize);
        }
        self.put(
            n,
            Node {
                val: node.val,
                child: g as u32,
            },
        );
        new & !old
    }

    /// Give leaf `n` 8 children carrying its value (OctoMap `expandNode`).
    fn expand_node(&mut self, n: usize) {
        let v = self.get(n).val;
        let g = self.alloc(0xff);
        for i in g + 1..g + 9 {
            self.put(
                i,
                Node {
                    val: v,
                    child: LEAF,
                },
            );
        }
        self.put(
            n,
            Node {
                val: v,
                child: g as u32,
            },
        );
        self.count(8);
    }

    /// `updateOccupancyChildren`: node `n` gets the max of its children.
    #[inline]
    fn set_max_child(&mut self, n: usize) {
        let node = self.get(n);
        let k = self.child_mask(n).count_ones() as usize;
        let g = node.child as usize;
        let mut m = -f32::MAX;
        for i in g + 1..g + 1 + k {
            let v = self.get(i).val;
            if v > m {
                m = v;
            }
        }
        self.put(
            n,
            Node {
                val: m,
                child: node.child,
            },
        );
    }

    /// OctoMap `pruneNode`: collapse 8 existing, childless, equal children.
    fn try_prune(&mut self, n: usize) -> bool {
        let g = self.get(n).child;
        if g == LEAF || self.get(g as usize).child as u8 != 0xff {
            return false;
        }
        let base = g as usize + 1;
        let first = self.get(base);
        if first.child != LEAF {
            return false;
        }
        for i in base + 1..base + 8 {
            let c = self.get(i);
            if c.child != LEAF || c.val != first.val {
                return false;
            }
        }
        self.release(g as usize);
        self.put(
            n,
            Node {
                val: first.val,
                child: LEAF,
            },
        );
        self.count(-8);
        true
    }

    /// `pruneNode` if collapsible, else `updateOccupancyChildren`.
    #[inline]
    fn prune_or_max(&mut self, n: usize) {
        if !self.try_prune(n) {
            self.set_max_child(n);
        }
    }
}

impl Slots for Octree {
    #[inline]
    fn get(&self, i: usize) -> Node {
        self.nodes[i]
    }
    #[inline]
    fn put(&mut self, i: usize, n: Node) {
        self.nodes[i] = n;
    }
    #[inline]
    fn alloc(&mut self, mask: u8) -> usize {
        self.alloc_group(mask)
    }
    #[inline]
    fn release(&mut self, g: usize) {
        self.free_group(g);
    }
    #[inline]
    fn count(&mut self, delta: isize) {
        self.num_nodes = self.num_nodes.wrapping_add_signed(delta);
    }
}

/// A node as the 8 bytes it occupies in the arena.
#[inline(always)]
fn to_bits(n: Node) -> u64 {
    let mut b = [0u8; 8];
    b[..4].copy_from_slice(&n.val.to_ne_bytes());
    b[4..].copy_from_slice(&n.child.to_ne_bytes());
    u64::from_ne_bytes(b)
}

#[inline(always)]
fn from_bits(x: u64) -> Node {
    let b = x.to_ne_bytes();
    Node {
        val: f32::from_ne_bytes([b[0], b[1], b[2], b[3]]),
        child: u32::from_ne_bytes([b[4], b[5], b[6], b[7]]),
    }
}

const _: () = assert!(
    std::mem::size_of::<Node>() == std::mem::size_of::<AtomicU64>()
        && std::mem::align_of::<Node>() == std::mem::align_of::<AtomicU64>()
);

/// The arena seen as atomics, so that threads may share it while each
/// writes only the slots of its own subtree.
pub(crate) fn shared_view(nodes: &mut [Node]) -> &[AtomicU64] {
    // SAFETY: `Node` and `AtomicU64` have the same size and alignment
    // (checked above), every bit pattern is valid for both, and the
    // exclusive borrow of `nodes` lasts as long as the view, so the slots
    // are only ever accessed through the atomics meanwhile.
    unsafe { &*(nodes as *mut [Node] as *const [AtomicU64]) }
}

/// One subtree of the tree written while other threads write others.
///
/// Slots below `base` (the arena as it was) are read and written in place
/// through the shared view: this part touches only its own subtree's slots
/// and groups it was given, so no slot is written by two threads. Groups
/// it makes go to `local`, addressed as `base + offset`; [`Part::stitch`]
/// appends them to the arena and moves those addresses to where they land.
pub(crate) struct Part<'a> {
    shared: &'a [AtomicU64],
    local: Vec<Node>,
    /// Reusable groups by child count: given to this part, or freed by it.
    free: [Vec<u32>; 9],
    /// Shared slots that were given a pointer into `local`.
    patched: Vec<u32>,
    added: isize,
}

impl<'a> Part<'a> {
    /// A part over `shared` that may reuse the groups in `free`, with room
    /// for `room` new slots.
    pub(crate) fn new(shared: &'a [AtomicU64], free: [Vec<u32>; 9], room: usize) -> Self {
        Part {
            shared,
            local: Vec::with_capacity(room),
            free,
            patched: Vec::new(),
            added: 0,
        }
    }

    /// What this part wrote, detached from the shared view.
    pub(crate) fn finish(self) -> Written {
        Written {
            local: self.local,
            free: self.free,
            patched: self.patched,
            added: self.added,
        }
    }

    #[inline(always)]
    fn header(&mut self, g: usize, mask: u8) {
        let h = Node {
            val: 0.0,
            child: mask as u32,
        };
        match g.checked_sub(self.shared.len()) {
            None => self.shared[g].store(to_bits(h), Ordering::Relaxed),
            Some(j) => self.local[j] = h,
        }
    }
}

impl Slots for Part<'_> {
    #[inline(always)]
    fn get(&self, i: usize) -> Node {
        match i.checked_sub(self.shared.len()) {
            None => from_bits(self.shared[i].load(Ordering::Relaxed)),
            Some(j) => self.local[j],
        }
    }
    #[inline(always)]
    fn put(&mut self, i: usize, n: Node) {
        let base = self.shared.len();
        if i < base {
            self.shared[i].store(to_bits(n), Ordering::Relaxed);
            if n.child != LEAF && n.child as usize >= base {
                self.patched.push(i as u32);
            }
        } else {
            self.local[i - base] = n;
        }
    }
    #[inline]
    fn alloc(&mut self, mask: u8) -> usize {
        let k = mask.count_ones() as usize;
        let g = match self.free[k].pop() {
            Some(g) => g as usize,
            None => {
                let g = self.shared.len() + self.local.len();
                self.local.resize(
                    self.local.len() + k + 1,
                    Node {
                        val: 0.0,
                        child: LEAF,
                    },
                );
                g
            }
        };
        self.header(g, mask);
        g
    }
    #[inline]
    fn release(&mut self, g: usize) {
        let k = (self.get(g).child as u8).count_ones() as usize;
        self.free[k].push(g as u32);
    }
    #[inline]
    fn count(&mut self, delta: isize) {
        self.added += delta;
    }
}

/// What a [`Part`] wrote beside the shared arena.
pub(crate) struct Written {
    local: Vec<Node>,
    free: [Vec<u32>; 9],
    patched: Vec<u32>,
    added: isize,
}

impl Octree {
    /// Take up to `n[k]` free groups of each child count `k` off the free
    /// lists, for a [`Part`] to reuse.
    pub(crate) fn take_free(&mut self, n: &[usize; 9]) -> [Vec<u32>; 9] {
        std::array::from_fn(|k| {
            let mut v = Vec::with_capacity(n[k]);
            while v.len() < n[k] {
                let Some(g) = self.pop_free(k) else { break };
                v.push(g as u32);
            }
            v
        })
    }

    /// Append what parts wrote (in order) to the arena: their groups move
    /// from `base + offset` to the end of the arena, the pointers to them
    /// follow, unused groups return to the free lists and the node count
    /// takes their changes. `base` is the arena length they were made over.
    pub(crate) fn stitch(&mut self, parts: Vec<Written>) {
        let base = self.nodes.len();
        let total: usize = parts.iter().map(|p| p.local.len()).sum();
        self.reserve_slots(total);
        for mut p in parts {
            let shift = (self.nodes.len() - base) as u32;
            let moved = |c: u32| {
                if c != LEAF && c as usize >= base {
                    c + shift
                } else {
                    c
                }
            };
            let mut g = 0;
            while g < p.local.len() {
                let k = (p.local[g].child as u8).count_ones() as usize;
                for n in &mut p.local[g + 1..g + 1 + k] {
                    n.child = moved(n.child);
                }
                g += k + 1;
            }
            self.nodes.extend_from_slice(&p.local);
            p.patched.sort_unstable();
            p.patched.dedup();
            for &i in &p.patched {
                let n = &mut self.nodes[i as usize];
                n.child = moved(n.child);
            }
            for list in &p.free {
                for &g in list {
                    self.free_group(moved(g) as usize);
                }
            }
            self.num_nodes = self.num_nodes.wrapping_add_signed(p.added);
        }
    }
}
