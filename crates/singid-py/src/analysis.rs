//! `singid.Analysis`, `singid.Escape`, `singid.AccelerationRoots` and the argument parsing shared
//! by `Robot.analyze`, `Robot.escape`, `Robot.feasible_acceleration` and `Robot.classify`.

use nalgebra::{DMatrix, DVector};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use singid::{AnalysisOptions, Classification, PartitionChoice, Task, Tolerances};

use crate::errors::{guard, to_py_err};

fn invalid(name: &str, reason: String) -> PyErr {
    to_py_err(singid::Error::InvalidParameter {
        name: name.to_owned(),
        reason,
    })
}

/// `task`: `None`, `"full"`, `"position"`, `"orientation"`, or a sequence of row indices.
pub(crate) fn extract_task(task: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Task>> {
    let Some(task) = task else { return Ok(None) };
    if task.is_none() {
        return Ok(None);
    }
    let parsed = if let Ok(text) = task.cast::<PyString>() {
        let text = text.to_cow()?;
        guard(|| Task::parse(&text))?
    } else {
        let rows: Vec<i64> = task.extract().map_err(|_| {
            invalid(
                "task",
                "expected 'full', 'position', 'orientation' or a sequence of row indices".into(),
            )
        })?;
        let rows = rows
            .iter()
            .map(|&r| usize::try_from(r).map_err(|_| invalid("task", format!("row {r} is negative"))))
            .collect::<PyResult<Vec<_>>>()?;
        Task::Rows(rows)
    };
    guard(|| parsed.rows())?;
    Ok(Some(parsed))
}

/// `partition`: `None` (column pivoting) or the secondary joints `q_s`, by index or name.
fn extract_partition(
    robot: &singid::Robot,
    partition: Option<&Bound<'_, PyAny>>,
) -> PyResult<PartitionChoice> {
    let Some(partition) = partition else {
        return Ok(PartitionChoice::Auto);
    };
    if partition.is_none() {
        return Ok(PartitionChoice::Auto);
    }
    let items: Vec<Bound<'_, PyAny>> = if partition.cast::<PyString>().is_ok() {
        vec![partition.clone()]
    } else {
        partition
            .try_iter()
            .map_err(|_| invalid("partition", "expected joint indices or names".into()))?
            .collect::<PyResult<Vec<_>>>()?
    };
    let mut joints = Vec::with_capacity(items.len());
    for item in items {
        if let Ok(name) = item.cast::<PyString>() {
            let name = name.to_cow()?;
            joints.push(guard(|| robot.joint_index(&name))?);
        } else if let Ok(index) = item.extract::<i64>() {
            let index = usize::try_from(index)
                .ok()
                .filter(|&i| i < robot.dof())
                .ok_or_else(|| {
                    invalid(
                        "partition",
                        format!("joint index {index} is outside 0..{}", robot.dof()),
                    )
                })?;
            joints.push(index);
        } else {
            return Err(invalid(
                "partition",
                "entries must be joint indices or names".into(),
            ));
        }
    }
    Ok(PartitionChoice::Secondary(joints))
}

/// The analysis options from the Python keyword arguments.
pub(crate) fn options(
    robot: &singid::Robot,
    task: Option<&Bound<'_, PyAny>>,
    threshold: Option<f64>,
    rank_rtol: Option<f64>,
    partition: Option<&Bound<'_, PyAny>>,
) -> PyResult<AnalysisOptions> {
    let defaults = Tolerances::default();
    let tolerances = Tolerances {
        rank_rtol: rank_rtol.unwrap_or(defaults.rank_rtol),
        near_singular_rtol: threshold.unwrap_or(defaults.near_singular_rtol),
        ..defaults
    };
    guard(|| tolerances.validate())?;
    Ok(AnalysisOptions {
        task: extract_task(task)?,
        tolerances,
        partition: extract_partition(robot, partition)?,
    })
}

fn matrix<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn(m.shape(), |(i, j)| m[(i, j)]).into_pyarray(py)
}

pub(crate) fn vector<'py>(py: Python<'py>, v: &DVector<f64>) -> Bound<'py, PyArray1<f64>> {
    Array1::from_iter(v.iter().copied()).into_pyarray(py)
}

fn stack<'py>(py: Python<'py>, ms: &[DMatrix<f64>]) -> Bound<'py, PyArray3<f64>> {
    let (r, c) = ms.first().map_or((0, 0), DMatrix::shape);
    Array3::from_shape_fn((ms.len(), r, c), |(k, i, j)| ms[k][(i, j)]).into_pyarray(py)
}

/// The analysis of one configuration (:meth:`Robot.analyze`).
///
/// Directions are task-space vectors over the task rows, in the base frame; matrices follow
/// THEORY.md's symbols. Attributes that exist only at a singularity are ``None`` elsewhere.
#[pyclass(frozen, module = "singid", name = "Analysis")]
pub struct PyAnalysis {
    inner: singid::Analysis,
    joint_names: Vec<String>,
    limit_violations: Vec<PyLimitViolation>,
}

impl PyAnalysis {
    pub(crate) fn new(inner: singid::Analysis, robot: &singid::Robot) -> Self {
        // `inner.q` passed the analysis' own checks (length n, finite), so this cannot fail.
        let limit_violations = robot
            .limit_violations(inner.q.as_slice())
            .unwrap_or_default()
            .into_iter()
            .map(|v| PyLimitViolation::new(v, robot))
            .collect();
        Self {
            inner,
            joint_names: robot.joints().iter().map(|j| j.name.clone()).collect(),
            limit_violations,
        }
    }

    fn terms(&self) -> Option<&singid::SingularTerms> {
        self.inner.singular.as_ref()
    }

    /// `A` (or `A_unit`) as a float when it is a scalar (corank 1, n = m), as an array
    /// `(n − r, n − r)` for corank 1, and `(corank, n − r, n − r)` beyond.
    fn scalar_or_array(py: Python<'_>, ms: &[DMatrix<f64>]) -> PyResult<Option<Py<PyAny>>> {
        Ok(match ms {
            [] => None,
            [one] if one.len() == 1 => Some(one[(0, 0)].into_pyobject(py)?.into_any().unbind()),
            [one] => Some(matrix(py, one).into_any().unbind()),
            many => Some(stack(py, many).into_any().unbind()),
        })
    }
}

#[pymethods]
impl PyAnalysis {
    /// ``"regular"``, ``"near_singular"``, ``"fold"``, ``"two_sided"``, ``"degenerate"``,
    /// ``"higher_corank"`` or ``"self_motion"``.
    #[getter]
    fn classification(&self) -> &'static str {
        self.inner.classification.name()
    }

    /// Index of :attr:`classification` in :data:`CLASS_NAMES`.
    #[getter]
    fn class_code(&self) -> u8 {
        self.inner.classification.code()
    }

    /// Whether the rank is below the task's row count.
    #[getter]
    fn is_singular(&self) -> bool {
        self.inner.classification.is_singular()
    }

    /// The configuration.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.q)
    }

    /// Rows of ``[v; w]`` in the task.
    #[getter]
    fn task_rows(&self) -> Vec<usize> {
        self.inner.task_rows.clone()
    }

    /// Task Jacobian (m, n), base frame, tool point.
    #[getter]
    fn jacobian<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix(py, &self.inner.jacobian)
    }

    /// ``sigma_1 >= ... >= sigma_m``.
    #[getter]
    fn singular_values<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.svd.sigma)
    }

    /// Smallest singular value.
    #[getter]
    fn sigma_min(&self) -> f64 {
        self.inner.sigma_min()
    }

    /// Yoshikawa's manipulability ``sqrt(det(J J^T))`` of the task Jacobian: the product of
    /// its singular values (0 at a singularity, up to rounding).
    #[getter]
    fn manipulability(&self) -> f64 {
        self.inner.manipulability()
    }

    /// ``sigma_1 / sigma_min`` of the task Jacobian; ``inf`` where ``sigma_min`` is 0.
    #[getter]
    fn condition_number(&self) -> f64 {
        self.inner.condition_number()
    }

    /// The joints of :attr:`q` outside the robot's limits, in joint order (empty when every
    /// joint is within; a value on a bound is within).
    #[getter]
    fn limit_violations(&self) -> Vec<PyLimitViolation> {
        self.limit_violations.clone()
    }

    /// Whether every joint of :attr:`q` is within the robot's limits (joints without limits
    /// always are).
    #[getter]
    fn within_limits(&self) -> bool {
        self.limit_violations.is_empty()
    }

    /// Left singular vectors (m, m).
    #[getter]
    #[allow(non_snake_case)]
    fn U<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix(py, &self.inner.svd.u)
    }

    /// Right singular vectors (n, n).
    #[getter]
    #[allow(non_snake_case)]
    fn V<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix(py, &self.inner.svd.v)
    }

    /// Rank under :attr:`rank_tolerance`.
    #[getter]
    fn rank(&self) -> usize {
        self.inner.rank
    }

    /// ``m - rank``.
    #[getter]
    fn corank(&self) -> usize {
        self.inner.corank
    }

    /// Absolute rank tolerance ``rank_rtol * sigma_1``.
    #[getter]
    fn rank_tolerance(&self) -> f64 {
        self.inner.rank_tolerance
    }

    /// Absolute near-singular threshold ``threshold * sigma_1``.
    #[getter]
    fn near_singular_threshold(&self) -> f64 {
        self.inner.near_singular_threshold
    }

    /// Lost directions ``u`` (m, corank), canonical signs; the one being lost when near
    /// singular.
    #[getter]
    fn singular_directions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix(py, &self.inner.singular_directions)
    }

    /// The first singular direction ``u`` (m,).
    #[getter]
    fn direction<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.singular_directions.column(0).into_owned())
    }

    /// Null-space basis of J: the last ``n - rank`` columns of V.
    #[getter]
    fn null_space<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix(py, &self.inner.null_space)
    }

    /// ``sign(A) u`` for a fold: the only side the tool can leave toward.
    #[getter]
    fn feasible_direction<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        match &self.inner.classification {
            Classification::Fold { feasible_direction } => Some(vector(py, feasible_direction)),
            _ => None,
        }
    }

    /// Regular rows of ``U^T J`` (r, n).
    #[getter]
    #[allow(non_snake_case)]
    fn K<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.terms().map(|t| matrix(py, &t.k))
    }

    /// Lost rows ``u^T J`` (corank, n).
    #[getter]
    #[allow(non_snake_case)]
    fn L<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.terms().map(|t| matrix(py, &t.l))
    }

    /// Primary columns of K (r, r).
    #[getter]
    #[allow(non_snake_case)]
    fn K_p<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.terms().map(|t| matrix(py, &t.partition.k_p))
    }

    /// Secondary columns of K (r, n - r).
    #[getter]
    #[allow(non_snake_case)]
    fn K_s<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.terms().map(|t| matrix(py, &t.partition.k_s))
    }

    /// ``P [K_p^-1; 0]`` (n, r).
    #[getter]
    #[allow(non_snake_case)]
    fn M<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.terms().map(|t| matrix(py, &t.partition.m))
    }

    /// ``P [-K_p^-1 K_s; I]`` (n, n - r).
    #[getter]
    #[allow(non_snake_case)]
    fn N<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.terms().map(|t| matrix(py, &t.partition.n))
    }

    /// Indices of ``q_p``.
    #[getter]
    fn primary_joints(&self) -> Option<Vec<usize>> {
        self.terms().map(|t| t.partition.primary.clone())
    }

    /// Indices of ``q_s``.
    #[getter]
    fn secondary_joints(&self) -> Option<Vec<usize>> {
        self.terms().map(|t| t.partition.secondary.clone())
    }

    /// Names of the secondary joints ``q_s``.
    #[getter]
    fn partition(&self) -> Option<Vec<String>> {
        self.terms().map(|t| {
            t.partition
                .secondary
                .iter()
                .map(|&j| self.joint_names[j].clone())
                .collect()
        })
    }

    /// ``Theta[k, j] = u^T dJ_j/dq_k`` per singular direction (corank, n, n).
    #[getter]
    #[allow(non_snake_case)]
    fn Theta<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray3<f64>>> {
        self.terms().map(|t| stack(py, &t.theta))
    }

    /// ``A = N^T Theta N`` for the chosen partition: a float when corank 1 and n = m, else
    /// (n - r, n - r), or (corank, n - r, n - r) for corank >= 2.
    #[getter]
    #[allow(non_snake_case)]
    fn A(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        match self.terms() {
            Some(t) => Self::scalar_or_array(py, &t.a),
            None => Ok(None),
        }
    }

    /// ``A`` for an orthonormal null basis (``A / |N|^2`` when n = m); shapes as :attr:`A`.
    #[getter]
    #[allow(non_snake_case)]
    fn A_unit(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        match self.terms() {
            Some(t) => Self::scalar_or_array(py, &t.a_unit),
            None => Ok(None),
        }
    }

    /// Eigenvalues of each ``A_unit``, ascending (corank, n - r).
    #[getter]
    #[allow(non_snake_case)]
    fn A_eigenvalues<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.terms().map(|t| {
            let k = t.a_eigenvalues.first().map_or(0, DVector::len);
            Array2::from_shape_fn((t.a_eigenvalues.len(), k), |(d, i)| t.a_eigenvalues[d][i]).into_pyarray(py)
        })
    }

    /// Absolute tolerance under which ``A``, ``c`` and ``T0`` count as zero (``kappa``:
    /// under ``zero_tolerance * (1 + 3 |w0|)``).
    #[getter]
    fn zero_tolerance(&self) -> Option<f64> {
        self.terms().map(|t| t.zero_tolerance)
    }

    /// Where ``A`` vanishes, the fibre ``q0 + sN + s^2 w0 / 2`` of the regular rows
    /// (THEORY.md §6): ``"direction"`` (unit null direction, (n,)), ``"c"`` (``Theta_sym N``,
    /// (n,)), ``"T0"`` (float), ``"w0"`` (the curvature that holds the regular rows, (n,)) and
    /// ``"kappa"`` (``T0 + 3 c.w0``, the cubic coefficient of ``d``: ``d ~ kappa s^3 / 6``) and
    /// ``"kappa_tolerance"`` (under which ``kappa`` counts as zero).
    #[getter]
    fn third_order<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(third) = self.terms().and_then(|t| t.third_order.as_ref()) else {
            return Ok(None);
        };
        let out = PyDict::new(py);
        out.set_item("direction", vector(py, &third.direction))?;
        out.set_item("c", vector(py, &third.c))?;
        out.set_item("T0", third.t0)?;
        out.set_item("w0", vector(py, &third.w0))?;
        out.set_item("kappa", third.kappa)?;
        if let Some(t) = self.terms() {
            out.set_item("kappa_tolerance", third.kappa_tolerance(t.zero_tolerance))?;
        }
        Ok(Some(out))
    }

    /// ``"indefinite_A"`` (redundant arms) or ``"cusp"`` (``A = 0``, ``kappa != 0``) for a
    /// two-sided singularity.
    #[getter]
    fn two_sided_cause(&self) -> Option<&'static str> {
        match &self.inner.classification {
            Classification::TwoSided { cause } => Some(match cause {
                singid::TwoSidedCause::IndefiniteA => "indefinite_A",
                singid::TwoSidedCause::Cusp { .. } => "cusp",
            }),
            _ => None,
        }
    }

    /// Which terms vanish, for a degenerate singularity.
    #[getter]
    fn degenerate_terms(&self) -> Option<String> {
        match &self.inner.classification {
            Classification::Degenerate { vanishing } => Some(vanishing.clone()),
            _ => None,
        }
    }

    /// For a self-motion, the unit null direction (n,) the curve of singular configurations
    /// with one tool pose starts along.
    #[getter]
    fn self_motion_tangent<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        match &self.inner.classification {
            Classification::SelfMotion { tangent } => Some(vector(py, tangent)),
            _ => None,
        }
    }

    /// Corank >= 2: the cone of lost directions reachable at second order (THEORY.md §7).
    #[getter]
    fn cone(&self) -> Option<PyCone> {
        match &self.inner.classification {
            Classification::HigherCorank { cone } => Some(PyCone { inner: cone.clone() }),
            _ => None,
        }
    }

    /// ``(B, C)`` per singular direction for regular task rates ``ydot`` (length r).
    fn coefficients<'py>(
        &self,
        py: Python<'py>,
        ydot: &Bound<'py, PyAny>,
    ) -> PyResult<Vec<(Bound<'py, PyArray1<f64>>, f64)>> {
        let ydot = crate::arrays::extract_vector(ydot, "ydot", None)?;
        let pairs = guard(|| self.inner.coefficients(&ydot))?;
        Ok(pairs.iter().map(|(b, c)| (vector(py, b), *c)).collect())
    }

    fn __repr__(&self) -> String {
        format!(
            "Analysis(classification='{}', rank={}, corank={}, sigma_min={:.3e})",
            self.inner.classification.name(),
            self.inner.rank,
            self.inner.corank,
            self.inner.sigma_min()
        )
    }
}

/// A joint value outside the joint's limits (:attr:`Analysis.limit_violations`).
#[pyclass(frozen, module = "singid", name = "LimitViolation")]
#[derive(Clone)]
pub struct PyLimitViolation {
    joint: usize,
    name: String,
    value: f64,
    lower: f64,
    upper: f64,
}

impl PyLimitViolation {
    fn new(violation: singid::LimitViolation, robot: &singid::Robot) -> Self {
        Self {
            joint: violation.joint,
            name: robot.joints()[violation.joint].name.clone(),
            value: violation.value,
            lower: violation.limits.lower,
            upper: violation.limits.upper,
        }
    }
}

#[pymethods]
impl PyLimitViolation {
    /// Index of the joint (0-based).
    #[getter]
    fn joint(&self) -> usize {
        self.joint
    }

    /// Name of the joint.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// Its value in the configuration (radians, metres).
    #[getter]
    fn value(&self) -> f64 {
        self.value
    }

    /// Lower limit.
    #[getter]
    fn lower(&self) -> f64 {
        self.lower
    }

    /// Upper limit.
    #[getter]
    fn upper(&self) -> f64 {
        self.upper
    }

    fn __repr__(&self) -> String {
        format!(
            "LimitViolation(joint={}, name={:?}, value={}, lower={}, upper={})",
            self.joint, self.name, self.value, self.lower, self.upper
        )
    }
}

/// Joint motion out of a singularity (:meth:`Robot.escape`).
#[pyclass(frozen, module = "singid", name = "Escape")]
pub struct PyEscape {
    inner: singid::Escape,
}

impl From<singid::Escape> for PyEscape {
    fn from(inner: singid::Escape) -> Self {
        Self { inner }
    }
}

#[pymethods]
impl PyEscape {
    /// ``"feasible"``, ``"infeasible"``, ``"undecided"`` or ``"after_reconfiguration"``
    /// (a self-motion: not reachable locally with the regular rows held, but from the end of
    /// :attr:`reconfiguration`, reached with the tool at rest).
    #[getter]
    fn feasibility(&self) -> &'static str {
        match self.inner.feasibility {
            singid::Feasibility::Feasible => "feasible",
            singid::Feasibility::Infeasible => "infeasible",
            singid::Feasibility::Undecided => "undecided",
            singid::Feasibility::AfterReconfiguration => "after_reconfiguration",
        }
    }

    /// Whether the direction can be taken from ``q`` itself (``feasibility == "feasible"``).
    #[getter]
    fn feasible(&self) -> bool {
        self.inner.feasibility == singid::Feasibility::Feasible
    }

    /// 1 (ordinary motion, also after a reconfiguration), 2 (second order) or 3 (the cusp's
    /// cubic of THEORY.md §6); 0 when undecided.
    #[getter]
    fn order(&self) -> u8 {
        self.inner.order
    }

    /// Joint rate (n,).
    #[getter]
    fn qdot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.qdot)
    }

    /// Joint acceleration (n,); after a reconfiguration, at its end ``reconfiguration["q"]``.
    #[getter]
    fn qddot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.qddot)
    }

    /// Joint jerk (n,) of the order-3 cusp path (holds the regular rows at third order);
    /// zero otherwise.
    #[getter]
    fn qdddot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.qdddot)
    }

    /// Predicted acceleration (orders 1 and 2) or jerk (order 3) of the tool along
    /// :attr:`direction`, the requested direction: ``magnitude`` where the motion realises the
    /// request (orders 1 and 2; after a reconfiguration, from rest at its end),
    /// ``magnitude * (u @ direction)**2`` at order 3 (the cubic moves the tool along ``u``
    /// only); 0 when infeasible or undecided. A feasible escape never reads negative.
    #[getter]
    fn predicted(&self) -> f64 {
        self.inner.predicted
    }

    /// The requested direction, normalised (m,): what :attr:`predicted` refers to.
    #[getter]
    fn direction<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.direction)
    }

    /// What was decided, in words.
    #[getter]
    fn reason(&self) -> String {
        self.inner.reason.clone()
    }

    /// For ``"after_reconfiguration"``: the walk along the self-motion with the tool at rest,
    /// ``{"q"`` (end configuration, (n,)), ``"joint_travel"`` (``q - q0``, (n,)),
    /// ``"arc_length"`` (joint-space length), ``"pose_drift"`` (largest change of the task
    /// map on the way, rounding only), ``"qdot_after"`` (joint rate at the end that moves the
    /// tool along the unit direction at unit speed, every row exact, (n,)),
    /// ``"residual_alignment"`` (``|u.v|`` at the end), ``"tangent"`` (the unit joint direction it
    /// starts along)``}``; ``None`` otherwise.
    #[getter]
    fn reconfiguration<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(r) = &self.inner.reconfiguration else {
            return Ok(None);
        };
        let out = PyDict::new(py);
        out.set_item("q", vector(py, &r.q))?;
        out.set_item("joint_travel", vector(py, &r.joint_travel))?;
        out.set_item("arc_length", r.arc_length)?;
        out.set_item("pose_drift", r.pose_drift)?;
        out.set_item("qdot_after", vector(py, &r.qdot_after))?;
        out.set_item("residual_alignment", r.residual_alignment)?;
        out.set_item("tangent", vector(py, &r.tangent))?;
        Ok(Some(out))
    }

    fn __repr__(&self) -> String {
        format!(
            "Escape(feasibility='{}', order={}, predicted={:.6e})",
            self.feasibility(),
            self.inner.order,
            self.inner.predicted
        )
    }
}

/// Real roots of the quadratic of THEORY.md §4 (:meth:`Robot.feasible_acceleration`).
#[pyclass(frozen, module = "singid", name = "AccelerationRoots")]
pub struct PyAccelerationRoots {
    inner: singid::AccelerationRoots,
    dof: usize,
}

impl PyAccelerationRoots {
    pub(crate) fn new(inner: singid::AccelerationRoots, dof: usize) -> Self {
        Self { inner, dof }
    }
}

#[pymethods]
impl PyAccelerationRoots {
    /// Real roots ``qs_dot`` (0, 1 or 2), ascending.
    #[getter]
    fn roots<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Array1::from(self.inner.roots.clone()).into_pyarray(py)
    }

    /// ``qdot = M Y_dot + N qs_dot`` per root (k, n).
    #[getter]
    fn joint_rates<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let rates = &self.inner.joint_rates;
        Array2::from_shape_fn((rates.len(), self.dof), |(k, j)| rates[k][j]).into_pyarray(py)
    }

    /// ``(A, B, C)``.
    #[getter]
    fn coefficients(&self) -> (f64, f64, f64) {
        self.inner.coefficients
    }

    /// Whether a real root exists.
    #[getter]
    fn feasible(&self) -> bool {
        !self.inner.roots.is_empty()
    }

    fn __repr__(&self) -> String {
        format!("AccelerationRoots(roots={:?})", self.inner.roots)
    }
}

/// `Robot.classify`: the batch loop over the rows of `q` ((N, n), any layout), with the GIL
/// released; returns a dict of arrays (with `"within_limits"` when `check_limits`).
pub(crate) fn classify<'py>(
    robot: &singid::Robot,
    q: &Bound<'py, PyAny>,
    options: &AnalysisOptions,
    threads: Option<usize>,
    check_limits: bool,
) -> PyResult<Bound<'py, PyDict>> {
    use numpy::{PyArrayLikeDyn, PyUntypedArrayMethods};
    let py = q.py();
    let n = robot.dof();
    let array: PyArrayLikeDyn<'py, f64, numpy::AllowTypeChange> = q.extract()?;
    let shape = array.shape().to_vec();
    let count = match shape.as_slice() {
        [count, cols] if *cols == n => *count,
        _ => {
            return Err(crate::arrays::shape_error("Q", format!("(N, {n})"), &shape));
        }
    };
    let m = guard(|| options.task.as_ref().unwrap_or(robot.task()).rows())?.len();
    let view = array.as_array();
    // Row-major values: borrowed when the input is C-contiguous, copied otherwise.
    let owned: Vec<f64>;
    let values: &[f64] = if let Some(slice) = view.as_slice() {
        slice
    } else {
        owned = view.iter().copied().collect();
        &owned
    };
    let mut class = vec![0u8; count];
    let mut sigma_min = vec![0.0; count];
    let mut corank = vec![0u8; count];
    let mut feasible_direction = vec![0.0; count * m];
    let mut a_unit = vec![0.0; count];
    let mut manipulability = vec![0.0; count];
    let mut condition_number = vec![0.0; count];
    let mut within_limits = vec![false; if check_limits { count } else { 0 }];
    py.detach(|| {
        guard(|| {
            let out = singid::BatchOutput {
                class: &mut class,
                sigma_min: &mut sigma_min,
                corank: &mut corank,
                feasible_direction: &mut feasible_direction,
                a_unit: &mut a_unit,
                manipulability: &mut manipulability,
                condition_number: &mut condition_number,
            };
            singid::batch::classify_parallel(robot, values, options, out, threads)?;
            if check_limits {
                robot.within_limits(values, &mut within_limits)?;
            }
            Ok(())
        })
    })?;
    let out = PyDict::new(py);
    out.set_item("class", Array1::from(class).into_pyarray(py))?;
    out.set_item("sigma_min", Array1::from(sigma_min).into_pyarray(py))?;
    out.set_item("corank", Array1::from(corank).into_pyarray(py))?;
    let dirs = Array2::from_shape_vec((count, m), feasible_direction)
        .map_err(|e| invalid("Q", format!("internal shape error: {e}")))?;
    out.set_item("feasible_direction", dirs.into_pyarray(py))?;
    out.set_item("a_unit", Array1::from(a_unit).into_pyarray(py))?;
    out.set_item("manipulability", Array1::from(manipulability).into_pyarray(py))?;
    out.set_item(
        "condition_number",
        Array1::from(condition_number).into_pyarray(py),
    )?;
    if check_limits {
        out.set_item("within_limits", Array1::from(within_limits).into_pyarray(py))?;
    }
    Ok(out)
}

/// The cone of lost directions reachable at second order at a corank >= 2 singularity,
/// the regular rows held (THEORY.md §7; :attr:`Analysis.cone`).
///
/// The tool starts along ``U_l Q(x)``, ``Q(x) = (x^T A_1 x, ..., x^T A_k x)`` for unit null
/// coordinates ``x``. The basis ``U_l`` of the lost subspace is arbitrary (any rotation of it
/// is an equally valid SVD); the cone does not depend on it.
#[pyclass(frozen, module = "singid", name = "ReachableCone")]
pub struct PyCone {
    inner: singid::ReachableCone,
}

#[pymethods]
impl PyCone {
    /// The lost directions ``U_l`` (m, k), canonical signs: the basis of :attr:`forms`.
    #[getter]
    fn lost_directions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix(py, &self.inner.lost_directions)
    }

    /// Orthonormal null basis (n, p) that the null coordinates ``x`` refer to.
    #[getter]
    fn null_basis<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix(py, &self.inner.null_basis)
    }

    /// ``A_i = Q^T Theta_sym(u_i) Q`` per lost direction (k, p, p).
    #[getter]
    fn forms<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        stack(py, &self.inner.forms)
    }

    /// The half-space that best contains the cone.
    ///
    /// Returns
    /// -------
    /// margin : float
    ///     ``max over unit v of lambda_min(sum_i v_i A_i)`` (units of ``A``): positive when
    ///     the cone lies strictly inside the half-space ``axis . y > 0``.
    /// axis : ndarray, shape (m,)
    ///     The task-space direction ``U_l v`` of the best ``v``.
    fn half_space<'py>(&self, py: Python<'py>) -> (f64, Bound<'py, PyArray1<f64>>) {
        let h = py.detach(|| self.inner.half_space());
        (h.margin, vector(py, &h.axis))
    }

    /// Whether every form vanishes (the cone is ``{0}`` at second order, nothing decided).
    #[getter]
    fn is_degenerate(&self) -> bool {
        self.inner.is_degenerate()
    }

    /// Whether the tool can start along a task direction with the regular rows held.
    ///
    /// Parameters
    /// ----------
    /// direction : array_like, shape (m,)
    ///     Task-space direction; only its component in the lost subspace counts.
    ///
    /// Returns
    /// -------
    /// tuple
    ///     ``("inside", null_rate)`` with the unit joint rate (n,) that starts the tool along
    ///     it, ``("outside", None)``, or ``("undecided", None)`` on the cone's boundary (or
    ///     for a degenerate cone, or a direction with no lost component).
    ///
    /// Raises
    /// ------
    /// ShapeError, NonFiniteError
    ///     For a bad ``direction``.
    fn reach<'py>(
        &self,
        py: Python<'py>,
        direction: &Bound<'py, PyAny>,
    ) -> PyResult<(&'static str, Option<Bound<'py, PyArray1<f64>>>)> {
        let m = self.inner.lost_directions.nrows();
        let direction = crate::arrays::extract_vector(direction, "direction", Some(m))?;
        guard(|| singid::error::check_finite("direction", &direction))?;
        let direction = DVector::from_vec(direction);
        Ok(match py.detach(|| self.inner.reach(&direction)) {
            singid::ConeReach::Inside { null_rate, .. } => ("inside", Some(vector(py, &null_rate))),
            singid::ConeReach::Outside { .. } => ("outside", None),
            singid::ConeReach::Undecided => ("undecided", None),
        })
    }

    /// A functional that certifies a task direction outside the cone, where one is found.
    ///
    /// A functional ``lam`` of the lost coordinates with ``sum_i lam_i A_i`` positive
    /// semidefinite holds every image in the half-space ``lam . z >= 0``; a direction with
    /// ``lam . y <= -5e-3 |lam| |y|`` then makes a cosine under the outside cosine of
    /// :meth:`reach` with all of it (:meth:`certifies_outside`). Found by the ellipsoid method on
    /// ``lam . y = -1``, where ``lambda_min(sum_i lam_i A_i)`` is concave.
    ///
    /// Parameters
    /// ----------
    /// direction : array_like, shape (m,)
    ///     Task-space direction; only its component in the lost subspace counts.
    ///
    /// Returns
    /// -------
    /// ndarray, shape (m,), or None
    ///     The functional in task space (its lost coordinates are ``U_l^T`` of it); ``None``
    ///     where none is found: inside the cone, on its boundary, within the convex hull of a
    ///     cone that is not convex, for a degenerate cone or a direction with no lost component.
    ///
    /// Raises
    /// ------
    /// ShapeError, NonFiniteError
    ///     For a bad ``direction``.
    fn separating_functional<'py>(
        &self,
        py: Python<'py>,
        direction: &Bound<'py, PyAny>,
    ) -> PyResult<Option<Bound<'py, PyArray1<f64>>>> {
        let m = self.inner.lost_directions.nrows();
        let direction = crate::arrays::extract_vector(direction, "direction", Some(m))?;
        guard(|| singid::error::check_finite("direction", &direction))?;
        let direction = DVector::from_vec(direction);
        Ok(py
            .detach(|| self.inner.separating_functional(&direction))
            .map(|f| vector(py, &f)))
    }

    /// Whether ``functional`` certifies that ``direction`` lies outside the cone: its lost
    /// coordinates ``lam`` have ``lam . y <= -5e-3 |lam| |y|`` and ``sum_i lam_i A_i`` factors
    /// by Cholesky with a slack of ``1e-12 p |lam|`` times the forms' scale. Then :meth:`reach`
    /// says ``"outside"``; one factorisation of a (p, p) matrix instead of a search.
    ///
    /// Parameters
    /// ----------
    /// functional, direction : array_like, shape (m,)
    ///     Task-space vectors; only their components in the lost subspace count.
    ///
    /// Raises
    /// ------
    /// ShapeError, NonFiniteError
    ///     For a bad ``functional`` or ``direction``.
    fn certifies_outside<'py>(
        &self,
        py: Python<'py>,
        functional: &Bound<'py, PyAny>,
        direction: &Bound<'py, PyAny>,
    ) -> PyResult<bool> {
        let m = self.inner.lost_directions.nrows();
        let functional = crate::arrays::extract_vector(functional, "functional", Some(m))?;
        guard(|| singid::error::check_finite("functional", &functional))?;
        let direction = crate::arrays::extract_vector(direction, "direction", Some(m))?;
        guard(|| singid::error::check_finite("direction", &direction))?;
        let (functional, direction) = (DVector::from_vec(functional), DVector::from_vec(direction));
        Ok(py.detach(|| self.inner.certifies_outside(&functional, &direction)))
    }

    /// Fraction of the lost directions (uniform on the unit sphere of the lost subspace)
    /// inside the cone, from ``samples`` deterministic draws; 0 for a degenerate cone.
    #[pyo3(signature = (samples = 400))]
    fn coverage(&self, py: Python<'_>, samples: usize) -> f64 {
        py.detach(|| self.inner.coverage(samples))
    }

    fn __repr__(&self) -> String {
        format!(
            "ReachableCone(corank={}, null_dimension={})",
            self.inner.corank(),
            self.inner.null_basis.ncols()
        )
    }
}
