//! The one mapping of core errors to Python exceptions (after polars' `PyPolarsErr`).
//!
//! Every core crate returns its own error enum; [`CoreError`] wraps each of them and
//! `From<CoreError> for PyErr` maps each variant once:
//!
//! * a start or goal no planner can use raises one of four `ValueError` subclasses named after
//!   Nav2's planner exceptions: [`StartOccupied`], [`GoalOccupied`], [`StartOutsideMap`],
//!   [`GoalOutsideMap`];
//! * a file that is not what it claims (an octree file, a calibration CSV) raises
//!   `octopath.FormatError`, also a `ValueError`;
//! * an operating-system failure raises `OSError`, an exhausted capacity `MemoryError`;
//! * every other bad argument raises `ValueError`.
//!
//! Bindings write `.map_err(CoreError::from)?`; [`CoreError::in_file`] prefixes the path of
//! the file an error came from. The exception classes are defined here, once, and re-exported
//! by `octopath.errors`.

use std::fmt;
use std::path::{Path, PathBuf};

use octopath_kinematics::KinematicsError;
use octopath_lidar::{CalibrationError, ConfigError, PacketError, RangeImageError};
use octopath_octree::OctreeError;
use octopath_planner::{GridSearchError, PlannerError};
use octopath_sim::SimError;
use pyo3::create_exception;
use pyo3::exceptions::{PyDeprecationWarning, PyMemoryError, PyOSError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    octopath,
    FormatError,
    PyValueError,
    "A file is truncated, corrupt, or not of the format it claims to be."
);
create_exception!(
    octopath,
    StartOccupied,
    PyValueError,
    "The start pose collides with the map (the footprint touches a blocked cell)."
);
create_exception!(
    octopath,
    GoalOccupied,
    PyValueError,
    "The goal pose collides with the map (the footprint touches a blocked cell)."
);
create_exception!(
    octopath,
    StartOutsideMap,
    PyValueError,
    "The start pose lies outside the grid."
);
create_exception!(
    octopath,
    GoalOutsideMap,
    PyValueError,
    "The goal pose lies outside the grid."
);

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("FormatError", py.get_type::<FormatError>())?;
    m.add("StartOccupied", py.get_type::<StartOccupied>())?;
    m.add("GoalOccupied", py.get_type::<GoalOccupied>())?;
    m.add("StartOutsideMap", py.get_type::<StartOutsideMap>())?;
    m.add("GoalOutsideMap", py.get_type::<GoalOutsideMap>())?;
    Ok(())
}

/// Issues a `DeprecationWarning` attributed to the calling Python line.
pub fn deprecated(py: Python<'_>, message: &std::ffi::CStr) -> PyResult<()> {
    PyErr::warn(py, &py.get_type::<PyDeprecationWarning>(), message, 1)
}

/// A `ValueError` carrying a message (for the bindings' own argument checks).
pub fn value_error(e: impl fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// An error of a core crate on its way to Python.
#[derive(Debug)]
pub enum CoreError {
    /// `octopath-planner`.
    Planner(PlannerError),
    /// `octopath-planner`'s grid search.
    GridSearch(GridSearchError),
    /// `octopath-octree`.
    Octree(OctreeError),
    /// `octopath-kinematics`.
    Kinematics(KinematicsError),
    /// `octopath-sim`.
    Sim(SimError),
    /// A calibration CSV (or angle table) that `octopath-lidar` refused.
    Calibration(CalibrationError),
    /// A UDP payload that is no Pandar40P data packet.
    Packet(PacketError),
    /// A decoder or assembler setting out of range.
    LidarConfig(ConfigError),
    /// A range image or codec that does not fit.
    RangeImage(RangeImageError),
    /// An error about the contents of the file at `path`.
    InFile {
        /// The file.
        path: PathBuf,
        /// What was wrong with it.
        error: Box<CoreError>,
    },
}

impl CoreError {
    /// The same error, its message prefixed with the file it came from.
    pub fn in_file(self, path: &Path) -> Self {
        Self::InFile {
            path: path.to_path_buf(),
            error: Box::new(self),
        }
    }
}

macro_rules! from_core {
    ($($variant:ident($ty:ty)),* $(,)?) => {
        $(impl From<$ty> for CoreError {
            fn from(e: $ty) -> Self {
                Self::$variant(e)
            }
        })*
    };
}

from_core!(
    Planner(PlannerError),
    GridSearch(GridSearchError),
    Octree(OctreeError),
    Kinematics(KinematicsError),
    Sim(SimError),
    Calibration(CalibrationError),
    Packet(PacketError),
    LidarConfig(ConfigError),
    RangeImage(RangeImageError),
);

impl fmt::Display for CoreError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Planner(e) => e.fmt(f),
            Self::GridSearch(e) => e.fmt(f),
            Self::Octree(e) => e.fmt(f),
            Self::Kinematics(e) => e.fmt(f),
            Self::Sim(e) => e.fmt(f),
            Self::Calibration(e) => e.fmt(f),
            Self::Packet(e) => e.fmt(f),
            Self::LidarConfig(e) => e.fmt(f),
            Self::RangeImage(e) => e.fmt(f),
            Self::InFile { path, error } => write!(f, "{}: {error}", path.display()),
        }
    }
}

/// The Python exception classes a core error can become.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Value,
    Format,
    Os,
    Memory,
    StartOccupied,
    GoalOccupied,
    StartOutsideMap,
    GoalOutsideMap,
}

/// The class for a start / goal pose that lies outside the grid (`outside`) or collides.
fn pose_kind(name: &str, outside: bool) -> Kind {
    match (name, outside) {
        ("start", true) => Kind::StartOutsideMap,
        ("goal", true) => Kind::GoalOutsideMap,
        ("start", false) => Kind::StartOccupied,
        ("goal", false) => Kind::GoalOccupied,
        _ => Kind::Value,
    }
}

impl CoreError {
    fn kind(&self) -> Kind {
        match self {
            Self::Planner(PlannerError::OutsideGrid { name, .. })
            | Self::GridSearch(GridSearchError::OutsideGrid { name, .. }) => pose_kind(name, true),
            Self::Planner(PlannerError::InCollision { name, .. })
            | Self::GridSearch(GridSearchError::Blocked { name, .. }) => pose_kind(name, false),
            Self::Octree(OctreeError::Io(_)) => Kind::Os,
            Self::Octree(OctreeError::Format(_)) => Kind::Format,
            Self::Octree(OctreeError::CapacityExceeded) => Kind::Memory,
            // every calibration error but a wrong-length angle table is about the CSV's text
            Self::Calibration(CalibrationError::Length { .. }) => Kind::Value,
            Self::Calibration(_) => Kind::Format,
            Self::InFile { error, .. } => error.kind(),
            _ => Kind::Value,
        }
    }
}

impl From<CoreError> for PyErr {
    fn from(e: CoreError) -> Self {
        let msg = e.to_string();
        match e.kind() {
            Kind::Value => PyValueError::new_err(msg),
            Kind::Format => FormatError::new_err(msg),
            Kind::Os => PyOSError::new_err(msg),
            Kind::Memory => PyMemoryError::new_err(msg),
            Kind::StartOccupied => StartOccupied::new_err(msg),
            Kind::GoalOccupied => GoalOccupied::new_err(msg),
            Kind::StartOutsideMap => StartOutsideMap::new_err(msg),
            Kind::GoalOutsideMap => GoalOutsideMap::new_err(msg),
        }
    }
}
