//! The Python exception hierarchy and the one mapping from [`singid::Error`] to it.
//!
//! Every exception derives from `singid.SingidError`, itself a `ValueError`. Each core error
//! variant has its own subclass; URDF problems share the intermediate class `UrdfError`.

use std::any::Any;
use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::create_exception;
use pyo3::exceptions::{PyBaseException, PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyList, PyTuple, PyType};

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
    "The URDF text is malformed, or an existing file cannot be read."
);
create_exception!(
    singid,
    UnsupportedJointError,
    UrdfError,
    "A joint type that a serial chain cannot hold (floating, planar, spherical, ...)."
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
    "A link (or Pinocchio frame) that the model does not define.\n\nAttributes\n----------\nlink : str\n    The requested name.\ncandidates : list of str\n    The model's links (frames) in file (model) order, at most :data:`MAX_LISTED`.\nomitted : int\n    How many more the model has."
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
    "The tip link was not given and the URDF tree has several leaves.\n\nAttributes\n----------\ncandidates : list of str\n    The leaves below the base link in file order, at most :data:`MAX_LISTED`.\nomitted : int\n    How many more leaves there are."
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

/// `singid.MissingFileError`, both a `FileNotFoundError` and a `SingidError`. A class of two
/// bases cannot come from `create_exception!`: it is made once by calling `type`.
/// `FileNotFoundError` comes first so that `OSError`'s constructor sets `errno`, `strerror`
/// and `filename`.
static MISSING_FILE_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// The class `singid.MissingFileError`.
pub(crate) fn missing_file_error(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    MISSING_FILE_ERROR
        .get_or_try_init(py, || {
            let bases = PyTuple::new(
                py,
                [py.get_type::<PyFileNotFoundError>(), py.get_type::<SingidError>()],
            )?;
            let namespace = PyDict::new(py);
            namespace.set_item("__module__", "singid")?;
            // The stub's docstring, as `inspect.cleandoc` leaves it.
            namespace.set_item(
                "__doc__",
                "A file to read does not exist (a FileNotFoundError and a SingidError).\n\n\
                 ``errno``, ``strerror`` and ``filename`` are set as for the \
                 ``FileNotFoundError`` of\n``open``.",
            )?;
            let class = py
                .get_type::<PyType>()
                .call1(("MissingFileError", bases, namespace))?;
            Ok(class.cast_into::<PyType>()?.unbind())
        })
        .map(|class| class.bind(py))
}

/// `MissingFileError(ENOENT, strerror, path)`, like the `FileNotFoundError` of `open`.
fn missing_file(py: Python<'_>, path: &std::path::Path) -> PyResult<PyErr> {
    let errno = py.import("errno")?.getattr("ENOENT")?;
    let strerror = py.import("os")?.getattr("strerror")?.call1((&errno,))?;
    let value = missing_file_error(py)?.call1((errno, strerror, path.as_os_str()))?;
    Ok(PyErr::from_value(value))
}

/// `err` with attributes set on its exception value (the error's data, beside its message).
fn with_data(err: PyErr, set: impl FnOnce(&Bound<'_, PyBaseException>) -> PyResult<()>) -> PyErr {
    Python::attach(|py| match set(err.value(py)) {
        Ok(()) => err,
        Err(failed) => failed,
    })
}

/// A core error on its way to Python.
pub(crate) struct CoreError(pub(crate) singid::Error);

impl From<CoreError> for PyErr {
    /// Converts a core error into the Python exception of its kind, with the core's message
    /// (a missing file gets `FileNotFoundError`'s `errno`, `strerror` and `filename` instead)
    /// and, for unknown links and ambiguous tips, the candidate names as attributes.
    ///
    /// This is the only place that knows which class a variant maps to. Taking the GIL for
    /// the errors with data is safe inside `py.detach`.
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
            E::FileNotFound { path } => Python::attach(|py| missing_file(py, &path).unwrap_or_else(|e| e)),
            E::UnknownLink {
                link,
                candidates,
                omitted,
            } => with_data(UnknownLinkError::new_err(message), |value| {
                value.setattr("link", link)?;
                value.setattr("candidates", PyList::new(value.py(), candidates)?)?;
                value.setattr("omitted", omitted)
            }),
            E::NotATree(_) => NotATreeError::new_err(message),
            E::NoPath { .. } => NoPathError::new_err(message),
            E::AmbiguousTip { candidates, omitted } => {
                with_data(AmbiguousTipError::new_err(message), |value| {
                    value.setattr("candidates", PyList::new(value.py(), candidates)?)?;
                    value.setattr("omitted", omitted)
                })
            }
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
    m.add("MissingFileError", missing_file_error(py)?)?;
    m.add("MAX_LISTED", singid::error::MAX_LISTED)?;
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
                candidates: vec!["a".into(), "b".into()],
                omitted: 3,
            });
            assert!(tip.is_instance_of::<AmbiguousTipError>(py));
            assert!(tip.is_instance_of::<UrdfError>(py));
            assert!(tip.is_instance_of::<SingidError>(py));
            let value = tip.value(py);
            let candidates: Vec<String> = value.getattr("candidates").unwrap().extract().unwrap();
            assert_eq!(candidates, ["a", "b"]);
            assert_eq!(value.getattr("omitted").unwrap().extract::<usize>().unwrap(), 3);
            assert!(value.to_string().contains("(a, b, and 3 more)"), "{value}");
            let missing = to_py_err(singid::Error::FileNotFound {
                path: "/no/such.urdf".into(),
            });
            assert!(missing.is_instance_of::<SingidError>(py));
            assert!(missing.is_instance_of::<PyFileNotFoundError>(py));
            let value = missing.value(py);
            assert_eq!(
                value.getattr("filename").unwrap().extract::<String>().unwrap(),
                "/no/such.urdf"
            );
        });
    }
}
