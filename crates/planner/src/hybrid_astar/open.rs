//! Open-list entries ordered by one integer comparison.
//!
//! An entry orders by `f`, then by the heuristic in single precision (nearer the goal first),
//! then by node index, as `f64::total_cmp` / `f32::total_cmp` would: each float is mapped to
//! an unsigned key with the same order and the three are packed into one `u128`. A heap pop
//! compares entries a few dozen times, and two float `total_cmp`s per comparison were a tenth
//! of the search's time.

use std::cmp::Ordering;

/// An open-list entry, 16 bytes (the heap is the search's largest array); the heap's top is
/// the smallest key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct QItem(u128);

/// `x`'s position in `f64::total_cmp`'s order, as an unsigned key.
fn key64(x: f64) -> u64 {
    let b = x.to_bits();
    // negative: flip every bit; positive: flip the sign bit
    if b >> 63 == 1 {
        !b
    } else {
        b | (1 << 63)
    }
}

/// `x`'s position in `f32::total_cmp`'s order, as an unsigned key.
fn key32(x: f32) -> u32 {
    let b = x.to_bits();
    if b >> 31 == 1 {
        !b
    } else {
        b | (1 << 31)
    }
}

/// The inverse of [`key32`].
fn unkey32(k: u32) -> f32 {
    f32::from_bits(if k >> 31 == 1 { k & !(1 << 31) } else { !k })
}

impl QItem {
    /// The entry of `node` with total cost estimate `f` and heuristic `h`.
    pub(super) fn new(f: f64, h: f32, node: u32) -> Self {
        Self(u128::from(key64(f)) << 64 | u128::from(key32(h)) << 32 | u128::from(node))
    }

    /// Its node.
    pub(super) fn node(self) -> u32 {
        self.0 as u32
    }

    /// Its heuristic (single precision).
    pub(super) fn h(self) -> f32 {
        unkey32((self.0 >> 32) as u32)
    }
}

impl Ord for QItem {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.cmp(&self.0)
    }
}

impl PartialOrd for QItem {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The old field-by-field order with `total_cmp`.
    fn reference(a: (f64, f32, u32), b: (f64, f32, u32)) -> Ordering {
        b.0.total_cmp(&a.0)
            .then_with(|| b.1.total_cmp(&a.1))
            .then_with(|| b.2.cmp(&a.2))
    }

    #[test]
    fn order_equals_total_cmp_and_h_round_trips() {
        let mut rng = crate::rng::Rng::new(2);
        let specials = [0.0, -0.0, 1.0, -1.0, 1e-310, f64::INFINITY, f64::MAX, 3.5];
        let pick = |rng: &mut crate::rng::Rng| -> (f64, f32, u32) {
            let f = if rng.uniform() < 0.3 {
                specials[rng.below(specials.len())]
            } else {
                rng.range(-10.0, 100.0).round() * 0.5
            };
            let h = (rng.range(-2.0, 50.0) as f32).round();
            (f, h, rng.below(4) as u32)
        };
        for _ in 0..20_000 {
            let (a, b) = (pick(&mut rng), pick(&mut rng));
            let (qa, qb) = (QItem::new(a.0, a.1, a.2), QItem::new(b.0, b.1, b.2));
            assert_eq!(qa.cmp(&qb), reference(a, b), "{a:?} {b:?}");
            assert_eq!(qa.h().to_bits(), a.1.to_bits());
            assert_eq!(qa.node(), a.2);
        }
    }
}
