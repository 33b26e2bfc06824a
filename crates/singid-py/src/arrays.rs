//! Reading configurations and transforms from Python array-likes, and shaping result arrays.
//!
//! Inputs may be any array-like that NumPy converts to `float64`, in C order, Fortran order or
//! with arbitrary strides: everything is read through strided views, never through raw slices.

use nalgebra::storage::RawStorage;
use nalgebra::{Dim, Isometry3, Matrix, Matrix4};
use numpy::ndarray::{ArrayD, ArrayView2, ArrayViewMutD, Axis, IxDyn};
use numpy::{
    AllowTypeChange, PyArray1, PyArray2, PyArrayLikeDyn, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyFloat, PyInt, PyList, PyTuple};

use crate::errors::to_py_err;

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A `ShapeError` for `what`, which has `shape` instead of `expected`.
pub(crate) fn shape_error(what: &str, expected: String, shape: &[usize]) -> PyErr {
    to_py_err(singid::Error::Shape {
        what: what.to_owned(),
        expected,
        got: shape_text(shape),
    })
}

fn float_array<'py>(obj: &Bound<'py, PyAny>) -> PyResult<PyArrayLikeDyn<'py, f64, AllowTypeChange>> {
    obj.extract()
}

/// Configurations `q`: one of length `n`, or a batch of shape `(N, n)`.
pub(crate) enum Configurations<'py> {
    /// A single configuration.
    Single(PyReadonlyArray1<'py, f64>),
    /// `N` configurations, one per row.
    Batch(PyReadonlyArray2<'py, f64>),
}

impl<'py> Configurations<'py> {
    /// Reads `q` for a robot with `dof` joints.
    ///
    /// # Errors
    /// `ShapeError` for another shape, `NonFiniteError` for a NaN or infinite entry, and NumPy's
    /// own error when the input does not convert to floats.
    pub(crate) fn extract(q: &Bound<'py, PyAny>, dof: usize) -> PyResult<Self> {
        if let Some(values) = float_items(q).filter(|v| v.len() == dof) {
            let this = Self::Single(PyArray1::from_vec(q.py(), values).readonly());
            this.check_finite()?;
            return Ok(this);
        }
        let array = float_array(q)?;
        let shape = array.shape().to_vec();
        let this = match shape.as_slice() {
            [n] if *n == dof => Self::Single(array.cast::<PyArray1<f64>>()?.readonly()),
            [_, n] if *n == dof => Self::Batch(array.cast::<PyArray2<f64>>()?.readonly()),
            _ => return Err(shape_error("q", format!("({dof},) or (N, {dof})"), &shape)),
        };
        this.check_finite()?;
        Ok(this)
    }

    /// The configurations as rows of a matrix (one row for a single configuration).
    pub(crate) fn rows(&self) -> ArrayView2<'_, f64> {
        match self {
            Self::Single(q) => q.as_array().insert_axis(Axis(0)),
            Self::Batch(q) => q.as_array(),
        }
    }

    fn check_finite(&self) -> PyResult<()> {
        for (i, row) in self.rows().outer_iter().enumerate() {
            if let Some((index, &value)) = row.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                let what = match self {
                    Self::Single(_) => "q".to_owned(),
                    Self::Batch(_) => format!("q[{i}]"),
                };
                return Err(to_py_err(singid::Error::NonFinite { what, index, value }));
            }
        }
        Ok(())
    }

    /// Drops the leading batch axis of `out` again for a single configuration.
    pub(crate) fn finish(&self, out: ArrayD<f64>) -> ArrayD<f64> {
        match self {
            Self::Single(_) => out.index_axis_move(Axis(0), 0),
            Self::Batch(_) => out,
        }
    }
}

/// Evaluates `item` for every row of `rows` into an array of shape `(N, *item_shape)`.
///
/// Each row is copied into a contiguous buffer of `n` values before the call, so any row
/// stride works.
pub(crate) fn map_rows(
    rows: &ArrayView2<'_, f64>,
    item_shape: &[usize],
    mut item: impl FnMut(&[f64], ArrayViewMutD<'_, f64>) -> singid::Result<()>,
) -> singid::Result<ArrayD<f64>> {
    let mut shape = Vec::with_capacity(item_shape.len() + 1);
    shape.push(rows.nrows());
    shape.extend_from_slice(item_shape);
    let mut out = ArrayD::zeros(IxDyn(&shape));
    let mut q = vec![0.0; rows.ncols()];
    for (row, slot) in rows.outer_iter().zip(out.outer_iter_mut()) {
        q.iter_mut().zip(row.iter()).for_each(|(dst, &src)| *dst = src);
        item(&q, slot)?;
    }
    Ok(out)
}

/// Writes a rigid transform as a 4×4 homogeneous matrix into `slot` (shape `(4, 4)`).
pub(crate) fn write_homogeneous(pose: &Isometry3<f64>, slot: &mut ArrayViewMutD<'_, f64>) {
    let m = pose.to_homogeneous();
    for r in 0..4 {
        for c in 0..4 {
            slot[[r, c]] = m[(r, c)];
        }
    }
}

/// Writes a matrix into `slot` of the same shape.
pub(crate) fn write_matrix<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    m: &Matrix<f64, R, C, S>,
    slot: &mut ArrayViewMutD<'_, f64>,
) {
    for r in 0..m.nrows() {
        for c in 0..m.ncols() {
            slot[[r, c]] = m[(r, c)];
        }
    }
}

/// The 4×4 homogeneous matrix of a rigid transform as an array.
pub(crate) fn homogeneous(pose: &Isometry3<f64>) -> ArrayD<f64> {
    let mut out = ArrayD::zeros(IxDyn(&[4, 4]));
    write_homogeneous(pose, &mut out.view_mut());
    out
}

/// Reads a 4×4 homogeneous rigid transform, `what` naming it in errors.
///
/// # Errors
/// `ShapeError` unless the shape is `(4, 4)`, `NonFiniteError` for a non-finite entry,
/// `InvalidParameterError` unless the last row is `[0, 0, 0, 1]` and the upper-left 3×3 block a
/// proper rotation, both to [`singid::model::RIGID_TOLERANCE`].
pub(crate) fn extract_transform(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Isometry3<f64>> {
    let array = float_array(obj)?;
    let shape = array.shape().to_vec();
    if shape != [4, 4] {
        return Err(shape_error(what, "(4, 4)".into(), &shape));
    }
    let view = array.as_array();
    let m = Matrix4::from_fn(|r, c| view[[r, c]]);
    singid::model::rigid_transform(what, &m).map_err(to_py_err)
}

/// Reads an `(n, 2)` array of joint limits; a row `(-inf, inf)` means unlimited.
///
/// # Errors
/// `ShapeError` for another shape. Bounds are checked by the core.
pub(crate) fn extract_limits(obj: &Bound<'_, PyAny>, dof: usize) -> PyResult<Vec<Option<singid::Limits>>> {
    let array = float_array(obj)?;
    let shape = array.shape().to_vec();
    if shape != [dof, 2] {
        return Err(shape_error("limits", format!("({dof}, 2)"), &shape));
    }
    let view = array.as_array();
    Ok((0..dof)
        .map(|i| {
            let (lower, upper) = (view[[i, 0]], view[[i, 1]]);
            (lower != f64::NEG_INFINITY || upper != f64::INFINITY).then_some(singid::Limits { lower, upper })
        })
        .collect())
}

/// A list or tuple whose items are all Python floats or ints, read item by item: the values
/// NumPy's conversion to `float64` gives, without its cost (several times a servo step's).
/// `None` for anything else (nested sequences, strings, NumPy scalars other than `float64`,
/// an int too large for a float), which is left to NumPy and its errors.
fn float_items(obj: &Bound<'_, PyAny>) -> Option<Vec<f64>> {
    let item = |x: Bound<'_, PyAny>| -> Option<f64> {
        if let Ok(float) = x.cast::<PyFloat>() {
            Some(float.value())
        } else if x.is_instance_of::<PyInt>() {
            x.extract().ok()
        } else {
            None
        }
    };
    if let Ok(list) = obj.cast::<PyList>() {
        list.iter().map(item).collect()
    } else if let Ok(tuple) = obj.cast::<PyTuple>() {
        tuple.iter().map(item).collect()
    } else {
        None
    }
}

/// Reads a 1-D array of `expected` floats (a DH column, a configuration, a twist), `what`
/// naming it in errors.
///
/// # Errors
/// `ShapeError` for another shape. Finiteness is checked by the core.
pub(crate) fn extract_vector(
    obj: &Bound<'_, PyAny>,
    what: &str,
    expected: Option<usize>,
) -> PyResult<Vec<f64>> {
    if let Some(values) = float_items(obj) {
        return match expected {
            Some(e) if values.len() != e => Err(shape_error(what, format!("({e},)"), &[values.len()])),
            _ => Ok(values),
        };
    }
    let array = float_array(obj)?;
    let shape = array.shape().to_vec();
    match (shape.as_slice(), expected) {
        ([n], Some(e)) if *n == e => {}
        ([_], None) => {}
        _ => {
            let expected = expected.map_or_else(|| "(n,)".to_owned(), |e| format!("({e},)"));
            return Err(shape_error(what, expected, &shape));
        }
    }
    Ok(array.as_array().iter().copied().collect())
}
