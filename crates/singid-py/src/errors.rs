//! The Python exception hierarchy and the one mapping from [`singid::Error`] to it.
//!
//! Every exception derives from `singid.SingidError`, itself a `ValueError`. Each core error
//! variant has its own subclass; URDF problems share the intermediate class `UrdfError`.

use std::any::Any;
use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

create_exception!(
    singid,
    SingidError,
    PyValueError,
    "Base class of every error singid raises (a ``ValueError``)."
);
create_exception!(
    singid,
    ShapeError,
    SingidError,
    "An array has the wrong number of dimensions or the wrong length."
);
create_exception!(
    singid,
    NonFiniteError,
    SingidError,
    "A configuration, parameter or matrix entry is NaN or infinite."
);
create_exception!(
    singid,
    InvalidParameterError,
    SingidError,
    "An option or parameter is outside the range it accepts."
);
create_exception!(
    singid,
    UrdfError,
    SingidError,
    "A URDF description cannot be turned into a serial chain."
);
create_exception!(
    singid,
    UrdfParseError,
    UrdfError,
    "The URDF text is malformed, or the file cannot be read."
);
create_exception!(
    singid,
    UnsupportedJointError,
    UrdfError,
    "A URDF joint type that a serial chain cannot hold (floating, planar)."
);
create_exception!(
    singid,
    MimicJointError,
    UrdfError,
    "A URDF joint on the chain mimics another joint."
);
create_exception!(
    singid,
    UnknownLinkError,
    UrdfError,
    "A link name that the URDF does not define."
);
create_exception!(
    singid,
    NotATreeError,
    UrdfError,
    "The URDF's links do not form a tree."
);
create_exception!(
    singid,
    NoPathError,
    UrdfError,
    "No kinematic path leads from the base link down to the tip link."
);
create_exception!(
    singid,
    AmbiguousTipError,
    UrdfError,
    "The tip link was not given and the URDF tree has several leaves."
);
create_exception!(
    singid,
    UnknownRobotError,
    SingidError,
    "A catalog name that singid does not know."
);
create_exception!(
    singid,
    UnknownJointError,
    SingidError,
    "A joint name that the robot does not have."
);
create_exception!(
    singid,
    NotSingularError,
    SingidError,
    "The configuration is not singular where the operation needs a singular one."
);
create_exception!(
    singid,
    SingularPartitionError,
    SingidError,
    "The chosen partition makes K_p singular."
);

/// A core error on its way to Python.
pub(crate) struct CoreError(pub(crate) singid::Error);

impl From<CoreError> for PyErr {
    /// Converts a core error into the Python exception of its kind, with the core's message.
    ///
    /// This is the only place that knows which class a variant maps to.
    fn from(CoreError(err): CoreError) -> Self {
        use singid::Error as E;
        let message = err.to_string();
        match err {
            E::Shape { .. } => ShapeError::new_err(message),
            E::NonFinite { .. } => NonFiniteError::new_err(message),
            E::InvalidParameter { .. } => InvalidParameterError::new_err(message),
            E::UrdfParse(_) => UrdfParseError::new_err(message),
            E::UnsupportedJoint { .. } => UnsupportedJointError::new_err(message),
            E::MimicJoint { .. } => MimicJointError::new_err(message),
            E::UnknownLink(_) => UnknownLinkError::new_err(message),
            E::NotATree(_) => NotATreeError::new_err(message),
            E::NoPath { .. } => NoPathError::new_err(message),
            E::AmbiguousTip { .. } => AmbiguousTipError::new_err(message),
            E::UnknownRobot { .. } => UnknownRobotError::new_err(message),
            E::UnknownJoint(_) => UnknownJointError::new_err(message),
            E::NotSingular { .. } => NotSingularError::new_err(message),
            E::SingularPartition { .. } => SingularPartitionError::new_err(message),
            // A variant added to the core after this binding was written.
            _ => SingidError::new_err(message),
        }
    }
}

/// Converts a core error into its Python exception (see [`CoreError`]).
pub(crate) fn to_py_err(err: singid::Error) -> PyErr {
    CoreError(err).into()
}

/// Runs a core call, mapping its error with [`to_py_err`] and a panic to
/// `SingidError("internal error: …")`, so that no panic crosses into Python.
///
/// Needs no GIL: call it inside `py.detach`.
pub(crate) fn guard<T>(call: impl FnOnce() -> singid::Result<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(call)) {
        Ok(result) => result.map_err(to_py_err),
        Err(payload) => Err(SingidError::new_err(format!(
            "internal error: {}; please report it with the input that caused it",
            panic_message(payload.as_ref())
        ))),
    }
}

fn panic_message(payload: &(dyn Any + Send)) -> &str {
    payload
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("a panic without message")
}

/// Adds the exception classes to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("SingidError", py.get_type::<SingidError>())?;
    m.add("ShapeError", py.get_type::<ShapeError>())?;
    m.add("NonFiniteError", py.get_type::<NonFiniteError>())?;
    m.add("InvalidParameterError", py.get_type::<InvalidParameterError>())?;
    m.add("UrdfError", py.get_type::<UrdfError>())?;
    m.add("UrdfParseError", py.get_type::<UrdfParseError>())?;
    m.add("UnsupportedJointError", py.get_type::<UnsupportedJointError>())?;
    m.add("MimicJointError", py.get_type::<MimicJointError>())?;
    m.add("UnknownLinkError", py.get_type::<UnknownLinkError>())?;
    m.add("NotATreeError", py.get_type::<NotATreeError>())?;
    m.add("NoPathError", py.get_type::<NoPathError>())?;
    m.add("AmbiguousTipError", py.get_type::<AmbiguousTipError>())?;
    m.add("UnknownRobotError", py.get_type::<UnknownRobotError>())?;
    m.add("UnknownJointError", py.get_type::<UnknownJointError>())?;
    m.add("NotSingularError", py.get_type::<NotSingularError>())?;
    m.add("SingularPartitionError", py.get_type::<SingularPartitionError>())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_becomes_an_internal_singid_error() {
        let err = guard::<()>(|| panic!("boom")).unwrap_err();
        Python::initialize();
        Python::attach(|py| {
            assert!(err.is_instance_of::<SingidError>(py));
            let text = err.value(py).to_string();
            assert!(text.starts_with("internal error: boom"), "{text}");
        });
    }

    #[test]
    fn each_kind_maps_to_its_class() {
        Python::initialize();
        Python::attach(|py| {
            let shape = to_py_err(singid::Error::Shape {
                what: "q".into(),
                expected: "(6,)".into(),
                got: "(5,)".into(),
            });
            assert!(shape.is_instance_of::<ShapeError>(py));
            assert!(shape.is_instance_of::<PyValueError>(py));
            let tip = to_py_err(singid::Error::AmbiguousTip {
                candidates: "a, b".into(),
            });
            assert!(tip.is_instance_of::<AmbiguousTipError>(py));
            assert!(tip.is_instance_of::<UrdfError>(py));
            assert!(tip.is_instance_of::<SingidError>(py));
        });
    }
}
