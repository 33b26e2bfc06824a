//! The `singid.Robot` class: construction, properties, kinematics.

use std::path::PathBuf;

use numpy::ndarray::{Array2, ArrayViewMutD, Axis};
use numpy::{IntoPyArray, PyArray2, PyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use singid::{DhConvention, DhRow, Frame, JointKind};

use crate::analysis::{self, PyAccelerationRoots, PyAnalysis, PyEscape};
use crate::arrays::{
    extract_limits, extract_transform, extract_vector, homogeneous, map_rows, shape_error, write_homogeneous,
    write_matrix, Configurations,
};
use crate::errors::{guard, to_py_err};
use crate::search::{self, PyFamily};

/// A serial robot arm: base transform, revolute and prismatic joints, tool transform.
///
/// Immutable. Build one with `Robot.from_dh`, `Robot.from_urdf` or `Robot.catalog`. Methods
/// taking `q` accept one configuration of length n or a batch of shape (N, n); poses and
/// Jacobians are in the base frame unless a frame is named. Full documentation: the type stub
/// `singid/_singid.pyi`.
#[pyclass(frozen, eq, module = "singid", name = "Robot")]
#[derive(Clone, PartialEq)]
pub struct PyRobot {
    pub(crate) inner: singid::Robot,
}

impl From<singid::Robot> for PyRobot {
    fn from(inner: singid::Robot) -> Self {
        Self { inner }
    }
}

fn invalid(name: &str, reason: String) -> PyErr {
    to_py_err(singid::Error::InvalidParameter {
        name: name.to_owned(),
        reason,
    })
}

fn parse_joint_type(text: &str, index: usize) -> PyResult<JointKind> {
    JointKind::parse(text).map_err(|e| match e {
        singid::Error::InvalidParameter { reason, .. } => {
            invalid("joint_types", format!("entry {index} is {reason}"))
        }
        other => to_py_err(other),
    })
}

/// Joint kinds from a string such as `"PRRRRR"` or a sequence of `"revolute"`/`"prismatic"`.
fn extract_joint_types(obj: &Bound<'_, PyAny>, dof: usize) -> PyResult<Vec<JointKind>> {
    let kinds = if let Ok(text) = obj.cast::<PyString>() {
        let text = text.to_cow()?;
        text.chars()
            .enumerate()
            .map(|(i, c)| parse_joint_type(&c.to_string(), i))
            .collect::<PyResult<Vec<_>>>()?
    } else {
        obj.extract::<Vec<String>>()?
            .iter()
            .enumerate()
            .map(|(i, t)| parse_joint_type(t, i))
            .collect::<PyResult<Vec<_>>>()?
    };
    if kinds.len() != dof {
        return Err(shape_error("joint_types", format!("({dof},)"), &[kinds.len()]));
    }
    Ok(kinds)
}

fn parse_convention(text: &str) -> PyResult<DhConvention> {
    DhConvention::parse(text).map_err(to_py_err)
}

fn parse_frame(frame: &str) -> PyResult<Frame> {
    guard(|| Frame::parse(frame))
}

impl PyRobot {
    /// Evaluates `item` at every configuration of `q` (one, or a batch of rows) with the GIL
    /// released, into an array of shape `item_shape`, with a leading batch axis for a batch.
    fn evaluate<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        item_shape: &[usize],
        item: impl Fn(&singid::Robot, &[f64], ArrayViewMutD<'_, f64>) -> singid::Result<()> + Sync,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let py = q.py();
        let configurations = Configurations::extract(q, self.inner.dof())?;
        let rows = configurations.rows();
        let robot = &self.inner;
        let out = py.detach(|| guard(|| map_rows(&rows, item_shape, |qi, slot| item(robot, qi, slot))))?;
        Ok(configurations.finish(out).into_pyarray(py))
    }
}

#[pymethods]
impl PyRobot {
    /// Builds a robot from a DH table.
    #[staticmethod]
    #[pyo3(signature = (
        a, alpha, d, theta, joint_types=None, convention="standard", names=None, limits=None,
        name="dh"
    ))]
    #[allow(clippy::too_many_arguments)]
    fn from_dh(
        a: &Bound<'_, PyAny>,
        alpha: &Bound<'_, PyAny>,
        d: &Bound<'_, PyAny>,
        theta: &Bound<'_, PyAny>,
        joint_types: Option<&Bound<'_, PyAny>>,
        convention: &str,
        names: Option<Vec<String>>,
        limits: Option<&Bound<'_, PyAny>>,
        name: &str,
    ) -> PyResult<Self> {
        let a = extract_vector(a, "a", None)?;
        let n = a.len();
        let alpha = extract_vector(alpha, "alpha", Some(n))?;
        let d = extract_vector(d, "d", Some(n))?;
        let theta = extract_vector(theta, "theta", Some(n))?;
        let kinds = match joint_types {
            Some(obj) => extract_joint_types(obj, n)?,
            None => vec![JointKind::Revolute; n],
        };
        let convention = parse_convention(convention)?;
        if let Some(names) = &names {
            if names.len() != n {
                return Err(shape_error("names", format!("({n},)"), &[names.len()]));
            }
        }
        let limits = match limits {
            Some(obj) => extract_limits(obj, n)?,
            None => vec![None; n],
        };
        let mut names = names.map(Vec::into_iter);
        let rows: Vec<DhRow> = (0..n)
            .map(|i| DhRow {
                name: names.as_mut().and_then(Iterator::next),
                kind: kinds[i],
                a: a[i],
                alpha: alpha[i],
                d: d[i],
                theta: theta[i],
                limits: limits[i],
            })
            .collect();
        guard(|| singid::Robot::from_dh(name, convention, &rows)).map(Self::from)
    }

    /// Loads the serial chain from `base` to `tip` of a URDF file or text.
    #[staticmethod]
    #[pyo3(signature = (path_or_text, base=None, tip=None))]
    fn from_urdf(
        py: Python<'_>,
        path_or_text: &Bound<'_, PyAny>,
        base: Option<&str>,
        tip: Option<&str>,
    ) -> PyResult<Self> {
        let text = match path_or_text.cast::<PyString>() {
            Ok(s) => Some(s.to_cow()?.into_owned()),
            Err(_) => None,
        };
        let robot = match text {
            Some(text) if text.trim_start().starts_with('<') => {
                py.detach(|| guard(|| singid::Robot::from_urdf_str(&text, base, tip)))?
            }
            Some(path) => py.detach(|| guard(|| singid::Robot::from_urdf_file(&path, base, tip)))?,
            None => {
                let path: PathBuf = path_or_text.extract()?;
                py.detach(|| guard(|| singid::Robot::from_urdf_file(&path, base, tip)))?
            }
        };
        Ok(robot.into())
    }

    /// A robot of the built-in catalog, with optional numeric parameters.
    #[staticmethod]
    #[pyo3(signature = (name, **params))]
    fn catalog(name: &str, params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let params: Vec<(String, f64)> = match params {
            Some(dict) => dict
                .iter()
                .map(|(k, v)| Ok((k.extract::<String>()?, v.extract::<f64>()?)))
                .collect::<PyResult<_>>()?,
            None => Vec::new(),
        };
        let params: Vec<(&str, f64)> = params.iter().map(|(k, v)| (k.as_str(), *v)).collect();
        guard(|| singid::catalog::by_name(name, &params)).map(Self::from)
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    /// The robot's name.
    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    /// Joint names, base to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joints().iter().map(|j| j.name.clone()).collect()
    }

    /// Joint types, `"revolute"` or `"prismatic"`.
    #[getter]
    fn joint_types(&self) -> Vec<&'static str> {
        self.inner.joints().iter().map(|j| j.kind.as_str()).collect()
    }

    /// Joint limits, shape `(n, 2)`, `±inf` for an unlimited joint.
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let joints = self.inner.joints();
        Array2::from_shape_fn((joints.len(), 2), |(i, c)| match (joints[i].limits, c) {
            (Some(l), 0) => l.lower,
            (Some(l), _) => l.upper,
            (None, 0) => f64::NEG_INFINITY,
            (None, _) => f64::INFINITY,
        })
        .into_pyarray(py)
    }

    /// Base transform, 4×4.
    #[getter]
    fn base<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        homogeneous(self.inner.base()).into_pyarray(py)
    }

    /// Tool transform in the end link, 4×4.
    #[getter]
    fn tool<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        homogeneous(self.inner.tool()).into_pyarray(py)
    }

    /// Fixed transform from the last joint frame to the end link, 4×4.
    #[getter]
    fn flange<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        homogeneous(self.inner.flange()).into_pyarray(py)
    }

    /// The same robot with another base transform.
    fn with_base(&self, transform: &Bound<'_, PyAny>) -> PyResult<Self> {
        let base = extract_transform(transform, "base transform")?;
        guard(|| self.inner.clone().with_base(base)).map(Self::from)
    }

    /// The same robot with another tool transform.
    fn with_tool(&self, transform: &Bound<'_, PyAny>) -> PyResult<Self> {
        let tool = extract_transform(transform, "tool transform")?;
        guard(|| self.inner.clone().with_tool(tool)).map(Self::from)
    }

    /// Tool pose in the base frame, 4×4 (`(N, 4, 4)` for a batch).
    fn fk<'py>(&self, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.evaluate(q, &[4, 4], |robot, qi, mut slot| {
            write_homogeneous(&robot.fk(qi)?, &mut slot);
            Ok(())
        })
    }

    /// Pose of every joint frame after its motion, `(n, 4, 4)` (`(N, n, 4, 4)` for a batch).
    fn joint_frames<'py>(&self, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.inner.dof();
        self.evaluate(q, &[n, 4, 4], |robot, qi, mut slot| {
            let state = robot.chain_state(qi)?;
            for (k, frame) in state.joint_frames.iter().enumerate() {
                write_homogeneous(frame, &mut slot.index_axis_mut(Axis(0), k));
            }
            Ok(())
        })
    }

    /// Geometric Jacobian, 6×n (`(N, 6, n)` for a batch).
    #[pyo3(signature = (q, frame="base"))]
    fn jacobian<'py>(&self, q: &Bound<'py, PyAny>, frame: &str) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let frame = parse_frame(frame)?;
        let n = self.inner.dof();
        self.evaluate(q, &[6, n], |robot, qi, mut slot| {
            write_matrix(&robot.jacobian(qi, frame)?, &mut slot);
            Ok(())
        })
    }

    /// Kinematic Hessian `H[k] = ∂J/∂q_k`, `(n, 6, n)` (`(N, n, 6, n)` for a batch).
    #[pyo3(signature = (q, frame="base"))]
    fn hessian<'py>(&self, q: &Bound<'py, PyAny>, frame: &str) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let frame = parse_frame(frame)?;
        let n = self.inner.dof();
        self.evaluate(q, &[n, 6, n], |robot, qi, mut slot| {
            for (k, hk) in robot.hessian(qi, frame)?.iter().enumerate() {
                write_matrix(hk, &mut slot.index_axis_mut(Axis(0), k));
            }
            Ok(())
        })
    }

    /// The identification algorithm at one configuration (THEORY.md §2–§7).
    #[pyo3(signature = (q, task=None, threshold=None, partition=None, rank_rtol=None))]
    fn analyze(
        &self,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        task: Option<&Bound<'_, PyAny>>,
        threshold: Option<f64>,
        partition: Option<&Bound<'_, PyAny>>,
        rank_rtol: Option<f64>,
    ) -> PyResult<PyAnalysis> {
        let options = analysis::options(&self.inner, task, threshold, rank_rtol, partition)?;
        let q = extract_vector(q, "q", Some(self.inner.dof()))?;
        let robot = &self.inner;
        let result = py.detach(|| guard(|| robot.analyze(&q, &options)))?;
        Ok(PyAnalysis::new(result, robot))
    }

    /// Joint rate and acceleration that start the tool along `direction` from a singular `q`.
    #[pyo3(signature = (q, direction, magnitude=1.0, task=None, threshold=None, partition=None, rank_rtol=None))]
    #[allow(clippy::too_many_arguments)]
    fn escape(
        &self,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        direction: &Bound<'_, PyAny>,
        magnitude: f64,
        task: Option<&Bound<'_, PyAny>>,
        threshold: Option<f64>,
        partition: Option<&Bound<'_, PyAny>>,
        rank_rtol: Option<f64>,
    ) -> PyResult<PyEscape> {
        let options = analysis::options(&self.inner, task, threshold, rank_rtol, partition)?;
        let q = extract_vector(q, "q", Some(self.inner.dof()))?;
        let direction = extract_vector(direction, "direction", None)?;
        let robot = &self.inner;
        let result = py.detach(|| guard(|| robot.escape(&q, &direction, magnitude, &options)))?;
        Ok(result.into())
    }

    /// Real roots of `A q̇_s² + B q̇_s + (C − d̈*) = 0` for regular task rates `ydot`.
    #[pyo3(signature = (q, ydot, dddot, task=None, threshold=None, partition=None, rank_rtol=None))]
    #[allow(clippy::too_many_arguments)]
    fn feasible_acceleration(
        &self,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        ydot: &Bound<'_, PyAny>,
        dddot: f64,
        task: Option<&Bound<'_, PyAny>>,
        threshold: Option<f64>,
        partition: Option<&Bound<'_, PyAny>>,
        rank_rtol: Option<f64>,
    ) -> PyResult<PyAccelerationRoots> {
        let options = analysis::options(&self.inner, task, threshold, rank_rtol, partition)?;
        let q = extract_vector(q, "q", Some(self.inner.dof()))?;
        let ydot = extract_vector(ydot, "ydot", None)?;
        let robot = &self.inner;
        let result = py.detach(|| guard(|| robot.feasible_acceleration(&q, &ydot, dddot, &options)))?;
        Ok(PyAccelerationRoots::new(result, robot.dof()))
    }

    /// Classifies every row of `Q` (N, n) in parallel with the GIL released.
    #[pyo3(signature = (q, threshold=None, threads=None, task=None, rank_rtol=None))]
    fn classify<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        threshold: Option<f64>,
        threads: Option<usize>,
        task: Option<&Bound<'py, PyAny>>,
        rank_rtol: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let options = analysis::options(&self.inner, task, threshold, rank_rtol, None)?;
        analysis::classify(&self.inner, q, &options, threads)
    }

    /// Pickle support: the robot's description as plain values (see `pickle.rs`).
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (crate::pickle::RobotState,))> {
        crate::pickle::reduce(py, &self.inner)
    }

    /// Singular sets of the robot: seeded sampling, Newton projection, families (see the stub).
    #[pyo3(signature = (
        samples=200, seed=0, max_newton_steps=50, task=None, threshold=None, rank_rtol=None,
        progress=None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn find_singularities(
        &self,
        py: Python<'_>,
        samples: usize,
        seed: u64,
        max_newton_steps: usize,
        task: Option<&Bound<'_, PyAny>>,
        threshold: Option<f64>,
        rank_rtol: Option<f64>,
        progress: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Vec<PyFamily>> {
        let analysis = analysis::options(&self.inner, task, threshold, rank_rtol, None)?;
        let defaults = singid::SearchOptions::default();
        let options = singid::SearchOptions {
            samples,
            seed,
            max_newton_steps,
            tolerance: defaults.tolerance.min(analysis.tolerances.rank_rtol),
            analysis,
        };
        search::find(py, &self.inner, &options, progress)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let types: String = self
            .inner
            .joints()
            .iter()
            .map(|j| match j.kind {
                JointKind::Revolute => 'R',
                JointKind::Prismatic => 'P',
            })
            .collect();
        let name = PyString::new(py, self.inner.name()).repr()?;
        Ok(format!(
            "Robot(name={name}, dof={}, joint_types='{types}')",
            self.inner.dof()
        ))
    }
}

/// Names of the built-in catalog robots.
#[pyfunction]
pub fn catalog_names() -> Vec<&'static str> {
    singid::catalog::NAMES.to_vec()
}
