//! The blocked cells packed one bit per cell, row-major like the grid, so that the exact test
//! reads a row of a footprint's candidate cells in one load and visits only the blocked ones.

/// Blocked cells as bits; bit `i` is cell `i` (`row · cols + col`).
#[derive(Debug)]
pub(super) struct BlockedBits {
    /// The bits, and one zero word past the end (a span is read as two words).
    words: Vec<u64>,
}

impl BlockedBits {
    /// Packs `blocked`, asking `keep_going` before each `chunk` cells (a multiple of 64);
    /// `None` when it says stop.
    pub(super) fn pack(
        blocked: &[bool],
        chunk: usize,
        keep_going: &mut dyn FnMut() -> bool,
    ) -> Option<Self> {
        debug_assert!(chunk.is_multiple_of(64));
        let mut words = Vec::with_capacity(blocked.len().div_ceil(64) + 1);
        for part in blocked.chunks(chunk.max(64)) {
            if !keep_going() {
                return None;
            }
            words.extend(part.chunks(64).map(|w| {
                w.iter()
                    .enumerate()
                    .fold(0u64, |v, (i, &b)| v | (u64::from(b) << i))
            }));
        }
        words.push(0);
        Some(Self { words })
    }

    /// Bits `start .. start + len` (`len ≤ 64`, all inside the grid) as the low bits.
    #[inline]
    pub(super) fn span(&self, start: usize, len: u32) -> u64 {
        let (w, shift) = (start / 64, start % 64);
        let pair = u128::from(self.words[w]) | (u128::from(self.words[w + 1]) << 64);
        let v = (pair >> shift) as u64;
        if len >= 64 {
            v
        } else {
            v & ((1u64 << len) - 1)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_equal_the_cells() {
        let mut rng = crate::rng::Rng::new(4);
        let cells: Vec<bool> = (0..1000).map(|_| rng.uniform() < 0.3).collect();
        let bits = BlockedBits::pack(&cells, 128, &mut || true).unwrap();
        for _ in 0..2000 {
            let start = rng.below(1000);
            let len = (1 + rng.below(64)).min(1000 - start) as u32;
            let v = bits.span(start, len);
            for k in 0..64 {
                let want = (k as u32) < len && cells[start + k];
                assert_eq!(v >> k & 1 == 1, want, "{start} {len} {k}");
            }
        }
        let mut calls = 0;
        assert!(BlockedBits::pack(&cells, 128, &mut || {
            calls += 1;
            calls < 3
        })
        .is_none());
    }
}
