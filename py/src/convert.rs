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

/// An integer argument of any size: what Python passed, saturated to `i128` (a value beyond
/// ±2¹²⁷ is one there too), so that a method can check its range and name the argument
/// instead of failing in the conversion with a bare `OverflowError`. Anything but an `int`
/// is a `TypeError` naming the argument (pyo3 adds the name).
#[derive(Debug, Clone, Copy)]
pub struct Int(pub i128);

impl<'py> FromPyObject<'_, 'py> for Int {
    type Error = PyErr;

    fn extract(ob: Borrowed<'_, 'py, PyAny>) -> PyResult<Self> {
        // A Python int, or what says it is one through `operator.index` (numpy's integers).
        let refused =
            || PyTypeError::new_err(format!("an integer is required, got {}", short_repr(&ob)));
        // A bool is an int to Python, but `True` for a robot index or a size is a mistake.
        if ob.is_instance_of::<PyBool>() {
            return Err(refused());
        }
        let int = if let Ok(int) = ob.cast::<PyInt>() {
            int.to_owned()
        } else {
            let index = ob.py().import("operator")?.getattr("index")?;
            let int = index.call1((&*ob,)).map_err(|_| refused())?;
            int.cast_into::<PyInt>().map_err(|_| refused())?
        };
        match int.extract::<i128>() {
            Ok(v) => Ok(Int(v)),
            Err(_) if int.lt(0)? => Ok(Int(i128::MIN)),
            Err(_) => Ok(Int(i128::MAX)),
        }
    }
}

impl Int {
    /// The value as `T` when it lies in `[lo, hi]`, else a `ValueError` naming `name`, the
    /// range and the value given.
    pub fn within<T>(self, name: &str, lo: T, hi: T) -> PyResult<T>
    where
        T: TryFrom<i128> + Into<i128> + Copy + std::fmt::Display,
    {
        let Int(v) = self;
        if v >= lo.into() && v <= hi.into() {
            if let Ok(t) = T::try_from(v) {
                return Ok(t);
            }
        }
        // [0, 2^64) reads better than the 20 digits of u64::MAX.
        let top =
            if hi.into() == i128::from(u64::MAX) { "2^64)".to_owned() } else { format!("{hi}]") };
        Err(pyo3::exceptions::PyValueError::new_err(format!(
            "{name} must be an integer in [{lo}, {top}, got {}",
            self.shown()
        )))
    }

    /// The value as `usize` when it is at least `lo` (and fits), else a `ValueError` naming
    /// `name`; upper bounds are the callee's to check.
    pub fn at_least(self, name: &str, lo: usize) -> PyResult<usize> {
        usize::try_from(self.0).ok().filter(|&v| v >= lo).ok_or_else(|| {
            pyo3::exceptions::PyValueError::new_err(format!(
                "{name} must be an integer >= {lo}, got {}",
                self.shown()
            ))
        })
    }

    /// The value as written, or "beyond ±2^127" when it was saturated.
    pub fn shown(self) -> String {
        match self.0 {
            i128::MAX => "an integer above 2^127".to_owned(),
            i128::MIN => "an integer below -2^127".to_owned(),
            v => v.to_string(),
        }
    }
}
