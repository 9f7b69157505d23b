//! Exact, call-free replacements for `f64::floor` and `rem_euclid(TAU)` on the search's hot
//! paths. Without SSE4.1 (the baseline x86-64 target the wheels are built for) `f64::floor` is
//! a libm call and `rem_euclid` an `fmod` call; hybrid A* evaluates both several times per
//! successor. Both functions here return bit-for-bit what the std versions return.

use std::f64::consts::TAU;

/// `x.floor() as i64` (saturating, NaN → 0) without a libm call.
#[inline]
pub(crate) fn floor_i64(x: f64) -> i64 {
    let t = x as i64; // truncates toward zero, saturates, NaN → 0
    if (t as f64) > x {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// `x.round() as usize` for `x ≥ 0` (and NaN → 0) without a libm call.
#[inline]
pub(crate) fn round_usize(x: f64) -> usize {
    let t = x as usize; // truncates; exact below 2⁵², where the fraction below is exact too
    if x - t as f64 >= 0.5 {
        t.saturating_add(1)
    } else {
        t
    }
}

/// `theta.rem_euclid(TAU)`, exact: one addition or subtraction (exact by Sterbenz' lemma, as
/// `fmod` is) within a turn of `[0, 2π)` (open at −2π), `rem_euclid` itself farther out.
#[inline]
pub(crate) fn wrap_tau(theta: f64) -> f64 {
    if (0.0..TAU).contains(&theta) {
        theta
    } else if (TAU..2.0 * TAU).contains(&theta) {
        theta - TAU
    } else if theta > -TAU && theta < 0.0 {
        // `rem_euclid` computes fmod(θ, 2π) = θ here, then θ + 2π: the same rounding (at
        // exactly −2π fmod gives −0, which `rem_euclid` returns)
        theta + TAU
    } else {
        theta.rem_euclid(TAU)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_to_std_bit_for_bit() {
        let mut rng = crate::rng::Rng::new(7);
        let special = [
            0.0,
            -0.0,
            TAU,
            -TAU,
            2.0 * TAU,
            -2.0 * TAU,
            TAU - 1e-16,
            -1e-300,
            0.5,
            -0.5,
            1.5,
            2.5,
            0.49999999999999994,
            4503599627370495.5,
            1e300,
            -1e300,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            9.3e18,
            -9.3e18,
        ];
        let random = (0..100_000).map(|i| {
            let scale = [1.0, 10.0, 1e3, 1e9][i % 4];
            rng.range(-scale, scale)
        });
        for x in special.into_iter().chain(random) {
            assert_eq!(floor_i64(x), x.floor() as i64, "{x}");
            if x >= 0.0 || x.is_nan() {
                assert_eq!(round_usize(x), x.round() as usize, "{x}");
            }
            assert_eq!(wrap_tau(x).to_bits(), x.rem_euclid(TAU).to_bits(), "{x}");
        }
    }
}
