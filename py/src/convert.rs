//! Python values to TOML values, for configuration overrides.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// A dict of overrides (nested dicts named after the TOML tables) as a TOML table.
pub fn dict_to_table(d: &Bound<'_, PyDict>, path: &str) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "override keys must be strings, got {} in {path}",
                k.repr().map_or_else(|_| "?".into(), |r| r.to_string())
            ))
        })?;
        let field = if path.is_empty() { key.clone() } else { format!("{path}.{key}") };
        t.insert(key, to_value(&v, &field)?);
    }
    Ok(t)
}

fn to_value(v: &Bound<'_, PyAny>, field: &str) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(toml::Value::Table(dict_to_table(d, field)?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, item) in v.try_iter()?.enumerate() {
            out.push(to_value(&item?, &format!("{field}[{i}]"))?);
        }
        return Ok(toml::Value::Array(out));
    }
    // numpy scalars, pathlib paths and other number-like or path-like values.
    if let Ok(i) = v.call_method0("__index__").and_then(|i| i.extract::<i64>()) {
        return Ok(toml::Value::Integer(i));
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
