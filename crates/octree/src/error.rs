//! Error type shared by every fallible operation of the crate.

/// Everything that can go wrong in this crate. Operations that return an
/// error leave the tree unchanged.
#[derive(Debug, thiserror::Error)]
pub enum OctreeError {
    /// The resolution must be finite and strictly positive.
    #[error("invalid resolution {0}: must be finite and > 0")]
    InvalidResolution(f64),
    /// A sensor-model probability is outside its allowed range.
    #[error("invalid sensor model: {0}")]
    InvalidSensorModel(&'static str),
    /// A point of an input cloud is unusable; `index` is the first bad one.
    #[error("point {index} is invalid: {reason}")]
    InvalidPoint {
        /// Index of the first offending point in the input slice.
        index: usize,
        /// Why the point was rejected.
        reason: &'static str,
    },
    /// The sensor origin (or ray origin) is unusable.
    #[error("invalid origin: {0}")]
    InvalidOrigin(&'static str),
    /// Some other argument (depth, shape, direction, ...) is unusable.
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// The operation would exceed the arena's index space.
    #[error("tree capacity exceeded")]
    CapacityExceeded,
    /// Underlying I/O failure while reading or writing a file.
    #[error("I/O error: {0}")]
    Io(#[from] std::io::Error),
    /// The input is not a valid OctoMap `.bt`/`.ot` stream (or is truncated).
    #[error("invalid octree file: {0}")]
    Format(String),
}
