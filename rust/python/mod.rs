//! The PyO3 bindings (`granjam._core`): a thin layer that converts arrays, releases
//! the GIL around the core's work, polls Ctrl-C, and maps the core's errors.
//! Python-facing argument checking of types and dtypes lives in `python/granjam`.

mod convert;
mod errors;

use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray2, PyReadonlyArray3 as PyReadonly3};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use crate::ensemble::{ChainParams, discharge_all, run_replicas};
use crate::{DepositParams, DepositStats, MoveOrder, Opening, Packing, Point, Rng, Support, SupportLoss, TapParams, interrupt::Interrupt};
use convert::{points_from, points_to_array, supports_from, supports_to_array};
use errors::{DepositionStuckError, to_py};

/// Runs `work` with the GIL released on a helper thread while this (the calling, main)
/// thread polls Python's signal handlers every 50 ms; Ctrl-C raises a flag that `work`
/// sees through its [`Interrupt`], so it stops and KeyboardInterrupt is raised. A panic
/// in `work` becomes a RuntimeError instead of crossing the boundary.
fn detach_interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&dyn Interrupt) -> crate::Result<T> + Send,
) -> PyResult<T> {
    let stop = AtomicBool::new(false);
    let stopped = || stop.load(Ordering::Relaxed);
    let outcome = py.detach(|| {
        std::thread::scope(|scope| {
            let (tx, rx) = mpsc::channel();
            let worker = scope.spawn(move || {
                let result = work(&stopped);
                let _ = tx.send(());
                result
            });
            while let Err(mpsc::RecvTimeoutError::Timeout) = rx.recv_timeout(Duration::from_millis(50)) {
                if Python::attach(|py| py.check_signals().is_err()) {
                    stop.store(true, Ordering::Relaxed);
                }
            }
            worker.join()
        })
    });
    match outcome {
        Ok(result) => result.map_err(to_py),
        Err(_) => Err(PyRuntimeError::new_err("internal error: the granjam core panicked (please report)")),
    }
}

/// Positions, supports and move counts of a packing produced by the core.
type PackingArrays<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i64>>, Bound<'py, PyDict>);

/// Flat member indices, offsets and spans of the arches of a packing.
type ArchArrays<'py> = (Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<f64>>);

/// `n` non-overlapping centres placed at random in a box `width` wide.
#[pyfunction]
#[pyo3(signature = (n, width, seed, packing))]
fn random_initial<'py>(
    py: Python<'py>,
    n: usize,
    width: f64,
    seed: u64,
    packing: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let points = detach_interruptible(py, |_| crate::random_initial(n, width, packing, &mut Rng::new(seed)))?;
    Ok(points_to_array(py, &points))
}

/// Deposits disks from `positions` (all supports cleared); returns the final
/// positions, supports and a dict of move counts.
#[pyfunction]
#[pyo3(signature = (positions, width, delta, seed, max_moves_per_disk=None, move_order="sweeps", support_loss="keep"))]
#[allow(clippy::too_many_arguments)]
fn deposit<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    width: f64,
    delta: f64,
    seed: u64,
    max_moves_per_disk: Option<u64>,
    move_order: &str,
    support_loss: &str,
) -> PyResult<PackingArrays<'py>> {
    let points = points_from(&positions)?;
    let params = deposit_params(delta, move_order, support_loss, max_moves_per_disk)?;
    let (packing, stats) = detach_interruptible(py, |interrupt| {
        let mut packing = Packing::unsupported(width, points)?;
        let stats = crate::deposit(&mut packing, &params, &mut Rng::new(seed), interrupt)?;
        Ok((packing, stats))
    })?;
    Ok((points_to_array(py, &packing.positions), supports_to_array(py, &packing.supports), deposit_info(py, &stats)?))
}

/// Deposition parameters from Python's values; unknown rule names are ValueError.
fn deposit_params(delta: f64, move_order: &str, support_loss: &str, max_moves_per_disk: Option<u64>) -> PyResult<DepositParams> {
    let mut params = DepositParams::new(delta).map_err(to_py)?;
    params.max_moves_per_disk = max_moves_per_disk;
    params.rules.move_order = match move_order {
        "sweeps" => MoveOrder::Sweeps,
        "random" => MoveOrder::RandomPick,
        other => return Err(PyValueError::new_err(format!("move_order must be 'sweeps' or 'random', got {other:?}"))),
    };
    params.rules.support_loss = match support_loss {
        "keep" => SupportLoss::KeepOther,
        "fall" => SupportLoss::Fall,
        other => return Err(PyValueError::new_err(format!("support_loss must be 'keep' or 'fall', got {other:?}"))),
    };
    Ok(params)
}

fn deposit_info<'py>(py: Python<'py>, stats: &DepositStats) -> PyResult<Bound<'py, PyDict>> {
    let info = PyDict::new(py);
    info.set_item("moves", stats.moves)?;
    info.set_item("falls", stats.falls)?;
    info.set_item("rolls", stats.rolls)?;
    info.set_item("zero_moves", stats.zero_moves)?;
    info.set_item("sweeps", stats.sweeps)?;
    info.set_item("max_moves_of_a_disk", stats.max_moves_of_a_disk)?;
    Ok(info)
}

/// Taps the packing at `positions`: expansion by `amplitude`, `mc_loops` Monte Carlo
/// loops, deposition; returns positions, supports and counts.
#[pyfunction]
#[pyo3(signature = (positions, width, amplitude, mc_loops, delta, scale_from, seed, move_order="sweeps", support_loss="keep"))]
#[allow(clippy::too_many_arguments)]
fn tap<'py>(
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
) -> PyResult<PackingArrays<'py>> {
    let points = points_from(&positions)?;
    let params = TapParams { amplitude, mc_loops, scale_from, deposit: deposit_params(delta, move_order, support_loss, None)? };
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
#[pyo3(signature = (n, width, amplitude, mc_loops, delta, scale_from, equilibration_taps, production_taps, save_every, initial_packing, margin, replicas, seed, threads, move_order="sweeps", support_loss="keep"))]
#[allow(clippy::too_many_arguments)]
fn steady_state<'py>(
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
) -> PyResult<EnsembleArrays<'py>> {
    let params = ChainParams {
        n,
        width,
        tap: TapParams { amplitude, mc_loops, scale_from, deposit: deposit_params(delta, move_order, support_loss, None)? },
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

/// Arches of a packing: flat member indices, offsets (len arches + 1) and spans.
#[pyfunction]
fn find_arches<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    supports: PyReadonlyArray2<'py, i64>,
    width: f64,
) -> PyResult<ArchArrays<'py>> {
    let packing = Packing::new(width, points_from(&positions)?, supports_from(&supports)?).map_err(to_py)?;
    let arches = crate::find_arches(&packing);
    let mut members = Vec::new();
    let mut offsets = vec![0i64];
    for a in &arches {
        members.extend(a.members.iter().map(|&m| m as i64));
        offsets.push(members.len() as i64);
    }
    let spans: Vec<f64> = arches.iter().map(|a| a.span).collect();
    Ok((members.into_pyarray(py), offsets.into_pyarray(py), spans.into_pyarray(py)))
}

/// The bulk window `(x0, x1, y0, y1)` of a packing, or None.
#[pyfunction]
fn bulk_window(positions: PyReadonlyArray2<'_, f64>, width: f64, margin: f64) -> PyResult<Option<(f64, f64, f64, f64)>> {
    Ok(crate::packing_fraction::bulk_window(&points_from(&positions)?, width, margin))
}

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

fn indices<'py>(py: Python<'py>, v: &[u32]) -> Bound<'py, PyArray1<i64>> {
    v.iter().map(|&i| i as i64).collect::<Vec<_>>().into_pyarray(py)
}

/// Opens a gap of width `aperture` centred at `center` under a deposited packing and lets
/// it flow until every remaining disk is stable.
#[pyfunction]
#[pyo3(signature = (positions, supports, width, aperture, center, delta, seed, move_order="sweeps", support_loss="keep", remove=Vec::new()))]
#[allow(clippy::too_many_arguments)]
fn discharge<'py>(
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
    remove: Vec<u32>,
) -> PyResult<DischargeArrays<'py>> {
    let points = points_from(&positions)?;
    let supports = supports_from(&supports)?;
    let params = deposit_params(delta, move_order, support_loss, None)?;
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
#[pyo3(signature = (positions, supports, width, apertures, center, delta, seed, threads, move_order="sweeps", support_loss="keep"))]
#[allow(clippy::too_many_arguments)]
fn discharge_batch<'py>(
    py: Python<'py>,
    positions: PyReadonly3<'py, f64>,
    supports: PyReadonly3<'py, i64>,
    width: f64,
    apertures: Vec<f64>,
    center: f64,
    delta: f64,
    seed: u64,
    threads: usize,
    move_order: &str,
    support_loss: &str,
) -> PyResult<BatchArrays<'py>> {
    let (pos, sup) = (positions.as_array(), supports.as_array());
    if pos.shape() != sup.shape() || pos.ndim() != 3 || pos.shape()[2] != 2 {
        return Err(PyValueError::new_err("positions and supports must both have shape (P, N, 2)"));
    }
    let mut packings = Vec::with_capacity(pos.shape()[0]);
    for (p, s) in pos.outer_iter().zip(sup.outer_iter()) {
        let points: Vec<Point> = p.rows().into_iter().map(|r| Point::new(r[0], r[1])).collect();
        let supports = s
            .rows()
            .into_iter()
            .map(|r| match (Support::from_code(r[0]), Support::from_code(r[1])) {
                (Some(a), Some(b)) => Ok([a, b]),
                _ => Err(PyValueError::new_err("unknown support code")),
            })
            .collect::<PyResult<Vec<_>>>()?;
        packings.push(Packing::new(width, points, supports).map_err(to_py)?);
    }
    let params = deposit_params(delta, move_order, support_loss, None)?;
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

/// Raises ValueError unless the arrays form a valid packing (with `deposited`, a
/// valid deposit).
#[pyfunction]
fn check_packing(
    py: Python<'_>,
    positions: PyReadonlyArray2<'_, f64>,
    supports: PyReadonlyArray2<'_, i64>,
    width: f64,
    deposited: bool,
) -> PyResult<()> {
    let points = points_from(&positions)?;
    let supports = supports_from(&supports)?;
    py.detach(|| {
        let packing = Packing::new(width, points, supports)?;
        if deposited { packing.check_deposited() } else { Ok(()) }
    })
    .map_err(to_py)
}

/// Total disk area inside the window `(x0, x1, y0, y1)` over the window's area.
#[pyfunction]
fn packing_fraction(positions: PyReadonlyArray2<'_, f64>, x0: f64, x1: f64, y0: f64, y1: f64) -> PyResult<f64> {
    let points = points_from(&positions)?;
    Ok(crate::packing_fraction::packing_fraction(&points, x0, x1, y0, y1))
}

/// The granjam simulation core.
#[pymodule]
#[pyo3(name = "_core")]
fn core_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("NONE", Support::NONE_CODE)?;
    m.add("BASE", Support::BASE_CODE)?;
    m.add("LEFT_WALL", Support::LEFT_WALL_CODE)?;
    m.add("RIGHT_WALL", Support::RIGHT_WALL_CODE)?;
    m.add("CONTACT_TOL", crate::geometry::CONTACT_TOL)?;
    m.add("ZERO_MOVE", crate::geometry::ZERO_MOVE)?;
    m.add("DepositionStuckError", m.py().get_type::<DepositionStuckError>())?;
    m.add_function(wrap_pyfunction!(random_initial, m)?)?;
    m.add_function(wrap_pyfunction!(deposit, m)?)?;
    m.add_function(wrap_pyfunction!(check_packing, m)?)?;
    m.add_function(wrap_pyfunction!(packing_fraction, m)?)?;
    m.add_function(wrap_pyfunction!(tap, m)?)?;
    m.add_function(wrap_pyfunction!(steady_state, m)?)?;
    m.add_function(wrap_pyfunction!(find_arches, m)?)?;
    m.add_function(wrap_pyfunction!(bulk_window, m)?)?;
    m.add_function(wrap_pyfunction!(discharge, m)?)?;
    m.add_function(wrap_pyfunction!(discharge_batch, m)?)?;
    Ok(())
}
