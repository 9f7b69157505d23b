//! Calibration CSV parsing: the vendor file, tolerated formatting, and every error.

mod common;

use octopath_lidar::{Calibration, CalibrationError, LASER_COUNT};

/// A predicate on the error a case must produce.
type Check = fn(&CalibrationError) -> bool;

fn rows(n: usize) -> String {
    (1..=n)
        .map(|i| format!("{i},{:.3},{:.3}\n", 15.0 - i as f64, -1.042))
        .collect()
}

#[test]
fn vendor_file_parses() {
    let cal = common::calibration();
    let l = cal.lasers();
    assert_eq!(l.len(), LASER_COUNT);
    assert_eq!(l[0].elevation_deg, 14.794);
    assert_eq!(l[0].azimuth_offset_deg, -1.042);
    assert_eq!(l[6].azimuth_offset_deg, 3.125);
    assert_eq!(l[39].elevation_deg, -24.985);
    assert_eq!(cal.laser(40), None);
}

#[test]
fn formatting_is_tolerated() {
    let plain = format!("Laser id,Elevation,Azimuth\n{}", rows(40));
    let a = Calibration::from_csv(&plain).unwrap();
    // CRLF, spaces, BOM, blank lines, no header, shuffled order.
    let mut lines: Vec<String> = rows(40).lines().map(|l| l.replace(',', " , ")).collect();
    lines.reverse();
    let messy = format!("\u{feff}\r\n{}\r\n\r\n", lines.join("\r\n"));
    let b: Calibration = messy.parse().unwrap();
    assert_eq!(a, b);
}

#[test]
fn from_angles_matches_csv() {
    let cal = common::calibration();
    let el: Vec<f64> = cal.lasers().iter().map(|l| l.elevation_deg).collect();
    let az: Vec<f64> = cal.lasers().iter().map(|l| l.azimuth_offset_deg).collect();
    assert_eq!(Calibration::from_angles(&el, &az).unwrap(), cal);
    assert!(matches!(
        Calibration::from_angles(&el[..39], &az),
        Err(CalibrationError::Length { len: 39, .. })
    ));
}

#[test]
fn errors_name_the_problem() {
    let header = "Laser id,Elevation,Azimuth\n";
    let cases: Vec<(String, Check)> = vec![
        (String::new(), |e| matches!(e, CalibrationError::Empty)),
        (header.to_string(), |e| matches!(e, CalibrationError::Empty)),
        (format!("{header}{}", rows(39)), |e| {
            matches!(
                e,
                CalibrationError::MissingLasers {
                    found: 39,
                    first_missing: 40,
                    ..
                }
            )
        }),
        (format!("{header}{}41,0,0\n", rows(40)), |e| {
            matches!(
                e,
                CalibrationError::LaserIdOutOfRange {
                    id: 41,
                    line: 42,
                    ..
                }
            )
        }),
        (format!("{header}{}0,0,0\n", rows(3)), |e| {
            matches!(e, CalibrationError::LaserIdOutOfRange { id: 0, .. })
        }),
        (format!("{header}{}3,0,0\n", rows(5)), |e| {
            matches!(e, CalibrationError::DuplicateLaser { id: 3, line: 7 })
        }),
        (format!("{header}1,2\n"), |e| {
            matches!(e, CalibrationError::FieldCount { found: 2, line: 2 })
        }),
        (format!("{header}1,2,3,4\n"), |e| {
            matches!(e, CalibrationError::FieldCount { found: 4, .. })
        }),
        (format!("{header}1,abc,3\n"), |e| {
            matches!(
                e,
                CalibrationError::BadNumber {
                    field: "elevation",
                    ..
                }
            )
        }),
        (format!("{header}1,2,\n"), |e| {
            matches!(
                e,
                CalibrationError::BadNumber {
                    field: "azimuth",
                    ..
                }
            )
        }),
        (format!("{header}1.5,2,3\n"), |e| {
            matches!(
                e,
                CalibrationError::BadNumber {
                    field: "laser id",
                    ..
                }
            )
        }),
        (format!("{header}1,NaN,3\n"), |e| {
            matches!(
                e,
                CalibrationError::AngleOutOfRange {
                    field: "elevation",
                    ..
                }
            )
        }),
        (format!("{header}1,95,3\n"), |e| {
            matches!(
                e,
                CalibrationError::AngleOutOfRange {
                    field: "elevation",
                    ..
                }
            )
        }),
        (format!("{header}1,5,inf\n"), |e| {
            matches!(
                e,
                CalibrationError::AngleOutOfRange {
                    field: "azimuth",
                    ..
                }
            )
        }),
        ("garbage\nmore garbage\n".to_string(), |e| {
            matches!(e, CalibrationError::FieldCount { line: 2, .. })
        }),
    ];
    for (text, check) in cases {
        let err = Calibration::from_csv(&text).expect_err(&text);
        assert!(check(&err), "{text:?} gave {err:?}");
        assert!(!err.to_string().is_empty());
    }
}
