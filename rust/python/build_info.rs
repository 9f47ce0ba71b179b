//! What the extension was built from: the git commit and dirty flag that `build.rs`
//! stamped into it at compile time, for the provenance of studies run from a
//! non-editable install (`python/granjam/_build.py` reads it).

use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The commit the extension was compiled from, or None when it was built outside a git
/// checkout (a source distribution without `GRANJAM_GIT_COMMIT` set).
const GIT_COMMIT: Option<&str> = option_env!("GRANJAM_GIT_COMMIT");

/// "true" or "false": whether tracked files differed from that commit when the build
/// script last ran; None when unknown.
const GIT_DIRTY: Option<&str> = option_env!("GRANJAM_GIT_DIRTY");

/// `{"git_commit": str | None, "git_dirty": bool | None, "version": str}`, fixed at
/// build time.
#[pyfunction]
pub fn build_info(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let info = PyDict::new(py);
    info.set_item("git_commit", GIT_COMMIT)?;
    info.set_item("git_dirty", GIT_DIRTY.map(|flag| flag == "true"))?;
    info.set_item("version", env!("CARGO_PKG_VERSION"))?;
    Ok(info)
}
