//! Precomputed Reeds-Shepp and Dubins lengths for hybrid A*'s non-holonomic heuristic.
//!
//! The table holds unit-radius lengths over the **start pose expressed in the goal frame**
//! `(Δx, Δy, Δθ)`: `Δx, Δy ∈ [−EXTENT, EXTENT]` radii at [`STEP`] radii and 72 headings; a
//! length for radius `r` is `r · table(Δx/r, Δy/r, Δθ)`. Because reflecting the query about the
//! goal's x-axis swaps left and right turns without changing any length, only `Δy ≥ 0` is stored.
//! Look-ups interpolate trilinearly (periodic in θ). Outside the table the Euclidean distance is
//! returned, a lower bound that the true length exceeds by at most a few radii, which the 2-D
//! obstacle term dominates at such distances anyway. Each table is process-wide and filled
//! lazily: an entry is computed exactly the first time a look-up needs it (the whole table took
//! about 3 s on a loaded 2-core machine, which made a process's first plan slow), so a search
//! pays only for the entries near its goal. Entries are atomics written with the same value by
//! whichever thread gets there first, so the table needs no lock.

use std::f64::consts::TAU;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::OnceLock;

use crate::curves::{unit_dubins_length, unit_rs_length};
use crate::num::wrap_tau;

/// Half-width of the tabulated square, in turning radii.
pub const EXTENT: f64 = 8.0;
/// Grid step of the table, in turning radii.
pub const STEP: f64 = 0.25;
/// Heading samples of the table.
pub const HEADINGS: usize = 72;

/// Which path family a table holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CurveKind {
    /// Forward and reverse (Reeds-Shepp).
    ReedsShepp,
    /// Forward only (Dubins).
    Dubins,
}

/// A table of unit-radius shortest-path lengths; see the [module documentation](self).
#[derive(Debug)]
pub struct LengthTable {
    kind: CurveKind,
    nx: usize,
    ny: usize,
    /// `f32` bits; NaN until computed.
    values: Vec<AtomicU32>,
}

static RS_TABLE: OnceLock<LengthTable> = OnceLock::new();
static DUBINS_TABLE: OnceLock<LengthTable> = OnceLock::new();

impl LengthTable {
    /// The process-wide table of `kind`, built on first use.
    pub fn get(kind: CurveKind) -> &'static LengthTable {
        match kind {
            CurveKind::ReedsShepp => RS_TABLE.get_or_init(|| Self::build(kind)),
            CurveKind::Dubins => DUBINS_TABLE.get_or_init(|| Self::build(kind)),
        }
    }

    fn build(kind: CurveKind) -> Self {
        let nx = (2.0 * EXTENT / STEP).round() as usize + 1;
        let ny = (EXTENT / STEP).round() as usize + 1;
        let values = (0..nx * ny * HEADINGS)
            .map(|_| AtomicU32::new(f32::NAN.to_bits()))
            .collect();
        Self {
            kind,
            nx,
            ny,
            values,
        }
    }

    /// Entry `(ix, iy, it)`, computed on first use.
    fn entry(&self, ix: usize, iy: usize, it: usize) -> f64 {
        let slot = &self.values[(ix * self.ny + iy) * HEADINGS + it];
        let v = f32::from_bits(slot.load(Ordering::Relaxed));
        if !v.is_nan() {
            return v as f64;
        }
        let x = -EXTENT + ix as f64 * STEP;
        let y = iy as f64 * STEP;
        let th = it as f64 * TAU / HEADINGS as f64;
        let v = exact_unit(self.kind, [x, y, th]) as f32;
        slot.store(v.to_bits(), Ordering::Relaxed);
        v as f64
    }

    /// Which family this table holds.
    pub fn kind(&self) -> CurveKind {
        self.kind
    }

    /// Interpolated length (m) from `start_in_goal` (the start pose in the goal frame) to the
    /// goal for turning radius `radius`; the Euclidean distance outside the table.
    pub fn length(&self, start_in_goal: [f64; 3], radius: f64) -> f64 {
        let x = start_in_goal[0] / radius;
        let mut y = start_in_goal[1] / radius;
        let mut th = start_in_goal[2];
        if y < 0.0 {
            y = -y;
            th = -th;
        }
        if x.abs() >= EXTENT || y >= EXTENT || !th.is_finite() {
            return radius * (x * x + y * y).sqrt();
        }
        let fx = (x + EXTENT) / STEP;
        let fy = y / STEP;
        let ft = wrap_tau(th) / TAU * HEADINGS as f64;
        // all three are non-negative here, so truncation is the floor (no libm call)
        let (ix, iy, it) = (fx as usize, fy as usize, ft as usize);
        let (ix, iy) = (ix.min(self.nx - 2), iy.min(self.ny - 2));
        let (ax, ay, at) = (fx - ix as f64, fy - iy as f64, ft - it as f64);
        let it = it % HEADINGS;
        let it1 = (it + 1) % HEADINGS;
        let v = |i: usize, j: usize, k: usize| self.entry(i, j, k);
        let mut acc = 0.0;
        for (i, wx) in [(ix, 1.0 - ax), (ix + 1, ax)] {
            for (j, wy) in [(iy, 1.0 - ay), (iy + 1, ay)] {
                for (k, wt) in [(it, 1.0 - at), (it1, at)] {
                    acc += wx * wy * wt * v(i, j, k);
                }
            }
        }
        radius * acc
    }
}

/// Exact unit-radius length from `start` (in the goal frame) to the origin goal.
pub(crate) fn exact_unit(kind: CurveKind, start: [f64; 3]) -> f64 {
    // goal (0,0,0) expressed in the start frame
    let (s, c) = start[2].sin_cos();
    let (dx, dy) = (-start[0], -start[1]);
    let (x, y, phi) = (c * dx + s * dy, -s * dx + c * dy, -start[2]);
    match kind {
        CurveKind::ReedsShepp => unit_rs_length(x, y, phi),
        CurveKind::Dubins => unit_dubins_length(x, y, phi),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn table_close_to_exact_on_grid_points_and_between() {
        for kind in [CurveKind::ReedsShepp, CurveKind::Dubins] {
            let t = LengthTable::get(kind);
            let mut rng = Rng::new(11);
            let mut close = 0usize;
            for _ in 0..2000 {
                let p = [
                    rng.range(-7.0, 7.0),
                    rng.range(-7.0, 7.0),
                    rng.range(-4.0, 4.0),
                ];
                let exact = exact_unit(kind, p);
                let approx = t.length(p, 1.0);
                // Lengths jump where the optimal word changes (Dubins near the goal jumps by
                // 2π), so interpolation is only close away from such seams.
                if (approx - exact).abs() <= 0.1 * exact.max(1.0) {
                    close += 1;
                }
            }
            let p = [2.0, -1.5, TAU * 7.0 / 72.0];
            let exact = exact_unit(kind, p);
            assert!((t.length(p, 1.0) - exact).abs() < 1e-5 * exact.max(1.0));
            // radius scaling
            let q = [4.0, -3.0, TAU * 7.0 / 72.0];
            assert!((t.length(q, 2.0) - 2.0 * exact).abs() < 1e-4);
            assert!(close >= 1800, "{kind:?} {close}");
        }
    }
}
