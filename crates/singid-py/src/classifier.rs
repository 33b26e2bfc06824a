//! `singid.Classifier`: glue over `singid::batch::Classifier`.

use numpy::PyArray1;
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use singid::batch::Classifier;

use crate::analysis::options;
use crate::arrays::extract_vector;
use crate::errors::guard;
use crate::robot::PyRobot;

/// The batch classification prepared once, for configurations that come one at a time (a
/// planner's states, a controller's cycles).
///
/// :meth:`classify` gives for one configuration what :meth:`Robot.classify` gives for its row,
/// the same bits, without preparing the classification on each call or building
/// :meth:`Robot.analyze`'s matrices. For many configurations at once, :meth:`Robot.classify` is
/// faster still.
///
/// Parameters
/// ----------
/// robot : Robot
/// task, threshold, rank_rtol
///     As :meth:`Robot.analyze`.
///
/// Raises
/// ------
/// InvalidParameterError
///     For options out of range.
///
/// Examples
/// --------
/// >>> import singid
/// >>> classifier = singid.Classifier(singid.Robot.catalog("ur5"))
/// >>> result = classifier.classify([0.3, -1.0, 0.0, 0.4, 1.1, 0.2])
/// >>> code, direction = result.get("class"), result.get("feasible_direction")
/// >>> singid.CLASS_NAMES[code], direction.shape
/// ('fold', (6,))
#[pyclass(frozen, module = "singid", name = "Classifier")]
pub struct PyClassifier {
    inner: Classifier<'static>,
    robot: PyRobot,
    /// The task's row count m.
    m: usize,
}

#[pymethods]
impl PyClassifier {
    #[new]
    #[pyo3(signature = (robot, *, task = None, threshold = None, rank_rtol = None))]
    fn new(
        robot: &PyRobot,
        task: Option<&Bound<'_, PyAny>>,
        threshold: Option<f64>,
        rank_rtol: Option<f64>,
    ) -> PyResult<Self> {
        let options = options(&robot.inner, task, threshold, rank_rtol, None)?;
        let m = guard(|| options.task.as_ref().unwrap_or(robot.inner.task()).rows())?.len();
        let inner = guard(|| Classifier::owned(robot.inner.clone(), options))?;
        Ok(Self {
            inner,
            robot: robot.clone(),
            m,
        })
    }

    /// The robot.
    #[getter]
    fn robot(&self) -> PyRobot {
        self.robot.clone()
    }

    /// The rows of ``[vx, vy, vz, wx, wy, wz]`` it classifies for.
    #[getter]
    fn task_rows(&self) -> PyResult<Vec<usize>> {
        let robot = self.inner.robot();
        guard(|| self.inner.options().task.as_ref().unwrap_or(robot.task()).rows())
    }

    /// Classify one configuration, with the GIL released.
    ///
    /// Parameters
    /// ----------
    /// q : array_like, shape (n,)
    ///     The configuration.
    ///
    /// Returns
    /// -------
    /// dict
    ///     The entries of :meth:`Robot.classify` for one row: ``"class"`` (int, index into
    ///     :data:`CLASS_NAMES`), ``"sigma_min"`` (float), ``"corank"`` (int),
    ///     ``"feasible_direction"`` ((m,) float64, zeros unless fold), ``"a_unit"``,
    ///     ``"manipulability"`` and ``"condition_number"`` (float).
    ///
    /// Raises
    /// ------
    /// ShapeError, NonFiniteError
    ///     For a bad ``q``.
    fn classify<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let q = extract_vector(q, "q", Some(self.inner.robot().dof()))?;
        let inner = &self.inner;
        let result = py.detach(|| guard(|| inner.classify(&q)))?;
        let out = PyDict::new(py);
        out.set_item(intern!(py, "class"), result.class)?;
        out.set_item(intern!(py, "sigma_min"), result.sigma_min)?;
        out.set_item(intern!(py, "corank"), result.corank)?;
        out.set_item(
            intern!(py, "feasible_direction"),
            PyArray1::from_slice(py, &result.feasible_direction[..self.m]),
        )?;
        out.set_item(intern!(py, "a_unit"), result.a_unit)?;
        out.set_item(intern!(py, "manipulability"), result.manipulability)?;
        out.set_item(intern!(py, "condition_number"), result.condition_number)?;
        Ok(out)
    }

    fn __repr__(&self) -> PyResult<String> {
        Ok(format!(
            "Classifier(robot={:?}, task_rows={:?})",
            self.inner.robot().name(),
            self.task_rows()?
        ))
    }
}
