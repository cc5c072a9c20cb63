//! The observation and info layout as Python values: info dicts and lists of field dicts.

use env_core::sim::{EndReason, FieldSpec, InfoValue, Layout, StepReport, INFO};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// The info dict of a step or reset: every field of the layout ([`INFO`]) that the report
/// has, per-robot fields as lists.
pub fn info_dict<'py>(py: Python<'py>, report: &StepReport<'_>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for field in &INFO {
        match (field.read)(report) {
            Some(InfoValue::Float(v)) => d.set_item(field.name, v)?,
            Some(InfoValue::Int(v)) => d.set_item(field.name, v)?,
            Some(InfoValue::PerRobot(v)) => d.set_item(field.name, v)?,
            None => {}
        }
    }
    Ok(d)
}

/// One field of a layout as a dict (see `Simulator.layout`).
fn field_dict<'py>(py: Python<'py>, kind: &str, f: &FieldSpec) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("kind", kind)?;
    d.set_item("name", f.name)?;
    d.set_item("dtype", f.dtype.name())?;
    d.set_item("shape", pyo3::types::PyTuple::new(py, &f.shape)?)?;
    d.set_item("low", f.low)?;
    d.set_item("high", f.high)?;
    d.set_item("per_robot", f.per_robot)?;
    d.set_item("step_only", f.step_only)?;
    d.set_item("doc", f.doc)?;
    Ok(d)
}

/// A layout as a list of dicts (see `Simulator.layout`).
pub fn layout_list<'py>(py: Python<'py>, layout: &Layout) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    list.append(field_dict(py, "action", &layout.action)?)?;
    for f in &layout.observation {
        list.append(field_dict(py, "observation", f)?)?;
    }
    for f in &layout.info {
        list.append(field_dict(py, "info", f)?)?;
    }
    Ok(list)
}

/// The info fields of every configuration, as `Simulator.layout()` lists them, with shape
/// `()` for scalars and `(1,)` standing for "one per robot" (see `per_robot`).
#[pyfunction]
pub fn info_fields(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let list = PyList::empty(py);
    for f in &INFO {
        list.append(field_dict(py, "info", &f.spec(1))?)?;
    }
    Ok(list)
}

/// The names of the `end_reason` info field's codes, indexed by code: `"running"` (0),
/// `"no_frontier_left"` (1), `"explored_threshold"` (2), `"budget"` (3, truncated).
/// `frontier_gym.END_REASONS` holds them as a tuple.
#[pyfunction]
pub fn end_reasons() -> Vec<&'static str> {
    EndReason::NAMES.to_vec()
}
