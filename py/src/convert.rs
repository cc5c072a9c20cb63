//! Python values to TOML values, for configuration overrides; grids to numpy arrays.

use numpy::ndarray::Array;
use numpy::{IntoPyArray, PyArray2};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::errors::ConfigError;

/// Deepest nesting of override dicts and lists: the scenario schema is four levels deep
/// (`world.floorplan.…`, spawn poses), and a bound keeps a self-referencing dict or list from
/// recursing until the stack overflows.
const MAX_DEPTH: usize = 16;

/// A dict of overrides (nested dicts named after the TOML tables) as a TOML table.
pub fn dict_to_table(d: &Bound<'_, PyDict>, path: &str) -> PyResult<toml::Table> {
    table_at(d, path, 0)
}

fn table_at(d: &Bound<'_, PyDict>, path: &str, depth: usize) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "override keys must be strings, got {} in {path}",
                k.repr().map_or_else(|_| "?".into(), |r| r.to_string())
            ))
        })?;
        let field = if path.is_empty() { key.clone() } else { format!("{path}.{key}") };
        t.insert(key, to_value(&v, &field, depth + 1)?);
    }
    Ok(t)
}

/// `repr(v)`, cut to a length an error line can hold.
fn short_repr(v: &Bound<'_, PyAny>) -> String {
    let text = v.repr().map_or_else(|_| "?".to_owned(), |r| r.to_string());
    if text.chars().count() > 40 {
        format!("{}… ({} characters)", text.chars().take(24).collect::<String>(), text.len())
    } else {
        text
    }
}

fn to_value(v: &Bound<'_, PyAny>, field: &str, depth: usize) -> PyResult<toml::Value> {
    if depth > MAX_DEPTH {
        return Err(ConfigError::new_err(format!(
            "invalid config field `{field}`: overrides nest more than {MAX_DEPTH} levels deep \
             (a dict or list that contains itself?); the scenario schema is at most 4 deep"
        )));
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return v.extract().map(toml::Value::Integer).map_err(|_| {
            ConfigError::new_err(format!(
                "invalid config field `{field}`: integer {} does not fit; allowed: integers \
                 in [-2**63, 2**63)",
                short_repr(v)
            ))
        });
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(toml::Value::Table(table_at(d, field, depth)?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, item) in v.try_iter()?.enumerate() {
            out.push(to_value(&item?, &format!("{field}[{i}]"), depth + 1)?);
        }
        return Ok(toml::Value::Array(out));
    }
    // numpy scalars, pathlib paths and other number-like or path-like values.
    if let Ok(i) = v.call_method0("__index__") {
        return to_value(&i, field, depth);
    }
    if let Ok(f) = v.call_method0("__float__").and_then(|f| f.extract::<f64>()) {
        return Ok(toml::Value::Float(f));
    }
    if let Ok(p) = v.call_method0("__fspath__").and_then(|p| p.extract::<String>()) {
        return Ok(toml::Value::String(p));
    }
    Err(PyTypeError::new_err(format!(
        "override `{field}` has type {}; allowed: bool, int, float, str, list, dict, path",
        v.get_type().name().map_or_else(|_| "?".into(), |n| n.to_string())
    )))
}

/// `v` as an `(h, w)` array.
pub fn grid<T: numpy::Element>(
    py: Python<'_>,
    h: usize,
    w: usize,
    v: Vec<T>,
) -> Bound<'_, PyArray2<T>> {
    // The vector is built with exactly h·w elements by every caller.
    Array::from_shape_vec((h, w), v)
        .map_or_else(|_| PyArray2::zeros(py, [h, w], false), |a| a.into_pyarray(py))
}
