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
use super::scene::{opening_from, scene_from};
use crate::kernel::Frames;
use crate::{BatchStreams, DischargeStreams, Opening, Packing, Rng};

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

/// The packing of `positions` and `supports` in the box of `scene`, and the scene's one
/// opening ([`crate::Scene::single_opening`]).
fn packing_and_opening(
    positions: &PyReadonlyArray2<'_, f64>,
    supports: &PyReadonlyArray2<'_, i64>,
    scene: &Bound<'_, PyDict>,
) -> PyResult<(Packing, Opening)> {
    let scene = scene_from(scene)?;
    let opening = scene.single_opening().map_err(to_py)?;
    let packing = scene.packing(points_from(positions)?, supports_from(supports)?).map_err(to_py)?;
    Ok((packing, opening))
}

/// Opens the one opening of `scene` under the deposited packing of `positions` and
/// `supports` and lets it flow under `model` (at its discharge step) until every
/// remaining disk is stable; the disks `remove` are taken out first. The random stream
/// starts from the state `stream` (what [`discharge_stream`] gives).
#[pyfunction]
#[pyo3(signature = (positions, supports, scene, model, stream, remove=Vec::new()))]
pub(super) fn discharge<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    supports: PyReadonlyArray2<'py, i64>,
    scene: &Bound<'py, PyDict>,
    model: &Bound<'py, PyDict>,
    stream: u64,
    remove: Vec<u32>,
) -> PyResult<DischargeArrays<'py>> {
    let (packing, opening) = packing_and_opening(&positions, &supports, scene)?;
    let params = model_from(model)?.discharge_params().map_err(to_py)?;
    let r = detach_interruptible(py, |interrupt| {
        crate::discharge::discharge_after_removing(
            &packing,
            &opening,
            &remove,
            &params,
            &mut Rng::new(stream),
            interrupt,
        )
    })?;
    discharge_arrays(py, &r)
}

fn discharge_arrays<'py>(py: Python<'py>, r: &crate::DischargeResult) -> PyResult<DischargeArrays<'py>> {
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

/// The state the random stream of a batch's discharge starts from: of packing `packing`
/// (its index in the whole set) through `openings[opening]`, by the scheme `scheme`
/// ([`DischargeStreams`]'s names), as [`discharge_batch`] draws it.
#[pyfunction]
pub(super) fn discharge_stream(
    seed: u64,
    packing: u64,
    openings: Vec<Bound<'_, PyDict>>,
    opening: usize,
    scheme: &str,
) -> PyResult<u64> {
    let openings: Vec<Opening> = openings.iter().map(opening_from).collect::<PyResult<_>>()?;
    let streams =
        BatchStreams { seed, first_packing: packing, scheme: DischargeStreams::parse(scheme).map_err(to_py)? };
    Ok(streams.rng(0, &openings, opening).map_err(to_py)?.state())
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

/// One discharge per (packing, opening) pair, in parallel, under `model` (at its
/// discharge step); the packings, (P, N, 2) arrays of positions and supports, stand in
/// the closed box of `scene`, and each discharge opens one of `openings` (opening dicts,
/// [`opening_from`]). `streams = (seed, first_packing, scheme)`: the packings are those
/// of the whole set from `first_packing` on, and each discharge draws the stream
/// `scheme` gives it ([`BatchStreams`], [`crate::discharge_all`]).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub(super) fn discharge_batch<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray3<'py, f64>,
    supports: PyReadonlyArray3<'py, i64>,
    scene: &Bound<'py, PyDict>,
    openings: Vec<Bound<'py, PyDict>>,
    model: &Bound<'py, PyDict>,
    streams: (u64, u64, String),
    threads: usize,
) -> PyResult<BatchArrays<'py>> {
    let mut scene = scene_from(scene)?;
    if !scene.openings.is_empty() {
        return Err(PyValueError::new_err("discharge_batch takes the closed box; its openings are listed apart"));
    }
    let (pos, sup) = (positions.as_array(), supports.as_array());
    if pos.shape() != sup.shape() || pos.ndim() != 3 || pos.shape()[2] != 2 {
        return Err(PyValueError::new_err("positions and supports must both have shape (P, N, 2)"));
    }
    let mut packings = Vec::with_capacity(pos.shape()[0]);
    for (p, s) in pos.outer_iter().zip(sup.outer_iter()) {
        packings.push(scene.packing(points_from_view(p)?, supports_from_view(s)?).map_err(to_py)?);
    }
    let params = model_from(model)?.discharge_params().map_err(to_py)?;
    let openings: Vec<Opening> = openings.iter().map(opening_from).collect::<PyResult<_>>()?;
    for opening in &openings {
        // Each opening is checked as the scene's one opening.
        scene.openings = vec![*opening];
        scene.check().map_err(to_py)?;
    }
    let (seed, first_packing, scheme) = streams;
    let streams = BatchStreams { seed, first_packing, scheme: DischargeStreams::parse(&scheme).map_err(to_py)? };
    let results = detach_interruptible(py, |interrupt| {
        crate::discharge_all(&packings, &openings, &params, &streams, threads, interrupt)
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

/// Snapshots of one discharge through the one opening of `scene`, its random stream
/// starting from the state `stream`: positions (F, N, 2) every `every` sweeps (start
/// and end included; exited disks where they left) and how many disks had left at each
/// (F,), then the discharge itself as [`discharge`] returns it (the same, bit for bit:
/// recording changes nothing). Either kernel, with the sweeps move order
/// ([`crate::kernel::Frames`]).
#[pyfunction]
pub(super) fn discharge_frames<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    supports: PyReadonlyArray2<'py, i64>,
    scene: &Bound<'py, PyDict>,
    model: &Bound<'py, PyDict>,
    stream: u64,
    every: u64,
) -> PyResult<FrameArrays<'py>> {
    let (packing, opening) = packing_and_opening(&positions, &supports, scene)?;
    let params = model_from(model)?.discharge_params().map_err(to_py)?;
    let (r, frames) = detach_interruptible(py, |interrupt| {
        let mut frames = Frames::every(every);
        let r = crate::discharge::discharge_recorded(
            &packing,
            &opening,
            &[],
            &params,
            &mut Rng::new(stream),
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
        discharge_arrays(py, &r)?,
    ))
}

/// Snapshots of a discharge as Python values (see [`discharge_frames`]).
type FrameArrays<'py> = (Bound<'py, PyArray3<f64>>, Bound<'py, PyArray1<i64>>, DischargeArrays<'py>);
