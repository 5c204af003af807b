//! The native module `cablespace._core` of the Python package `cablespace` (python/).
//!
//! A thin layer over the engine crates: `Robot` (model), `Robot.workspace` / `Robot.search`
//! (search, run with the GIL released), `feasible` (feasibility). Errors go through
//! `error.rs`, the one conversion point to Python exceptions. The Python package re-exports
//! everything and adds the plots; `python/cablespace/_core.pyi` is the typed interface.

mod arrays;
mod convert;
mod error;
mod feasible;
mod robot;
mod search;
mod trajectory;

use pyo3::prelude::*;

/// The native core of cablespace; import ``cablespace`` instead.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<robot::PyArrangement>()?;
    m.add_class::<robot::PyWorkspace>()?;
    m.add_class::<search::PySearchResult>()?;
    m.add_class::<trajectory::PyTrajectory>()?;
    m.add_class::<search::PySearchPlan>()?;
    m.add_class::<search::PyShardResult>()?;
    m.add_class::<feasible::PyFeasibilityResult>()?;
    m.add_function(wrap_pyfunction!(feasible::feasible, m)?)?;
    m.add_function(wrap_pyfunction!(feasible::algorithms, m)?)?;
    m.add_function(wrap_pyfunction!(robot::presets, m)?)?;
    m.add("ConfigError", py.get_type::<error::ConfigError>())?;
    m.add(
        "DEFAULT_ALGORITHM",
        cablespace_feasibility::DEFAULT_ALGORITHM,
    )?;
    m.add("DEFAULT_TOL", cablespace_feasibility::DEFAULT_TOL)?;
    m.add("MAX_CABLES", cablespace_feasibility::MAX_CABLES)?;
    m.add("DEFAULT_PRESET", cablespace_model::DEFAULT_PRESET)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
