//! The one place where the core's [`Error`] becomes a Python exception.

use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use crate::Error;

pyo3::create_exception!(
    granjam,
    DepositionStuckError,
    PyRuntimeError,
    "A disk exceeded the move cap: the deposition did not settle (a bug worth reporting)."
);

/// Bad values are ValueError, a stuck deposition is DepositionStuckError (a
/// RuntimeError), an interrupt is KeyboardInterrupt.
pub fn to_py(error: Error) -> PyErr {
    match error {
        Error::InvalidParameter(_) | Error::InvalidPacking { .. } => PyValueError::new_err(error.to_string()),
        Error::Stuck { .. } => DepositionStuckError::new_err(error.to_string()),
        Error::Interrupted => PyKeyboardInterrupt::new_err("interrupted"),
    }
}
