//! Helpers shared by the integration tests: the packet fixture, the shared data folder and a
//! minimal binary-PCD reader.
#![allow(dead_code)]

use std::path::PathBuf;

use octopath_lidar::Calibration;

/// Environment variable that overrides where the Pandar40P data folder is.
pub const DATA_ENV: &str = "OCTOPATH_PANDAR40P_DIR";

/// The shared data folder: `$OCTOPATH_PANDAR40P_DIR`, else `<repo>/../shared/data/lidar/pandar40p`
/// (CI clones the repository with `shared/` as a sibling).
pub fn data_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os(DATA_ENV) {
        return PathBuf::from(dir);
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/lidar/pandar40p")
}

fn read_shared(name: &str) -> Vec<u8> {
    let path = data_dir().join(name);
    std::fs::read(&path).unwrap_or_else(|e| {
        panic!(
            "cannot read {} ({e}); set {DATA_ENV} to the folder holding Pandar40P.csv",
            path.display()
        )
    })
}

/// The vendor calibration of the capture.
pub fn calibration() -> Calibration {
    let text = String::from_utf8(read_shared("Pandar40P.csv")).expect("CSV is UTF-8");
    Calibration::from_csv(&text).expect("vendor CSV parses")
}

/// The 384 packets of the ground-truth revolution (see tests/data/extract_packets.py).
pub fn fixture_packets() -> Vec<Vec<u8>> {
    let bytes = include_bytes!("../data/pandar40p_gt_revolution.bin");
    let mut out = Vec::new();
    let mut rest: &[u8] = bytes;
    while rest.len() >= 4 {
        let n = u32::from_le_bytes([rest[0], rest[1], rest[2], rest[3]]) as usize;
        out.push(rest[4..4 + n].to_vec());
        rest = &rest[4 + n..];
    }
    assert!(rest.is_empty(), "fixture has trailing bytes");
    out
}

/// Reads a binary PCD with float32 fields `x y z` (COUNT 1 each), as the ground truth is.
pub fn read_pcd_xyz(name: &str) -> Vec<[f32; 3]> {
    let bytes = read_shared(name);
    let marker = b"DATA binary\n";
    let start = bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .expect("binary PCD")
        + marker.len();
    let header = std::str::from_utf8(&bytes[..start]).expect("ASCII header");
    let field = |key: &str| {
        header
            .lines()
            .find_map(|l| l.strip_prefix(key).map(|v| v.trim().to_string()))
            .unwrap_or_else(|| panic!("PCD header lacks {key}"))
    };
    assert_eq!(field("FIELDS"), "x y z");
    assert_eq!(field("SIZE"), "4 4 4");
    assert_eq!(field("TYPE"), "F F F");
    let n: usize = field("POINTS").parse().expect("POINTS is a number");
    let body = &bytes[start..];
    assert!(body.len() >= 12 * n, "PCD body too short");
    body.chunks_exact(12)
        .take(n)
        .map(|c| {
            let f = |i: usize| f32::from_le_bytes([c[i], c[i + 1], c[i + 2], c[i + 3]]);
            [f(0), f(4), f(8)]
        })
        .collect()
}
