//! The one converter of the model: a Python dict of field names to plain values (what
//! `granjam.Model._core_dict()` makes) becomes a [`Model`], and back. Every binding
//! takes the model this way; the rule names are parsed by the enums in
//! [`crate::model`], nowhere else.

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use super::errors::to_py;
use crate::model::{ExitRule, Kernel, MAX_MC_LOOPS, McOrder, McStep, Model, MoveOrder, RollArc, SupportLoss};

/// The fields of a model, in the order `granjam.Model` lists them.
const FIELDS: &[&str] = &[
    "delta",
    "discharge_delta",
    "kernel",
    "move_order",
    "support_loss",
    "roll_arc",
    "exit_rule",
    "scale_from",
    "mc_loops",
    "mc_order",
    "mc_step",
];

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

/// The model described by `dict`, checked ([`Model::check`]): unknown or missing fields
/// and bad values are ValueError, wrong types TypeError.
pub fn model_from(dict: &Bound<'_, PyDict>) -> PyResult<Model> {
    for key in dict.keys() {
        let key: String = key.extract()?;
        if !FIELDS.contains(&key.as_str()) {
            return Err(PyValueError::new_err(format!("unknown model field {key:?}; the fields are {FIELDS:?}")));
        }
    }
    let discharge_delta = item(dict, "discharge_delta")?;
    let mc_loops = item(dict, "mc_loops")?
        .extract::<u64>()
        .map_err(|_| PyValueError::new_err(format!("mc_loops must be an integer in [0, {MAX_MC_LOOPS}]")))?;
    if mc_loops > u64::from(MAX_MC_LOOPS) {
        return Err(PyValueError::new_err(format!("mc_loops must be in [0, {MAX_MC_LOOPS}], got {mc_loops}")));
    }
    let model = Model {
        delta: real(dict, "delta")?,
        discharge_delta: if discharge_delta.is_none() { None } else { Some(real(dict, "discharge_delta")?) },
        kernel: Kernel::parse(&name(dict, "kernel")?).map_err(to_py)?,
        move_order: MoveOrder::parse(&name(dict, "move_order")?).map_err(to_py)?,
        support_loss: SupportLoss::parse(&name(dict, "support_loss")?).map_err(to_py)?,
        roll_arc: RollArc::parse(&name(dict, "roll_arc")?).map_err(to_py)?,
        exit_rule: ExitRule::parse(&name(dict, "exit_rule")?).map_err(to_py)?,
        scale_from: real(dict, "scale_from")?,
        mc_loops: mc_loops as u32,
        mc_order: McOrder::parse(&name(dict, "mc_order")?).map_err(to_py)?,
        mc_step: McStep::parse(&name(dict, "mc_step")?).map_err(to_py)?,
    };
    model.check().map_err(to_py)?;
    Ok(model)
}

/// `model` as a dict of plain values (the inverse of [`model_from`]).
pub fn model_to_dict<'py>(py: Python<'py>, model: &Model) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    dict.set_item("delta", model.delta)?;
    dict.set_item("discharge_delta", model.discharge_delta)?;
    dict.set_item("kernel", model.kernel.name())?;
    dict.set_item("move_order", model.move_order.name())?;
    dict.set_item("support_loss", model.support_loss.name())?;
    dict.set_item("roll_arc", model.roll_arc.name())?;
    dict.set_item("exit_rule", model.exit_rule.name())?;
    dict.set_item("scale_from", model.scale_from)?;
    dict.set_item("mc_loops", model.mc_loops)?;
    dict.set_item("mc_order", model.mc_order.name())?;
    dict.set_item("mc_step", model.mc_step.name())?;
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
    let add = |field: &str, names: &[&str]| dict.set_item(field, PyTuple::new(py, names)?);
    add(Kernel::FIELD, Kernel::NAMES)?;
    add(MoveOrder::FIELD, MoveOrder::NAMES)?;
    add(SupportLoss::FIELD, SupportLoss::NAMES)?;
    add(RollArc::FIELD, RollArc::NAMES)?;
    add(ExitRule::FIELD, ExitRule::NAMES)?;
    add(McOrder::FIELD, McOrder::NAMES)?;
    add(McStep::FIELD, McStep::NAMES)?;
    Ok(dict)
}
