//! Bindings of the discharge and of parallel discharge batches.

use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::{
    points_from, points_from_view, points_to_array, supports_from, supports_from_view, supports_to_array,
};
use super::deposition::deposit_info;
use super::detach_interruptible;
use super::errors::to_py;
use super::model::model_from;
use crate::kernel::Frames;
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

/// The arrays and width of a packing, as Python passes them: `(positions, supports, width)`.
type PackingArgs<'py> = (PyReadonlyArray2<'py, f64>, PyReadonlyArray2<'py, i64>, f64);

/// The width, centres and supports of a packing handed in as [`PackingArgs`].
fn packing_parts(packing: &PackingArgs<'_>) -> PyResult<(f64, Vec<crate::Point>, Vec<[crate::Support; 2]>)> {
    Ok((packing.2, points_from(&packing.0)?, supports_from(&packing.1)?))
}

/// Opens a gap `opening = (aperture, center)` under a deposited packing and lets it flow
/// under `model` (at its discharge step) until every remaining disk is stable; the disks
/// `remove` are taken out first.
#[pyfunction]
#[pyo3(signature = (packing, opening, model, seed, remove=Vec::new()))]
pub(super) fn discharge<'py>(
    py: Python<'py>,
    packing: PackingArgs<'py>,
    opening: (f64, f64),
    model: &Bound<'py, PyDict>,
    seed: u64,
    remove: Vec<u32>,
) -> PyResult<DischargeArrays<'py>> {
    let (width, points, supports) = packing_parts(&packing)?;
    let params = model_from(model)?.discharge_params().map_err(to_py)?;
    let opening = Opening { aperture: opening.0, center: opening.1 };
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

/// One discharge per (packing, aperture) pair, in parallel, under `model` (at its
/// discharge step); packings given as `(positions, supports, width)` with (P, N, 2)
/// arrays. `streams = (seed, first_stream)`: pair `k` draws from stream
/// `first_stream + k` of `seed` ([`crate::discharge_all`]).
#[pyfunction]
pub(super) fn discharge_batch<'py>(
    py: Python<'py>,
    packings: (PyReadonlyArray3<'py, f64>, PyReadonlyArray3<'py, i64>, f64),
    apertures: Vec<f64>,
    center: f64,
    model: &Bound<'py, PyDict>,
    streams: (u64, u64),
    threads: usize,
) -> PyResult<BatchArrays<'py>> {
    let (positions, supports, width) = packings;
    let (pos, sup) = (positions.as_array(), supports.as_array());
    if pos.shape() != sup.shape() || pos.ndim() != 3 || pos.shape()[2] != 2 {
        return Err(PyValueError::new_err("positions and supports must both have shape (P, N, 2)"));
    }
    let mut packings = Vec::with_capacity(pos.shape()[0]);
    for (p, s) in pos.outer_iter().zip(sup.outer_iter()) {
        packings.push(Packing::new(width, points_from_view(p)?, supports_from_view(s)?).map_err(to_py)?);
    }
    let params = model_from(model)?.discharge_params().map_err(to_py)?;
    let openings: Vec<Opening> = apertures.iter().map(|&aperture| Opening { aperture, center }).collect();
    let results = detach_interruptible(py, |interrupt| {
        crate::discharge_all(&packings, &openings, &params, streams.0, streams.1, threads, interrupt)
    })?;
    let shape = (packings.len(), openings.len());
    let take = |f: &dyn Fn(&crate::DischargeResult) -> i64| {
        Array2::from_shape_vec(shape, results.iter().map(f).collect()).expect("shape").into_pyarray(py)
    };
    Ok((
        take(&|r| r.exited.len() as i64),
        take(&|r| r.jammed as i64),
        take(&|r| r.blocking.len() as i64),
        Array2::from_shape_vec(shape, results.iter().map(|r| r.blocking_span).collect())
            .expect("shape")
            .into_pyarray(py),
        take(&|r| r.stats.moves as i64),
    ))
}

/// Snapshots of one discharge: positions (F, N, 2) every `every` sweeps (start and end
/// included; exited disks where they left), how many disks had left at each (F,), the
/// exit order, and the blocking arch (final indices) with the disks kept. Recorded by
/// the plain kernel with the sweeps move order ([`crate::kernel::Frames`]).
#[pyfunction]
pub(super) fn discharge_frames<'py>(
    py: Python<'py>,
    packing: PackingArgs<'py>,
    opening: (f64, f64),
    model: &Bound<'py, PyDict>,
    seed: u64,
    every: u64,
) -> PyResult<FrameArrays<'py>> {
    let (width, points, supports) = packing_parts(&packing)?;
    let params = model_from(model)?.discharge_params().map_err(to_py)?;
    let opening = Opening { aperture: opening.0, center: opening.1 };
    let (r, frames) = detach_interruptible(py, |interrupt| {
        let packing = Packing::new(width, points, supports)?;
        let mut frames = Frames::every(every);
        let r = crate::discharge::discharge_recorded(
            &packing,
            &opening,
            &[],
            &params,
            &mut Rng::new(seed),
            interrupt,
            Some(&mut frames),
        )?;
        Ok((r, frames))
    })?;
    let n = frames.positions.first().map_or(0, Vec::len);
    let flat: Vec<f64> = frames.positions.iter().flat_map(|f| f.iter().flat_map(|p| [p.x, p.y])).collect();
    Ok((
        Array3::from_shape_vec((frames.positions.len(), n, 2), flat).expect("shape").into_pyarray(py),
        frames.exited.iter().map(|&e| e as i64).collect::<Vec<_>>().into_pyarray(py),
        indices(py, &r.exited),
        indices(py, &r.kept),
        indices(py, &r.blocking),
    ))
}

/// Snapshots of a discharge as Python values (see [`discharge_frames`]).
type FrameArrays<'py> = (
    Bound<'py, PyArray3<f64>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<i64>>,
);
