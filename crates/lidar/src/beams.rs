//! The unit directions of a grid of beams (the simulator's columns every `step` degrees, and
//! the range images of [`crate::RangeCodec::grid`]), kept compact.
//!
//! A beam's direction `[cos e cos a, −cos e sin a, sin e]` ([`crate::grid_direction`]) factors
//! into a per-laser part (`cos e`, `sin e`) and a per-column part (`cos a`, `sin a`) that only
//! depends on the laser's azimuth offset, which the Pandar40P's 40 lasers share in three
//! groups. So instead of 40 × `C` directions (1.7 MB at 0.2°, more than a core's L2 cache)
//! [`GridBeams`] keeps 40 elevations and `C` × groups azimuths (86 kB) and multiplies the two
//! when asked: the same operations on the same operands as [`crate::grid_direction`], hence
//! the same bits.

use crate::calibration::{Calibration, LASER_COUNT};

/// The beam directions of a grid of `columns` columns every `step` degrees.
#[derive(Debug, Clone, PartialEq)]
pub struct GridBeams {
    columns: usize,
    groups: usize,
    cos_el: [f64; LASER_COUNT],
    sin_el: [f64; LASER_COUNT],
    /// Each laser's azimuth group: lasers with the same offset (to the bit) share one.
    group: [usize; LASER_COUNT],
    /// `(cos a, sin a)` of column `k` and group `g` at `trig[k * groups + g]`.
    trig: Vec<[f64; 2]>,
}

impl GridBeams {
    /// The beams of `columns` columns, column `k` at azimuth `k · step_deg` plus each laser's
    /// offset (Hesai convention: degrees, clockwise from forward).
    pub fn new(calibration: &Calibration, step_deg: f64, columns: usize) -> Self {
        let lasers = calibration.lasers();
        let mut offsets: Vec<f64> = Vec::new();
        let mut group = [0usize; LASER_COUNT];
        let (mut cos_el, mut sin_el) = ([0.0; LASER_COUNT], [0.0; LASER_COUNT]);
        for (l, laser) in lasers.iter().enumerate() {
            let (se, ce) = laser.elevation_deg.to_radians().sin_cos();
            (cos_el[l], sin_el[l]) = (ce, se);
            let off = laser.azimuth_offset_deg;
            group[l] = match offsets.iter().position(|o| o.to_bits() == off.to_bits()) {
                Some(g) => g,
                None => {
                    offsets.push(off);
                    offsets.len() - 1
                }
            };
        }
        let mut trig = Vec::with_capacity(columns * offsets.len());
        for k in 0..columns {
            for off in &offsets {
                let (sa, ca) = (k as f64 * step_deg + off).to_radians().sin_cos();
                trig.push([ca, sa]);
            }
        }
        Self {
            columns,
            groups: offsets.len(),
            cos_el,
            sin_el,
            group,
            trig,
        }
    }

    /// Number of columns.
    pub fn columns(&self) -> usize {
        self.columns
    }

    /// The unit direction of `laser` in `column`, bit for bit
    /// `grid_direction(elevation, column · step + offset)`; `None` out of range.
    pub fn get(&self, column: usize, laser: usize) -> Option<[f64; 3]> {
        (column < self.columns && laser < LASER_COUNT).then(|| self.column(column).direction(laser))
    }

    /// All the directions, column-major (`[k * 40 + l]`): the dense table for the loops
    /// that read every beam of a revolution in order.
    pub fn table(&self) -> Vec<[f64; 3]> {
        let mut dirs = Vec::with_capacity(self.columns * LASER_COUNT);
        for k in 0..self.columns {
            let col = self.column(k);
            dirs.extend((0..LASER_COUNT).map(|l| col.direction(l)));
        }
        dirs
    }

    /// Column `column`'s beams (`column < columns`, else it panics: callers check it first).
    #[inline]
    pub fn column(&self, column: usize) -> ColumnBeams<'_> {
        let g = self.groups;
        ColumnBeams {
            beams: self,
            trig: &self.trig[column * g..(column + 1) * g],
        }
    }
}

/// The beams of one column of a [`GridBeams`].
#[derive(Debug, Clone, Copy)]
pub struct ColumnBeams<'a> {
    beams: &'a GridBeams,
    trig: &'a [[f64; 2]],
}

impl ColumnBeams<'_> {
    /// The unit direction of `laser` (`< 40`, else it panics).
    #[inline]
    pub fn direction(&self, laser: usize) -> [f64; 3] {
        let b = self.beams;
        let [ca, sa] = self.trig[b.group[laser]];
        let (ce, se) = (b.cos_el[laser], b.sin_el[laser]);
        // Exactly `grid_direction`'s expressions.
        [ce * ca, -ce * sa, se]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid_direction;

    #[test]
    fn directions_are_grid_direction_to_the_bit() {
        // Three shared offsets (the Pandar40P's pattern), then forty different ones.
        let el: Vec<f64> = (0..LASER_COUNT).map(|l| 15.3 - 1.07 * l as f64).collect();
        let shared: Vec<f64> = (0..LASER_COUNT)
            .map(|l| [-1.042, 3.125, 1.042][l % 3])
            .collect();
        let distinct: Vec<f64> = (0..LASER_COUNT).map(|l| 0.37 * l as f64 - 6.1).collect();
        for (az, groups) in [(shared, 3), (distinct, LASER_COUNT)] {
            let cal = Calibration::from_angles(&el, &az).expect("valid angles");
            for (step, columns) in [(0.2, 1800), (1.5, 240)] {
                let beams = GridBeams::new(&cal, step, columns);
                assert_eq!(beams.groups, groups);
                for k in 0..columns {
                    for (l, laser) in cal.lasers().iter().enumerate() {
                        let want = grid_direction(
                            laser.elevation_deg,
                            k as f64 * step + laser.azimuth_offset_deg,
                        );
                        let got = beams.get(k, l).expect("in range");
                        assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "{k} {l}");
                    }
                }
                assert_eq!(
                    beams.table()[7 * LASER_COUNT + 3],
                    beams.get(7, 3).expect("in range")
                );
                assert!(beams.get(columns, 0).is_none());
                assert!(beams.get(0, LASER_COUNT).is_none());
            }
        }
    }
}
