//! Amanatides-Woo ray traversal reproducing `OcTreeBaseImpl::computeRayKeys`
//! bit for bit (float points and direction, double `tMax`/`tDelta`).

use crate::insert::BrickMap;
use crate::key::{KeyCoder, OcTreeKey};

/// `(p - o).norm()` as OctoMap computes it: float squares summed in float,
/// square root in double.
#[inline]
pub(crate) fn norm_f32(d: [f32; 3]) -> f64 {
    ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) as f64).sqrt()
}

#[inline]
pub(crate) fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `Vector3::normalized()`: divide by `(float) norm` when the norm is > 0.
#[inline]
pub(crate) fn normalized(d: [f32; 3]) -> [f32; 3] {
    let len = norm_f32(d);
    if len > 0.0 {
        let l = len as f32;
        [d[0] / l, d[1] / l, d[2] / l]
    } else {
        d
    }
}

/// End of a beam clipped to `maxrange`: `origin + direction * (float) maxrange`.
#[inline]
pub(crate) fn clipped_end(origin: [f32; 3], p: [f32; 3], maxrange: f64) -> [f32; 3] {
    let d = normalized(sub(p, origin));
    let m = maxrange as f32;
    [
        origin[0] + d[0] * m,
        origin[1] + d[1] * m,
        origin[2] + d[2] * m,
    ]
}

/// Upper bound on traversal steps; a valid ray inside the key space needs
/// far fewer, so this only guards against pathological float input.
const MAX_STEPS: usize = 3 * 65536 + 8;

/// Visit the free-space keys of the beam `origin -> end` exactly as
/// `computeRayKeys` would push them (origin key first, end key excluded).
/// `ko`/`ke` are the already checked keys of `origin`/`end`.
#[inline]
pub(crate) fn for_each_ray_key<F: FnMut(OcTreeKey)>(
    coder: &KeyCoder,
    origin: [f32; 3],
    end: [f32; 3],
    ko: OcTreeKey,
    ke: OcTreeKey,
    mut f: F,
) {
    if ko == ke {
        return;
    }
    f(ko);
    let mut dir = sub(end, origin);
    let length = norm_f32(dir) as f32;
    dir = [dir[0] / length, dir[1] / length, dir[2] / length];
    let res = coder.resolution;
    let mut step = [0i32; 3];
    let mut t_max = [f64::MAX; 3];
    let mut t_delta = [f64::MAX; 3];
    for i in 0..3 {
        step[i] = if dir[i] > 0.0 {
            1
        } else if dir[i] < 0.0 {
            -1
        } else {
            0
        };
        if step[i] != 0 {
            let mut border = coder.key_to_coord(ko.0[i]);
            border += (step[i] as f64 * res * 0.5) as f32 as f64;
            t_max[i] = (border - origin[i] as f64) / dir[i] as f64;
            t_delta[i] = res / (dir[i].abs() as f64);
        }
    }
    let length = length as f64;
    let mut cur = ko;
    for _ in 0..MAX_STEPS {
        let dim = if t_max[0] < t_max[1] {
            if t_max[0] < t_max[2] {
                0
            } else {
                2
            }
        } else if t_max[1] < t_max[2] {
            1
        } else {
            2
        };
        cur.0[dim] = cur.0[dim].wrapping_add_signed(step[dim] as i16);
        t_max[dim] += t_delta[dim];
        if cur == ke {
            return;
        }
        // std::min(std::min(a, b), c)
        let m01 = if t_max[1] < t_max[0] {
            t_max[1]
        } else {
            t_max[0]
        };
        let dist = if t_max[2] < m01 { t_max[2] } else { m01 };
        if dist > length {
            return;
        }
        f(cur);
    }
}

/// Bits of axis `a` in a brick-local leaf index (`x` at bits 0, 3, 6, ...).
const AXIS_BITS: [u16; 3] = [0b001_001_001, 0b010_010_010, 0b100_100_100];

/// [`for_each_ray_key`] fused with marking the keys free in `map`: the
/// same traversal (identical float/double arithmetic and exit tests), but
/// the current brick and the leaf's bit inside it are updated incrementally
/// (one brick lookup per brick entered instead of one per key).
#[inline]
pub(crate) fn mark_ray_free(
    map: &mut BrickMap,
    coder: &KeyCoder,
    origin: [f32; 3],
    end: [f32; 3],
    ko: OcTreeKey,
    ke: OcTreeKey,
) {
    if ko == ke {
        return;
    }
    let mut dir = sub(end, origin);
    let length = norm_f32(dir) as f32;
    dir = [dir[0] / length, dir[1] / length, dir[2] / length];
    let res = coder.resolution;
    let mut step = [0i32; 3];
    let mut t_max = [f64::MAX; 3];
    let mut t_delta = [f64::MAX; 3];
    for i in 0..3 {
        step[i] = if dir[i] > 0.0 {
            1
        } else if dir[i] < 0.0 {
            -1
        } else {
            0
        };
        if step[i] != 0 {
            let mut border = coder.key_to_coord(ko.0[i]);
            border += (step[i] as f64 * res * 0.5) as f32 as f64;
            t_max[i] = (border - origin[i] as f64) / dir[i] as f64;
            t_delta[i] = res / (dir[i].abs() as f64);
        }
    }
    let length = length as f64;
    let mut cur = ko;
    let (mut brick, mut bit) = map.enter(cur);
    map.mark_free(brick, bit);
    for _ in 0..MAX_STEPS {
        let dim = if t_max[0] < t_max[1] {
            if t_max[0] < t_max[2] {
                0
            } else {
                2
            }
        } else if t_max[1] < t_max[2] {
            1
        } else {
            2
        };
        let old = cur.0[dim];
        let new = old.wrapping_add_signed(step[dim] as i16);
        cur.0[dim] = new;
        t_max[dim] += t_delta[dim];
        if cur == ke {
            return;
        }
        // std::min(std::min(a, b), c)
        let m01 = if t_max[1] < t_max[0] {
            t_max[1]
        } else {
            t_max[0]
        };
        let dist = if t_max[2] < m01 { t_max[2] } else { m01 };
        if dist > length {
            return;
        }
        if (old ^ new) & !7 != 0 {
            (brick, bit) = map.enter(cur);
        } else {
            bit = (bit & !AXIS_BITS[dim]) | (crate::insert::LUT3[(new & 7) as usize] << dim);
        }
        map.mark_free(brick, bit);
    }
}
