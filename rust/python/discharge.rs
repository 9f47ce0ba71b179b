//! Bindings of the discharge and of parallel discharge batches.

use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::{
    packing_in, points_from, points_from_view, points_to_array, radii_from, supports_from, supports_from_view,
    supports_to_array,
};
use super::deposition::deposit_info;
use super::detach_interruptible;
use super::errors::to_py;
use super::model::model_from;
use super::scene::{opening_from, scene_from};
use crate::kernel::Frames;
use crate::{BatchStreams, DischargeOptions, DischargeStreams, Opening, Packing, Rng};

/// A discharge result as Python values: exited (original indices, exit order), kept
/// (original indices), final positions, final supports, jammed, blocking (final indices),
/// blocking span, counts, and per opening ([`OpeningArrays`]).
type DischargeArrays<'py> = (
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<i64>>,
    bool,
    Bound<'py, PyArray1<i64>>,
    f64,
    Bound<'py, PyDict>,
    OpeningArrays<'py>,
);

/// Per opening of a discharge: the opening each exited disk left by and where it was
/// when it left (both aligned with exited), the blocking arches' members flat (final
/// indices) with their offsets (one more than the openings), and their spans.
type OpeningArrays<'py> = (
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<f64>>,
);

pub(super) fn indices<'py>(py: Python<'py>, v: &[u32]) -> Bound<'py, PyArray1<i64>> {
    v.iter().map(|&i| i as i64).collect::<Vec<_>>().into_pyarray(py)
}

/// The packing of `positions`, `supports` and the disks' `radii` (`None`: all 0.5) in
/// the box of `scene`, and the scene's openings ([`crate::Scene::discharge_openings`]).
fn sized_packing_and_openings(
    positions: &PyReadonlyArray2<'_, f64>,
    supports: &PyReadonlyArray2<'_, i64>,
    scene: &Bound<'_, PyDict>,
    radii: Option<Vec<f64>>,
) -> PyResult<(Packing, Vec<Opening>)> {
    let scene = scene_from(scene)?;
    let openings = scene.discharge_openings().map_err(to_py)?.to_vec();
    let packing = packing_in(&scene, points_from(positions)?, supports_from(supports)?, radii).map_err(to_py)?;
    Ok((packing, openings))
}

/// Opens every opening of `scene` at once under the deposited packing of `positions` and
/// `supports` and lets it flow under `model` (at its discharge step) until every
/// remaining disk is stable; the disks `remove` are taken out first. The random stream
/// starts from the state `stream` (what [`discharge_stream`] gives). With `recirculate`
/// (a seed), every disk out is put back above the free surface while the silo flows
/// ([`crate::kernel::Recirculation`]), and the openings close after `stop_after` disks
/// out.
#[pyfunction]
#[pyo3(signature = (positions, supports, scene, model, stream, remove=Vec::new(), radii=None, recirculate=None, stop_after=None))]
#[allow(clippy::too_many_arguments)]
pub(super) fn discharge<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    supports: PyReadonlyArray2<'py, i64>,
    scene: &Bound<'py, PyDict>,
    model: &Bound<'py, PyDict>,
    stream: u64,
    remove: Vec<u32>,
    radii: Option<PyReadonlyArray1<'py, f64>>,
    recirculate: Option<u64>,
    stop_after: Option<u64>,
) -> PyResult<DischargeArrays<'py>> {
    let (packing, openings) = sized_packing_and_openings(&positions, &supports, scene, radii_from(&radii))?;
    let params = model_from(model)?.discharge_params().map_err(to_py)?;
    let recirculation = recirculation_from(recirculate, stop_after)?;
    let r = detach_interruptible(py, |interrupt| {
        crate::discharge::discharge(
            &packing,
            &openings,
            &params,
            &mut Rng::new(stream),
            interrupt,
            DischargeOptions { remove: &remove, recirculation, ..DischargeOptions::default() },
        )
    })?;
    discharge_arrays(py, &r)
}

/// The recirculation of a discharge's `recirculate` (a seed) and `stop_after`, checked.
fn recirculation_from(
    recirculate: Option<u64>,
    stop_after: Option<u64>,
) -> PyResult<Option<crate::kernel::Recirculation>> {
    if stop_after.is_some() && recirculate.is_none() {
        return Err(PyValueError::new_err(
            "stop_after needs recirculate (a seed): only a recirculating flow may never jam",
        ));
    }
    Ok(recirculate.map(|seed| crate::kernel::Recirculation { seed, stop_after }))
}

fn discharge_arrays<'py>(py: Python<'py>, r: &crate::DischargeResult) -> PyResult<DischargeArrays<'py>> {
    let info = deposit_info(py, &r.stats)?;
    // When each disk left, and when the flow stopped (a flow of avalanches' clock).
    info.set_item("exit_sweeps", r.exit_sweeps.iter().map(|&t| t as i64).collect::<Vec<_>>().into_pyarray(py))?;
    info.set_item("elapsed_sweeps", r.elapsed_sweeps)?;
    info.set_item("stopped", r.stopped)?;
    Ok((
        indices(py, &r.exited),
        indices(py, &r.kept),
        points_to_array(py, &r.packing.positions),
        supports_to_array(py, &r.packing.supports),
        r.jammed,
        indices(py, &r.blocking),
        r.blocking_span,
        info,
        opening_arrays(py, r),
    ))
}

fn opening_arrays<'py>(py: Python<'py>, r: &crate::DischargeResult) -> OpeningArrays<'py> {
    let mut offsets = vec![0i64];
    let mut members = Vec::new();
    for b in &r.blocking_arches {
        members.extend(b.members.iter().map(|&m| m as i64));
        offsets.push(members.len() as i64);
    }
    (
        indices(py, &r.exit_openings),
        points_to_array(py, &r.exit_positions),
        members.into_pyarray(py),
        offsets.into_pyarray(py),
        r.blocking_arches.iter().map(|b| b.span).collect::<Vec<_>>().into_pyarray(py),
    )
}

/// The groups of openings of a call: each a list of opening dicts ([`opening_from`]),
/// open at once, checked against a box `width` wide ([`Opening::check_all`]).
fn groups_from(groups: &[Vec<Bound<'_, PyDict>>], width: Option<f64>) -> PyResult<Vec<Vec<Opening>>> {
    let mut out = Vec::with_capacity(groups.len());
    for group in groups {
        let openings: Vec<Opening> = group.iter().map(opening_from).collect::<PyResult<_>>()?;
        if let Some(width) = width {
            Opening::check_all(&openings, width).map_err(to_py)?;
        } else if openings.is_empty() {
            return Err(PyValueError::new_err("a group of openings must hold at least one opening"));
        }
        out.push(openings);
    }
    Ok(out)
}

/// The state the random stream of a batch's discharge starts from: of packing `packing`
/// (its index in the whole set) through the group of openings `groups[item]` (the
/// openings open at once, each a list of opening dicts), by the scheme `scheme`
/// ([`DischargeStreams`]'s names), as [`discharge_batch`] draws it.
#[pyfunction]
pub(super) fn discharge_stream(
    seed: u64,
    packing: u64,
    groups: Vec<Vec<Bound<'_, PyDict>>>,
    item: usize,
    scheme: &str,
) -> PyResult<u64> {
    let groups = groups_from(&groups, None)?;
    let Some(group) = groups.get(item) else {
        return Err(PyValueError::new_err(format!("opening {item} of a list of {}", groups.len())));
    };
    let streams =
        BatchStreams { seed, first_packing: packing, scheme: DischargeStreams::parse(scheme).map_err(to_py)? };
    Ok(streams.rng_through(0, group, groups.len(), item).map_err(to_py)?.state())
}

/// Per-discharge arrays of a batch, each of shape (P, A): avalanche size, jammed (0/1),
/// blocking arch size, blocking arch span, moves; then of shape (P, A, M), M the
/// largest group: the avalanche by opening and whether each opening is blocked (0/1),
/// -1 past a group's openings.
type BatchArrays<'py> = (
    Bound<'py, PyArray2<i64>>,
    Bound<'py, PyArray2<i64>>,
    Bound<'py, PyArray2<i64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<i64>>,
    Bound<'py, PyArray3<i64>>,
    Bound<'py, PyArray3<i64>>,
);

/// One discharge per (packing, group of openings) pair, in parallel, under `model` (at
/// its discharge step); the packings, (P, N, 2) arrays of positions and supports, stand
/// in the closed box of `scene`, and each discharge opens every opening of one of
/// `groups` at once (lists of opening dicts, [`opening_from`]; a group of one is the
/// one-opening discharge, bit for bit). `streams = (seed, first_packing, scheme)`: the packings are those
/// of the whole set from `first_packing` on, and each discharge draws the stream
/// `scheme` gives it ([`BatchStreams`], [`crate::discharge_all`]). `radii` (P, N) are
/// the packings' disks' radii, or `None` when every packing has equal disks.
#[pyfunction]
#[pyo3(signature = (positions, supports, scene, groups, model, streams, threads, radii=None))]
#[allow(clippy::too_many_arguments)]
pub(super) fn discharge_batch<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray3<'py, f64>,
    supports: PyReadonlyArray3<'py, i64>,
    scene: &Bound<'py, PyDict>,
    groups: Vec<Vec<Bound<'py, PyDict>>>,
    model: &Bound<'py, PyDict>,
    streams: (u64, u64, String),
    threads: usize,
    radii: Option<PyReadonlyArray2<'py, f64>>,
) -> PyResult<BatchArrays<'py>> {
    let scene = scene_from(scene)?;
    if !scene.openings.is_empty() {
        return Err(PyValueError::new_err("discharge_batch takes the closed box; its openings are listed apart"));
    }
    let (pos, sup) = (positions.as_array(), supports.as_array());
    if pos.shape() != sup.shape() || pos.ndim() != 3 || pos.shape()[2] != 2 {
        return Err(PyValueError::new_err("positions and supports must both have shape (P, N, 2)"));
    }
    let radii = radii.as_ref().map(|r| r.as_array());
    if let Some(r) = &radii {
        if r.shape() != &pos.shape()[..2] {
            return Err(PyValueError::new_err(format!(
                "radii must have shape (P, N) = {:?}, got {:?}",
                &pos.shape()[..2],
                r.shape()
            )));
        }
    }
    let mut packings = Vec::with_capacity(pos.shape()[0]);
    for (i, (p, s)) in pos.outer_iter().zip(sup.outer_iter()).enumerate() {
        let (points, supports) = (points_from_view(p)?, supports_from_view(s)?);
        let packing = scene.packing(points, Some(supports), radii.as_ref().map(|r| r.row(i).to_vec()));
        packings.push(packing.map_err(to_py)?);
    }
    let params = model_from(model)?.discharge_params().map_err(to_py)?;
    let groups = groups_from(&groups, Some(scene.width))?;
    let (seed, first_packing, scheme) = streams;
    let streams = BatchStreams { seed, first_packing, scheme: DischargeStreams::parse(&scheme).map_err(to_py)? };
    let results = detach_interruptible(py, |interrupt| {
        crate::discharge_groups(&packings, &groups, &params, &streams, threads, interrupt)
    })?;
    let shape = (packings.len(), groups.len());
    let most = groups.iter().map(Vec::len).max().unwrap_or(0);
    let by_opening = |f: &dyn Fn(&crate::DischargeResult, usize) -> i64| {
        let values = results
            .iter()
            .flat_map(|r| (0..most).map(move |o| if o < r.blocking_arches.len() { f(r, o) } else { -1 }))
            .collect();
        Array3::from_shape_vec((shape.0, shape.1, most), values).expect("shape").into_pyarray(py)
    };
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
        by_opening(&|r, o| r.exit_openings.iter().filter(|&&e| e as usize == o).count() as i64),
        by_opening(&|r, o| !r.blocking_arches[o].members.is_empty() as i64),
    ))
}

/// Snapshots of one discharge through the openings of `scene` (all at once), its random stream
/// starting from the state `stream`: positions (F, N, 2) every `every` sweeps (start
/// and end included; exited disks where they left) and how many disks had left at each
/// (F,), then the discharge itself as [`discharge`] returns it (the same, bit for bit:
/// recording changes nothing). Either kernel, with the sweeps move order
/// ([`crate::kernel::Frames`]). `radii` (one per disk, or `None` for all 0.5) are the
/// disks' radii; the disks `remove` are taken out first, as [`discharge`] takes them (a
/// flow's avalanche after `unjam="remove"`: the frames start with them gone). With
/// `recirculate` (a seed) and `stop_after`, every disk out is put back above the free
/// surface while the silo flows and the openings close after `stop_after` disks out, as
/// [`discharge`] does (a flow's avalanche under `refill="continuous"`: a disk out is
/// where it came back, not where it left).
#[pyfunction]
#[pyo3(signature = (positions, supports, scene, model, stream, every, radii=None, remove=Vec::new(), recirculate=None, stop_after=None))]
#[allow(clippy::too_many_arguments)]
pub(super) fn discharge_frames<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    supports: PyReadonlyArray2<'py, i64>,
    scene: &Bound<'py, PyDict>,
    model: &Bound<'py, PyDict>,
    stream: u64,
    every: u64,
    radii: Option<PyReadonlyArray1<'py, f64>>,
    remove: Vec<u32>,
    recirculate: Option<u64>,
    stop_after: Option<u64>,
) -> PyResult<FrameArrays<'py>> {
    let (packing, openings) = sized_packing_and_openings(&positions, &supports, scene, radii_from(&radii))?;
    let params = model_from(model)?.discharge_params().map_err(to_py)?;
    let recirculation = recirculation_from(recirculate, stop_after)?;
    let (r, frames) = detach_interruptible(py, |interrupt| {
        let mut frames = Frames::every(every);
        let r = crate::discharge::discharge(
            &packing,
            &openings,
            &params,
            &mut Rng::new(stream),
            interrupt,
            DischargeOptions { frames: Some(&mut frames), remove: &remove, recirculation },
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

/// Deposits the packing of `positions` and `supports` in the closed box of `scene` (its
/// openings, if any, are ignored: the base is whole) under `model` at its discharge step,
/// keeping every support given: only the disks left unstable (no support, or one that
/// does not hold them) move, under the model's own rules. The random stream starts from
/// the state `stream`. A flow of avalanches drops the disks it puts back into the silo
/// this way, and lets a blasted region deposit again (`granjam.flow`). Returns the
/// positions, supports and the move counts.
#[pyfunction]
#[pyo3(signature = (positions, supports, scene, model, stream, radii=None))]
pub(super) fn settle<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    supports: PyReadonlyArray2<'py, i64>,
    scene: &Bound<'py, PyDict>,
    model: &Bound<'py, PyDict>,
    stream: u64,
    radii: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<super::deposition::PackingArrays<'py>> {
    let scene = scene_from(scene)?;
    let mut packing =
        packing_in(&scene, points_from(&positions)?, supports_from(&supports)?, radii_from(&radii)).map_err(to_py)?;
    let params = model_from(model)?.discharge_params().map_err(to_py)?;
    let stats =
        detach_interruptible(py, |interrupt| crate::deposit(&mut packing, &params, &mut Rng::new(stream), interrupt))?;
    Ok((points_to_array(py, &packing.positions), supports_to_array(py, &packing.supports), deposit_info(py, &stats)?))
}
