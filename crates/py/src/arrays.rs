//! Small numpy helpers: owned Rust data to read-only arrays, array-likes to matrices.

use crate::error::{Error, Result};
use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Marks an array read-only (results are shared by every access of an attribute).
fn freeze<'py, T>(a: Bound<'py, T>) -> Result<Bound<'py, T>> {
    a.as_any().getattr("flags")?.setattr("writeable", false)?;
    Ok(a)
}

/// A read-only 1-D array.
pub fn vec1<'py, T: numpy::Element>(py: Python<'py>, v: Vec<T>) -> Result<Bound<'py, PyArray1<T>>> {
    freeze(PyArray1::from_vec(py, v))
}

/// A read-only `rows × cols` array from row-major data.
pub fn mat<'py, T: numpy::Element>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    data: Vec<T>,
) -> Result<Bound<'py, PyArray2<T>>> {
    debug_assert_eq!(data.len(), rows * cols);
    let a = PyArray1::from_vec(py, data).reshape([rows, cols])?;
    freeze(a)
}

/// A read-only `n × 3` array of points.
pub fn points<'py>(
    py: Python<'py>,
    pts: impl IntoIterator<Item = [f64; 3]>,
) -> Result<Bound<'py, PyArray2<f64>>> {
    let data: Vec<f64> = pts.into_iter().flatten().collect();
    let n = data.len() / 3;
    mat(py, n, 3, data)
}

/// Any array-like as a float64 array of `ndim` dimensions: (shape, row-major data).
pub fn float_array(
    obj: &Bound<'_, PyAny>,
    what: &str,
    ndim: usize,
) -> Result<(Vec<usize>, Vec<f64>)> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let kw = PyDict::new(py);
    kw.set_item("dtype", "float64")?;
    let a = np
        .getattr("asarray")?
        .call((obj,), Some(&kw))
        .map_err(|e| Error::value(format!("{what}: not an array of numbers ({e})")))?;
    let a = a
        .downcast_into::<PyArrayDyn<f64>>()
        .map_err(|_| Error::value(format!("{what}: not an array of numbers")))?;
    if a.ndim() != ndim {
        return Err(Error::value(format!(
            "{what}: expected a {ndim}-D array, got shape {:?}",
            a.shape()
        )));
    }
    let shape = a.shape().to_vec();
    let ro = a.readonly();
    let data: Vec<f64> = ro.as_array().iter().copied().collect();
    Ok((shape, data))
}
