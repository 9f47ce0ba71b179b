//! The one converter of the model: a Python dict of field names to plain values (what
//! `granjam.Model.to_dict()` makes) becomes a [`Model`], and back. Every binding
//! takes the model this way. The rule fields are read, written and listed through
//! [`Model::rule_fields_mut`], so a new rule needs nothing here; their names are
//! parsed, and every value checked, by [`crate::rules`], nowhere else.

use pyo3::exceptions::{PyOverflowError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use super::errors::to_py;
use crate::model::Model;
use crate::rules::{check_mc_loops, mc_loops_error};

/// The fields of a model that are numbers; the rest are the rule fields.
const NUMBERS: [&str; 4] = ["delta", "discharge_delta", "scale_from", "mc_loops"];

/// Every field of a model: the numbers, then the rules in declaration order.
fn fields() -> Vec<&'static str> {
    let mut model = Model::default();
    NUMBERS.into_iter().chain(model.rule_fields_mut().map(|rule| rule.field())).collect()
}

fn item<'py>(dict: &Bound<'py, PyDict>, key: &str) -> PyResult<Bound<'py, PyAny>> {
    dict.get_item(key)?.ok_or_else(|| PyValueError::new_err(format!("the model has no field {key:?}")))
}

fn real(dict: &Bound<'_, PyDict>, key: &str) -> PyResult<f64> {
    item(dict, key)?
        .extract::<f64>()
        .map_err(|_| PyTypeError::new_err(format!("model field {key} must be a real number")))
}

fn name(dict: &Bound<'_, PyDict>, key: &str) -> PyResult<String> {
    item(dict, key)?
        .extract::<String>()
        .map_err(|_| PyTypeError::new_err(format!("model field {key} must be a string")))
}

/// The count of Monte Carlo loops, range-checked by [`check_mc_loops`]: any Python
/// integer is handed to it, one beyond `i128` straight to its error.
fn mc_loops(dict: &Bound<'_, PyDict>) -> PyResult<u32> {
    let value = item(dict, "mc_loops")?;
    match value.extract::<i128>() {
        Ok(loops) => check_mc_loops(loops).map_err(to_py),
        Err(err) if err.is_instance_of::<PyOverflowError>(value.py()) => Err(to_py(mc_loops_error(value.str()?))),
        Err(_) => Err(PyTypeError::new_err("model field mc_loops must be an integer")),
    }
}

/// The model described by `dict`, checked ([`Model::check`]): unknown or missing fields
/// and bad values are ValueError, wrong types TypeError.
pub fn model_from(dict: &Bound<'_, PyDict>) -> PyResult<Model> {
    let fields = fields();
    for key in dict.keys() {
        let key: String = key.extract()?;
        if !fields.contains(&key.as_str()) {
            return Err(PyValueError::new_err(format!("unknown model field {key:?}; the fields are {fields:?}")));
        }
    }
    let discharge_delta = item(dict, "discharge_delta")?;
    let mut model = Model {
        delta: real(dict, "delta")?,
        discharge_delta: if discharge_delta.is_none() { None } else { Some(real(dict, "discharge_delta")?) },
        scale_from: real(dict, "scale_from")?,
        mc_loops: mc_loops(dict)?,
        ..Model::default()
    };
    for rule in model.rule_fields_mut() {
        rule.set_name(&name(dict, rule.field())?).map_err(to_py)?;
    }
    model.check().map_err(to_py)?;
    Ok(model)
}

/// `model` as a dict of plain values (the inverse of [`model_from`]).
pub fn model_to_dict<'py>(py: Python<'py>, model: &Model) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    dict.set_item("delta", model.delta)?;
    dict.set_item("discharge_delta", model.discharge_delta)?;
    dict.set_item("scale_from", model.scale_from)?;
    dict.set_item("mc_loops", model.mc_loops)?;
    let mut model = *model;
    for rule in model.rule_fields_mut() {
        dict.set_item(rule.field(), rule.name())?;
    }
    Ok(dict)
}

/// The default model, as a dict.
#[pyfunction]
pub(super) fn default_model(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    model_to_dict(py, &Model::default())
}

/// Checks a model dict (ValueError or TypeError naming the field) and returns it as the
/// core reads it.
#[pyfunction]
pub(super) fn check_model<'py>(py: Python<'py>, model: &Bound<'py, PyDict>) -> PyResult<Bound<'py, PyDict>> {
    model_to_dict(py, &model_from(model)?)
}

/// For each rule field, the names it accepts.
pub fn model_choices(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let dict = PyDict::new(py);
    for rule in Model::default().rule_fields_mut() {
        dict.set_item(rule.field(), PyTuple::new(py, rule.choices())?)?;
    }
    Ok(dict)
}
