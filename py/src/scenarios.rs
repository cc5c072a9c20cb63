//! Scenarios: configurations loaded from a name or path with overrides, the module's functions
//! on shipped scenarios and map folders, and the configuration properties both simulator
//! classes share.

use env_core::Config;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert;
use crate::errors::Error;

/// The configuration `config` (a shipped scenario name or a TOML path) names, with `overrides`.
pub fn load_config(config: &str, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Config> {
    let table = overrides.map(|d| convert::dict_to_table(d, "")).transpose()?;
    Ok(Config::load(config, table).map_err(Error)?)
}

// The properties `Simulator` and `VectorSimulator` both have: one body each, so the two
// classes cannot drift apart.

/// `action_mode`: the action mode's name.
pub fn action_mode(config: &Config) -> &'static str {
    config.action.mode.name()
}

/// `max_frontiers`: rows of the frontier table.
pub fn max_frontiers(config: &Config) -> usize {
    config.observation.max_frontiers
}

/// `discrete_actions`: the discrete actions' names, in index order.
pub fn discrete_actions() -> Vec<&'static str> {
    env_core::sim::DISCRETE_ACTIONS.iter().map(|(n, _)| *n).collect()
}

/// Names of the shipped scenarios, the default first.
#[pyfunction]
pub fn builtin_scenarios() -> Vec<&'static str> {
    Config::builtin_names().collect()
}

/// Names of the frontier detector backends (values of `frontier.detector`); with
/// `exact_only`, only those whose cells always equal the definition.
#[pyfunction]
#[pyo3(signature = (exact_only = false))]
pub fn frontier_detectors(exact_only: bool) -> Vec<&'static str> {
    env_core::config::DetectorKind::ALL
        .iter()
        .filter(|d| !exact_only || d.is_exact())
        .map(|d| d.name())
        .collect()
}

/// Number of robots of a scenario (name or path), without building its world.
#[pyfunction]
pub fn scenario_robots(config: &str) -> PyResult<usize> {
    Ok(load_config(config, None)?.robot.count)
}

/// The TOML text of a shipped scenario.
#[pyfunction]
pub fn scenario_text(name: &str) -> PyResult<&'static str> {
    Ok(Config::builtin_text(name).map_err(Error)?)
}

/// Validate a scenario (name or path) with overrides; returns the effective TOML text.
#[pyfunction]
#[pyo3(signature = (config = "office", overrides = None))]
pub fn validate_config(config: &str, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<String> {
    Ok(load_config(config, overrides)?.to_toml_string().map_err(Error)?)
}

/// The map files of `split` (`"all"`, `"train"`, `"test"`) in the dataset folder `map_dir`,
/// file names sorted, as `world.generator = "dataset"` draws from them (split by the FNV-1a
/// hash of the file name against `test_fraction`). `skip_bad_maps`: a YAML whose image cannot
/// be read is listed (to be skipped when played) instead of an error.
#[pyfunction]
#[pyo3(signature = (map_dir, split = "all", test_fraction = env_core::world::DEFAULT_TEST_FRACTION, skip_bad_maps = false))]
pub fn dataset_maps(
    map_dir: std::path::PathBuf,
    split: &str,
    test_fraction: f64,
    skip_bad_maps: bool,
) -> PyResult<Vec<String>> {
    let split: env_core::world::MapSplit = split.parse().map_err(Error)?;
    Ok(env_core::world::split_names(&map_dir, split, test_fraction, skip_bad_maps)
        .map_err(Error)?)
}
