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

/// Bits of axis `a` in a brick-local leaf index (`x` at bits 0, 3, 6).
const AXIS_BITS: [u32; 3] = [0b001_001_001, 0b010_010_010, 0b100_100_100];

/// Key packed into 16-bit lanes of a `u64` (x, y, z from the low end).
#[inline(always)]
fn pack(k: OcTreeKey) -> u64 {
    k.0[0] as u64 | ((k.0[1] as u64) << 16) | ((k.0[2] as u64) << 32)
}

#[inline(always)]
fn unpack(k: u64) -> OcTreeKey {
    OcTreeKey([k as u16, (k >> 16) as u16, (k >> 32) as u16])
}

/// [`for_each_ray_key`] fused with marking the keys free in `map`.
///
/// The traversal is the same (identical float/double arithmetic, choice of
/// axis and exit tests); it is only reorganised: the `tMax` values live in
/// registers, the key is packed into one `u64` (a step is one add; a
/// carry out of a lane, i.e. a `u16` wrap, is undone), and the current
/// brick and the leaf bit inside it are updated incrementally. A brick is
/// looked up only when the ray crosses into the next one, through links
/// between face neighbours. Rays whose `tMax`/`tDelta` are not all finite
/// (only possible for absurd resolutions) take the plain traversal.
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
    if !t_max.iter().chain(t_delta.iter()).all(|t| t.is_finite()) {
        for_each_ray_key(coder, origin, end, ko, ke, |k| map.set(k, false));
        return;
    }
    let length = length as f64;
    let [mut t0, mut t1, mut t2] = t_max;
    let [d0, d1, d2] = t_delta;
    // per axis: packed increment, lane value after a brick crossing (8: never)
    let inc = |a: usize| ((step[a] as i64) << (16 * a)) as u64;
    let edge = |a: usize| match step[a] {
        1 => 0u32,
        -1 => 7,
        _ => 8,
    };
    let (i0, i1, i2) = (inc(0), inc(1), inc(2));
    let (e0, e1, e2) = (edge(0), edge(1), edge(2));
    let kend = pack(ke);
    let mut k = pack(ko);
    let (brick0, bit0) = map.enter(ko);
    let (mut brick, mut bit) = (brick0, bit0 as u32);
    map.bricks[brick].free[(bit >> 6) as usize & 7] |= 1 << (bit & 63);
    for _ in 0..MAX_STEPS {
        let dim = if t0 < t1 {
            if t0 < t2 {
                0
            } else {
                2
            }
        } else if t1 < t2 {
            1
        } else {
            2
        };
        let (lane, cross) = match dim {
            0 => {
                k = k.wrapping_add(i0);
                t0 += d0;
                let l = k as u32 & 7;
                (l, l == e0)
            }
            1 => {
                k = k.wrapping_add(i1);
                t1 += d1;
                let l = (k >> 16) as u32 & 7;
                (l, l == e1)
            }
            _ => {
                k = k.wrapping_add(i2);
                t2 += d2;
                let l = (k >> 32) as u32 & 7;
                (l, l == e2)
            }
        };
        if cross {
            // a u16 wrap of the lane carried into the next lane: undo it
            let full = (k >> (16 * dim)) as u16;
            if step[dim] > 0 && full == 0 {
                k = k.wrapping_sub(1 << (16 * (dim + 1)));
            } else if step[dim] < 0 && full == u16::MAX {
                k = k.wrapping_add(1 << (16 * (dim + 1)));
            }
        }
        if k == kend {
            return;
        }
        // std::min(std::min(a, b), c)
        let m01 = if t1 < t0 { t1 } else { t0 };
        let dist = if t2 < m01 { t2 } else { m01 };
        if dist > length {
            return;
        }
        bit = (bit & !AXIS_BITS[dim]) | ((crate::insert::LUT3[lane as usize] as u32) << dim);
        if cross {
            brick = map.neighbour(brick, 2 * dim + usize::from(step[dim] > 0), unpack(k));
        }
        map.bricks[brick].free[(bit >> 6) as usize & 7] |= 1 << (bit & 63);
    }
}
