//! Conversions between numpy arrays and the core's types.

use numpy::ndarray::{Array2, ArrayView2};
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::{Point, Support};

/// An (N, 2) float64 array as points.
pub fn points_from(array: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<Point>> {
    points_from_view(array.as_array())
}

/// An (N, 2) view of centres as points (also one packing of a (P, N, 2) batch).
pub fn points_from_view(view: ArrayView2<'_, f64>) -> PyResult<Vec<Point>> {
    if view.ncols() != 2 {
        return Err(PyValueError::new_err(format!("positions must have shape (N, 2), got {:?}", view.shape())));
    }
    Ok(view.rows().into_iter().map(|r| Point::new(r[0], r[1])).collect())
}

/// An (N, 2) int64 array of support codes as supports.
pub fn supports_from(array: &PyReadonlyArray2<'_, i64>) -> PyResult<Vec<[Support; 2]>> {
    supports_from_view(array.as_array())
}

/// An (N, 2) view of support codes as supports (also one packing of a batch).
pub fn supports_from_view(view: ArrayView2<'_, i64>) -> PyResult<Vec<[Support; 2]>> {
    if view.ncols() != 2 {
        return Err(PyValueError::new_err(format!("supports must have shape (N, 2), got {:?}", view.shape())));
    }
    view.rows()
        .into_iter()
        .enumerate()
        .map(|(i, r)| {
            let decode = |c: i64| {
                Support::from_code(c)
                    .ok_or_else(|| PyValueError::new_err(format!("supports[{i}] has an unknown code {c}")))
            };
            Ok([decode(r[0])?, decode(r[1])?])
        })
        .collect()
}

/// Points as a new (N, 2) float64 array.
pub fn points_to_array<'py>(py: Python<'py>, points: &[Point]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = points.iter().flat_map(|p| [p.x, p.y]).collect();
    Array2::from_shape_vec((points.len(), 2), flat).expect("shape matches").into_pyarray(py)
}

/// Supports as a new (N, 2) int64 array of codes.
pub fn supports_to_array<'py>(py: Python<'py>, supports: &[[Support; 2]]) -> Bound<'py, PyArray2<i64>> {
    let flat: Vec<i64> = supports.iter().flat_map(|s| [s[0].code(), s[1].code()]).collect();
    Array2::from_shape_vec((supports.len(), 2), flat).expect("shape matches").into_pyarray(py)
}
