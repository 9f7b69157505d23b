//! The update set of one batch: the cells to update as occupied or free,
//! de-duplicated in sparse bitmaps of 8x8x8 leaves ("bricks", one per
//! depth-13 node), collected by beams through an open-addressing map and
//! merged into one list sorted by Morton code for the write path.

use crate::key::{spread3, OcTreeKey};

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
}

/// A brick-local coordinate 0..8 spread to bits 0, 3, 6 (the leaf bit is
/// `LUT3[x] | LUT3[y] << 1 | LUT3[z] << 2`).
pub(crate) const LUT3: [u16; 8] = [0, 1, 8, 9, 64, 65, 72, 73];

/// Open-addressing map from brick code to a brick; consecutive keys of a
/// ray usually fall into the same brick, which is cached.
pub(crate) struct BrickMap {
    /// `(code, brick index + 1)`; index 0 marks an empty slot.
    slots: Vec<(u64, u32)>,
    shift: u32,
    pub(crate) bricks: Vec<Brick>,
    /// Per brick, the indices + 1 of its face neighbours (`2 * axis + (step > 0)`),
    /// 0 while not yet looked up.
    links: Vec<[u32; 6]>,
    last_hi: u64,
    last_idx: usize,
}

impl BrickMap {
    pub(crate) fn new(expected: usize) -> Self {
        let cap = (expected.max(8) * 2).next_power_of_two();
        BrickMap {
            slots: vec![(0, 0); cap],
            shift: 64 - cap.trailing_zeros(),
            bricks: Vec::with_capacity(expected),
            links: Vec::with_capacity(expected),
            last_hi: u64::MAX,
            last_idx: 0,
        }
    }

    #[inline]
    fn hash(code: u64, shift: u32) -> usize {
        (code.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> shift) as usize
    }

    fn grow(&mut self) {
        let cap = self.slots.len() * 2;
        self.slots = vec![(0, 0); cap];
        self.shift = 64 - cap.trailing_zeros();
        let mask = cap - 1;
        for (i, b) in self.bricks.iter().enumerate() {
            let mut h = Self::hash(b.code, self.shift);
            while self.slots[h].1 != 0 {
                h = (h + 1) & mask;
            }
            self.slots[h] = (b.code, i as u32 + 1);
        }
    }

    #[inline]
    fn lookup(&mut self, code: u64) -> usize {
        let mask = self.slots.len() - 1;
        let mut h = Self::hash(code, self.shift);
        loop {
            let (c, s) = self.slots[h];
            if s == 0 {
                break;
            }
            if c == code {
                return s as usize - 1;
            }
            h = (h + 1) & mask;
        }
        let idx = self.bricks.len();
        self.bricks.push(Brick::new(code));
        self.links.push([0; 6]);
        self.slots[h] = (code, idx as u32 + 1);
        if self.bricks.len() * 2 > self.slots.len() {
            self.grow();
        }
        idx
    }

    /// Brick index and brick-local leaf bit of `key` (the brick is created
    /// if needed and becomes the cached one).
    #[inline]
    pub(crate) fn enter(&mut self, key: OcTreeKey) -> (usize, u16) {
        let k = key.0;
        let hi = ((k[0] >> 3) as u64) | (((k[1] >> 3) as u64) << 16) | (((k[2] >> 3) as u64) << 32);
        if hi != self.last_hi {
            let code = spread3((k[0] >> 3) as u64)
                | (spread3((k[1] >> 3) as u64) << 1)
                | (spread3((k[2] >> 3) as u64) << 2);
            self.last_idx = self.lookup(code);
            self.last_hi = hi;
        }
        let b = LUT3[(k[0] & 7) as usize]
            | (LUT3[(k[1] & 7) as usize] << 1)
            | (LUT3[(k[2] & 7) as usize] << 2);
        (self.last_idx, b)
    }

    /// Index of the brick containing `key`, a face neighbour (direction
    /// `slot` = `2 * axis + (step > 0)`) of brick `from`; the link is
    /// remembered both ways.
    ///
    /// Only the remembered link is read inline: the look-up is a cold call,
    /// so that a ray walk keeps its state in registers around it.
    #[inline(always)]
    pub(crate) fn neighbour(&mut self, from: usize, slot: usize, key: OcTreeKey) -> usize {
        let l = self.links[from][slot];
        if l != 0 {
            return l as usize - 1;
        }
        self.link(from, slot, key)
    }

    /// First crossing from brick `from` towards `slot`: look the brick up by
    /// hash and remember the link both ways.
    #[cold]
    #[inline(never)]
    fn link(&mut self, from: usize, slot: usize, key: OcTreeKey) -> usize {
        let k = key.0;
        let code = spread3((k[0] >> 3) as u64)
            | (spread3((k[1] >> 3) as u64) << 1)
            | (spread3((k[2] >> 3) as u64) << 2);
        let idx = self.lookup(code);
        self.links[from][slot] = idx as u32 + 1;
        self.links[idx][slot ^ 1] = from as u32 + 1;
        idx
    }

    /// Mark `key` as occupied (`hit`) or free without making its brick the
    /// cached one (so the cache keeps a beam origin's brick).
    #[inline]
    pub(crate) fn set_uncached(&mut self, key: OcTreeKey, hit: bool) {
        let k = key.0;
        let code = spread3((k[0] >> 3) as u64)
            | (spread3((k[1] >> 3) as u64) << 1)
            | (spread3((k[2] >> 3) as u64) << 2);
        let i = self.lookup(code);
        let b = LUT3[(k[0] & 7) as usize]
            | (LUT3[(k[1] & 7) as usize] << 1)
            | (LUT3[(k[2] & 7) as usize] << 2);
        let brick = &mut self.bricks[i];
        let w = if hit { &mut brick.occ } else { &mut brick.free };
        w[(b >> 6) as usize] |= 1 << (b & 63);
    }

    /// Mark `key` as free (`hit == false`) or occupied.
    #[inline]
    pub(crate) fn set(&mut self, key: OcTreeKey, hit: bool) {
        let (i, b) = self.enter(key);
        let brick = &mut self.bricks[i];
        let w = if hit { &mut brick.occ } else { &mut brick.free };
        w[(b >> 6) as usize] |= 1 << (b & 63);
    }
}

/// One tracer's bricks with their `(code, index)` order sorted by code
/// (codes are unique within a part); sorting is done where the part is made,
/// so that parallel tracers sort in parallel.
pub(crate) struct Part {
    bricks: Vec<Brick>,
    order: Vec<(u64, u32)>,
}

impl Part {
    pub(crate) fn new(bricks: Vec<Brick>) -> Self {
        let mut order: Vec<(u64, u32)> = bricks
            .iter()
            .enumerate()
            .map(|(i, b)| (b.code, i as u32))
            .collect();
        order.sort_unstable();
        Part { bricks, order }
    }
}

/// Merge brick lists (OR of equal codes), sort by code and remove occupied
/// cells from the free masks. Deterministic for any split of the input.
pub(crate) fn finish_bricks(parts: Vec<Vec<Brick>>) -> Vec<Brick> {
    merge_parts(parts.into_iter().map(Part::new).collect())
}

/// [`finish_bricks`] for parts already sorted: a merge of the sorted orders,
/// in which each brick is copied once.
pub(crate) fn merge_parts(parts: Vec<Part>) -> Vec<Brick> {
    let total: usize = parts.iter().map(|p| p.order.len()).sum();
    let mut out: Vec<Brick> = Vec::with_capacity(total);
    let mut pos = vec![0usize; parts.len()];
    loop {
        let mut code = u64::MAX;
        let mut any = false;
        for (p, &at) in parts.iter().zip(&pos) {
            if let Some(&(c, _)) = p.order.get(at) {
                if !any || c < code {
                    code = c;
                    any = true;
                }
            }
        }
        if !any {
            break;
        }
        let mut b = Brick::new(code);
        for (p, at) in parts.iter().zip(pos.iter_mut()) {
            if let Some(&(c, i)) = p.order.get(*at) {
                if c == code {
                    let src = &p.bricks[i as usize];
                    for w in 0..8 {
                        b.occ[w] |= src.occ[w];
                        b.free[w] |= src.free[w];
                    }
                    *at += 1;
                }
            }
        }
        for w in 0..8 {
            b.free[w] &= !b.occ[w];
        }
        out.push(b);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use std::collections::BTreeMap;

    /// Updates split at random among 1..6 maps merge to the same sorted
    /// bricks as a plain per-key reference (a hit wins over a miss).
    #[test]
    fn merged_parts_equal_reference_for_any_split() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        for _ in 0..50 {
            let updates: Vec<(OcTreeKey, bool)> = (0..rng.random_range(0..3000))
                .map(|_| {
                    let k = std::array::from_fn(|_| 32768 + rng.random_range(0..40u16));
                    (OcTreeKey(k), rng.random_bool(0.2))
                })
                .collect();
            let mut reference: BTreeMap<OcTreeKey, bool> = BTreeMap::new();
            for &(k, hit) in &updates {
                *reference.entry(k).or_insert(false) |= hit;
            }
            let n = rng.random_range(1..6);
            let mut maps: Vec<BrickMap> = (0..n).map(|_| BrickMap::new(8)).collect();
            for &(k, hit) in &updates {
                maps[rng.random_range(0..n)].set(k, hit);
            }
            let parts = maps.into_iter().map(|m| Part::new(m.bricks)).collect();
            let merged = merge_parts(parts);
            assert!(merged.windows(2).all(|w| w[0].code < w[1].code));
            let mut got: BTreeMap<OcTreeKey, bool> = BTreeMap::new();
            for b in &merged {
                for bit in 0..512u64 {
                    let (w, m) = ((bit / 64) as usize, 1u64 << (bit % 64));
                    assert!(b.occ[w] & b.free[w] == 0);
                    if (b.occ[w] | b.free[w]) & m == 0 {
                        continue;
                    }
                    // brick code and leaf bit back to a key (both are interleaved x, y, z)
                    let leaf = |a: u32| {
                        let c = crate::key::compact3(b.code >> a) << 3;
                        (c | crate::key::compact3(bit >> a)) as u16
                    };
                    got.insert(OcTreeKey([leaf(0), leaf(1), leaf(2)]), b.occ[w] & m != 0);
                }
            }
            assert_eq!(got, reference);
        }
    }
}
