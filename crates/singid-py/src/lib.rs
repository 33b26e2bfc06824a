//! Python bindings of singid: the extension module `singid._singid`.
//!
//! Glue only: each entry point extracts its arguments, releases the GIL for the real work,
//! calls the core crate and converts the result. All mathematics lives in `singid`.

mod analysis;
mod arrays;
mod classifier;
mod errors;
mod pickle;
mod robot;
mod search;
mod servo;
mod trajectory;

use pyo3::prelude::*;

/// The compiled core of singid: kinematic singularity identification for serial robot arms.
///
/// The package ``singid`` re-exports everything here. Each class and function carries its
/// numpy-style docstring (``help(singid.Robot)``); ``_singid.pyi`` holds the same text with the
/// types.
///
/// Data
/// ----
/// __version__ : str
///     The version of singid.
/// CLASS_NAMES : tuple[str, ...]
///     Class names by integer code, as :meth:`Robot.classify` returns them.
/// MAX_LISTED : int
///     Most names an error lists to choose from (``candidates`` of :class:`UnknownLinkError` and
///     :class:`AmbiguousTipError`); ``omitted`` counts the others.
#[pymodule]
fn _singid(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<analysis::PyAnalysis>()?;
    m.add_class::<analysis::PyEscape>()?;
    m.add_class::<analysis::PyCone>()?;
    m.add_class::<analysis::PyAccelerationRoots>()?;
    m.add_class::<analysis::PyLimitViolation>()?;
    m.add_class::<search::PyFamily>()?;
    m.add_class::<classifier::PyClassifier>()?;
    m.add_class::<servo::PyServo>()?;
    m.add_class::<servo::PyServoStep>()?;
    m.add_class::<trajectory::PyTrajectoryReport>()?;
    m.add_class::<trajectory::PyTrajectoryEvent>()?;
    m.add(
        "CLASS_NAMES",
        pyo3::types::PyTuple::new(m.py(), singid::Classification::NAMES)?,
    )?;
    m.add_function(wrap_pyfunction!(robot::catalog_names, m)?)?;
    // Private (kept out of `__all__`): the constructor that pickles of `Robot` name.
    m.setattr(
        "_robot_from_state",
        wrap_pyfunction!(pickle::robot_from_state, m)?,
    )?;
    errors::register(m)?;
    Ok(())
}
