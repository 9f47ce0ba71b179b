//! Bindings of the arch finder.

use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::{packing_in, points_from, radii_from, supports_from};
use super::errors::to_py;
use super::scene::scene_from;

/// Flat member indices, offsets and spans of the arches of a packing.
type ArchArrays<'py> = (Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<f64>>);

/// Arches of a packing: flat member indices, offsets (len arches + 1) and spans.
#[pyfunction]
#[pyo3(signature = (positions, supports, scene, radii=None))]
pub(super) fn find_arches<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    supports: PyReadonlyArray2<'py, i64>,
    scene: &Bound<'py, PyDict>,
    radii: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<ArchArrays<'py>> {
    let scene = scene_from(scene)?;
    let packing =
        packing_in(&scene, points_from(&positions)?, supports_from(&supports)?, radii_from(&radii)).map_err(to_py)?;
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
