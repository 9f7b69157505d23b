//! `octopath-octree`: a sparse probabilistic octree that reproduces
//! OctoMap 1.10 (`octomap::OcTree`) exactly — node and leaf counts, `f32`
//! log-odds, `.bt`/`.ot` bytes — while inserting scans much faster.
//!
//! * Keys are `u16` per axis, depth 16, offset 32768, with OctoMap's exact
//!   float/double arithmetic ([`key`], ray traversal).
//! * [`Octree::insert_point_cloud`] traces beams (optionally in parallel),
//!   de-duplicates cells in sparse 8x8x8 bitmaps and applies all updates in
//!   one ordered depth-first pass; the result equals OctoMap's sequential
//!   `insertPointCloud` (see the `insert` module docs for the argument).
//! * [`Octree::clear_outside`] forgets everything outside a box (OctoMap's
//!   `deleteNode` per outside cell, done in one pass), for maps that follow
//!   a robot on drives of any length with bounded memory.
//! * Nodes are 8 bytes (`f32` log-odds + `u32` child-block index) stored in
//!   blocks of 8 with block reuse.
//!
//! ```
//! use octopath_octree::Octree;
//! let mut t = Octree::new(0.1).unwrap();
//! t.insert_point_cloud(&[[1.0, 0.0, 0.0]], [0.0, 0.0, 0.0], -1.0, false, false).unwrap();
//! assert!(t.occupancy_at([1.0, 0.0, 0.0]).unwrap() > 0.5);
//! assert!(t.occupancy_at([0.5, 0.0, 0.0]).unwrap() < 0.5);
//! ```

#![deny(missing_docs)]

mod brick;
mod clear;
mod error;
mod insert;
mod io;
pub mod key;
mod query;
mod ray;
pub mod sensor;
mod tree;
mod update;

pub use error::OctreeError;
pub use insert::InsertStats;
pub use io::{format_g, BT_HEADER, OT_HEADER};
pub use key::{KeyCoder, OcTreeKey, TREE_DEPTH, TREE_MAX_VAL};
pub use query::{BoxLeaves, Projection2d, MAX_GRID_CELLS, MAX_WINDOW_SAMPLES};
pub use sensor::{logodds, probability, SensorModel};
pub use tree::{NodeInfo, Octree};

/// OctoMap `Vector3::rotate_IP(roll, pitch, yaw)` with its exact float
/// rounding (used to rebuild OctoMap's test scans bit for bit).
pub fn rotate_ip(p: [f32; 3], roll: f64, pitch: f64, yaw: f64) -> [f32; 3] {
    let mut v = p;
    let (x, z) = (v[0] as f64, v[2] as f64);
    v[0] = (z * pitch.sin() + x * pitch.cos()) as f32;
    v[2] = (z * pitch.cos() - x * pitch.sin()) as f32;
    let (x, y) = (v[0] as f64, v[1] as f64);
    v[0] = (x * yaw.cos() - y * yaw.sin()) as f32;
    v[1] = (x * yaw.sin() + y * yaw.cos()) as f32;
    let (y, z) = (v[1] as f64, v[2] as f64);
    v[1] = (y * roll.cos() - z * roll.sin()) as f32;
    v[2] = (y * roll.sin() + z * roll.cos()) as f32;
    v
}
