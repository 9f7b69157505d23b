//! Mapping of core errors to Python exceptions.
//!
//! Bad arguments become `ValueError`; files that are not what they claim become
//! `octopath.FormatError` (a `ValueError`); operating-system failures become `OSError`.

use pyo3::create_exception;
use pyo3::exceptions::{PyMemoryError, PyOSError, PyValueError};
use pyo3::PyErr;

use octopath_octree::OctreeError;

create_exception!(
    octopath,
    FormatError,
    PyValueError,
    "A file is truncated, corrupt, or not of the format it claims to be."
);

/// A `ValueError` carrying the error's message.
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The Python exception for an octree error.
pub fn octree_error(e: OctreeError) -> PyErr {
    match e {
        OctreeError::Io(io) => PyOSError::new_err(io.to_string()),
        OctreeError::Format(msg) => FormatError::new_err(msg),
        OctreeError::CapacityExceeded => PyMemoryError::new_err(e.to_string()),
        other => PyValueError::new_err(other.to_string()),
    }
}
