//! Range images: a revolution stored as the sensor measures it, 40 rings × `C` columns of
//! ranges in the Pandar40P's own unit (4 mm, `u16`, 0 = no return), with the beam directions
//! coming from the [`Calibration`] (stored once per recording).
//!
//! Two column models cover the scans OctoPath writes:
//!
//! * [`ColumnModel::Firing`] — the decoder's: each column is one firing with its raw block
//!   azimuth (0.01°), and a point is computed exactly as [`crate::Decoder`] computes it.
//! * [`ColumnModel::Grid`] — the simulator's: column `k` points at azimuth `k · step` (plus each
//!   laser's offset), directions from [`grid_direction`], a point is `(range · dir) as f32`.
//!
//! [`RangeCodec::encode`] turns a point cloud into an image only when decoding the image gives
//! back the very same `f32` bits in the same order (it checks by decoding); otherwise it says
//! `None` and the caller keeps the points as they are. So a stored image is lossless by
//! construction. The point order is column by column, rings ascending within a column.

use crate::beams::GridBeams;
use crate::calibration::{Calibration, LASER_COUNT};
use crate::decode::firing_point;
use crate::error::RangeImageError;
use crate::packet::DISTANCE_UNIT_M;

/// One range-image unit in metres (the Pandar40P's 4 mm).
pub const RANGE_UNIT_M: f64 = DISTANCE_UNIT_M;

/// How columns map to azimuths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ColumnModel {
    /// Each column is a firing with its own raw azimuth (0.01°), as decoded from packets.
    Firing,
    /// `columns` columns every `azimuth_step_deg` degrees, as the simulator casts them.
    Grid {
        /// Azimuth step between columns (deg).
        azimuth_step_deg: f64,
        /// Columns per revolution (`360 / step`).
        columns: usize,
    },
}

/// A revolution as a range image.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RangeImage {
    /// Number of columns `C`.
    pub columns: usize,
    /// Ranges in [`RANGE_UNIT_M`], ring-major: `range[ring * C + column]`; 0 = no return.
    pub range: Vec<u16>,
    /// Raw azimuth (0.01°) of each column for [`ColumnModel::Firing`]; empty for a grid.
    pub azimuth: Vec<u16>,
}

/// Unit direction in the REP-103 sensor frame (x forward, y left, z up) of a beam with an
/// elevation and a Hesai azimuth (deg, clockwise from forward): the simulator's beams.
pub fn grid_direction(elevation_deg: f64, azimuth_deg: f64) -> [f64; 3] {
    let (se, ce) = elevation_deg.to_radians().sin_cos();
    let (sa, ca) = azimuth_deg.to_radians().sin_cos();
    [ce * ca, -ce * sa, se]
}

/// Encodes point clouds as range images and decodes them back, for one calibration and column
/// model.
#[derive(Debug, Clone)]
pub struct RangeCodec {
    calibration: Calibration,
    model: ColumnModel,
    /// Grid directions, column-major `dirs[k * 40 + l]` (empty for firings).
    dirs: Vec<[f64; 3]>,
}

impl RangeCodec {
    /// A codec for firing columns (decoded Pandar40P packets).
    pub fn firing(calibration: Calibration) -> Self {
        Self {
            calibration,
            model: ColumnModel::Firing,
            dirs: Vec::new(),
        }
    }

    /// A codec for a grid of `360 / azimuth_step_deg` columns (the simulator's); the step must
    /// be in `[0.01, 10]` degrees and divide 360.
    pub fn grid(calibration: Calibration, azimuth_step_deg: f64) -> Result<Self, RangeImageError> {
        let columns_f = 360.0 / azimuth_step_deg;
        if !(0.01..=10.0).contains(&azimuth_step_deg)
            || (columns_f - columns_f.round()).abs() > 1e-6
        {
            return Err(RangeImageError::Step(azimuth_step_deg));
        }
        let columns = columns_f.round() as usize;
        // The same bits as `grid_direction` cell by cell, with 40 × fewer sines and cosines
        // (a reader makes a codec per recording it opens).
        let dirs = GridBeams::new(&calibration, azimuth_step_deg, columns).table();
        Ok(Self {
            calibration,
            model: ColumnModel::Grid {
                azimuth_step_deg,
                columns,
            },
            dirs,
        })
    }

    /// The column model.
    pub fn model(&self) -> ColumnModel {
        self.model
    }

    /// The calibration.
    pub fn calibration(&self) -> &Calibration {
        &self.calibration
    }

    /// The point of `laser` in `column` at `units` of range (grid only).
    #[cfg(test)]
    fn grid_point(&self, column: usize, laser: usize, units: u16) -> [f32; 3] {
        grid_point(&self.dirs[column * LASER_COUNT + laser], units)
    }

    /// Decodes an image into points (column by column, rings ascending) and their rings,
    /// appended to `xyz` and `ring`. Fails on an image whose shape or azimuths do not fit the
    /// model.
    pub fn decode(
        &self,
        image: &RangeImage,
        xyz: &mut Vec<[f32; 3]>,
        ring: &mut Vec<u16>,
    ) -> Result<(), RangeImageError> {
        self.decode_slices(image.columns, &image.range, &image.azimuth, xyz, ring)
    }

    /// [`RangeCodec::decode`] of an image given as borrowed arrays (no copies).
    pub fn decode_slices(
        &self,
        c: usize,
        range: &[u16],
        azimuth: &[u16],
        xyz: &mut Vec<[f32; 3]>,
        ring: &mut Vec<u16>,
    ) -> Result<(), RangeImageError> {
        let n = range.iter().filter(|&&u| u != 0).count();
        xyz.reserve(n);
        ring.reserve(n);
        self.decode_each(c, range, azimuth, |p, l| {
            xyz.push(p);
            ring.push(l);
        })
    }

    /// Number of returns (non-zero cells) of an image.
    pub fn count(range: &[u16]) -> usize {
        range.iter().filter(|&&u| u != 0).count()
    }

    /// Decodes a grid or firing image of exactly `xyz.len()` returns into `xyz` and `ring`
    /// (of equal lengths), overwriting them: the fast path of a recording's reader, with no
    /// allocation and no branch per cell for grids; it only writes the outputs, and on success
    /// has written every element. Fails (leaving the outputs unspecified) on an image that does
    /// not fit the model or holds another number of returns.
    pub fn decode_into(
        &self,
        c: usize,
        range: &[u16],
        azimuth: &[u16],
        xyz: &mut [[f32; 3]],
        ring: &mut [u16],
    ) -> Result<(), RangeImageError> {
        let n = xyz.len();
        if ring.len() != n {
            return Err(RangeImageError::Shape("one ring per point"));
        }
        let ColumnModel::Grid { columns, .. } = self.model else {
            let found = Self::count(range);
            if found != n {
                return Err(RangeImageError::Count { found, expected: n });
            }
            let mut out = xyz.iter_mut().zip(ring.iter_mut());
            return self.decode_each(c, range, azimuth, |p, l| {
                if let Some((a, b)) = out.next() {
                    (*a, *b) = (p, l);
                }
            });
        };
        if c != columns || !azimuth.is_empty() || range.len() != c * LASER_COUNT {
            return Err(RangeImageError::Shape(
                "a grid image has 40 × the grid's columns and no azimuths",
            ));
        }
        // A full column (the common case) is computed straight into the output, rings
        // ascending; in any other, every cell is written to the next free slot, which advances
        // only for a return: an empty cell's write is overwritten by the next return, and those
        // after the last return go to a spare slot. `i` counts the returns as it goes (no
        // counting pass first): writes past the output are skipped, and a count other than
        // its length is an error at the end, so success means every slot was written.
        let (mut spare_p, mut spare_r) = ([0.0f32; 3], 0u16);
        let mut i = 0usize;
        for_each_column(range, c, |k, col| {
            let dirs = &self.dirs[k * LASER_COUNT..(k + 1) * LASER_COUNT];
            let end = i + LASER_COUNT;
            if let (true, Some(out_p), Some(out_r)) = (
                col.iter().all(|&u| u != 0),
                xyz.get_mut(i..end),
                ring.get_mut(i..end),
            ) {
                for ((p, d), &u) in out_p.iter_mut().zip(dirs).zip(col) {
                    *p = grid_point(d, u);
                }
                out_r.copy_from_slice(&RINGS);
                i = end;
                return;
            }
            for (l, (&u, d)) in col.iter().zip(dirs).enumerate() {
                let p = grid_point(d, u);
                let (slot_p, slot_r) = match (xyz.get_mut(i), ring.get_mut(i)) {
                    (Some(a), Some(b)) => (a, b),
                    _ => (&mut spare_p, &mut spare_r),
                };
                *slot_p = p;
                *slot_r = l as u16;
                i += usize::from(u != 0);
            }
        });
        if i != n {
            return Err(RangeImageError::Count {
                found: i,
                expected: n,
            });
        }
        Ok(())
    }

    /// Calls `emit(point, ring)` for every return of an image, in decoding order (column by
    /// column, rings ascending); fails, before emitting anything, on an image that does not fit
    /// the model.
    pub fn decode_each(
        &self,
        c: usize,
        range: &[u16],
        azimuth: &[u16],
        mut emit: impl FnMut([f32; 3], u16),
    ) -> Result<(), RangeImageError> {
        let cells = c
            .checked_mul(LASER_COUNT)
            .ok_or(RangeImageError::Shape("columns overflow"))?;
        if range.len() != cells {
            return Err(RangeImageError::Shape("range is not 40 × columns"));
        }
        match self.model {
            ColumnModel::Grid { columns, .. } => {
                if c != columns || !azimuth.is_empty() {
                    return Err(RangeImageError::Shape(
                        "a grid image has the grid's columns and no azimuths",
                    ));
                }
                for_each_column(range, c, |k, col| {
                    let dirs = &self.dirs[k * LASER_COUNT..(k + 1) * LASER_COUNT];
                    for (l, (&u, d)) in col.iter().zip(dirs).enumerate() {
                        if u != 0 {
                            emit(grid_point(d, u), l as u16);
                        }
                    }
                });
            }
            ColumnModel::Firing => {
                if azimuth.len() != c {
                    return Err(RangeImageError::Shape("one azimuth per column"));
                }
                if azimuth.iter().any(|&a| a >= 36_000) {
                    return Err(RangeImageError::Shape("azimuth >= 360 deg"));
                }
                for_each_column(range, c, |k, col| {
                    let (sa, ca) = (f64::from(azimuth[k]) * 0.01).to_radians().sin_cos();
                    for (l, &u) in col.iter().enumerate() {
                        if u != 0 {
                            let d = f64::from(u) * RANGE_UNIT_M;
                            emit(firing_point(&self.calibration, l, sa, ca, d), l as u16);
                        }
                    }
                });
            }
        }
        Ok(())
    }

    /// The range image of a point cloud, or `None` when the points are not exactly such an
    /// image of this codec (other sensor, other order, a range that is not a whole number of
    /// units, a ring ≥ 40). `column` gives each point's grid column when the caller knows it
    /// (the simulator does); otherwise it is found from the point's azimuth.
    pub fn encode(
        &self,
        xyz: &[[f32; 3]],
        ring: &[u16],
        column: Option<&[u16]>,
    ) -> Option<RangeImage> {
        if ring.len() != xyz.len() || column.is_some_and(|c| c.len() != xyz.len()) {
            return None;
        }
        let image = match self.model {
            ColumnModel::Grid {
                azimuth_step_deg,
                columns,
            } => return self.encode_grid(xyz, ring, column, azimuth_step_deg, columns),
            ColumnModel::Firing => self.encode_firing(xyz, ring)?,
        };
        // Decode and compare: an image is kept only if it gives back the very same bits.
        let (mut back, mut back_ring) = (Vec::with_capacity(xyz.len()), Vec::new());
        self.decode(&image, &mut back, &mut back_ring).ok()?;
        let same = back.len() == xyz.len()
            && back
                .iter()
                .zip(xyz)
                .all(|(a, b)| a.iter().zip(b).all(|(u, v)| u.to_bits() == v.to_bits()))
            && back_ring == ring;
        same.then_some(image)
    }

    /// The grid image of points whose cells are known: each return's `ring`, `column` and
    /// range in 4 mm `units`, as the simulator hands them over. Nothing is re-derived from the
    /// points (no projection, no rounding); each point is only checked to be bit for bit the
    /// one its cell decodes to, and cells to come in decoding order, so the image is exactly
    /// the one [`RangeCodec::encode`] makes. `None` when any check fails, for firing codecs
    /// and for arrays of unequal lengths.
    pub fn encode_units(
        &self,
        xyz: &[[f32; 3]],
        ring: &[u16],
        column: &[u16],
        units: &[u16],
    ) -> Option<RangeImage> {
        let ColumnModel::Grid { columns, .. } = self.model else {
            return None;
        };
        let n = xyz.len();
        if ring.len() != n || column.len() != n || units.len() != n {
            return None;
        }
        let mut range = vec![0u16; columns * LASER_COUNT];
        let mut last: Option<(usize, usize)> = None;
        for (((p, &l), &k), &u) in xyz.iter().zip(ring).zip(column).zip(units) {
            let (l, k) = (usize::from(l), usize::from(k));
            if l >= LASER_COUNT || k >= columns || u == 0 || last.is_some_and(|prev| prev >= (k, l))
            {
                return None;
            }
            last = Some((k, l));
            let back = grid_point(&self.dirs[k * LASER_COUNT + l], u);
            if back.iter().zip(p).any(|(a, b)| a.to_bits() != b.to_bits()) {
                return None;
            }
            range[l * columns + k] = u;
        }
        Some(RangeImage {
            columns,
            range,
            azimuth: Vec::new(),
        })
    }

    /// [`RangeCodec::encode_units`] straight into a chunk's raw bytes: `raw` becomes the two
    /// byte planes of the image ([`crate::chunk::image_bytes`] of it, no azimuths, no
    /// intensity), with no `u16` image in between. Returns the columns, or `None` (`raw` then
    /// unspecified) exactly where [`RangeCodec::encode_units`] does.
    pub fn encode_units_planes(
        &self,
        xyz: &[[f32; 3]],
        ring: &[u16],
        column: &[u16],
        units: &[u16],
        raw: &mut Vec<u8>,
    ) -> Option<usize> {
        let ColumnModel::Grid { columns, .. } = self.model else {
            return None;
        };
        let n = xyz.len();
        if ring.len() != n || column.len() != n || units.len() != n {
            return None;
        }
        let cells = columns * LASER_COUNT;
        raw.clear();
        raw.resize(2 * cells, 0);
        let (lo, hi) = raw.split_at_mut(cells);
        let dirs = self.dirs.get(..cells)?;
        // Cells must strictly increase in decoding order (column, then ring): `next` is the
        // least key the next point may have. The checks are folded into one flag per point,
        // tested once per point (a branch that is never taken on good data).
        let mut next = 0usize;
        for (((p, &l), &k), &u) in xyz.iter().zip(ring).zip(column).zip(units) {
            let (l, k) = (usize::from(l), usize::from(k));
            let key = k * LASER_COUNT + l;
            if (l >= LASER_COUNT) | (k >= columns) | (u == 0) | (key < next) {
                return None;
            }
            next = key + 1;
            let back = grid_point(&dirs[key], u);
            let diff = (back[0].to_bits() ^ p[0].to_bits())
                | (back[1].to_bits() ^ p[1].to_bits())
                | (back[2].to_bits() ^ p[2].to_bits());
            if diff != 0 {
                return None;
            }
            let cell = l * columns + k;
            lo[cell] = u as u8;
            hi[cell] = (u >> 8) as u8;
        }
        Some(columns)
    }

    /// A grid image, checked point by point as it is built: each point must be exactly the
    /// one its cell decodes to, and cells must come in decoding order (strictly increasing
    /// column, then ring), so decoding the image gives back the same points in the same order.
    fn encode_grid(
        &self,
        xyz: &[[f32; 3]],
        ring: &[u16],
        column: Option<&[u16]>,
        step: f64,
        columns: usize,
    ) -> Option<RangeImage> {
        let mut range = vec![0u16; columns * LASER_COUNT];
        let mut last: Option<(usize, usize)> = None;
        for (i, (p, &l)) in xyz.iter().zip(ring).enumerate() {
            let l = usize::from(l);
            if l >= LASER_COUNT {
                return None;
            }
            let k = match column {
                Some(c) => usize::from(c[i]),
                None => {
                    let az = f64::from(-p[1]).atan2(f64::from(p[0])).to_degrees();
                    let off = self.calibration.lasers()[l].azimuth_offset_deg;
                    ((az - off) / step).round().rem_euclid(columns as f64) as usize
                }
            };
            if k >= columns || last.is_some_and(|prev| prev >= (k, l)) {
                return None;
            }
            last = Some((k, l));
            // The range along the beam's own unit direction (no square root, no division);
            // the check below makes any rounding slip a refusal, never a wrong image.
            let d = &self.dirs[k * LASER_COUNT + l];
            let along = f64::from(p[0]) * d[0] + f64::from(p[1]) * d[1] + f64::from(p[2]) * d[2];
            let u = round_half_away(along * (1.0 / RANGE_UNIT_M));
            if !(1.0..=f64::from(u16::MAX)).contains(&u) {
                return None;
            }
            let u = u as u16;
            let back = grid_point(d, u);
            if back.iter().zip(p).any(|(a, b)| a.to_bits() != b.to_bits()) {
                return None;
            }
            range[l * columns + k] = u;
        }
        Some(RangeImage {
            columns,
            range,
            azimuth: Vec::new(),
        })
    }

    fn encode_firing(&self, xyz: &[[f32; 3]], ring: &[u16]) -> Option<RangeImage> {
        // Columns in order of appearance: a new one whenever the azimuth changes or the ring
        // does not increase (a dual return, or the next firing at the same azimuth).
        let mut cols: Vec<(u16, Vec<(usize, u16)>)> = Vec::new();
        for (p, &l) in xyz.iter().zip(ring) {
            let l = usize::from(l);
            if l >= LASER_COUNT {
                return None;
            }
            let az = f64::from(p[0]).atan2(f64::from(p[1])).to_degrees();
            let off = self.calibration.lasers()[l].azimuth_offset_deg;
            let raw = ((az - off) * 100.0).round().rem_euclid(36_000.0) as u16;
            let u = units(p)?;
            match cols.last_mut() {
                Some((a, cells)) if *a == raw && cells.last().is_some_and(|&(pl, _)| pl < l) => {
                    cells.push((l, u));
                }
                _ => cols.push((raw, vec![(l, u)])),
            }
        }
        let c = cols.len();
        let mut range = vec![0u16; c * LASER_COUNT];
        let mut azimuth = Vec::with_capacity(c);
        for (k, (a, cells)) in cols.iter().enumerate() {
            azimuth.push(*a);
            for &(l, u) in cells {
                range[l * c + k] = u;
            }
        }
        Some(RangeImage {
            columns: c,
            range,
            azimuth,
        })
    }
}

/// Ring numbers 0..40, as a full column lists them.
const RINGS: [u16; LASER_COUNT] = {
    let mut r = [0u16; LASER_COUNT];
    let mut l = 0;
    while l < LASER_COUNT {
        r[l] = l as u16;
        l += 1;
    }
    r
};

/// Calls `f(k, ranges of column k)` for every column of a ring-major image of `c` columns,
/// transposing blocks of columns first so that the image is read sequentially.
fn for_each_column(range: &[u16], c: usize, mut f: impl FnMut(usize, &[u16; LASER_COUNT])) {
    const BLOCK: usize = 32;
    let mut block = [[0u16; LASER_COUNT]; BLOCK];
    for k0 in (0..c).step_by(BLOCK) {
        let w = BLOCK.min(c - k0);
        for l in 0..LASER_COUNT {
            let row = &range[l * c + k0..l * c + k0 + w];
            for (col, &u) in block.iter_mut().zip(row) {
                col[l] = u;
            }
        }
        for (j, col) in block.iter().enumerate().take(w) {
            f(k0 + j, col);
        }
    }
}

/// The grid point at `units` of range along the unit direction `d`.
#[inline]
fn grid_point(d: &[f64; 3], units: u16) -> [f32; 3] {
    let r = f64::from(units) * RANGE_UNIT_M;
    [(r * d[0]) as f32, (r * d[1]) as f32, (r * d[2]) as f32]
}

/// `x.round()` (halves away from zero), bit for bit, without the library call that
/// `f64::round` becomes on baseline x86-64 (no SSE4.1 `roundsd`) and without a branch on the
/// fraction (a coin toss for ranges): the fraction `x - trunc(x)` is exact below 2^52, every
/// float from 2^52 up is whole already, and the result has the sign of `x` (as `-0.0` for
/// `-0.3`).
#[inline]
pub fn round_half_away(x: f64) -> f64 {
    if x.is_nan() || x.abs() >= 4_503_599_627_370_496.0 {
        return x; // whole already, or not a number
    }
    let t = x as i64 as f64;
    let f = x - t;
    let step = f64::from(u8::from(f >= 0.5)) - f64::from(u8::from(f <= -0.5));
    (t + step).copysign(x)
}

/// The range of a point in whole units, if it is 1..=65535 of them.
#[inline]
fn units(p: &[f32; 3]) -> Option<u16> {
    let (x, y, z) = (f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
    let u = round_half_away((x * x + y * y + z * z).sqrt() / RANGE_UNIT_M);
    (1.0..=f64::from(u16::MAX)).contains(&u).then_some(u as u16)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn calibration() -> Calibration {
        let el: Vec<f64> = (0..LASER_COUNT).map(|l| 15.0 - l as f64).collect();
        let az: Vec<f64> = (0..LASER_COUNT)
            .map(|l| [-1.042, 3.125, 1.042][l % 3])
            .collect();
        Calibration::from_angles(&el, &az).expect("valid angles")
    }

    #[test]
    fn grid_round_trip_is_bit_exact() {
        let codec = RangeCodec::grid(calibration(), 2.0).expect("valid step");
        let (mut xyz, mut ring, mut col) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..180usize {
            for l in 0..LASER_COUNT {
                if (k * 7 + l) % 5 == 0 {
                    continue; // no return
                }
                let u = (300 + k * 37 + l * 11) as u16;
                xyz.push(codec.grid_point(k, l, u));
                ring.push(l as u16);
                col.push(k as u16);
            }
        }
        for column in [Some(col.as_slice()), None] {
            let image = codec.encode(&xyz, &ring, column).expect("an exact image");
            let (mut back, mut back_ring) = (Vec::new(), Vec::new());
            codec
                .decode(&image, &mut back, &mut back_ring)
                .expect("decodes");
            assert_eq!(back, xyz);
            assert_eq!(back_ring, ring);
        }
    }

    #[test]
    fn decode_into_gives_decode_for_full_and_partial_columns() {
        let codec = RangeCodec::grid(calibration(), 2.0).expect("valid step");
        // Columns 0..90 full, the rest with a few lasers (sky beams) missing.
        let range: Vec<u16> = (0..LASER_COUNT * 180)
            .map(|i| {
                let (l, k) = (i / 180, i % 180);
                if k >= 90 && (l + k) % 7 == 0 {
                    0
                } else {
                    (250 + 31 * k + 7 * l) as u16
                }
            })
            .collect();
        let (mut want, mut want_ring) = (Vec::new(), Vec::new());
        codec
            .decode_slices(180, &range, &[], &mut want, &mut want_ring)
            .expect("decodes");
        let n = want.len();
        let (mut xyz, mut ring) = (vec![[0.0f32; 3]; n], vec![0u16; n]);
        codec
            .decode_into(180, &range, &[], &mut xyz, &mut ring)
            .expect("decodes");
        assert_eq!((xyz, ring), (want, want_ring));
        let (mut short, mut short_ring) = (vec![[0.0f32; 3]; n - 1], vec![0u16; n - 1]);
        assert!(codec
            .decode_into(180, &range, &[], &mut short, &mut short_ring)
            .is_err());
    }

    #[test]
    fn points_off_the_grid_are_refused() {
        let codec = RangeCodec::grid(calibration(), 2.0).expect("valid step");
        let mut p = codec.grid_point(3, 4, 1000);
        p[0] += 1e-3;
        assert!(codec.encode(&[p], &[4], Some(&[3])).is_none());
        // Out of order (ring decreasing within a column) and bad rings are refused too.
        let a = codec.grid_point(3, 4, 1000);
        let b = codec.grid_point(3, 2, 1000);
        assert!(codec.encode(&[a, b], &[4, 2], Some(&[3, 3])).is_none());
        assert!(codec.encode(&[a], &[40], Some(&[3])).is_none());
    }

    #[test]
    fn handed_over_units_give_the_encoded_image_or_none() {
        let codec = RangeCodec::grid(calibration(), 2.0).expect("valid step");
        let (mut xyz, mut ring, mut col, mut units) = (Vec::new(), Vec::new(), Vec::new(), vec![]);
        for k in (0..180usize).step_by(3) {
            for l in (0..LASER_COUNT).step_by(2) {
                let u = (400 + k * 29 + l * 13) as u16;
                xyz.push(codec.grid_point(k, l, u));
                ring.push(l as u16);
                col.push(k as u16);
                units.push(u);
            }
        }
        let image = codec.encode_units(&xyz, &ring, &col, &units);
        assert_eq!(image, codec.encode(&xyz, &ring, Some(&col)));
        let image = image.expect("an exact image");
        // The planes path makes the chunk bytes of the same image (into a used buffer).
        let mut raw = vec![7u8; 5];
        let planes = |xyz: &[[f32; 3]], ring: &[u16], col: &[u16], units: &[u16], raw: &mut _| {
            codec.encode_units_planes(xyz, ring, col, units, raw)
        };
        assert_eq!(planes(&xyz, &ring, &col, &units, &mut raw), Some(180));
        assert_eq!(raw, crate::chunk::image_bytes(&image.range, &[], &[]));
        // A unit that does not give the point back, a zero, a wrong column, a ring out of
        // range, cells out of order or repeated, short arrays: refused by both.
        for (i, v) in [(5, units[5] + 1), (7, 0)] {
            let mut bad = units.clone();
            bad[i] = v;
            assert!(codec.encode_units(&xyz, &ring, &col, &bad).is_none());
            assert!(planes(&xyz, &ring, &col, &bad, &mut raw).is_none());
        }
        let mut bad_col = col.clone();
        bad_col[3] += 1;
        assert!(codec.encode_units(&xyz, &ring, &bad_col, &units).is_none());
        assert!(planes(&xyz, &ring, &bad_col, &units, &mut raw).is_none());
        let mut bad_ring = ring.clone();
        bad_ring[4] = LASER_COUNT as u16;
        assert!(codec.encode_units(&xyz, &bad_ring, &col, &units).is_none());
        assert!(planes(&xyz, &bad_ring, &col, &units, &mut raw).is_none());
        for swap in [true, false] {
            // Points 8 and 9 swapped, or point 8 twice.
            let (mut x, mut r, mut c, mut u) =
                (xyz.clone(), ring.clone(), col.clone(), units.clone());
            (x[9], r[9], c[9], u[9]) = (xyz[8], ring[8], col[8], units[8]);
            if swap {
                (x[8], r[8], c[8], u[8]) = (xyz[9], ring[9], col[9], units[9]);
            }
            assert!(codec.encode_units(&x, &r, &c, &u).is_none());
            assert!(planes(&x, &r, &c, &u, &mut raw).is_none());
        }
        assert!(codec.encode_units(&xyz, &ring, &col, &units[1..]).is_none());
        assert!(planes(&xyz, &ring, &col, &units[1..], &mut raw).is_none());
        let firing = RangeCodec::firing(calibration());
        assert!(firing.encode_units(&xyz, &ring, &col, &units).is_none());
        assert!(firing
            .encode_units_planes(&xyz, &ring, &col, &units, &mut raw)
            .is_none());
    }

    #[test]
    fn firing_round_trip_matches_the_decoder_formula() {
        let cal = calibration();
        let codec = RangeCodec::firing(cal.clone());
        let (mut xyz, mut ring) = (Vec::new(), Vec::new());
        for (k, az) in [35_990u16, 10, 30, 30].into_iter().enumerate() {
            let (sa, ca) = (f64::from(az) * 0.01).to_radians().sin_cos();
            for l in (k % 2..LASER_COUNT).step_by(2) {
                let d = f64::from(75 + 1000 * l as u16) * RANGE_UNIT_M;
                xyz.push(firing_point(&cal, l, sa, ca, d));
                ring.push(l as u16);
            }
        }
        let image = codec.encode(&xyz, &ring, None).expect("an exact image");
        assert_eq!(image.azimuth, vec![35_990, 10, 30, 30]);
        let (mut back, mut back_ring) = (Vec::new(), Vec::new());
        codec
            .decode(&image, &mut back, &mut back_ring)
            .expect("decodes");
        assert_eq!((back, back_ring), (xyz, ring));
    }

    #[test]
    fn round_half_away_is_std_round() {
        let mut v = vec![
            0.5,
            1.5,
            2.5,
            -0.5,
            -2.5,
            0.49999999999999994,
            -0.3,
            4.5e15,
            1e300,
        ];
        v.extend((0..20_000).map(|i| (i as f64) * 0.25 - 2500.0 + (i as f64) * 1e-9));
        v.extend([f64::INFINITY, f64::NEG_INFINITY, 2f64.powi(52) - 0.5]);
        for x in v {
            assert_eq!(round_half_away(x).to_bits(), x.round().to_bits(), "{x}");
        }
        assert!(round_half_away(f64::NAN).is_nan());
    }

    #[test]
    fn malformed_images_are_errors() {
        let codec = RangeCodec::firing(calibration());
        let bad = RangeImage {
            columns: 2,
            range: vec![1; 79],
            azimuth: vec![0, 0],
        };
        let (mut a, mut b) = (Vec::new(), Vec::new());
        assert!(codec.decode(&bad, &mut a, &mut b).is_err());
        let bad = RangeImage {
            columns: 1,
            range: vec![1; 40],
            azimuth: vec![36_000],
        };
        assert!(codec.decode(&bad, &mut a, &mut b).is_err());
        assert!(RangeCodec::grid(calibration(), 0.7).is_err());
    }
}
