//! Python bindings of frontier-gym: the compiled module `frontier_gym._core`.
//!
//! Thin on purpose: every class holds its Rust value in an `inner` field and only converts and
//! validates; the simulation lives in `env_core`, the policies in `agents`. One file per class
//! or group of functions:
//!
//! - `simulator.rs`: `Simulator`, one environment (episodes, observations, read access);
//! - `vector.rs`: `VectorSimulator`, many single-robot worlds stepped into numpy buffers;
//! - `policies.rs`: the baselines, `NearestFrontierPolicy` and `TeamPolicy`;
//! - `pickling.rs`: the pickled states of both simulator classes;
//! - `scenarios.rs`: configurations from names, paths and overrides, and the functions on
//!   shipped scenarios and map folders;
//! - `layout.rs`: the observation and info layout as dicts (`info_fields`, `end_reasons`);
//! - `schema.rs`: every scenario key with its type, default, range and unit (`config_schema`);
//! - `render.rs`: images as arrays, the palette, PNG files;
//! - `actions.rs`, `convert.rs`: Python values to actions and TOML; `errors.rs`: one mapping
//!   from core errors to exception classes.
//!
//! This file only registers the module.
// pyo3 hands extracted arguments (arrays, paths) over by value.
#![allow(clippy::needless_pass_by_value)]

mod actions;
mod convert;
mod errors;
mod layout;
mod lending;
mod pickling;
mod policies;
mod render;
mod scenarios;
mod schema;
mod simulator;
mod vector;

use pyo3::prelude::*;

pub use policies::{PyNearestFrontier, PyTeamPolicy};
pub use simulator::PySim;
pub use vector::PyVecSim;

use errors::{ActionError, ConfigError, InternalError, MapFileError, StateError};

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySim>()?;
    m.add_class::<PyNearestFrontier>()?;
    m.add_class::<PyVecSim>()?;
    m.add_class::<PyTeamPolicy>()?;
    m.add_function(wrap_pyfunction!(scenarios::builtin_scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::scenario_text, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::frontier_detectors, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::scenario_robots, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::validate_config, m)?)?;
    m.add_function(wrap_pyfunction!(render::save_png, m)?)?;
    m.add_function(wrap_pyfunction!(render::render_palette, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::dataset_maps, m)?)?;
    m.add_function(wrap_pyfunction!(layout::info_fields, m)?)?;
    m.add_function(wrap_pyfunction!(layout::end_reasons, m)?)?;
    m.add_function(wrap_pyfunction!(schema::config_schema, m)?)?;
    let py = m.py();
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("MapFileError", py.get_type::<MapFileError>())?;
    m.add("ActionError", py.get_type::<ActionError>())?;
    m.add("StateError", py.get_type::<StateError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
