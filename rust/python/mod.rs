//! The PyO3 bindings (`granjam._core`): a thin layer that converts arrays, releases
//! the GIL around the core's work, polls Ctrl-C, and maps the core's errors. One file
//! per part of the core; Python-facing checks of types and dtypes live in
//! `python/granjam`.

mod arches;
mod build_info;
mod convert;
mod deposition;
mod discharge;
mod errors;
mod model;
mod scene;
mod tapping;

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use crate::{Support, interrupt::Interrupt};
use errors::{DepositionStuckError, to_py};

/// Runs `work` with the GIL released on a helper thread while this (the calling, main)
/// thread polls Python's signal handlers every 50 ms; Ctrl-C raises a flag that `work`
/// sees through its [`Interrupt`], so it stops and KeyboardInterrupt is raised. A panic
/// in `work` becomes a RuntimeError instead of crossing the boundary.
///
/// The exception the signal handler raised (KeyboardInterrupt, or whatever a custom
/// handler raises) is the one re-raised, and it wins over whatever `work` returned: a
/// computation that ignores the flag, or that finishes between the signal and its next
/// poll, must not swallow the user's Ctrl-C (issue 11, F8).
fn detach_interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&dyn Interrupt) -> crate::Result<T> + Send,
) -> PyResult<T> {
    let stop = AtomicBool::new(false);
    let stopped = || stop.load(Ordering::Relaxed);
    let (outcome, signal) = py.detach(|| {
        std::thread::scope(|scope| {
            let (tx, rx) = mpsc::channel();
            let worker = scope.spawn(move || {
                let result = work(&stopped);
                let _ = tx.send(());
                result
            });
            let mut signal: Option<PyErr> = None;
            while let Err(mpsc::RecvTimeoutError::Timeout) = rx.recv_timeout(Duration::from_millis(50)) {
                if signal.is_none() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        signal = Some(e);
                        stop.store(true, Ordering::Relaxed);
                    }
                }
            }
            (worker.join(), signal)
        })
    });
    if let Some(e) = signal {
        return Err(e);
    }
    match outcome {
        Ok(result) => result.map_err(to_py),
        Err(_) => Err(PyRuntimeError::new_err("internal error: the granjam core panicked (please report)")),
    }
}

/// The granjam simulation core.
#[pymodule]
#[pyo3(name = "_core")]
fn core_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("NONE", Support::NONE_CODE)?;
    m.add("BASE", Support::BASE_CODE)?;
    m.add("LEFT_WALL", Support::LEFT_WALL_CODE)?;
    m.add("RIGHT_WALL", Support::RIGHT_WALL_CODE)?;
    m.add("FIRST_OBSTACLE", Support::FIRST_OBSTACLE_CODE)?;
    m.add("FIRST_WALL", Support::FIRST_WALL_CODE)?;
    m.add("MAX_OBSTACLE_RADIUS", crate::MAX_OBSTACLE_RADIUS)?;
    m.add("MAX_WALLS", crate::MAX_WALLS)?;
    m.add("MAX_OBSTACLES", crate::MAX_OBSTACLES)?;
    m.add("MAX_POLYGON_VERTICES", crate::MAX_POLYGON_VERTICES)?;
    m.add("CONTACT_TOL", crate::geometry::CONTACT_TOL)?;
    m.add("ZERO_MOVE", crate::geometry::ZERO_MOVE)?;
    m.add("DepositionStuckError", m.py().get_type::<DepositionStuckError>())?;
    m.add("MAX_MC_LOOPS", crate::rules::MAX_MC_LOOPS)?;
    m.add("MODEL_CHOICES", model::model_choices(m.py())?)?;
    m.add_function(wrap_pyfunction!(build_info::build_info, m)?)?;
    m.add_function(wrap_pyfunction!(model::default_model, m)?)?;
    m.add_function(wrap_pyfunction!(model::check_model, m)?)?;
    m.add_function(wrap_pyfunction!(scene::default_protocol, m)?)?;
    m.add_function(wrap_pyfunction!(scene::check_protocol, m)?)?;
    m.add_function(wrap_pyfunction!(scene::check_scene, m)?)?;
    m.add_function(wrap_pyfunction!(deposition::random_initial, m)?)?;
    m.add_function(wrap_pyfunction!(deposition::deposit, m)?)?;
    m.add_function(wrap_pyfunction!(deposition::check_packing, m)?)?;
    m.add_function(wrap_pyfunction!(deposition::packing_fraction, m)?)?;
    m.add_function(wrap_pyfunction!(tapping::tap, m)?)?;
    m.add_function(wrap_pyfunction!(tapping::chain_segments, m)?)?;
    m.add_function(wrap_pyfunction!(arches::find_arches, m)?)?;
    m.add_function(wrap_pyfunction!(deposition::bulk_window, m)?)?;
    m.add_function(wrap_pyfunction!(discharge::discharge, m)?)?;
    m.add_function(wrap_pyfunction!(discharge::discharge_batch, m)?)?;
    m.add_function(wrap_pyfunction!(discharge::discharge_stream, m)?)?;
    m.add_function(wrap_pyfunction!(discharge::discharge_frames, m)?)?;
    m.add_function(wrap_pyfunction!(discharge::settle, m)?)?;
    Ok(())
}
