//! The PyO3 bindings (`granjam._core`): a thin layer that converts arrays, releases
//! the GIL around the core's work, polls Ctrl-C, and maps the core's errors.
//! Python-facing argument checking of types and dtypes lives in `python/granjam`.

mod convert;
mod errors;

use numpy::{PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{DepositParams, Packing, Rng, Support, interrupt::Interrupt};
use convert::{points_from, points_to_array, supports_from, supports_to_array};
use errors::{DepositionStuckError, to_py};

/// Polls Python's signal handlers from inside `Python::detach`, so Ctrl-C stops a
/// long core call with KeyboardInterrupt.
struct PythonSignals;

impl Interrupt for PythonSignals {
    fn interrupted(&self) -> bool {
        Python::attach(|py| py.check_signals().is_err())
    }
}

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
    let points = py
        .detach(|| crate::random_initial(n, width, packing, &mut Rng::new(seed)))
        .map_err(to_py)?;
    Ok(points_to_array(py, &points))
}

/// Deposits disks from `positions` (all supports cleared); returns the final
/// positions, supports and a dict of move counts.
#[pyfunction]
#[pyo3(signature = (positions, width, delta, seed, max_moves_per_disk=None))]
fn deposit<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    width: f64,
    delta: f64,
    seed: u64,
    max_moves_per_disk: Option<u64>,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i64>>, Bound<'py, PyDict>)> {
    let points = points_from(&positions)?;
    let mut params = DepositParams::new(delta).map_err(to_py)?;
    params.max_moves_per_disk = max_moves_per_disk;
    let (packing, stats) = py
        .detach(|| {
            let mut packing = Packing::unsupported(width, points)?;
            let stats = crate::deposit(&mut packing, &params, &mut Rng::new(seed), &PythonSignals)?;
            Ok((packing, stats))
        })
        .map_err(to_py)?;
    let info = PyDict::new(py);
    info.set_item("moves", stats.moves)?;
    info.set_item("falls", stats.falls)?;
    info.set_item("rolls", stats.rolls)?;
    info.set_item("zero_moves", stats.zero_moves)?;
    info.set_item("sweeps", stats.sweeps)?;
    info.set_item("max_moves_of_a_disk", stats.max_moves_of_a_disk)?;
    Ok((points_to_array(py, &packing.positions), supports_to_array(py, &packing.supports), info))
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
    Ok(())
}
