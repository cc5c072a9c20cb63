//! `config_schema()`: every key of a scenario file, from the tables that validate them.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// A TOML value as the Python value the overrides take.
fn value<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => f.into_pyobject(py)?.into_any(),
        toml::Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        toml::Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(value(py, item)?)?;
            }
            list.into_any()
        }
        toml::Value::Table(table) => {
            let dict = PyDict::new(py);
            for (k, item) in table {
                dict.set_item(k, value(py, item)?)?;
            }
            dict.into_any()
        }
    })
}

/// Every key a scenario file accepts, one dict per key in file order (`name`, `[world]` and
/// every generator's table, `[robot]` … `[action]`): `path` (dotted, `"lidar.beams"`), `type`
/// (`"integer"`, `"float"`, `"bool"`, `"string"`, `"path"`, `"list"` or `"enum"`), `default`
/// (the value used when the key is not given; None when it has none), `range` (the allowed
/// values in interval notation, bounds that depend on other keys named by them, then rules
/// across keys in words; `""` when any value of the type is allowed), `unit` (`"m"`, `"m/s"`,
/// … or `""`), `doc` (one line) and, for enums, `choices` (the allowed strings). The ranges
/// are the ones `validate_config` checks.
#[pyfunction]
pub fn config_schema(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let list = PyList::empty(py);
    for f in env_core::config::config_schema() {
        let d = PyDict::new(py);
        d.set_item("path", &f.path)?;
        d.set_item("type", f.kind.name())?;
        match &f.default {
            Some(v) => d.set_item("default", value(py, v)?)?,
            None => d.set_item("default", py.None())?,
        }
        d.set_item("range", &f.range)?;
        d.set_item("unit", f.unit)?;
        d.set_item("doc", &f.doc)?;
        if let env_core::schema::Kind::Choice(names) = f.kind {
            d.set_item("choices", names.to_vec())?;
        }
        list.append(d)?;
    }
    Ok(list)
}
