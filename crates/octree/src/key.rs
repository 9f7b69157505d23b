//! Discrete keys and the coordinate <-> key arithmetic of OctoMap
//! (`OcTreeBaseImpl::coordToKey*`, `keyToCoord`, `computeChildIdx`).

/// Depth of the tree (number of levels below the root), as in OctoMap.
pub const TREE_DEPTH: u32 = 16;
/// Key offset: key 32768 is the cell whose lower corner is the origin.
pub const TREE_MAX_VAL: i32 = 32768;

/// A discrete cell address: one `u16` per axis, like OctoMap's `OcTreeKey`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct OcTreeKey(pub [u16; 3]);

/// Spread the low 16 bits of `x` so that bit `i` lands on bit `3 i`.
#[inline(always)]
pub(crate) fn spread3(x: u64) -> u64 {
    let mut x = x & 0xffff;
    x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

/// Inverse of [`spread3`].
#[inline(always)]
pub(crate) fn compact3(x: u64) -> u64 {
    let mut x = x & 0x1249_2492_4924_9249;
    x = (x | (x >> 2)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x >> 4)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x >> 8)) & 0x001f_0000_ff00_00ff;
    x = (x | (x >> 16)) & 0x001f_0000_0000_ffff;
    x = (x | (x >> 32)) & 0xffff;
    x
}

impl OcTreeKey {
    /// Child index (0..8) taken at tree level `level` (0 = finest), i.e.
    /// OctoMap's `computeChildIdx(key, level)`: bit of k0 -> +1, k1 -> +2, k2 -> +4.
    #[inline]
    pub fn child_index(&self, level: u32) -> usize {
        let b = |k: u16| ((k >> level) & 1) as usize;
        b(self.0[0]) | (b(self.0[1]) << 1) | (b(self.0[2]) << 2)
    }

    /// 48-bit Morton code whose ascending order is the depth-first (child
    /// 0..7) order of the tree; bits `3l..3l+3` hold `child_index(l)`.
    #[inline]
    pub fn morton(&self) -> u64 {
        spread3(self.0[0] as u64)
            | (spread3(self.0[1] as u64) << 1)
            | (spread3(self.0[2] as u64) << 2)
    }

    /// Inverse of [`OcTreeKey::morton`].
    #[inline]
    pub fn from_morton(m: u64) -> Self {
        OcTreeKey([
            compact3(m) as u16,
            compact3(m >> 1) as u16,
            compact3(m >> 2) as u16,
        ])
    }

    /// OctoMap's `adjustKeyAtDepth`: the key of the centre cell of the node
    /// at `depth` (1..=16) containing this key.
    pub fn at_depth(&self, depth: u32) -> Self {
        let diff = TREE_DEPTH.saturating_sub(depth);
        if diff == 0 {
            return *self;
        }
        let adj = |k: u16| {
            let v = k as i32 - TREE_MAX_VAL;
            (((v >> diff) << diff) + (1 << (diff - 1)) + TREE_MAX_VAL) as u16
        };
        OcTreeKey([adj(self.0[0]), adj(self.0[1]), adj(self.0[2])])
    }
}

/// Resolution-dependent conversions, with OctoMap's exact float/double mix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeyCoder {
    /// Edge length of a leaf cell in metres.
    pub resolution: f64,
    /// `1.0 / resolution` (OctoMap multiplies by this instead of dividing).
    pub factor: f64,
}

impl KeyCoder {
    /// Coder for `resolution` (caller checks it is finite and > 0).
    pub fn new(resolution: f64) -> Self {
        KeyCoder {
            resolution,
            factor: 1.0 / resolution,
        }
    }

    /// `coordToKeyChecked`: `floor(coord * factor) + 32768`, `None` outside 0..65536 or NaN.
    ///
    /// `floor(x)` lies in `[-32768, 32768)` exactly when `x` does (the bounds
    /// are integers), and there it is the truncation minus one where that
    /// rounded up: no call to `floor` (a library call on baseline x86-64).
    #[inline]
    pub fn coord_to_key_checked(&self, coord: f64) -> Option<u16> {
        let x = self.factor * coord;
        // the comparison is false for NaN, rejecting it
        if x >= -(TREE_MAX_VAL as f64) && x < TREE_MAX_VAL as f64 {
            let t = x as i32;
            let s = t - i32::from(t as f64 > x);
            Some((s + TREE_MAX_VAL) as u16)
        } else {
            None
        }
    }

    /// Key of a float point (each coordinate widened to `f64` first, as in OctoMap).
    #[inline]
    pub fn point_to_key(&self, p: [f32; 3]) -> Option<OcTreeKey> {
        Some(OcTreeKey([
            self.coord_to_key_checked(p[0] as f64)?,
            self.coord_to_key_checked(p[1] as f64)?,
            self.coord_to_key_checked(p[2] as f64)?,
        ]))
    }

    /// `keyToCoord(key)`: centre of the leaf cell, in double precision.
    #[inline]
    pub fn key_to_coord(&self, key: u16) -> f64 {
        ((key as i32 - TREE_MAX_VAL) as f64 + 0.5) * self.resolution
    }

    /// `keyToCoord(key, depth)`: centre of the node at `depth` containing `key`.
    pub fn key_to_coord_depth(&self, key: u16, depth: u32) -> f64 {
        if depth == 0 {
            0.0
        } else if depth >= TREE_DEPTH {
            self.key_to_coord(key)
        } else {
            let scale = (1u32 << (TREE_DEPTH - depth)) as f64;
            (((key as f64 - TREE_MAX_VAL as f64) / scale).floor() + 0.5) * self.node_size(depth)
        }
    }

    /// Centre of a leaf key as a float point (`point3d keyToCoord(OcTreeKey)`).
    #[inline]
    pub fn key_to_point(&self, k: OcTreeKey) -> [f32; 3] {
        [
            self.key_to_coord(k.0[0]) as f32,
            self.key_to_coord(k.0[1]) as f32,
            self.key_to_coord(k.0[2]) as f32,
        ]
    }

    /// Centre of the node at `depth` containing `k`, as a float point.
    pub fn key_to_point_depth(&self, k: OcTreeKey, depth: u32) -> [f32; 3] {
        [
            self.key_to_coord_depth(k.0[0], depth) as f32,
            self.key_to_coord_depth(k.0[1], depth) as f32,
            self.key_to_coord_depth(k.0[2], depth) as f32,
        ]
    }

    /// Edge length of a node at `depth` (`sizeLookupTable`).
    #[inline]
    pub fn node_size(&self, depth: u32) -> f64 {
        self.resolution * (1u64 << (TREE_DEPTH - depth.min(TREE_DEPTH))) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// OctoMap's `coordToKeyChecked` written with `floor`, as in its source.
    fn reference(coder: &KeyCoder, coord: f64) -> Option<u16> {
        let s = (coder.factor * coord).floor();
        if s >= -(TREE_MAX_VAL as f64) && s < TREE_MAX_VAL as f64 {
            Some((s as i32 + TREE_MAX_VAL) as u16)
        } else {
            None
        }
    }

    #[test]
    fn coord_to_key_equals_floor_formula() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        for res in [0.05, 0.1, 0.2, 0.37] {
            let coder = KeyCoder::new(res);
            let lim = 32768.0 * res;
            let mut coords = vec![0.0, -0.0, f64::NAN, f64::INFINITY, -f64::INFINITY];
            for i in -40..40 {
                // cell borders, their neighbouring floats and the key range's ends
                for c in [i as f64 * res, lim + i as f64 * res, -lim + i as f64 * res] {
                    coords.extend([c, c.next_up(), c.next_down()]);
                }
            }
            coords.extend((0..20000).map(|_| rng.random_range(-1.1 * lim..1.1 * lim)));
            coords.extend((0..20000).map(|_| rng.random_range(-3.0..3.0)));
            for c in coords {
                assert_eq!(coder.coord_to_key_checked(c), reference(&coder, c), "{c:?}");
                let f = c as f32 as f64;
                assert_eq!(coder.coord_to_key_checked(f), reference(&coder, f), "{f:?}");
            }
        }
    }
}
