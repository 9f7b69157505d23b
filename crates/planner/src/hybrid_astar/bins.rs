//! Which node holds each search bin, and whether it has been expanded.
//!
//! The search looks a bin up for every successor it makes, so this is its hottest memory
//! access. Up to [`DENSE_LIMIT`] bins the table is one slot per bin, indexed by the bin key
//! (cells row-major, headings innermost), so successors of one node land in nearby slots; its
//! pages of [`PAGE`] slots are allocated when first written, so a short search on a big grid
//! pays only for what it touches. Larger bin spaces fall back to a hash map.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// Most bins held densely (a page pointer per [`PAGE`] bins: 1 MiB of pointers at most).
pub(super) const DENSE_LIMIT: u64 = 1 << 27;

/// Slots per page of the dense table (4 bytes each: 8 KiB).
pub(super) const PAGE: usize = 1 << 11;

/// A bin's holder: its node index, 4 bytes (the table's pages are the search's most scattered
/// memory accesses, so fewer bytes per slot is fewer cache and TLB misses; the holder's cost,
/// needed only when a successor lands in an occupied bin, is read from the node itself).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Slot {
    /// Node index + 1 (0: empty), with [`CLOSED`] set once expanded.
    tag: u32,
}

const CLOSED: u32 = 1 << 31;

impl Slot {
    /// The slot of node `node`, open.
    pub(super) fn open(node: u32) -> Self {
        Self { tag: node + 1 }
    }

    /// The holder's node index, if any.
    pub(super) fn node(&self) -> Option<u32> {
        (self.tag != 0).then(|| (self.tag & !CLOSED) - 1)
    }

    /// Whether the holder has been expanded.
    pub(super) fn closed(&self) -> bool {
        self.tag & CLOSED != 0
    }

    /// This slot, expanded.
    pub(super) fn close(self) -> Self {
        Self {
            tag: self.tag | CLOSED,
        }
    }
}

#[derive(Default)]
pub(super) struct FxHasher(u64);
impl Hasher for FxHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

/// Bin key → [`Slot`].
pub(super) enum BinTable {
    /// One slot per bin, in pages allocated on first write.
    Dense(Vec<Option<Box<[Slot]>>>),
    /// Slots of the bins touched so far.
    Sparse(HashMap<u64, Slot, BuildHasherDefault<FxHasher>>),
}

impl BinTable {
    /// A table for keys `0..bins`.
    pub(super) fn new(bins: u64) -> Self {
        if bins <= DENSE_LIMIT {
            BinTable::Dense(vec![None; (bins as usize).div_ceil(PAGE)])
        } else {
            BinTable::Sparse(HashMap::default())
        }
    }

    /// The slot of bin `key` (empty when untouched).
    #[inline]
    pub(super) fn get(&self, key: u64) -> Slot {
        match self {
            BinTable::Dense(pages) => {
                let (page, i) = (key as usize / PAGE, key as usize % PAGE);
                match pages.get(page) {
                    Some(Some(p)) => p[i],
                    _ => Slot::default(),
                }
            }
            BinTable::Sparse(m) => m.get(&key).copied().unwrap_or_default(),
        }
    }

    /// Sets the slot of bin `key`.
    #[inline]
    pub(super) fn set(&mut self, key: u64, slot: Slot) {
        match self {
            BinTable::Dense(pages) => {
                let (page, i) = (key as usize / PAGE, key as usize % PAGE);
                if let Some(p) = pages.get_mut(page) {
                    p.get_or_insert_with(|| vec![Slot::default(); PAGE].into_boxed_slice())[i] =
                        slot;
                }
            }
            BinTable::Sparse(m) => {
                m.insert(key, slot);
            }
        }
    }
}
