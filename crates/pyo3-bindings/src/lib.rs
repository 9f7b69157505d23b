//! `octopath._core`: the Python face of OctoPath's Rust crates.
//!
//! This crate only converts: NumPy arrays in (borrowed, checked), NumPy arrays out (moved from
//! Rust memory, no copies), core errors to Python exceptions. All behaviour lives in the core
//! crates, which know nothing of Python.

mod arrays;
mod controllers;
mod errors;
mod grid_search;
mod kinematics;
mod lidar;
mod octree;
mod planner;
mod sim;

use pyo3::prelude::*;

/// The extension module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    kinematics::register(m)?;
    lidar::register(m)?;
    octree::register(m)?;
    planner::register(m)?;
    grid_search::register(m)?;
    controllers::register(m)?;
    sim::register(m)?;
    Ok(())
}
