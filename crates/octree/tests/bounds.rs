//! Arguments that would make unbounded work, and sensor models that would answer wrongly, are
//! refused before anything is allocated (the hardening issue's reproducers).

use octopath_octree::{Octree, OctreeError, SensorModel, MAX_WINDOW_SAMPLES};

fn refused(r: Result<Vec<f32>, OctreeError>) -> String {
    match r {
        Err(OctreeError::InvalidArgument(msg)) => msg,
        other => panic!("expected InvalidArgument, got {other:?}"),
    }
}

#[test]
fn dense_window_z_range_1e30() {
    let t = Octree::new(0.1).unwrap();
    let msg = refused(t.dense_window([0.0; 2], 0.0, &[4, 4], 0.25, (-1e30, 1e30)));
    assert!(msg.contains("z_range"), "{msg}");
}

#[test]
fn dense_window_z_range_1e9() {
    let t = Octree::new(0.1).unwrap();
    let msg = refused(t.dense_window([0.0; 2], 0.0, &[4, 4], 0.25, (-1e9, 1e9)));
    assert!(msg.contains(&MAX_WINDOW_SAMPLES.to_string()), "{msg}");
}

#[test]
fn dense_window_cell_1e4() {
    let t = Octree::new(0.1).unwrap();
    let msg = refused(t.dense_window([0.0; 2], 0.0, &[1, 1], 1e4, (0.0, 1.0)));
    assert!(msg.contains("`cell`"), "{msg}");
}

#[test]
fn dense_window_slices_count_their_samples() {
    // 3 slices of a 3000 m band: 10⁴ samples a slice, 64² cells → far past the limit
    let t = Octree::new(0.1).unwrap();
    refused(t.dense_window([0.0; 2], 0.0, &[64, 64, 3], 0.25, (-1500.0, 1500.0)));
    // the default window is well inside it
    let w = t
        .dense_window([0.0; 2], 0.0, &[64, 64], 0.25, (0.0, 2.0))
        .unwrap();
    assert_eq!(w.len(), 64 * 64);
    assert!(
        w.iter().all(|&v| v == 0.0),
        "an empty tree is unknown everywhere"
    );
}

#[test]
fn clamp_min_above_threshold() {
    // clamp 0.6..0.9 with threshold 0.5: a saturated free cell (0.6) would read as occupied
    let e = SensorModel::from_probabilities(0.7, 0.4, 0.6, 0.9, 0.5).unwrap_err();
    assert!(matches!(e, OctreeError::InvalidSensorModel(_)));
    let e = SensorModel::from_probabilities(0.7, 0.4, 0.1, 0.4, 0.5).unwrap_err();
    assert!(matches!(e, OctreeError::InvalidSensorModel(_)));
    // the threshold may sit on a clamp
    assert!(SensorModel::from_probabilities(0.7, 0.4, 0.5, 0.9, 0.5).is_ok());
}
