//! The one converter of the scene and the protocol: Python dicts of plain values (what
//! `granjam.Scene.to_dict()` and `granjam.Protocol.to_dict()` make) become a [`Scene`]
//! and a [`Protocol`], checked. Every binding takes them this way; no binding reads a
//! box width, an opening or a protocol field from anywhere else.

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use super::errors::to_py;
use crate::{FixedBodies, Obstacle, Opening, Polygon, Protocol, Scene, Wall};

fn item<'py>(dict: &Bound<'py, PyDict>, what: &str, key: &str) -> PyResult<Bound<'py, PyAny>> {
    dict.get_item(key)?.ok_or_else(|| PyValueError::new_err(format!("the {what} has no field {key:?}")))
}

fn value<'py, T: FromPyObjectOwned<'py>>(dict: &Bound<'py, PyDict>, what: &str, key: &str) -> PyResult<T> {
    item(dict, what, key)?
        .extract::<T>()
        .map_err(|_| PyTypeError::new_err(format!("{what} field {key} has a value of the wrong type or range")))
}

fn only_fields(dict: &Bound<'_, PyDict>, what: &str, fields: &[&str]) -> PyResult<()> {
    for key in dict.keys() {
        let key: String = key.extract()?;
        if !fields.contains(&key.as_str()) {
            return Err(PyValueError::new_err(format!("unknown {what} field {key:?}; the fields are {fields:?}")));
        }
    }
    Ok(())
}

/// An opening dict `{"width": D, "center": c}`, unchecked (the scene checks it).
pub fn opening_from(dict: &Bound<'_, PyDict>) -> PyResult<Opening> {
    only_fields(dict, "opening", &["width", "center"])?;
    Ok(Opening { aperture: value(dict, "opening", "width")?, center: value(dict, "opening", "center")? })
}

/// An obstacle dict `{"x": x, "y": y, "radius": R}`, unchecked (the scene checks it).
pub fn obstacle_from(dict: &Bound<'_, PyDict>) -> PyResult<Obstacle> {
    only_fields(dict, "obstacle", &["x", "y", "radius"])?;
    let what = "obstacle";
    Ok(Obstacle::new(value(dict, what, "x")?, value(dict, what, "y")?, value(dict, what, "radius")?))
}

/// A wall dict `{"a": [x, y], "b": [x, y]}`, unchecked (the scene checks it).
pub fn wall_from(dict: &Bound<'_, PyDict>) -> PyResult<Wall> {
    only_fields(dict, "wall", &["a", "b"])?;
    let end = |key: &str| -> PyResult<(f64, f64)> {
        match value::<Vec<f64>>(dict, "wall", key)?.as_slice() {
            [x, y] => Ok((*x, *y)),
            _ => Err(PyValueError::new_err(format!("wall field {key} must be a point (x, y)"))),
        }
    };
    let (a, b) = (end("a")?, end("b")?);
    Ok(Wall::new(a.0, a.1, b.0, b.1))
}

/// A polygon dict `{"vertices": [[x, y], ...]}`, unchecked (the scene checks it). The
/// count is bounded before the vertices are converted.
pub fn polygon_from(dict: &Bound<'_, PyDict>) -> PyResult<Polygon> {
    only_fields(dict, "polygon", &["vertices"])?;
    let list = item(dict, "polygon", "vertices")?;
    let list = list
        .cast::<PyList>()
        .map_err(|_| PyTypeError::new_err("polygon field vertices must be a list of points (x, y)"))?;
    if list.len() > crate::MAX_POLYGON_VERTICES {
        return Err(PyValueError::new_err(format!(
            "a polygon has at most {} vertices, got {}",
            crate::MAX_POLYGON_VERTICES,
            list.len()
        )));
    }
    let mut vertices = Vec::with_capacity(list.len());
    for v in list.iter() {
        let v: Vec<f64> =
            v.extract().map_err(|_| PyTypeError::new_err("a polygon's vertex must be a point (x, y) of floats"))?;
        match v.as_slice() {
            [x, y] => vertices.push(crate::Point::new(*x, *y)),
            _ => return Err(PyValueError::new_err("a polygon's vertex must be a point (x, y)")),
        }
    }
    Ok(Polygon::new(vertices))
}

/// The scene described by `dict` (`{"width": W, "openings": [opening, ...]}`, and
/// `"obstacles": [obstacle, ...]` and `"walls": [wall, ...]` when it has any), checked
/// ([`Scene::check`]).
pub fn scene_from(dict: &Bound<'_, PyDict>) -> PyResult<Scene> {
    only_fields(dict, "scene", &["width", "openings", "obstacles", "walls", "polygons"])?;
    // The counts first, before any body is converted: a list of a million walls is
    // refused at once, not after converting them all (FixedBodies::check checks again).
    let count = |key: &str| -> PyResult<usize> {
        Ok(match dict.get_item(key)? {
            Some(list) => list.cast::<PyList>().map(|l| l.len()).unwrap_or(0),
            None => 0,
        })
    };
    crate::bodies::check_counts(count("obstacles")? + count("polygons")?, count("walls")?).map_err(to_py)?;
    let mut walls = Vec::new();
    if let Some(list) = dict.get_item("walls")? {
        let list = list
            .cast::<PyList>()
            .map_err(|_| PyTypeError::new_err("scene field walls must be a list of wall dicts"))?;
        for w in list.iter() {
            let w = w.cast::<PyDict>().map_err(|_| PyTypeError::new_err("a wall must be a dict"))?;
            walls.push(wall_from(w)?);
        }
    }
    let mut obstacles = Vec::new();
    if let Some(list) = dict.get_item("obstacles")? {
        let list = list
            .cast::<PyList>()
            .map_err(|_| PyTypeError::new_err("scene field obstacles must be a list of obstacle dicts"))?;
        for o in list.iter() {
            let o = o.cast::<PyDict>().map_err(|_| PyTypeError::new_err("an obstacle must be a dict"))?;
            obstacles.push(obstacle_from(o)?);
        }
    }
    let mut polygons = Vec::new();
    if let Some(list) = dict.get_item("polygons")? {
        let list = list
            .cast::<PyList>()
            .map_err(|_| PyTypeError::new_err("scene field polygons must be a list of polygon dicts"))?;
        for p in list.iter() {
            let p = p.cast::<PyDict>().map_err(|_| PyTypeError::new_err("a polygon must be a dict"))?;
            polygons.push(polygon_from(p)?);
        }
    }
    let openings = item(dict, "scene", "openings")?;
    let openings = openings
        .cast::<PyList>()
        .map_err(|_| PyTypeError::new_err("scene field openings must be a list of opening dicts"))?;
    let mut list = Vec::with_capacity(openings.len());
    for o in openings.iter() {
        let o = o.cast::<PyDict>().map_err(|_| PyTypeError::new_err("an opening must be a dict"))?;
        list.push(opening_from(o)?);
    }
    let scene = Scene {
        width: value(dict, "scene", "width")?,
        openings: list,
        bodies: FixedBodies::with_polygons(obstacles, walls, polygons),
    };
    scene.check().map_err(to_py)?;
    Ok(scene)
}

/// The protocol described by `dict` (every field of [`Protocol::FIELDS`]), checked
/// ([`Protocol::check`]).
pub fn protocol_from(dict: &Bound<'_, PyDict>) -> PyResult<Protocol> {
    only_fields(dict, "protocol", Protocol::FIELDS)?;
    let what = "protocol";
    let protocol = Protocol {
        n: value(dict, what, "n")?,
        equilibration_taps: value(dict, what, "equilibration_taps")?,
        production_taps: value(dict, what, "production_taps")?,
        save_every: value(dict, what, "save_every")?,
        replicas: value(dict, what, "replicas")?,
        seed: value(dict, what, "seed")?,
        initial_packing: value(dict, what, "initial_packing")?,
        margin: value(dict, what, "margin")?,
    };
    protocol.check().map_err(to_py)?;
    Ok(protocol)
}

/// `protocol` as a dict of plain values (the inverse of [`protocol_from`]).
fn protocol_to_dict<'py>(py: Python<'py>, protocol: &Protocol) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    dict.set_item("n", protocol.n)?;
    dict.set_item("equilibration_taps", protocol.equilibration_taps)?;
    dict.set_item("production_taps", protocol.production_taps)?;
    dict.set_item("save_every", protocol.save_every)?;
    dict.set_item("replicas", protocol.replicas)?;
    dict.set_item("seed", protocol.seed)?;
    dict.set_item("initial_packing", protocol.initial_packing)?;
    dict.set_item("margin", protocol.margin)?;
    Ok(dict)
}

/// The default protocol (the paper's), as a dict.
#[pyfunction]
pub(super) fn default_protocol(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    protocol_to_dict(py, &Protocol::default())
}

/// Checks a protocol dict (ValueError naming the field, TypeError for a wrong type).
#[pyfunction]
pub(super) fn check_protocol(protocol: &Bound<'_, PyDict>) -> PyResult<()> {
    protocol_from(protocol).map(|_| ())
}

/// Checks a scene dict (ValueError naming the problem, TypeError for a wrong type).
#[pyfunction]
pub(super) fn check_scene(scene: &Bound<'_, PyDict>) -> PyResult<()> {
    scene_from(scene).map(|_| ())
}
