//! Amanatides-Woo ray traversal reproducing `OcTreeBaseImpl::computeRayKeys`
//! bit for bit (float points and direction, double `tMax`/`tDelta`).

use crate::brick::BrickMap;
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

/// The key step along one axis of a ray direction: +1, -1, or 0 where the ray is parallel
/// to that axis's cell borders.
#[inline(always)]
pub(crate) fn axis_step(d: f32) -> i32 {
    if d > 0.0 {
        1
    } else if d < 0.0 {
        -1
    } else {
        0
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

/// What the set-up of a walk needs of its origin, the same for every beam
/// of a scan: the origin, its key, and per axis the distance (double) from
/// the origin to its cell's border on the side of a step -1 or +1.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Start {
    pub origin: [f32; 3],
    pub ko: OcTreeKey,
    gap: [[f64; 2]; 3],
}

impl Start {
    /// `ko` must be the key of `origin`.
    pub(crate) fn new(coder: &KeyCoder, origin: [f32; 3], ko: OcTreeKey) -> Self {
        let res = coder.resolution;
        let gap = std::array::from_fn(|i| {
            [-1.0, 1.0].map(|s: f64| {
                let mut border = coder.key_to_coord(ko.0[i]);
                border += (s * res * 0.5) as f32 as f64;
                border - origin[i] as f64
            })
        });
        Start { origin, ko, gap }
    }
}

/// The set-up of `computeRayKeys` for the beam from `start` to `end`: per
/// axis the step, `tMax` and `tDelta`, and the beam's length (float, then
/// widened), all with OctoMap's arithmetic.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Walk {
    pub step: [i32; 3],
    pub t_max: [f64; 3],
    pub t_delta: [f64; 3],
    pub length: f64,
}

impl Walk {
    #[inline(always)]
    pub(crate) fn new(coder: &KeyCoder, start: &Start, end: [f32; 3]) -> Self {
        let mut dir = sub(end, start.origin);
        let length = norm_f32(dir) as f32;
        dir = [dir[0] / length, dir[1] / length, dir[2] / length];
        let res = coder.resolution;
        let mut step = [0i32; 3];
        let mut t_max = [f64::MAX; 3];
        let mut t_delta = [f64::MAX; 3];
        for i in 0..3 {
            step[i] = axis_step(dir[i]);
            if step[i] != 0 {
                // (border - origin) / dir, the border's terms taken from `start`
                t_max[i] = start.gap[i][usize::from(step[i] > 0)] / dir[i] as f64;
                t_delta[i] = res / (dir[i].abs() as f64);
            }
        }
        Walk {
            step,
            t_max,
            t_delta,
            length: length as f64,
        }
    }

    /// Whether every `tMax` and `tDelta` is finite (only absurd resolutions
    /// or coordinates make one infinite or NaN).
    #[inline(always)]
    pub(crate) fn finite(&self) -> bool {
        self.t_max
            .iter()
            .chain(self.t_delta.iter())
            .all(|t| t.is_finite())
    }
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
    let Walk {
        step,
        mut t_max,
        t_delta,
        length,
    } = Walk::new(coder, &Start::new(coder, origin, ko), end);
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

/// Bits of the x axis in a brick-local leaf index (y: `<< 1`, z: `<< 2`).
const X_BITS: u32 = 0b001_001_001;

/// `LUT3` widened: local coordinate 0..8 spread to bits 0, 3, 6.
const LUT3_32: [u32; 8] = [0, 1, 8, 9, 64, 65, 72, 73];

/// Key packed into 16-bit lanes of a `u64` (x, y, z from the low end).
#[inline(always)]
fn pack(k: OcTreeKey) -> u64 {
    k.0[0] as u64 | ((k.0[1] as u64) << 16) | ((k.0[2] as u64) << 32)
}

#[inline(always)]
fn unpack(k: u64) -> OcTreeKey {
    OcTreeKey([k as u16, (k >> 16) as u16, (k >> 32) as u16])
}

/// [`for_each_ray_key`] fused with marking the keys free in `map`, and the
/// end cell `ke` occupied if `hit` (from `start`, key `start.ko`).
///
/// The traversal is the same (identical float/double arithmetic, choice of
/// axis and exit tests); it is only reorganised: the `tMax` values live in
/// registers, the key is packed into one `u64` (a step is one add; a
/// carry out of a lane, i.e. a `u16` wrap, is undone), and the current
/// brick and the leaf bit inside it are updated incrementally. A brick is
/// looked up only when the ray crosses into the next one, through links
/// between face neighbours. Rays whose `tMax`/`tDelta` are not all finite
/// (only possible for absurd resolutions) take the plain traversal.
///
/// Per beam no brick is looked up by hash in the common case: the origin's
/// brick stays the map's cached one (the end cell never replaces it), and
/// a walk that stops on `ke` marks it in the brick it stepped into.
///
/// Measured on a 2 GHz Zen 1 core: about 10 cycles per step, not set by
/// the marking (a walk that marks nothing is no faster). No faster were:
/// four beams in AVX2 lanes (Zen 1 splits 256-bit operations), a
/// branch-free brick crossing through the links, a step count in place of
/// the test against `ke`, an exit test on the stepped axis only, and
/// set-ups done a block ahead.
///
/// The cost is not the axis choice's mispredicts: a scan's consecutive
/// beams take almost the same axis sequence, so its branches predict well
/// (beams along one axis, which never mispredict, still take about 8
/// cycles a step). Nor is it simply the loop's length (about 37
/// instructions a step): shorter variants were no faster. Also no faster:
/// the axis chosen with SSE2 compare masks (no branch; 15 % faster on beams
/// of random directions, 20-25 % slower on the street and indoor scans),
/// the exit test moved to the next step's chosen `tMax` (5-10 % slower on
/// the street scan), the same test as a count of the axes whose `tMax` is
/// still within `length` (8-12 % slower on the street scan), and the step
/// bound counted at brick crossings only (two instructions fewer a step;
/// within the noise).
///
/// On the Zen 5 core (AVX-512; the `trace_timing` tool in `insert.rs`, the
/// trace alone, minimum of 31 runs, before and after interleaved) a step
/// costs about 3.3 ns on both scans (street 15.7 M steps at 0.1 m in 53 ms,
/// dense indoor 4.05 M in 13.7 ms); per-beam set-up is small beside it. The
/// bitmap write is not what bounds it: a walk that marks nothing took the
/// same time (13.7 vs 13.7 ms dense, 52.7 vs 52.7 ms street, 0.1 m), so
/// the load-OR-store on a word that 3 of 4 steps share costs nothing on the
/// critical path. Also measured and not kept there: the current bitmap word
/// in a register, written back when the lane's top bit changes or the walk
/// ends (exact, but 7-25 % slower: dense 0.1 m 14.2-15.6 -> 16.3-19.6 ms,
/// street 0.2 m 25.5-26.8 -> 28.8-31.5 ms; the word-change branch is taken
/// once in about four steps, irregularly), and two walks stepped in one loop,
/// each lane refilled with the next beam when its walk ends (1.6-1.9x slower:
/// street 0.1 m 54-57 -> 91-93 ms, dense 16-18 -> 25-32 ms; the two lanes'
/// state does not fit the registers, and the same walk as one lane in a
/// struct was already 0-13 % slower). The step is throughput bound, not
/// latency bound (its only loop-carried chain is one `addsd`), so there is
/// no latency for a second walk to hide.
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn mark_beam(
    map: &mut BrickMap,
    coder: &KeyCoder,
    start: &Start,
    end: [f32; 3],
    ke: OcTreeKey,
    hit: bool,
) {
    let w = Walk::new(coder, start, end);
    let (origin, ko) = (start.origin, start.ko);
    if !mark_ray_free(map, coder, origin, end, ko, ke, hit, &w) && hit {
        map.set_uncached(ke, true);
    }
}

/// The walk of [`mark_beam`] (set up as `w`); returns whether it marked
/// `ke` (only when `hit` and the walk stopped on `ke`).
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn mark_ray_free(
    map: &mut BrickMap,
    coder: &KeyCoder,
    origin: [f32; 3],
    end: [f32; 3],
    ko: OcTreeKey,
    ke: OcTreeKey,
    hit: bool,
    w: &Walk,
) -> bool {
    if ko == ke {
        return false;
    }
    if !w.finite() {
        for_each_ray_key(coder, origin, end, ko, ke, |k| map.set(k, false));
        return false;
    }
    let Walk {
        step,
        t_max,
        t_delta,
        length,
    } = *w;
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
    let slot = |a: usize| 2 * a + usize::from(step[a] > 0);
    let (p0, p1, p2) = (slot(0), slot(1), slot(2));
    let (brick0, bit0) = map.enter(ko);
    let mut bit = bit0 as u32;
    let mut brick = brick0;
    let mut free = &mut map.bricks[brick].free;
    free[(bit >> 6) as usize & 7] |= 1 << (bit & 63);
    // one axis step: the same tests as for_each_ray_key, constants per axis
    macro_rules! step_axis {
        ($t:ident, $d:ident, $inc:ident, $edge:ident, $slot:ident, $axis:literal) => {{
            k = k.wrapping_add($inc);
            $t += $d;
            let lane = (k >> (16 * $axis)) as u32 & 7;
            let cross = lane == $edge;
            if cross {
                // a u16 wrap of the lane carried into the next lane: undo it
                let full = (k >> (16 * $axis)) as u16;
                if $edge == 0 && full == 0 {
                    k = k.wrapping_sub(1 << (16 * ($axis + 1)));
                } else if $edge == 7 && full == u16::MAX {
                    k = k.wrapping_add(1 << (16 * ($axis + 1)));
                }
            }
            bit = (bit & !(X_BITS << $axis)) | (LUT3_32[lane as usize] << $axis);
            if k == kend {
                if hit {
                    if cross {
                        brick = map.neighbour(brick, $slot, unpack(k));
                    }
                    map.bricks[brick].occ[(bit >> 6) as usize & 7] |= 1 << (bit & 63);
                }
                return hit;
            }
            // std::min(std::min(a, b), c)
            let m01 = if t1 < t0 { t1 } else { t0 };
            let dist = if t2 < m01 { t2 } else { m01 };
            if dist > length {
                return false;
            }
            if cross {
                brick = map.neighbour(brick, $slot, unpack(k));
                free = &mut map.bricks[brick].free;
            }
            free[(bit >> 6) as usize & 7] |= 1 << (bit & 63);
        }};
    }
    for _ in 0..MAX_STEPS {
        if t0 < t1 {
            if t0 < t2 {
                step_axis!(t0, d0, i0, e0, p0, 0)
            } else {
                step_axis!(t2, d2, i2, e2, p2, 2)
            }
        } else if t1 < t2 {
            step_axis!(t1, d1, i1, e1, p1, 1)
        } else {
            step_axis!(t2, d2, i2, e2, p2, 2)
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::brick::finish_bricks;
    use rand::{Rng, SeedableRng};

    /// Bricks marked by the fused walk vs the plain traversal + `set`.
    fn both(coder: &KeyCoder, o: [f32; 3], e: [f32; 3], ko: OcTreeKey, ke: OcTreeKey) {
        let hit = (ke.0[0] ^ ke.0[1]) & 1 == 0;
        let mut fused = BrickMap::new(8);
        mark_beam(&mut fused, coder, &Start::new(coder, o, ko), e, ke, hit);
        let mut plain = BrickMap::new(8);
        for_each_ray_key(coder, o, e, ko, ke, |k| plain.set(k, false));
        if hit {
            plain.set(ke, true);
        }
        let (a, b) = (
            finish_bricks(vec![fused.bricks]),
            finish_bricks(vec![plain.bricks]),
        );
        assert_eq!(a.len(), b.len(), "{o:?} -> {e:?}");
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(
                (x.code, x.free, x.occ),
                (y.code, y.free, y.occ),
                "{o:?} -> {e:?}"
            );
        }
    }

    #[test]
    fn fused_walk_equals_plain_walk() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        for res in [0.05, 0.1, 0.3] {
            let coder = KeyCoder::new(res);
            for i in 0..3000 {
                let mut o: [f32; 3] = std::array::from_fn(|_| rng.random_range(-3.0..3.0));
                let mut e: [f32; 3] = std::array::from_fn(|_| rng.random_range(-40.0..40.0));
                if i % 5 == 0 {
                    // axis-aligned components (step 0) and cell-centre origins
                    let a = rng.random_range(0..3);
                    e[a] = o[a];
                    o = coder.key_to_point(coder.point_to_key(o).unwrap());
                }
                let ko = coder.point_to_key(o).unwrap();
                let ke = coder.point_to_key(e).unwrap();
                both(&coder, o, e, ko, ke);
            }
        }
    }

    #[test]
    fn fused_walk_wraps_like_u16_keys() {
        // rays leaving the key range: ke is never met, the walk ends on
        // `length` after the key wrapped around (65535 -> 0 and 0 -> 65535)
        let coder = KeyCoder::new(0.1);
        let mut rng = rand::rngs::StdRng::seed_from_u64(9);
        let lim = 3276.7f32;
        let mut wrapped = 0;
        for _ in 0..500 {
            let a = rng.random_range(0..3);
            let s = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let mut o: [f32; 3] = std::array::from_fn(|_| rng.random_range(-2.0..2.0));
            o[a] = s * (lim - rng.random_range(0.0..1.5));
            let mut e: [f32; 3] = std::array::from_fn(|i| o[i] + rng.random_range(-3.0..3.0));
            e[a] = s * (lim + rng.random_range(0.5..4.0));
            let ko = coder.point_to_key(o).unwrap();
            let ke = OcTreeKey([ko.0[0] ^ 0x5555, ko.0[1], ko.0[2]]);
            let far = |k: u16| k.abs_diff(ko.0[a]) > 30000;
            let mut w = false;
            for_each_ray_key(&coder, o, e, ko, ke, |k| w |= far(k.0[a]));
            wrapped += usize::from(w);
            both(&coder, o, e, ko, ke);
        }
        assert!(wrapped > 100, "only {wrapped} rays wrapped");
    }
}
