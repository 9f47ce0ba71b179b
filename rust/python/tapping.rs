//! Bindings of the tap and steady-state ensembles.

use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray2, PyArray3, PyReadonlyArray2};
use pyo3::prelude::*;

use super::convert::{points_from, points_to_array, supports_to_array};
use super::deposition::{PackingArrays, deposit_info, deposit_params};
use super::detach_interruptible;
use crate::ensemble::{ChainParams, run_replicas};
use crate::{Packing, Rng, TapParams};

/// Taps the packing at `positions`: expansion by `amplitude`, `mc_loops` Monte Carlo
/// loops, deposition; returns positions, supports and counts.
#[pyfunction]
#[pyo3(signature = (positions, width, amplitude, mc_loops, delta, scale_from, seed, move_order="sweeps", support_loss="keep", kernel="plain"))]
#[allow(clippy::too_many_arguments)]
pub(super) fn tap<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    width: f64,
    amplitude: f64,
    mc_loops: u32,
    delta: f64,
    scale_from: f64,
    seed: u64,
    move_order: &str,
    support_loss: &str,
    kernel: &str,
) -> PyResult<PackingArrays<'py>> {
    let points = points_from(&positions)?;
    let params = TapParams { amplitude, mc_loops, scale_from, deposit: deposit_params(delta, move_order, support_loss, kernel, None)? };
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

/// Saved packings and per-tap series of `replicas` tapping chains.
type EnsembleArrays<'py> = (
    Bound<'py, PyArray3<f64>>,
    Bound<'py, PyArray3<i64>>,
    Bound<'py, PyArray2<i64>>,
    Bound<'py, PyArray2<f64>>,
);

/// Runs `replicas` tapping chains in parallel. Returns saved positions (R*S, N, 2),
/// saved supports (R*S, N, 2), saved (replica, tap) pairs (R*S, 2), and the series
/// (rows: replica, tap, phi, arches, arch_disks, moves).
#[pyfunction]
#[pyo3(signature = (n, width, amplitude, mc_loops, delta, scale_from, equilibration_taps, production_taps, save_every, initial_packing, margin, replicas, seed, threads, move_order="sweeps", support_loss="keep", kernel="plain"))]
#[allow(clippy::too_many_arguments)]
pub(super) fn steady_state<'py>(
    py: Python<'py>,
    n: usize,
    width: f64,
    amplitude: f64,
    mc_loops: u32,
    delta: f64,
    scale_from: f64,
    equilibration_taps: u32,
    production_taps: u32,
    save_every: u32,
    initial_packing: f64,
    margin: f64,
    replicas: usize,
    seed: u64,
    threads: usize,
    move_order: &str,
    support_loss: &str,
    kernel: &str,
) -> PyResult<EnsembleArrays<'py>> {
    let params = ChainParams {
        n,
        width,
        tap: TapParams { amplitude, mc_loops, scale_from, deposit: deposit_params(delta, move_order, support_loss, kernel, None)? },
        equilibration_taps,
        production_taps,
        save_every,
        initial_packing,
        margin,
    };
    let chains = detach_interruptible(py, |interrupt| run_replicas(&params, seed, replicas, threads, interrupt))?;
    let saved: Vec<(usize, u32, &Packing)> =
        chains.iter().enumerate().flat_map(|(r, c)| c.saved.iter().map(move |(t, p)| (r, *t, p))).collect();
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
    for (r, c) in chains.iter().enumerate() {
        for rec in &c.series {
            series.extend([r as f64, rec.tap as f64, rec.phi, rec.arches as f64, rec.arch_disks as f64, rec.moves as f64]);
            rows += 1;
        }
    }
    let shape = |len: usize, cols: usize| (len, cols);
    Ok((
        Array3::from_shape_vec((saved.len(), n, 2), pos).expect("shape").into_pyarray(py),
        Array3::from_shape_vec((saved.len(), n, 2), sup).expect("shape").into_pyarray(py),
        Array2::from_shape_vec(shape(saved.len(), 2), ids).expect("shape").into_pyarray(py),
        Array2::from_shape_vec(shape(rows, 6), series).expect("shape").into_pyarray(py),
    ))
}
