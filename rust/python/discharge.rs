//! Bindings of the discharge and of parallel discharge batches.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::{points_from, points_from_view, points_to_array, supports_from, supports_from_view, supports_to_array};
use super::deposition::{deposit_info, deposit_params};
use super::detach_interruptible;
use super::errors::to_py;
use crate::ensemble::discharge_all;
use crate::{Opening, Packing, Rng};

/// A discharge result as Python values: exited (original indices, exit order), kept
/// (original indices), final positions, final supports, jammed, blocking (final indices),
/// blocking span, counts.
type DischargeArrays<'py> = (
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<i64>>,
    bool,
    Bound<'py, PyArray1<i64>>,
    f64,
    Bound<'py, PyDict>,
);

pub(super) fn indices<'py>(py: Python<'py>, v: &[u32]) -> Bound<'py, PyArray1<i64>> {
    v.iter().map(|&i| i as i64).collect::<Vec<_>>().into_pyarray(py)
}

/// Opens a gap of width `aperture` centred at `center` under a deposited packing and lets
/// it flow until every remaining disk is stable.
#[pyfunction]
#[pyo3(signature = (positions, supports, width, aperture, center, delta, seed, move_order="sweeps", support_loss="keep", kernel="plain", remove=Vec::new()))]
#[allow(clippy::too_many_arguments)]
pub(super) fn discharge<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    supports: PyReadonlyArray2<'py, i64>,
    width: f64,
    aperture: f64,
    center: f64,
    delta: f64,
    seed: u64,
    move_order: &str,
    support_loss: &str,
    kernel: &str,
    remove: Vec<u32>,
) -> PyResult<DischargeArrays<'py>> {
    let points = points_from(&positions)?;
    let supports = supports_from(&supports)?;
    let params = deposit_params(delta, move_order, support_loss, kernel, None)?;
    let opening = Opening { aperture, center };
    let r = detach_interruptible(py, |interrupt| {
        let packing = Packing::new(width, points, supports)?;
        crate::discharge::discharge_after_removing(&packing, &opening, &remove, &params, &mut Rng::new(seed), interrupt)
    })?;
    Ok((
        indices(py, &r.exited),
        indices(py, &r.kept),
        points_to_array(py, &r.packing.positions),
        supports_to_array(py, &r.packing.supports),
        r.jammed,
        indices(py, &r.blocking),
        r.blocking_span,
        deposit_info(py, &r.stats)?,
    ))
}

/// Per-discharge arrays of a batch, each of shape (P, A): avalanche size, jammed (0/1),
/// blocking arch size, blocking arch span, moves.
type BatchArrays<'py> = (
    Bound<'py, PyArray2<i64>>,
    Bound<'py, PyArray2<i64>>,
    Bound<'py, PyArray2<i64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<i64>>,
);

/// One discharge per (packing, aperture) pair, in parallel; packings given as (P, N, 2)
/// arrays.
#[pyfunction]
#[pyo3(signature = (positions, supports, width, apertures, center, delta, seed, threads, move_order="sweeps", support_loss="keep", kernel="plain"))]
#[allow(clippy::too_many_arguments)]
pub(super) fn discharge_batch<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray3<'py, f64>,
    supports: PyReadonlyArray3<'py, i64>,
    width: f64,
    apertures: Vec<f64>,
    center: f64,
    delta: f64,
    seed: u64,
    threads: usize,
    move_order: &str,
    support_loss: &str,
    kernel: &str,
) -> PyResult<BatchArrays<'py>> {
    let (pos, sup) = (positions.as_array(), supports.as_array());
    if pos.shape() != sup.shape() || pos.ndim() != 3 || pos.shape()[2] != 2 {
        return Err(PyValueError::new_err("positions and supports must both have shape (P, N, 2)"));
    }
    let mut packings = Vec::with_capacity(pos.shape()[0]);
    for (p, s) in pos.outer_iter().zip(sup.outer_iter()) {
        packings.push(Packing::new(width, points_from_view(p)?, supports_from_view(s)?).map_err(to_py)?);
    }
    let params = deposit_params(delta, move_order, support_loss, kernel, None)?;
    let openings: Vec<Opening> = apertures.iter().map(|&aperture| Opening { aperture, center }).collect();
    let results = detach_interruptible(py, |interrupt| discharge_all(&packings, &openings, &params, seed, threads, interrupt))?;
    let shape = (packings.len(), openings.len());
    let take = |f: &dyn Fn(&crate::DischargeResult) -> i64| {
        Array2::from_shape_vec(shape, results.iter().map(f).collect()).expect("shape").into_pyarray(py)
    };
    Ok((
        take(&|r| r.exited.len() as i64),
        take(&|r| r.jammed as i64),
        take(&|r| r.blocking.len() as i64),
        Array2::from_shape_vec(shape, results.iter().map(|r| r.blocking_span).collect()).expect("shape").into_pyarray(py),
        take(&|r| r.stats.moves as i64),
    ))
}
