//! Fuzz harnesses: each takes arbitrary bytes, feeds them to one reader of untrusted input and
//! checks that it answers with a value or an error, never a panic, an abort or a hang.
//!
//! The same functions serve two drivers: the libFuzzer targets under `fuzz_targets/`
//! (`make fuzz`, nightly, coverage-guided and long) and `tests/replay.rs`, which replays the
//! checked-in corpus plus a fixed number of seeded mutations of it on stable Rust as part of
//! `cargo test` (short and deterministic, so CI needs no nightly toolchain).

use octopath_lidar::{
    AssemblerConfig, Calibration, Decoder, DecoderConfig, PointCloud, ScanAssembler, LASER_COUNT,
};
use octopath_octree::Octree;
use octopath_planner::grid_search::{grid_astar, GridSearchConfig};
use octopath_planner::{
    CellState, CollisionChecker, CollisionConfig, GridGeometry, OccupancyGrid, ReedsShepp,
};

/// A plausible Pandar40P calibration (elevations from +15° down to −25°, small azimuth
/// offsets), so that the harness does not depend on the vendor file.
fn calibration() -> Calibration {
    let elevation: Vec<f64> = (0..LASER_COUNT)
        .map(|i| 15.0 - 40.0 * i as f64 / (LASER_COUNT - 1) as f64)
        .collect();
    let azimuth: Vec<f64> = (0..LASER_COUNT)
        .map(|i| [-1.042, 3.125, -4.167, 1.042][i % 4])
        .collect();
    Calibration::from_angles(&elevation, &azimuth).expect("the built-in angles are valid")
}

/// Splits `data` into packets, each prefixed by its length as a little-endian `u16`.
fn packets(data: &[u8]) -> Vec<&[u8]> {
    let mut out = Vec::new();
    let mut rest = data;
    while rest.len() >= 2 {
        let n = u16::from_le_bytes([rest[0], rest[1]]) as usize;
        let end = (2 + n).min(rest.len());
        out.push(&rest[2..end]);
        rest = &rest[end..];
    }
    out
}

/// The Pandar packet decoder and revolution assembler: `data` is a stream of length-prefixed
/// UDP payloads (see [`packets`]); every payload is decoded alone and pushed to an assembler.
pub fn pandar_packet(data: &[u8]) {
    let decoder = Decoder::new(calibration(), DecoderConfig::default()).expect("default config");
    let mut cloud = PointCloud::new();
    for p in packets(data) {
        let _ = decoder.decode_bytes(p, &mut cloud);
        assert!(cloud.is_consistent(), "point columns differ in length");
    }
    let config = AssemblerConfig {
        emit_partial: true,
        ..AssemblerConfig::default()
    };
    let mut asm = ScanAssembler::new(decoder, config).expect("default config");
    for p in packets(data) {
        let _ = asm.push_bytes(p);
    }
    asm.finish();
    while let Some(rev) = asm.pop_revolution() {
        assert!(
            rev.points.is_consistent(),
            "revolution columns differ in length"
        );
    }
}

/// The vendor calibration CSV (`id,elevation,azimuth` rows).
pub fn calibration_csv(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    if let Ok(cal) = Calibration::from_csv(&text) {
        assert_eq!(cal.lasers().len(), LASER_COUNT);
        for l in cal.lasers() {
            assert!(
                (-90.0..=90.0).contains(&l.elevation_deg),
                "elevation out of range"
            );
        }
    }
}

/// Queries a tree that was read from untrusted bytes and writes it back.
fn exercise(tree: &Octree) {
    let _ = tree.num_nodes();
    let _ = tree.num_leaves();
    let _ = tree.occupancy_batch(&[[0.0, 0.0, 0.0], [1.0, -2.0, 0.5]], 16);
    let _ = tree.dense_window([0.0, 0.0], 0.3, &[8, 8], 0.5, (-1.0, 1.0));
    let _ = tree.projection_2d(-0.5, 0.5);
    let mut bytes = Vec::new();
    tree.write_bt(&mut bytes)
        .expect("writing to memory succeeds");
    Octree::read_bt(bytes.as_slice()).expect("a written .bt reads back");
}

/// OctoMap's compact `.bt` reader.
pub fn octree_bt(data: &[u8]) {
    if let Ok(tree) = Octree::read_bt(data) {
        exercise(&tree);
    }
}

/// OctoMap's full `.ot` reader.
pub fn octree_ot(data: &[u8]) {
    if let Ok(tree) = Octree::read_ot(data) {
        exercise(&tree);
    }
}

/// A planner grid as the bindings read a `uint8` array (0 free, 255 unknown, anything else
/// occupied): byte 0 and 1 give rows and columns (1–64), byte 2 the resolution, the rest the
/// cells (zero-padded). Builds the collision checker and runs the checker's queries and the
/// grid search between two cells the bytes name.
pub fn planner_grid(data: &[u8]) {
    let byte = |i: usize| data.get(i).copied().unwrap_or(0);
    let (rows, cols) = (1 + (byte(0) % 64) as usize, 1 + (byte(1) % 64) as usize);
    let resolution = [0.05, 0.1, 0.25, 1.0, 1e-3, 1e3][(byte(2) % 6) as usize];
    let cells: Vec<CellState> = (0..rows * cols)
        .map(|i| match byte(3 + i) {
            0 => CellState::Free,
            255 => CellState::Unknown,
            _ => CellState::Occupied,
        })
        .collect();
    let geometry = GridGeometry::new(rows, cols, [-1.0, 2.0], resolution).expect("valid");
    let grid = OccupancyGrid::new(geometry, cells).expect("cells match the shape");
    let at = |i: usize| {
        (
            byte(i) as i64 % rows as i64,
            byte(i + 1) as i64 % cols as i64,
        )
    };
    let config = GridSearchConfig {
        clearance: (byte(3) % 4) as usize,
        unknown_is_occupied: byte(4) % 2 == 0,
    };
    let _ = grid_astar(&grid, at(5), at(7), &config);
    let collision = CollisionConfig {
        outside_is_occupied: byte(9) % 2 == 0,
        ..CollisionConfig::default()
    };
    let Ok(checker) = CollisionChecker::new(grid, collision) else {
        return; // a footprint too large for this resolution is refused, which is fine
    };
    let pose = |i: usize| {
        let (r, c) = at(i);
        [
            -1.0 + (c as f64 + 0.5) * resolution,
            2.0 + (r as f64 + 0.5) * resolution,
            byte(i + 2) as f64 * 0.1,
        ]
    };
    let (a, b) = (pose(10), pose(13));
    let _ = checker.check_path(&[a, b], 0.5 * resolution);
    let _ = checker.nearest_free_pose(a[0], a[1], a[2], 1e9);
    if let Ok(rs) = ReedsShepp::new(1.0) {
        let _ = rs.sample(a, b, 0.1);
    }
}
