//! The `singid.Robot` class: construction, properties, kinematics.

use std::path::PathBuf;

use nalgebra::{Isometry3, Vector3};
use numpy::ndarray::{Array2, ArrayViewMutD, Axis};
use numpy::{IntoPyArray, PyArray2, PyArrayDyn};
use pyo3::exceptions::PyTypeError;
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
/// Poses and Jacobians are expressed in the *base frame* (the world frame of a URDF). The
/// tool frame is ``base · Π(origin_i · motion_i(q_i)) · flange · tool``; its origin is the
/// *tool point* at which Jacobians are taken. Lengths are in metres, angles in radians.
///
/// Robots are immutable: ``with_base`` and ``with_tool`` return new robots. Build one with
/// :meth:`from_dh`, :meth:`from_urdf`, :meth:`from_pinocchio`, :meth:`from_joints` or
/// :meth:`catalog`.
///
/// Every method taking ``q`` accepts one configuration (1-D, length ``n``) or a batch of
/// shape ``(N, n)``; for a batch the result gains a leading axis of length ``N``. Any
/// array-like that converts to ``float64`` is accepted, in any memory layout.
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

/// Rejects `xacro_args` for input that is not a xacro file.
fn no_xacro_args(xacro_args: Option<&Bound<'_, PyAny>>, input: &str) -> PyResult<()> {
    match xacro_args {
        Some(_) => Err(invalid(
            "xacro_args",
            format!("they apply to .xacro files, and the input is {input}"),
        )),
        None => Ok(()),
    }
}

/// The path in `obj` (a `str` or an `os.PathLike`). For a Pinocchio object the `TypeError` says
/// to use `Robot.from_pinocchio`.
fn extract_path(obj: &Bound<'_, PyAny>) -> PyResult<PathBuf> {
    obj.extract().map_err(|err| {
        let class = obj.get_type();
        let module = class.module().map(|m| m.to_string()).unwrap_or_default();
        if module.split('.').next() == Some("pinocchio") {
            let name = class.name().map(|n| n.to_string()).unwrap_or_default();
            PyTypeError::new_err(format!(
                "Robot.from_urdf takes a URDF or xacro path or URDF text, not a pinocchio.{name}; \
                 for a pinocchio.Model use Robot.from_pinocchio(model, frame)"
            ))
        } else {
            err
        }
    })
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
    /// Build a robot from a Denavit–Hartenberg table, base to tip.
    ///
    /// Parameters
    /// ----------
    /// a, alpha, d, theta : array_like, shape (n,)
    ///     The DH columns. For a revolute joint ``theta`` is the offset added to ``q``; for
    ///     a prismatic joint ``d`` is. In the modified convention row ``i`` holds
    ///     ``a_{i-1}`` and ``alpha_{i-1}``.
    /// joint_types : str or list of str, optional
    ///     ``"PRRRRR"``-style string, or a list of ``"revolute"``/``"prismatic"``.
    ///     All revolute by default.
    /// convention : {"standard", "modified"}
    ///     Standard (distal) DH, ``Rz(θ) Tz(d) Tx(a) Rx(α)``, or modified (Craig)
    ///     ``Rx(α) Tx(a) Rz(θ) Tz(d)``.
    /// names : list of str, optional
    ///     Unique joint names; ``joint1``, ``joint2``, ... by default.
    /// limits : array_like, shape (n, 2), optional
    ///     Lower and upper bound per joint; a row ``(-inf, inf)`` means unlimited.
    /// name : str
    ///     The robot's name.
    ///
    /// Returns
    /// -------
    /// Robot
    ///     The end link is the last DH frame; base and tool transforms are the identity.
    ///
    /// Raises
    /// ------
    /// ShapeError
    ///     If the columns, ``joint_types``, ``names`` or ``limits`` do not have ``n`` rows.
    /// NonFiniteError
    ///     If a DH entry is NaN or infinite, or a limit NaN.
    /// InvalidParameterError
    ///     For an empty table, an unknown joint type or convention, duplicate names, or a
    ///     lower limit above the upper one.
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

    /// Load the serial chain from ``base`` to ``tip`` of a URDF or xacro description.
    ///
    /// Parameters
    /// ----------
    /// path_or_text : str or os.PathLike
    ///     URDF text (a string starting with ``<`` after whitespace) or the path of a file.
    ///     A path ending in ``.xacro`` is expanded first by the ``xacro`` package
    ///     (``pip install xacro``). A ``pinocchio.Model`` is not accepted: use
    ///     :meth:`from_pinocchio`.
    /// base : str, optional
    ///     Base link; the root of the URDF tree by default.
    /// tip : str, optional
    ///     Tip link; the tree's only leaf by default.
    /// xacro_args : mapping of str to str, optional
    ///     Values of a xacro file's ``<xacro:arg>`` arguments (xacro's ``name:=value``).
    ///
    /// Returns
    /// -------
    /// Robot
    ///     Revolute, continuous and prismatic joints of the chain become joints; fixed ones
    ///     are folded into the transforms. Base and tool transforms are the identity.
    ///
    /// Raises
    /// ------
    /// MissingFileError
    ///     If the file does not exist (also a ``FileNotFoundError``).
    /// UrdfError
    ///     Or one of its subclasses: ``UrdfParseError`` (malformed text, a file that cannot
    ///     be read, a xacro file that xacro cannot expand), ``UnsupportedJointError``,
    ///     ``MimicJointError``, ``UnknownLinkError`` (its ``candidates`` lists the links),
    ///     ``NotATreeError``, ``NoPathError``, ``AmbiguousTipError`` (its ``candidates``
    ///     lists the leaves).
    /// InvalidParameterError
    ///     If ``xacro_args`` is given for input that is not a xacro file.
    /// ModuleNotFoundError
    ///     For a xacro file when the ``xacro`` package is not installed.
    /// TypeError
    ///     If ``path_or_text`` is neither a str nor a path (the message names
    ///     :meth:`from_pinocchio` for a Pinocchio model).
    #[staticmethod]
    #[pyo3(signature = (path_or_text, base=None, tip=None, xacro_args=None))]
    fn from_urdf(
        py: Python<'_>,
        path_or_text: &Bound<'_, PyAny>,
        base: Option<&str>,
        tip: Option<&str>,
        xacro_args: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let text = match path_or_text.cast::<PyString>() {
            Ok(s) => Some(s.to_cow()?.into_owned()),
            Err(_) => None,
        };
        let path = match text {
            Some(text) if text.trim_start().starts_with('<') => {
                no_xacro_args(xacro_args, "URDF text")?;
                let robot = py.detach(|| guard(|| singid::Robot::from_urdf_str(&text, base, tip)))?;
                return Ok(robot.into());
            }
            Some(path) => PathBuf::from(path),
            None => extract_path(path_or_text)?,
        };
        let robot = if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("xacro")) {
            let text: String = py
                .import("singid._xacro")?
                .getattr("urdf_text")?
                .call1((&path, xacro_args))?
                .extract()?;
            py.detach(|| guard(|| singid::Robot::from_urdf_str(&text, base, tip)))?
        } else {
            no_xacro_args(xacro_args, "a URDF file")?;
            py.detach(|| guard(|| singid::Robot::from_urdf_file(&path, base, tip)))?
        };
        Ok(robot.into())
    }

    /// Build the serial chain from the universe to ``frame`` of a Pinocchio model.
    ///
    /// Pinocchio (``pip install pin``) is imported when this is called; the conversion is
    /// :func:`singid.pinocchio.robot_from_model`, which lists the joint types it accepts.
    ///
    /// Parameters
    /// ----------
    /// model : pinocchio.Model
    ///     The model, for example from ``pinocchio.buildModelFromUrdf``.
    /// frame : str or int
    ///     Name or index of the frame at the chain's end.
    ///
    /// Returns
    /// -------
    /// Robot
    ///     The joints from the universe to the frame's parent joint, with Pinocchio's
    ///     placements, axes, limits and names; the flange is the frame's placement. Poses
    ///     and Jacobians are in Pinocchio's world frame: ``jacobian(q, "base")`` equals
    ///     ``pinocchio.computeFrameJacobian(model, data, q, frame_id, LOCAL_WORLD_ALIGNED)``.
    ///     :func:`singid.pinocchio.chain_configuration` converts Pinocchio's ``q``.
    ///
    /// Raises
    /// ------
    /// ModuleNotFoundError
    ///     If Pinocchio is not installed.
    /// TypeError
    ///     If ``model`` is not a ``pinocchio.Model`` or ``frame`` neither a str nor an int.
    /// UnknownLinkError
    ///     If the model has no such frame (``candidates`` lists the model's frames).
    /// UnsupportedJointError
    ///     For a free-flyer, spherical, planar or other joint that is not revolute or
    ///     prismatic on the chain.
    /// InvalidParameterError
    ///     If the frame is fixed to the universe.
    #[staticmethod]
    fn from_pinocchio<'py>(
        model: &Bound<'py, PyAny>,
        frame: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, Self>> {
        let robot = model
            .py()
            .import("singid.pinocchio")?
            .getattr("robot_from_model")?
            .call1((model, frame))?;
        Ok(robot.cast_into::<Self>()?)
    }

    /// Build a robot from its joints, base to tip.
    ///
    /// Joint ``i``'s frame sits at ``origins[i]`` in the frame of joint ``i - 1`` after
    /// that joint's motion (in the base frame for the first joint); the joint then turns
    /// about, or slides along, ``axes[i]`` through its frame's origin. The tool frame is
    /// ``Π(origin_i · motion_i(q_i)) · flange``.
    ///
    /// Parameters
    /// ----------
    /// origins : sequence of array_like, each shape (4, 4)
    ///     Homogeneous rigid transforms (metres).
    /// axes : sequence of array_like, each shape (3,)
    ///     Joint axes in the joint frames, any non-zero length (they are normalised).
    /// joint_types : str or list of str, optional
    ///     ``"PRRRRR"``-style string, or a list of ``"revolute"``/``"prismatic"``.
    ///     All revolute by default.
    /// names : list of str, optional
    ///     Unique joint names; ``joint1``, ``joint2``, ... by default.
    /// limits : array_like, shape (n, 2), optional
    ///     Lower and upper bound per joint; a row ``(-inf, inf)`` means unlimited.
    /// flange : array_like, shape (4, 4), optional
    ///     Fixed transform from the last joint frame to the end link; the identity by
    ///     default.
    /// name : str
    ///     The robot's name.
    ///
    /// Returns
    /// -------
    /// Robot
    ///     Base and tool transforms are the identity.
    ///
    /// Raises
    /// ------
    /// ShapeError
    ///     If a transform is not 4×4, an axis not of length 3, or ``axes``,
    ///     ``joint_types``, ``names`` or ``limits`` do not have one entry per origin.
    /// NonFiniteError
    ///     For a non-finite transform or axis entry, or a NaN limit.
    /// InvalidParameterError
    ///     For no joints, a zero axis, a transform that is not rigid, an unknown joint type,
    ///     duplicate names, or a lower limit above the upper one.
    #[staticmethod]
    #[pyo3(signature = (origins, axes, joint_types=None, names=None, limits=None, flange=None, name="chain"))]
    // pyo3 extracts the sequences as owned vectors.
    #[allow(clippy::too_many_arguments, clippy::needless_pass_by_value)]
    fn from_joints(
        py: Python<'_>,
        origins: Vec<Bound<'_, PyAny>>,
        axes: Vec<Bound<'_, PyAny>>,
        joint_types: Option<&Bound<'_, PyAny>>,
        names: Option<Vec<String>>,
        limits: Option<&Bound<'_, PyAny>>,
        flange: Option<&Bound<'_, PyAny>>,
        name: &str,
    ) -> PyResult<Self> {
        let n = origins.len();
        if axes.len() != n {
            return Err(to_py_err(singid::Error::Shape {
                what: "axes".into(),
                expected: format!("({n}, 3), one row per origin"),
                got: format!("{} rows", axes.len()),
            }));
        }
        let origins = origins
            .iter()
            .enumerate()
            .map(|(i, origin)| extract_transform(origin, &format!("origins[{i}]")))
            .collect::<PyResult<Vec<_>>>()?;
        let axes = axes
            .iter()
            .enumerate()
            .map(|(i, axis)| {
                extract_vector(axis, &format!("axes[{i}]"), Some(3)).map(|v| Vector3::new(v[0], v[1], v[2]))
            })
            .collect::<PyResult<Vec<_>>>()?;
        let kinds = match joint_types {
            Some(obj) => extract_joint_types(obj, n)?,
            None => vec![JointKind::Revolute; n],
        };
        let names = match names {
            Some(names) if names.len() != n => {
                return Err(shape_error("names", format!("({n},)"), &[names.len()]))
            }
            Some(names) => names,
            None => (1..=n).map(|i| format!("joint{i}")).collect(),
        };
        let limits = match limits {
            Some(obj) => extract_limits(obj, n)?,
            None => vec![None; n],
        };
        let flange = match flange {
            Some(obj) => extract_transform(obj, "flange")?,
            None => Isometry3::identity(),
        };
        let robot = py.detach(|| {
            guard(|| {
                let joints = (0..n)
                    .map(|i| {
                        let limits = limits[i]
                            .map(|l| singid::Limits::new(l.lower, l.upper))
                            .transpose()?;
                        singid::Joint::new(names[i].clone(), kinds[i], origins[i], axes[i], limits)
                    })
                    .collect::<singid::Result<Vec<_>>>()?;
                singid::Robot::new(name, joints, flange)
            })
        })?;
        Ok(robot.into())
    }

    /// Build a robot of the built-in catalog.
    ///
    /// Parameters
    /// ----------
    /// name : str
    ///     One of :func:`catalog_names` (case-insensitive).
    /// **params : float
    ///     Numeric parameters: ``paper`` takes ``a1``, ``a2``, ``d4``; ``planar2r`` takes
    ///     ``l1``, ``l2``; ``planar3r`` takes ``l1``, ``l2``, ``l3``.
    ///
    /// Returns
    /// -------
    /// Robot
    ///
    /// Raises
    /// ------
    /// UnknownRobotError
    ///     For a name that is not in the catalog.
    /// InvalidParameterError
    ///     For a parameter the robot does not take or a value it rejects.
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

    /// Number of joints ``n``.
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

    /// Joint types, base to tip: ``"revolute"`` or ``"prismatic"``.
    #[getter]
    fn joint_types(&self) -> Vec<&'static str> {
        self.inner.joints().iter().map(|j| j.kind.as_str()).collect()
    }

    /// Joint limits, shape ``(n, 2)`` (lower, upper); ``±inf`` for an unlimited joint.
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

    /// Base transform, 4×4 homogeneous: placement of the first joint's parent frame.
    #[getter]
    fn base<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        homogeneous(self.inner.base()).into_pyarray(py)
    }

    /// Tool transform in the end link, 4×4 homogeneous.
    #[getter]
    fn tool<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        homogeneous(self.inner.tool()).into_pyarray(py)
    }

    /// Fixed transform from the last joint frame to the end link, 4×4 homogeneous.
    #[getter]
    fn flange<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        homogeneous(self.inner.flange()).into_pyarray(py)
    }

    /// Return the same robot with another base transform.
    ///
    /// Parameters
    /// ----------
    /// transform : array_like, shape (4, 4)
    ///     Homogeneous rigid transform: last row ``[0, 0, 0, 1]``, rotation block
    ///     orthonormal with determinant +1 (to 1e-6; it is re-normalised).
    ///
    /// Returns
    /// -------
    /// Robot
    ///
    /// Raises
    /// ------
    /// ShapeError
    ///     Unless the shape is ``(4, 4)``.
    /// NonFiniteError
    ///     For a NaN or infinite entry.
    /// InvalidParameterError
    ///     If the matrix is not a rigid transform.
    fn with_base(&self, transform: &Bound<'_, PyAny>) -> PyResult<Self> {
        let base = extract_transform(transform, "base transform")?;
        guard(|| self.inner.clone().with_base(base)).map(Self::from)
    }

    /// Return the same robot with another tool transform (tool frame in the end link).
    ///
    /// Parameters
    /// ----------
    /// transform : array_like, shape (4, 4)
    ///     Homogeneous rigid transform, checked as in :meth:`with_base`.
    ///
    /// Returns
    /// -------
    /// Robot
    ///
    /// Raises
    /// ------
    /// ShapeError, NonFiniteError, InvalidParameterError
    ///     As :meth:`with_base`.
    fn with_tool(&self, transform: &Bound<'_, PyAny>) -> PyResult<Self> {
        let tool = extract_transform(transform, "tool transform")?;
        guard(|| self.inner.clone().with_tool(tool)).map(Self::from)
    }

    /// Forward kinematics: the tool pose in the base frame.
    ///
    /// Parameters
    /// ----------
    /// q : array_like, shape (n,) or (N, n)
    ///     Joint values (radians, metres).
    ///
    /// Returns
    /// -------
    /// ndarray, shape (4, 4) or (N, 4, 4)
    ///     Homogeneous transform ``T`` with ``T @ p_tool = p_base``.
    ///
    /// Raises
    /// ------
    /// ShapeError
    ///     If ``q`` has another shape.
    /// NonFiniteError
    ///     If ``q`` has a NaN or infinite entry.
    fn fk<'py>(&self, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.evaluate(q, &[4, 4], |robot, qi, mut slot| {
            write_homogeneous(&robot.fk(qi)?, &mut slot);
            Ok(())
        })
    }

    /// Pose of every joint frame in the base frame, after its motion.
    ///
    /// Parameters
    /// ----------
    /// q : array_like, shape (n,) or (N, n)
    ///
    /// Returns
    /// -------
    /// ndarray, shape (n, 4, 4) or (N, n, 4, 4)
    ///
    /// Raises
    /// ------
    /// ShapeError, NonFiniteError
    ///     As :meth:`fk`.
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

    /// Geometric Jacobian: column ``j`` is the twist ``[v; ω]`` of a unit rate of joint ``j``.
    ///
    /// Parameters
    /// ----------
    /// q : array_like, shape (n,) or (N, n)
    /// frame : {"base", "tool", "spatial"}
    ///     ``"base"``: velocity of the tool point, both vectors in the base frame
    ///     (Pinocchio's ``LOCAL_WORLD_ALIGNED``). ``"tool"``: the same in the tool frame
    ///     (``LOCAL``). ``"spatial"``: velocity of the point at the base origin and angular
    ///     velocity, in the base frame (``WORLD``).
    ///
    /// Returns
    /// -------
    /// ndarray, shape (6, n) or (N, 6, n)
    ///
    /// Raises
    /// ------
    /// ShapeError, NonFiniteError
    ///     As :meth:`fk`.
    /// InvalidParameterError
    ///     For an unknown ``frame``.
    #[pyo3(signature = (q, frame="base"))]
    fn jacobian<'py>(&self, q: &Bound<'py, PyAny>, frame: &str) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let frame = parse_frame(frame)?;
        let n = self.inner.dof();
        self.evaluate(q, &[6, n], |robot, qi, mut slot| {
            write_matrix(&robot.jacobian(qi, frame)?, &mut slot);
            Ok(())
        })
    }

    /// Kinematic Hessian: ``H[k] = ∂J/∂q_k`` of the Jacobian in ``frame``.
    ///
    /// Parameters
    /// ----------
    /// q : array_like, shape (n,) or (N, n)
    /// frame : {"base", "tool", "spatial"}
    ///     As :meth:`jacobian`.
    ///
    /// Returns
    /// -------
    /// ndarray, shape (n, 6, n) or (N, n, 6, n)
    ///     ``H[k, r, j] = ∂J[r, j] / ∂q_k``.
    ///
    /// Raises
    /// ------
    /// ShapeError, NonFiniteError, InvalidParameterError
    ///     As :meth:`jacobian`.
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

    /// Identify the configuration ``q``: rank, singular directions and, at a singularity,
    /// the partition, ``A`` and the class with its feasible direction (THEORY.md §2–§7).
    ///
    /// Parameters
    /// ----------
    /// q : array_like, shape (n,)
    ///     One configuration (radians, metres).
    /// task : {"full", "position", "orientation"} or sequence of int, optional
    ///     Rows of the twist ``[vx, vy, vz, wx, wy, wz]`` (base frame, tool point); default the
    ///     robot's task (all six rows; the planar rows for planar arms).
    /// threshold : float, optional
    ///     Near-singular threshold relative to ``sigma_1`` (default ``1e-2``).
    /// partition : sequence of int or str, optional
    ///     The secondary joints ``q_s`` (indices or names); default column pivoting.
    /// rank_rtol : float, optional
    ///     Relative rank tolerance (default ``1e-4``): ``sigma_i <= rank_rtol * sigma_1``
    ///     counts as zero.
    ///
    /// Returns
    /// -------
    /// Analysis
    ///
    /// Raises
    /// ------
    /// ShapeError, NonFiniteError
    ///     For a bad ``q``.
    /// InvalidParameterError
    ///     For tolerances out of range, a bad task or a forced partition of the wrong size.
    /// SingularPartitionError
    ///     When the forced partition makes ``K_p`` singular.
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

    /// Joint motion that starts the tool along ``direction`` from the singular ``q``.
    ///
    /// Parameters
    /// ----------
    /// q : array_like, shape (n,)
    /// direction : array_like, shape (m,)
    ///     Task-space direction (base frame), normalised here.
    /// magnitude : float
    ///     Requested tool acceleration (orders 1 and 2) or jerk (order 3) along it, > 0.
    /// task, threshold, partition, rank_rtol
    ///     As :meth:`analyze`.
    ///
    /// Returns
    /// -------
    /// Escape
    ///     Follow ``q(t) = q + qdot t + qddot t**2 / 2 + qdddot t**3 / 6`` for small ``t``;
    ///     for ``"after_reconfiguration"`` first walk to ``reconfiguration["q"]`` (tool at
    ///     rest), then start from there.
    ///
    /// Raises
    /// ------
    /// NotSingularError
    ///     When ``q`` is not singular.
    /// ShapeError, NonFiniteError, InvalidParameterError
    ///     For a bad ``q``, ``direction`` or ``magnitude``.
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

    /// Solve ``A qs_dot**2 + B qs_dot + (C - dddot) = 0`` at the singular ``q``
    /// (THEORY.md §4).
    ///
    /// Parameters
    /// ----------
    /// q : array_like, shape (n,)
    /// ydot : array_like, shape (m - 1,)
    ///     Regular task rates ``Y_dot``.
    /// dddot : float
    ///     Requested acceleration along the singular direction ``u``.
    /// task, threshold, partition, rank_rtol
    ///     As :meth:`analyze`.
    ///
    /// Returns
    /// -------
    /// AccelerationRoots
    ///
    /// Raises
    /// ------
    /// NotSingularError
    ///     When ``q`` is not singular.
    /// InvalidParameterError
    ///     For a redundant or corank >= 2 configuration.
    /// ShapeError, NonFiniteError
    ///     For bad input.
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

    /// :meth:`feasible_acceleration` for a task twist instead of the rotated rates.
    ///
    /// ``Y_dot = U_r.T @ twist`` is derived from the analysis at ``q``; the joint rates of the
    /// result then realise the twist (``J @ joint_rates[i] == twist``).
    ///
    /// Parameters
    /// ----------
    /// q : array_like, shape (n,)
    /// twist : array_like, shape (m,)
    ///     Task twist: the task rows of ``[v; omega]`` in the base frame. It must have no
    ///     component along the lost direction ``u`` (up to ``1e-9 * max|twist|``): no joint
    ///     rate gives one at the singularity; ``dddot`` requests the motion along ``u``.
    /// dddot : float
    ///     Requested acceleration along the singular direction ``u``.
    /// task, threshold, partition, rank_rtol
    ///     As :meth:`analyze`.
    ///
    /// Returns
    /// -------
    /// AccelerationRoots
    ///
    /// Raises
    /// ------
    /// NotSingularError
    ///     When ``q`` is not singular.
    /// InvalidParameterError
    ///     For a redundant or corank >= 2 configuration, or a twist along ``u``.
    /// ShapeError, NonFiniteError
    ///     For bad input.
    #[pyo3(signature = (q, twist, dddot, task=None, threshold=None, partition=None, rank_rtol=None))]
    #[allow(clippy::too_many_arguments)]
    fn feasible_acceleration_for_twist(
        &self,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        twist: &Bound<'_, PyAny>,
        dddot: f64,
        task: Option<&Bound<'_, PyAny>>,
        threshold: Option<f64>,
        partition: Option<&Bound<'_, PyAny>>,
        rank_rtol: Option<f64>,
    ) -> PyResult<PyAccelerationRoots> {
        let options = analysis::options(&self.inner, task, threshold, rank_rtol, partition)?;
        let q = extract_vector(q, "q", Some(self.inner.dof()))?;
        let twist = extract_vector(twist, "twist", None)?;
        let robot = &self.inner;
        let result =
            py.detach(|| guard(|| robot.feasible_acceleration_for_twist(&q, &twist, dddot, &options)))?;
        Ok(PyAccelerationRoots::new(result, robot.dof()))
    }

    /// Classify every row of ``q`` in parallel, with the GIL released.
    ///
    /// Parameters
    /// ----------
    /// q : array_like, shape (N, n)
    ///     Configurations, C or Fortran order.
    /// threshold, task, rank_rtol
    ///     As :meth:`analyze`.
    /// threads : int, optional
    ///     Worker threads (default: all cores).
    /// check_limits : bool
    ///     Also check every row against the robot's joint limits (``"within_limits"``).
    ///
    /// Returns
    /// -------
    /// dict
    ///     ``"class"`` (uint8, index into :data:`CLASS_NAMES`), ``"sigma_min"`` (float64),
    ///     ``"corank"`` (uint8), ``"feasible_direction"`` ((N, m) float64, zeros unless fold),
    ///     ``"a_unit"`` (float64: for corank 1 the eigenvalue of ``A_unit`` of smallest
    ///     magnitude, NaN otherwise), ``"manipulability"`` and ``"condition_number"``
    ///     (float64, as :attr:`Analysis.manipulability` and
    ///     :attr:`Analysis.condition_number`) and, with ``check_limits``, ``"within_limits"``
    ///     (bool: every joint of the row within its limits).
    ///
    /// Raises
    /// ------
    /// ShapeError, NonFiniteError, InvalidParameterError
    ///     For bad input; the message names the first bad row.
    #[pyo3(signature = (q, threshold=None, threads=None, task=None, rank_rtol=None, check_limits=false))]
    fn classify<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        threshold: Option<f64>,
        threads: Option<usize>,
        task: Option<&Bound<'py, PyAny>>,
        rank_rtol: Option<f64>,
        check_limits: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let options = analysis::options(&self.inner, task, threshold, rank_rtol, None)?;
        analysis::classify(&self.inner, q, &options, threads, check_limits)
    }

    /// Check a sampled joint trajectory against the singular sets: its crossings, touches
    /// and near approaches, and whether its tool path can pass through each crossing.
    ///
    /// Between samples the joints move on straight segments. Each segment is cut into pieces
    /// until ``sigma_min`` stays (by an estimate) above the rank tolerance on every piece
    /// (Weyl's bound from each end with the kinematic Hessian's slope and a curvature
    /// allowance), the piece lies on the singular set, or it is ``resolution`` long; so
    /// crossings between coarse samples are found. A crossing is a sign change of ``det J``
    /// (square tasks) located by bisection; a touch reaches the singular set without one (any
    /// task); a near approach is a local minimum of ``sigma_min/sigma_1`` under ``threshold``.
    /// At each crossing and touch ``q*`` the verdict: with the trajectory's ``Y_dot = K qdot``
    /// the tool path passes through only if ``A qs_dot**2 + B qs_dot + C = 0`` has a real root
    /// (``"feasible"``, else ``"infeasible"``; THEORY.md §4); two-sided points are feasible;
    /// self-motions, degenerate and corank >= 2 points and folds where the tool stops are
    /// ``"undecided"``. The GIL is released.
    ///
    /// Parameters
    /// ----------
    /// q : array_like, shape (N, n)
    ///     Joint samples, N >= 2 (radians, metres), any memory layout.
    /// times : array_like, shape (N,), optional
    ///     Strictly increasing sample times (default: the sample index).
    /// task, threshold, rank_rtol
    ///     As :meth:`analyze`; ``threshold`` is the near-approach threshold.
    /// resolution : float, optional
    ///     Shortest piece (joint-space Euclidean length) a segment is cut into (default
    ///     ``1e-3``): two crossings closer than this can be missed.
    /// max_step : float, optional
    ///     Longest piece checked without cutting it (default ``0.1``).
    /// max_pieces : int, optional
    ///     Most pieces per segment (default ``100000``); a segment that needs more is listed in
    ///     :attr:`TrajectoryReport.unresolved` and fails the check.
    ///
    /// Returns
    /// -------
    /// TrajectoryReport
    ///
    /// Raises
    /// ------
    /// ShapeError, NonFiniteError
    ///     For a bad ``q`` or ``times``.
    /// InvalidParameterError
    ///     For fewer than two samples, times that do not increase strictly, or options out of
    ///     range.
    #[pyo3(signature = (
        q, times=None, *, task=None, threshold=None, rank_rtol=None, resolution=None, max_step=None,
        max_pieces=None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn check_trajectory(
        &self,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        times: Option<&Bound<'_, PyAny>>,
        task: Option<&Bound<'_, PyAny>>,
        threshold: Option<f64>,
        rank_rtol: Option<f64>,
        resolution: Option<f64>,
        max_step: Option<f64>,
        max_pieces: Option<usize>,
    ) -> PyResult<crate::trajectory::PyTrajectoryReport> {
        crate::trajectory::check(
            py,
            &self.inner,
            q,
            times,
            task,
            threshold,
            rank_rtol,
            resolution,
            max_step,
            max_pieces,
        )
    }

    /// Pickle support: the robot's description travels, not a pointer.
    ///
    /// Returns
    /// -------
    /// tuple
    ///     ``(_robot_from_state, (state,))``; ``state`` is a dict of built-in values (name,
    ///     joints with kind, origin, axis and limits, flange, base, tool, default task).
    ///     Transforms are stored as translation and unit quaternion, exactly as held, so the
    ///     unpickled robot gives bit-identical results.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (crate::pickle::RobotState,))> {
        crate::pickle::reduce(py, &self.inner)
    }

    /// Find the robot's singular sets: sample the joint space, project every sample onto
    /// ``sigma_min = 0`` by Newton steps and group the singular configurations found into
    /// families.
    ///
    /// Samples are uniform within the joint limits (an unlimited side is clamped to ±π);
    /// each comes from its own stream derived from ``seed`` and its index, so the result
    /// depends on the seed only, not on the number of threads. The GIL is released during
    /// the search.
    ///
    /// Parameters
    /// ----------
    /// samples : int
    ///     Number of sampled configurations, at least 1.
    /// seed : int
    ///     Seed of the sampling (0 to 2**64 - 1).
    /// max_newton_steps : int
    ///     Newton steps allowed per sample, at least 1; a sample that does not converge is
    ///     discarded.
    /// task, threshold, rank_rtol
    ///     As :meth:`analyze`, for the analysis of each configuration found.
    /// progress : callable, optional
    ///     Called as ``progress(done, total)`` on the calling thread after every batch of
    ///     samples (at most about 100 calls; the last has ``done == total``). An exception
    ///     it raises stops the search and propagates; so does ``KeyboardInterrupt``.
    ///
    /// Returns
    /// -------
    /// list of Family
    ///     Sorted by defining joints, then by class code.
    ///
    /// Raises
    /// ------
    /// InvalidParameterError
    ///     For ``samples`` or ``max_newton_steps`` of 0, tolerances out of range, or a task
    ///     with more rows than joints.
    /// TypeError
    ///     If ``progress`` is not callable.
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

/// Names accepted by :meth:`Robot.catalog`, in catalog order.
///
/// Returns
/// -------
/// list of str
#[pyfunction]
pub fn catalog_names() -> Vec<&'static str> {
    singid::catalog::NAMES.to_vec()
}
