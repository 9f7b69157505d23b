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

/// Merge brick lists (OR of equal codes), sort by code and remove occupied
/// cells from the free masks. Deterministic for any split of the input.
/// Only `(code, part, index)` triples are sorted; each brick moves once.
pub(crate) fn finish_bricks(parts: Vec<Vec<Brick>>) -> Vec<Brick> {
    let total: usize = parts.iter().map(|p| p.len()).sum();
    let mut order: Vec<(u64, u32, u32)> = Vec::with_capacity(total);
    for (pi, p) in parts.iter().enumerate() {
        order.extend(
            p.iter()
                .enumerate()
                .map(|(i, b)| (b.code, pi as u32, i as u32)),
        );
    }
    order.sort_unstable();
    let mut out: Vec<Brick> = Vec::with_capacity(total);
    for (code, pi, i) in order {
        let b = &parts[pi as usize][i as usize];
        match out.last_mut() {
            Some(last) if last.code == code => {
                for w in 0..8 {
                    last.occ[w] |= b.occ[w];
                    last.free[w] |= b.free[w];
                }
            }
            _ => out.push(b.clone()),
        }
    }
    for b in &mut out {
        for w in 0..8 {
            b.free[w] &= !b.occ[w];
        }
    }
    out
}
