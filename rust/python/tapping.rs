//! Bindings of the tap and steady-state ensembles.

use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray2, PyArray3, PyReadonlyArray2};
use pyo3::prelude::*;

use pyo3::exceptions::PyValueError;
use pyo3::types::PyDict;

use super::convert::{points_from, points_to_array, supports_from, supports_to_array};
use super::deposition::{PackingArrays, deposit_info};
use super::detach_interruptible;
use super::errors::to_py;
use super::model::model_from;
use crate::ensemble::{ChainParams, ChainState, run_segments};
use crate::{Packing, Rng};

/// Taps the packing at `positions` under `model`: expansion by `amplitude`, Monte
/// Carlo disordering, deposition; returns positions, supports and counts.
#[pyfunction]
pub(super) fn tap<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    width: f64,
    amplitude: f64,
    model: &Bound<'py, PyDict>,
    seed: u64,
) -> PyResult<PackingArrays<'py>> {
    let points = points_from(&positions)?;
    let params = model_from(model)?.tap_params(amplitude).map_err(to_py)?;
    let (packing, stats) = detach_interruptible(py, |interrupt| {
        let mut packing = Packing::unsupported(width, points)?;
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

/// A value of the protocol dict, by name.
fn field<'py, T: FromPyObjectOwned<'py>>(protocol: &Bound<'py, PyDict>, key: &str) -> PyResult<T> {
    protocol
        .get_item(key)?
        .ok_or_else(|| PyValueError::new_err(format!("the protocol has no field {key:?}")))?
        .extract::<T>()
        .map_err(|_| PyValueError::new_err(format!("protocol field {key} has a value of the wrong kind or range")))
}

/// The chain parameters of `model` and the `protocol` dict (`n`, `width`, `amplitude`,
/// `equilibration_taps`, `production_taps`, `save_every`, `initial_packing`, `margin`).
fn chain_params(model: &Bound<'_, PyDict>, protocol: &Bound<'_, PyDict>) -> PyResult<ChainParams> {
    let params = ChainParams {
        n: field(protocol, "n")?,
        width: field(protocol, "width")?,
        tap: model_from(model)?.tap_params(field(protocol, "amplitude")?).map_err(to_py)?,
        equilibration_taps: field(protocol, "equilibration_taps")?,
        production_taps: field(protocol, "production_taps")?,
        save_every: field(protocol, "save_every")?,
        initial_packing: field(protocol, "initial_packing")?,
        margin: field(protocol, "margin")?,
    };
    params.check().map_err(to_py)?;
    Ok(params)
}

/// Runs tapping chains in parallel under `model`, as the `protocol` dict describes
/// them, each from its start in `starts` (`(replica, state)`, with state `None` for the
/// start of replica `replica`'s stream of `seed`, or `(tap, positions, supports,
/// rng_state)` to continue a chain) on to tap `until`. Returns saved positions (S, N,
/// 2), saved supports (S, N, 2), saved (replica, tap) pairs (S, 2), the series (rows:
/// replica, tap, phi, arches, arch_disks, moves) and each chain's final state, in the
/// order of `starts`. Segments continue a chain bit for bit.
#[pyfunction]
pub(super) fn chain_segments<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyDict>,
    protocol: &Bound<'py, PyDict>,
    seed: u64,
    starts: Vec<(u64, Option<StateArgs<'py>>)>,
    until: u32,
    threads: usize,
) -> PyResult<SegmentArrays<'py>> {
    let params = chain_params(model, protocol)?;
    let n = params.n;
    let mut begin = Vec::with_capacity(starts.len());
    for (replica, state) in starts {
        let state = match state {
            None => None,
            Some((tap, positions, supports, rng)) => {
                let packing =
                    Packing::new(params.width, points_from(&positions)?, supports_from(&supports)?).map_err(to_py)?;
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
