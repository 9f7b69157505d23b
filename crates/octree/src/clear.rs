//! Forgetting the map outside a box (a map that follows the robot).
//!
//! Semantics are OctoMap's `deleteNode` applied to every cell outside the
//! box: a pruned leaf straddling the boundary is expanded first, a node
//! whose children are all deleted is deleted too, and nothing is pruned.
//! Unlike `deleteNode` (which refreshes only the parent of a deleted node),
//! every inner node above a change gets the max of its children again,
//! exactly as `updateInnerOccupancy` would leave it.

use crate::key::TREE_DEPTH;
use crate::tree::{Node, Octree, LEAF};
use crate::OctreeError;

/// Where a node's cube lies relative to the key box.
#[derive(PartialEq, Eq)]
enum Side {
    Inside,
    Outside,
    Straddling,
}

fn side(corner: [u16; 3], span: u32, lo: [u16; 3], hi: [u16; 3]) -> Side {
    let mut inside = true;
    for a in 0..3 {
        let (c0, c1) = (corner[a] as u32, corner[a] as u32 + span - 1);
        if c0 > hi[a] as u32 || c1 < lo[a] as u32 {
            return Side::Outside;
        }
        inside &= c0 >= lo[a] as u32 && c1 <= hi[a] as u32;
    }
    if inside {
        Side::Inside
    } else {
        Side::Straddling
    }
}

impl Octree {
    /// Make every cell outside the axis-aligned box `[min, max]` (metres)
    /// unknown and return the number of leaves deleted.
    ///
    /// A leaf cell is kept iff it intersects the box (its key lies between
    /// the keys of `min` and `max`, the rule of [`Octree::leaves_in_bbx`]).
    /// Kept cells keep their log-odds; a pruned leaf crossing the boundary
    /// is expanded and only its outside part deleted; inner nodes above a
    /// change get the max of their children; nothing is pruned. The arena
    /// is compacted when deleted nodes leave more than an eighth of it
    /// unused, so [`Octree::memory_bytes`] falls. Cost: the nodes outside
    /// or on the boundary, plus a copy of the tree when compacting.
    pub fn clear_outside(&mut self, min: [f32; 3], max: [f32; 3]) -> Result<usize, OctreeError> {
        let (lo, hi) = self.bbx_keys(min, max)?;
        if !self.has_root() {
            return Ok(0);
        }
        let (removed, gone) = self.clear_rec(0, 0, [0; 3], lo, hi);
        if gone {
            self.clear();
        } else if removed > 0 && self.slack_slots() * 8 > self.nodes.len() {
            self.compact();
        }
        Ok(removed)
    }

    /// Clear below node `n` (cube at `corner`, `depth`); returns the leaves
    /// deleted and whether `n` itself is to be deleted by its parent.
    fn clear_rec(
        &mut self,
        n: usize,
        depth: u32,
        corner: [u16; 3],
        lo: [u16; 3],
        hi: [u16; 3],
    ) -> (usize, bool) {
        let span = 1u32 << (TREE_DEPTH - depth);
        match side(corner, span, lo, hi) {
            Side::Inside => return (0, false),
            Side::Outside => return (self.drop_below(n, depth), true),
            Side::Straddling => {}
        }
        // a straddling cube is larger than one cell, so depth < 16 here
        if self.nodes[n].child == LEAF {
            self.expand_node(n);
        }
        let half = (span / 2) as u16;
        let mut removed = 0;
        let mut drop = 0u8;
        for (c, slot) in self.kids(n) {
            let mut ck = corner;
            for (a, k) in ck.iter_mut().enumerate() {
                if (c >> a) & 1 == 1 {
                    *k += half;
                }
            }
            let (r, gone) = self.clear_rec(slot, depth + 1, ck, lo, hi);
            removed += r;
            if gone {
                drop |= 1 << c;
            }
        }
        let keep = self.mask_of(n) & !drop;
        if drop != 0 {
            self.num_nodes -= drop.count_ones() as usize;
            if keep == 0 {
                let g = self.nodes[n].child as usize;
                self.free_group(g);
                self.nodes[n].child = LEAF;
                return (removed, true);
            }
            self.keep_children(n, keep);
        }
        if removed > 0 {
            self.set_max_child(n);
        }
        (removed, false)
    }

    /// Free every group below `n` (the slot of `n` itself stays with its
    /// parent's group); returns the leaves in the subtree of `n`.
    fn drop_below(&mut self, n: usize, depth: u32) -> usize {
        let g = self.nodes[n].child;
        if g == LEAF || depth >= TREE_DEPTH {
            return 1;
        }
        let mut leaves = 0;
        for (_, slot) in self.kids(n) {
            leaves += self.drop_below(slot, depth + 1);
            self.num_nodes -= 1;
        }
        self.free_group(g as usize);
        self.nodes[n].child = LEAF;
        leaves
    }

    /// Replace the child group of `n` by one holding only the children in
    /// `keep` (a non-empty subset of the current ones).
    fn keep_children(&mut self, n: usize, keep: u8) {
        let old_g = self.nodes[n].child as usize;
        let old = self.mask_of(n);
        let g = self.alloc_group(keep);
        let (mut src, mut dst) = (old_g + 1, g + 1);
        for c in 0..8 {
            if (old >> c) & 1 == 1 {
                if (keep >> c) & 1 == 1 {
                    self.nodes[dst] = self.nodes[src];
                    dst += 1;
                }
                src += 1;
            }
        }
        self.free_group(old_g);
        self.nodes[n].child = g as u32;
    }

    /// Slots held by freed groups, waiting in the free lists for reuse.
    pub(crate) fn slack_slots(&self) -> usize {
        let mut slack = 0;
        for (k, &head) in self.free_heads.iter().enumerate() {
            let mut g = head;
            while g != u32::MAX {
                slack += k + 1;
                g = self.nodes[g as usize].child;
            }
        }
        slack
    }

    /// Copy the tree into a fresh arena with no freed groups and no spare
    /// capacity (node values and shape unchanged).
    pub(crate) fn compact(&mut self) {
        let mut out: Vec<Node> = Vec::with_capacity(self.num_nodes + self.num_nodes / 7 + 2);
        out.push(self.nodes[0]);
        let mut stack = vec![(0usize, 0usize)]; // (old slot, new slot)
        while let Some((old, new)) = stack.pop() {
            let g = self.nodes[old].child;
            if g == LEAF {
                continue;
            }
            let k = (self.nodes[g as usize].child as u8).count_ones() as usize;
            let ng = out.len();
            out.extend_from_slice(&self.nodes[g as usize..g as usize + 1 + k]);
            out[new].child = ng as u32;
            for i in 1..=k {
                stack.push((g as usize + i, ng + i));
            }
        }
        out.shrink_to_fit();
        self.nodes = out;
        self.free_heads = [u32::MAX; 9];
    }
}
