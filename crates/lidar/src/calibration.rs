//! Per-laser angle calibration of a Pandar40P, read from the vendor's CSV.

use std::str::FromStr;

use crate::error::CalibrationError;

/// Number of lasers (channels, rings) of a Pandar40 / Pandar40P.
pub const LASER_COUNT: usize = 40;

/// The calibrated angles of one laser, in degrees, as the vendor CSV states them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaserAngles {
    /// Elevation above the sensor's horizontal plane (deg, positive up).
    pub elevation_deg: f64,
    /// Horizontal offset added to the block azimuth (deg, same sense as the azimuth).
    pub azimuth_offset_deg: f64,
}

/// Angle calibration of all 40 lasers, with the trigonometry the decoder needs precomputed.
///
/// Every unit of sensor differs slightly, so the angles are never hard-coded: they come from the
/// vendor CSV (`Laser id,Elevation,Azimuth`, degrees, one row per laser — the format Hesai ships
/// and that tier4/nebula's `calibration/Pandar40P.csv` and HesaiLidar_General_SDK read) via
/// [`Calibration::from_csv`], or from two arrays via [`Calibration::from_angles`].
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    lasers: [LaserAngles; LASER_COUNT],
    pub(crate) cos_el: [f64; LASER_COUNT],
    pub(crate) sin_el: [f64; LASER_COUNT],
    pub(crate) cos_az_off: [f64; LASER_COUNT],
    pub(crate) sin_az_off: [f64; LASER_COUNT],
    pub(crate) min_az_off_deg: f64,
    pub(crate) max_az_off_deg: f64,
}

impl Calibration {
    /// Parses the vendor CSV text.
    ///
    /// Accepted: an optional header line (any first line whose first field is not an integer),
    /// then exactly 40 rows `id,elevation,azimuth` with ids `1..=40` in any order, each once.
    /// Whitespace around fields, CRLF line ends, a UTF-8 byte-order mark and blank lines are
    /// tolerated. Elevations must lie in `[-90, 90]` deg and azimuth offsets in `(-180, 180)` deg.
    pub fn from_csv(text: &str) -> Result<Self, CalibrationError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut angles: [Option<LaserAngles>; LASER_COUNT] = [None; LASER_COUNT];
        let mut rows = 0usize;
        let mut seen_content = false;
        for (idx, raw) in text.lines().enumerate() {
            let line_no = idx + 1;
            let line = raw.trim();
            if line.is_empty() {
                continue;
            }
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            let first_line = !seen_content;
            seen_content = true;
            if first_line && fields.first().is_some_and(|f| f.parse::<i64>().is_err()) {
                continue; // header
            }
            if fields.len() != 3 {
                return Err(CalibrationError::FieldCount {
                    line: line_no,
                    found: fields.len(),
                });
            }
            let id: i64 = fields[0].parse().map_err(|_| CalibrationError::BadNumber {
                line: line_no,
                field: "laser id",
                text: fields[0].to_string(),
            })?;
            let elevation_deg = parse_angle(fields[1], line_no, "elevation")?;
            let azimuth_offset_deg = parse_angle(fields[2], line_no, "azimuth")?;
            check_angles(elevation_deg, azimuth_offset_deg, line_no)?;
            if !(1..=LASER_COUNT as i64).contains(&id) {
                return Err(CalibrationError::LaserIdOutOfRange {
                    line: line_no,
                    id,
                    max: LASER_COUNT,
                });
            }
            let index = (id - 1) as usize;
            let slot = &mut angles[index];
            if slot.is_some() {
                return Err(CalibrationError::DuplicateLaser {
                    line: line_no,
                    id: index + 1,
                });
            }
            *slot = Some(LaserAngles {
                elevation_deg,
                azimuth_offset_deg,
            });
            rows += 1;
        }
        if rows == 0 {
            return Err(CalibrationError::Empty);
        }
        let mut lasers = [LaserAngles {
            elevation_deg: 0.0,
            azimuth_offset_deg: 0.0,
        }; LASER_COUNT];
        for (i, slot) in angles.iter().enumerate() {
            match slot {
                Some(a) => lasers[i] = *a,
                None => {
                    return Err(CalibrationError::MissingLasers {
                        found: rows,
                        expected: LASER_COUNT,
                        first_missing: i + 1,
                    })
                }
            }
        }
        Ok(Self::from_lasers(lasers))
    }

    /// Builds a calibration from per-laser elevations and azimuth offsets (degrees, laser
    /// index 0..39), for callers that hold the angles in another format. Same range checks as
    /// [`Calibration::from_csv`]; errors report the laser index + 1 as the "line".
    pub fn from_angles(
        elevation_deg: &[f64],
        azimuth_offset_deg: &[f64],
    ) -> Result<Self, CalibrationError> {
        for (name, len) in [
            ("elevation_deg", elevation_deg.len()),
            ("azimuth_offset_deg", azimuth_offset_deg.len()),
        ] {
            if len != LASER_COUNT {
                return Err(CalibrationError::Length {
                    name,
                    len,
                    expected: LASER_COUNT,
                });
            }
        }
        let mut lasers = [LaserAngles {
            elevation_deg: 0.0,
            azimuth_offset_deg: 0.0,
        }; LASER_COUNT];
        for (i, (slot, (&el, &az))) in lasers
            .iter_mut()
            .zip(elevation_deg.iter().zip(azimuth_offset_deg))
            .enumerate()
        {
            check_angles(el, az, i + 1)?;
            *slot = LaserAngles {
                elevation_deg: el,
                azimuth_offset_deg: az,
            };
        }
        Ok(Self::from_lasers(lasers))
    }

    fn from_lasers(lasers: [LaserAngles; LASER_COUNT]) -> Self {
        let mut cal = Self {
            lasers,
            cos_el: [0.0; LASER_COUNT],
            sin_el: [0.0; LASER_COUNT],
            cos_az_off: [0.0; LASER_COUNT],
            sin_az_off: [0.0; LASER_COUNT],
            min_az_off_deg: f64::INFINITY,
            max_az_off_deg: f64::NEG_INFINITY,
        };
        for (i, l) in lasers.iter().enumerate() {
            let (s, c) = l.elevation_deg.to_radians().sin_cos();
            cal.sin_el[i] = s;
            cal.cos_el[i] = c;
            let (s, c) = l.azimuth_offset_deg.to_radians().sin_cos();
            cal.sin_az_off[i] = s;
            cal.cos_az_off[i] = c;
            cal.min_az_off_deg = cal.min_az_off_deg.min(l.azimuth_offset_deg);
            cal.max_az_off_deg = cal.max_az_off_deg.max(l.azimuth_offset_deg);
        }
        cal
    }

    /// All lasers' angles, index = laser (ring) 0..39 = CSV id − 1.
    pub fn lasers(&self) -> &[LaserAngles; LASER_COUNT] {
        &self.lasers
    }

    /// Angles of one laser (0-based), `None` past the last laser.
    pub fn laser(&self, index: usize) -> Option<LaserAngles> {
        self.lasers.get(index).copied()
    }
}

impl FromStr for Calibration {
    type Err = CalibrationError;

    /// Same as [`Calibration::from_csv`].
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::from_csv(s)
    }
}

fn parse_angle(text: &str, line: usize, field: &'static str) -> Result<f64, CalibrationError> {
    text.parse::<f64>()
        .map_err(|_| CalibrationError::BadNumber {
            line,
            field,
            text: text.to_string(),
        })
}

fn check_angles(el: f64, az: f64, line: usize) -> Result<(), CalibrationError> {
    if !(el.is_finite() && (-90.0..=90.0).contains(&el)) {
        return Err(CalibrationError::AngleOutOfRange {
            line,
            field: "elevation",
            value: el,
            reason: "must be finite and within [-90, 90]",
        });
    }
    if !(az.is_finite() && az > -180.0 && az < 180.0) {
        return Err(CalibrationError::AngleOutOfRange {
            line,
            field: "azimuth",
            value: az,
            reason: "must be finite and within (-180, 180)",
        });
    }
    Ok(())
}
