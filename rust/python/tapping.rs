//! Bindings of the tap and steady-state ensembles.

use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use pyo3::exceptions::PyValueError;
use pyo3::types::PyDict;

use super::convert::{packing_in, points_from, points_to_array, radii_from, supports_from, supports_to_array};
use super::deposition::{PackingArrays, deposit_info};
use super::detach_interruptible;
use super::errors::to_py;
use super::model::model_from;
use super::scene::{protocol_from, scene_from};
use crate::ensemble::{ChainParams, ChainState, run_segments};
use crate::{Packing, Rng};

/// Taps the packing at `positions` in the box of `scene` under `model`: expansion by `amplitude`, Monte
/// Carlo disordering, deposition; returns positions, supports and counts.
/// `radii` (one per disk, or `None` for all 0.5) are the disks' radii.
#[pyfunction]
#[pyo3(signature = (positions, scene, amplitude, model, seed, radii=None))]
pub(super) fn tap<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    scene: &Bound<'py, PyDict>,
    amplitude: f64,
    model: &Bound<'py, PyDict>,
    seed: u64,
    radii: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<PackingArrays<'py>> {
    let scene = scene_from(scene)?;
    let points = points_from(&positions)?;
    let radii = radii_from(&radii);
    let params = model_from(model)?.tap_params(amplitude).map_err(to_py)?;
    let (packing, stats) = detach_interruptible(py, |interrupt| {
        let n = points.len();
        let mut packing = packing_in(&scene, points, vec![[crate::Support::None; 2]; n], radii)?;
        let stats = crate::tap(&mut packing, &params, &mut Rng::new(seed), interrupt)?;
        Ok((packing, stats))
    })?;
    let info = deposit_info(py, &stats.deposit)?;
    info.set_item("mc_accepted", stats.mc_accepted)?;
    info.set_item("mc_rejected", stats.mc_rejected)?;
    Ok((points_to_array(py, &packing.positions), supports_to_array(py, &packing.supports), info))
}

/// Saved packings and per-tap series of a set of chain segments, and the states they end in.
type SegmentArrays<'py> = (
    Bound<'py, PyArray3<f64>>,
    Bound<'py, PyArray3<i64>>,
    Bound<'py, PyArray2<i64>>,
    Bound<'py, PyArray2<f64>>,
    Vec<StateArrays<'py>>,
);

/// A chain state as Python holds it: `(tap, positions, supports, rng_state)`.
type StateArrays<'py> = (u32, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i64>>, u64);

/// A chain state handed in by Python: `(tap, positions, supports, rng_state)`.
type StateArgs<'py> = (u32, PyReadonlyArray2<'py, f64>, PyReadonlyArray2<'py, i64>, u64);

/// The chain parameters of `model`, `scene` and `protocol` (the one converter of each)
/// at tap amplitude `amplitude`.
fn chain_params(
    model: &Bound<'_, PyDict>,
    scene: &Bound<'_, PyDict>,
    protocol: &Bound<'_, PyDict>,
    amplitude: f64,
    radii: Option<Vec<f64>>,
) -> PyResult<ChainParams> {
    let scene = scene_from(scene)?;
    let params = ChainParams {
        protocol: protocol_from(protocol)?,
        width: scene.width,
        bodies: scene.bodies,
        tap: model_from(model)?.tap_params(amplitude).map_err(to_py)?,
        radii,
    };
    params.check().map_err(to_py)?;
    Ok(params)
}

/// Runs tapping chains at tap amplitude `amplitude` in parallel under `model`, in the
/// box of `scene`, as `protocol` describes them, each from its start in `starts`
/// (`(replica, state)`, with state `None` for the start of replica `replica`'s stream
/// of the protocol's seed, or `(tap, positions, supports,
/// rng_state)` to continue a chain) on to tap `until`; `radii` (one per disk, or `None`
/// for equal disks) are the chains' disks' radii, kept through every tap. Returns saved positions (S, N,
/// 2), saved supports (S, N, 2), saved (replica, tap) pairs (S, 2), the series (rows:
/// replica, tap, phi, arches, arch_disks, moves) and each chain's final state, in the
/// order of `starts`. Segments continue a chain bit for bit.
#[pyfunction]
#[pyo3(signature = (model, scene, protocol, amplitude, starts, until, threads, radii=None))]
#[allow(clippy::too_many_arguments)]
pub(super) fn chain_segments<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyDict>,
    scene: &Bound<'py, PyDict>,
    protocol: &Bound<'py, PyDict>,
    amplitude: f64,
    starts: Vec<(u64, Option<StateArgs<'py>>)>,
    until: u32,
    threads: usize,
    radii: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<SegmentArrays<'py>> {
    let params = chain_params(model, scene, protocol, amplitude, radii_from(&radii))?;
    let (n, seed) = (params.protocol.n, params.protocol.seed);
    let mut begin = Vec::with_capacity(starts.len());
    for (replica, state) in starts {
        let state = match state {
            None => None,
            Some((tap, positions, supports, rng)) => {
                let (positions, supports) = (points_from(&positions)?, supports_from(&supports)?);
                if positions.len() != n {
                    return Err(PyValueError::new_err(format!(
                        "the state of replica {replica} has {} disks, the protocol {n}",
                        positions.len()
                    )));
                }
                let packing = params.packing(positions, supports).map_err(to_py)?;
                if packing.len() != n {
                    return Err(PyValueError::new_err(format!(
                        "the state of replica {replica} has {} disks, the protocol {n}",
                        packing.len()
                    )));
                }
                Some(ChainState { tap, packing, rng: Rng::new(rng) })
            }
        };
        begin.push((replica, state));
    }
    let replicas: Vec<u64> = begin.iter().map(|(r, _)| *r).collect();
    let chains = detach_interruptible(py, |interrupt| run_segments(&params, seed, begin, until, threads, interrupt))?;
    let saved: Vec<(u64, u32, &Packing)> =
        chains.iter().zip(&replicas).flat_map(|((c, _), &r)| c.saved.iter().map(move |(t, p)| (r, *t, p))).collect();
    let mut pos = Vec::with_capacity(saved.len() * n * 2);
    let mut sup = Vec::with_capacity(saved.len() * n * 2);
    let mut ids = Vec::with_capacity(saved.len() * 2);
    for (r, t, p) in &saved {
        pos.extend(p.positions.iter().flat_map(|q| [q.x, q.y]));
        sup.extend(p.supports.iter().flat_map(|s| [s[0].code(), s[1].code()]));
        ids.extend([*r as i64, *t as i64]);
    }
    let mut series = Vec::new();
    let mut rows = 0;
    for ((c, _), &r) in chains.iter().zip(&replicas) {
        for rec in &c.series {
            series.extend([
                r as f64,
                rec.tap as f64,
                rec.phi,
                rec.arches as f64,
                rec.arch_disks as f64,
                rec.moves as f64,
            ]);
            rows += 1;
        }
    }
    let states = chains
        .iter()
        .map(|(_, s)| {
            (
                s.tap,
                points_to_array(py, &s.packing.positions),
                supports_to_array(py, &s.packing.supports),
                s.rng.state(),
            )
        })
        .collect();
    Ok((
        Array3::from_shape_vec((saved.len(), n, 2), pos).expect("shape").into_pyarray(py),
        Array3::from_shape_vec((saved.len(), n, 2), sup).expect("shape").into_pyarray(py),
        Array2::from_shape_vec((saved.len(), 2), ids).expect("shape").into_pyarray(py),
        Array2::from_shape_vec((rows, 6), series).expect("shape").into_pyarray(py),
        states,
    ))
}
