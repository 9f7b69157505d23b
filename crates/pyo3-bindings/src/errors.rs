//! Mapping of core errors to Python exceptions: bad arguments become `ValueError`.

use pyo3::exceptions::PyValueError;
use pyo3::PyErr;

/// A `ValueError` carrying the error's message.
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}
