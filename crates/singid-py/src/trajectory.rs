//! `Robot.check_trajectory`, `singid.TrajectoryReport` and `singid.TrajectoryEvent`: glue over
//! `singid::trajectory`.

use nalgebra::{DMatrix, DVector};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use singid::trajectory::{PassCoefficients, TrajectoryEvent, TrajectoryOptions, TrajectoryReport};

use crate::analysis::{self, PyAnalysis};
use crate::arrays::{extract_vector, Configurations};
use crate::errors::guard;

fn vector<'py>(py: Python<'py>, v: &DVector<f64>) -> Bound<'py, PyArray1<f64>> {
    Array1::from_iter(v.iter().copied()).into_pyarray(py)
}

fn matrix<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyAny> {
    Array2::from_shape_fn(m.shape(), |(i, j)| m[(i, j)])
        .into_pyarray(py)
        .into_any()
}

/// One event along a trajectory (:meth:`Robot.check_trajectory`).
#[pyclass(frozen, module = "singid", name = "TrajectoryEvent")]
pub struct PyTrajectoryEvent {
    inner: TrajectoryEvent,
    analysis: Py<PyAnalysis>,
}

#[pymethods]
impl PyTrajectoryEvent {
    /// ``"crossing"`` (``det J`` changes sign), ``"touch"`` (the singular set reached without a
    /// located sign change) or ``"near_approach"`` (a local minimum of ``sigma_min/sigma_1``
    /// under the threshold, not singular).
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.kind.name()
    }

    /// Fractional sample index of :attr:`q` (sample ``a`` plus the segment parameter ``s``).
    #[getter]
    fn index(&self) -> f64 {
        self.inner.index
    }

    /// The samples around the event, ``(first, last)``; equal for an event at a sample.
    #[getter]
    fn samples(&self) -> (usize, usize) {
        self.inner.samples
    }

    /// Time of :attr:`q` (linear between samples; the sample index without times).
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time
    }

    /// The located configuration ``q*`` (n,).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.q)
    }

    /// The trajectory's joint velocity at :attr:`q` (n,): the difference quotient of its
    /// segment.
    #[getter]
    fn qdot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.qdot)
    }

    /// ``sigma_min/sigma_1`` at :attr:`q`.
    #[getter]
    fn sigma_ratio(&self) -> f64 {
        self.inner.sigma_ratio
    }

    /// :meth:`Robot.analyze` at :attr:`q`, with the check's options.
    #[getter]
    fn analysis(&self, py: Python<'_>) -> Py<PyAnalysis> {
        self.analysis.clone_ref(py)
    }

    /// ``"feasible"``, ``"infeasible"`` or ``"undecided"``: whether the tool path can pass
    /// through :attr:`q`; ``None`` for a near approach.
    #[getter]
    fn verdict(&self) -> Option<&'static str> {
        self.inner.passage.as_ref().map(|p| p.verdict.name())
    }

    /// The verdict in words (empty for a near approach).
    #[getter]
    fn reason(&self) -> String {
        self.inner
            .passage
            .as_ref()
            .map(|p| p.reason(self.inner.analysis.classification.name()))
            .unwrap_or_default()
    }

    /// The trajectory's regular task rates ``Y_dot = K qdot`` (r,) at a fold; ``None``
    /// otherwise.
    #[getter]
    fn ydot<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        let passage = self.inner.passage.as_ref()?;
        passage.ydot.as_ref().map(|y| vector(py, y))
    }

    /// ``(A, B, C)`` of ``d'' = qs_dot^T A qs_dot + B qs_dot + C`` where the quadratic decided
    /// (a fold the tool moves through): floats for a non-redundant arm, ``(A (k, k), B (k,),
    /// C)`` arrays for a redundant one; ``None`` otherwise.
    #[getter]
    fn coefficients<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyTuple>>> {
        let Some(coefficients) = self.inner.passage.as_ref().and_then(|p| p.coefficients.as_ref()) else {
            return Ok(None);
        };
        let tuple = match coefficients {
            PassCoefficients::Scalar { a, b, c, .. } => PyTuple::new(py, [*a, *b, *c])?,
            PassCoefficients::Matrix { a, b, c, .. } => PyTuple::new(
                py,
                [
                    matrix(py, a),
                    vector(py, b).into_any(),
                    c.into_pyobject(py)?.into_any(),
                ],
            )?,
        };
        Ok(Some(tuple))
    }

    /// Real roots ``qs_dot`` of ``A qs_dot**2 + B qs_dot + C = 0`` (non-redundant fold,
    /// ascending); ``None`` otherwise.
    #[getter]
    fn roots(&self) -> Option<Vec<f64>> {
        match self.inner.passage.as_ref()?.coefficients.as_ref()? {
            PassCoefficients::Scalar { roots, .. } => Some(roots.clone()),
            PassCoefficients::Matrix { .. } => None,
        }
    }

    /// Redundant fold: ``sign(A) (C - B A^-1 B^T / 4)``, the least value of ``sign(A) d''`` over
    /// the null rates (<= 0: a root exists); ``None`` otherwise.
    #[getter]
    fn least(&self) -> Option<f64> {
        match self.inner.passage.as_ref()?.coefficients.as_ref()? {
            PassCoefficients::Matrix { least, .. } => Some(*least),
            PassCoefficients::Scalar { .. } => None,
        }
    }

    /// ``d'' = qdot^T Theta_sym qdot`` of the trajectory itself along ``u`` (corank 1);
    /// ``None`` otherwise.
    #[getter]
    fn trajectory_dddot(&self) -> Option<f64> {
        self.inner.passage.as_ref()?.trajectory_dddot
    }

    fn __repr__(&self) -> String {
        format!(
            "TrajectoryEvent(kind='{}', index={:.6}, classification='{}', verdict={})",
            self.inner.kind.name(),
            self.inner.index,
            self.inner.analysis.classification.name(),
            self.inner
                .passage
                .as_ref()
                .map_or_else(|| "None".to_owned(), |p| format!("'{}'", p.verdict.name()))
        )
    }
}

/// What :meth:`Robot.check_trajectory` found.
#[pyclass(frozen, module = "singid", name = "TrajectoryReport")]
pub struct PyTrajectoryReport {
    inner: TrajectoryReport,
    events: Vec<Py<PyTrajectoryEvent>>,
}

#[pymethods]
impl PyTrajectoryReport {
    /// The events (crossings, touches, near approaches) in trajectory order.
    #[getter]
    fn events(&self, py: Python<'_>) -> Vec<Py<PyTrajectoryEvent>> {
        self.events.iter().map(|e| e.clone_ref(py)).collect()
    }

    /// Task rows of ``[vx, vy, vz, wx, wy, wz]``.
    #[getter]
    fn task_rows(&self) -> Vec<usize> {
        self.inner.task_rows.clone()
    }

    /// Number of samples.
    #[getter]
    fn samples(&self) -> usize {
        self.inner.samples
    }

    /// Number of crossings and touches.
    #[getter]
    fn crossings(&self) -> usize {
        self.inner.crossings().count()
    }

    /// Number of crossings and touches whose verdict is ``"infeasible"``.
    #[getter]
    fn infeasible(&self) -> usize {
        self.inner.infeasible().count()
    }

    /// Segments not searched to the resolution (more than ``max_pieces`` pieces): dicts with
    /// ``"samples"`` (the two samples), ``"length"`` (joint-space length) and ``"finest"``
    /// (shortest piece reached). Any of them fails the check.
    #[getter]
    fn unresolved<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .unresolved
            .iter()
            .map(|segment| {
                let out = PyDict::new(py);
                out.set_item("samples", segment.samples)?;
                out.set_item("length", segment.length)?;
                out.set_item("finest", segment.finest)?;
                Ok(out)
            })
            .collect()
    }

    /// Configurations evaluated by the search between and at the samples.
    #[getter]
    fn evaluations(&self) -> usize {
        self.inner.evaluations
    }

    /// The longest segment: the largest joint-space distance between consecutive samples.
    #[getter]
    fn longest_segment(&self) -> f64 {
        self.inner.longest_segment
    }

    /// The resolution the segments were searched to (the ``resolution`` option, or its
    /// default).
    #[getter]
    fn resolution(&self) -> f64 {
        self.inner.resolution
    }

    /// The budget of pieces per segment (the ``max_pieces`` option, or its default).
    #[getter]
    fn max_pieces(&self) -> usize {
        self.inner.max_pieces
    }

    /// Whether the trajectory passes: no infeasible crossing and no unresolved segment.
    #[getter]
    fn passes(&self) -> bool {
        self.inner.passes()
    }

    fn __repr__(&self) -> String {
        format!(
            "TrajectoryReport(samples={}, events={}, crossings={}, infeasible={}, passes={})",
            self.inner.samples,
            self.inner.events.len(),
            self.inner.crossings().count(),
            self.inner.infeasible().count(),
            if self.inner.passes() { "True" } else { "False" }
        )
    }
}

/// `Robot.check_trajectory`: extract, run the core with the GIL released, wrap.
#[allow(clippy::too_many_arguments)]
pub(crate) fn check(
    py: Python<'_>,
    robot: &singid::Robot,
    q: &Bound<'_, PyAny>,
    times: Option<&Bound<'_, PyAny>>,
    task: Option<&Bound<'_, PyAny>>,
    threshold: Option<f64>,
    rank_rtol: Option<f64>,
    resolution: Option<f64>,
    max_step: Option<f64>,
    max_pieces: Option<usize>,
) -> PyResult<PyTrajectoryReport> {
    let defaults = TrajectoryOptions::default();
    let options = TrajectoryOptions {
        analysis: analysis::options(robot, task, threshold, rank_rtol, None)?,
        resolution: resolution.unwrap_or(defaults.resolution),
        max_step: max_step.unwrap_or(defaults.max_step),
        max_pieces: max_pieces.unwrap_or(defaults.max_pieces),
    };
    let configurations = Configurations::extract(q, robot.dof())?;
    let rows: Vec<Vec<f64>> = configurations
        .rows()
        .outer_iter()
        .map(|row| row.iter().copied().collect())
        .collect();
    let times = match times {
        Some(t) if !t.is_none() => Some(extract_vector(t, "times", Some(rows.len()))?),
        _ => None,
    };
    let report = py.detach(|| guard(|| robot.check_trajectory(&rows, times.as_deref(), &options)))?;
    let events = report
        .events
        .iter()
        .map(|event| {
            let analysis = Py::new(py, PyAnalysis::new(event.analysis.clone(), robot))?;
            Py::new(
                py,
                PyTrajectoryEvent {
                    inner: event.clone(),
                    analysis,
                },
            )
        })
        .collect::<PyResult<Vec<_>>>()?;
    Ok(PyTrajectoryReport {
        inner: report,
        events,
    })
}
