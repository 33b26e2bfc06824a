//! `singid.Family` and `Robot.find_singularities`: the core's singularity search with the GIL
//! released, reporting progress to an optional Python callable.

use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

use crate::analysis::PyAnalysis;
use crate::errors::guard;

/// A family of singular configurations found by :meth:`Robot.find_singularities`.
///
/// One singular set, or several with the same defining joints and class. Its class is the
/// class of :attr:`analysis`, the analysis at :attr:`representative`.
#[pyclass(frozen, module = "singid", name = "Family")]
pub struct PyFamily {
    inner: singid::Family,
    joint_names: Vec<String>,
    analysis: Py<PyAnalysis>,
}

impl PyFamily {
    fn new(py: Python<'_>, family: singid::Family, robot: &singid::Robot) -> PyResult<Self> {
        let joint_names = family
            .joints
            .iter()
            .map(|&k| robot.joints()[k].name.clone())
            .collect();
        let analysis = Py::new(py, PyAnalysis::new(family.analysis.clone(), robot))?;
        Ok(Self {
            inner: family,
            joint_names,
            analysis,
        })
    }
}

#[pymethods]
impl PyFamily {
    /// The joints (0-based indices, ascending) whose values define the set near the
    /// configurations found: the support of the set's normal. Empty when ``sigma_min`` has
    /// no first-order normal there.
    #[getter]
    fn joints(&self) -> Vec<usize> {
        self.inner.joints.clone()
    }

    /// Names of :attr:`joints`.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.joint_names.clone()
    }

    /// For a one-joint family, the distinct values of that joint on the set, ascending
    /// (revolute: modulo 2π in ``(-π, π]``, radians; prismatic: metres); empty otherwise.
    #[getter]
    fn values(&self) -> Vec<f64> {
        self.inner.values.clone()
    }

    /// The defining condition in words: ``"joint3 = 0 or π"``,
    /// ``"f(joint2, joint3, joint4) = 0"``; ``" (corank 2)"`` is appended for crossings.
    #[getter]
    fn condition(&self) -> &str {
        &self.inner.condition
    }

    /// The first configuration, in sample order, that landed in the family (n,).
    #[getter]
    fn representative<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Array1::from(self.inner.representative.clone()).into_pyarray(py)
    }

    /// How many samples landed in the family.
    #[getter]
    fn count(&self) -> usize {
        self.inner.count
    }

    /// ``"fold"``, ``"two_sided"``, ``"degenerate"``, ``"higher_corank"`` or
    /// ``"self_motion"``.
    #[getter]
    fn classification(&self) -> &'static str {
        self.inner.class_name()
    }

    /// Corank of the representative.
    #[getter]
    fn corank(&self) -> usize {
        self.inner.corank()
    }

    /// :meth:`Robot.analyze` at :attr:`representative`, with the search's options.
    #[getter]
    fn analysis(&self, py: Python<'_>) -> Py<PyAnalysis> {
        self.analysis.clone_ref(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "Family(condition={:?}, classification='{}', count={})",
            self.inner.condition,
            self.inner.class_name(),
            self.inner.count
        )
    }
}

/// The unwind payload that stops a search whose progress callback raised (or was interrupted).
///
/// The core's progress callback cannot return an error, so the callback stores the Python
/// exception and unwinds with [`std::panic::resume_unwind`] (which, unlike `panic!`, runs no
/// panic hook and prints nothing); [`guard`] catches the unwind on this side of the boundary and
/// the stored exception is raised instead. The search holds only owned buffers on the calling
/// thread between batches, so unwinding there leaks nothing.
struct Stopped;

/// `Robot.find_singularities`: runs the search with the GIL released; between batches of samples
/// it re-attaches to check for signals (Ctrl-C) and to call `progress(done, total)`.
pub(crate) fn find(
    py: Python<'_>,
    robot: &singid::Robot,
    options: &singid::SearchOptions,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<PyFamily>> {
    let progress: Option<Py<PyAny>> = match progress {
        Some(callback) if callback.is_none() => None,
        Some(callback) if !callback.is_callable() => {
            return Err(PyTypeError::new_err(
                "progress must be a callable taking (done, total), or None",
            ));
        }
        Some(callback) => Some(callback.clone().unbind()),
        None => None,
    };
    let mut stopped: Option<PyErr> = None;
    let result = py.detach(|| {
        let mut report = |done: usize, total: usize| {
            let outcome = Python::attach(|py| -> PyResult<()> {
                py.check_signals()?;
                if let Some(callback) = &progress {
                    callback.call1(py, (done, total))?;
                }
                Ok(())
            });
            if let Err(err) = outcome {
                stopped = Some(err);
                std::panic::resume_unwind(Box::new(Stopped));
            }
        };
        guard(|| robot.find_singularities_with_progress(options, &mut report))
    });
    if let Some(err) = stopped {
        return Err(err);
    }
    result?
        .into_iter()
        .map(|family| PyFamily::new(py, family, robot))
        .collect()
}
