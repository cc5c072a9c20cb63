//! Pickling: a `Simulator` as its configuration and episode log (replayed on unpickling), a
//! `VectorSimulator` as its configuration, number of worlds and threads.

use env_core::batch::SimBatch;
use env_core::config::ActionMode;
use env_core::sim::{Action, EpisodeLog};
use env_core::{Config, Sim};
use numpy::ndarray::Array;
use numpy::{IntoPyArray, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::Error;

/// `state[key]`, or a `ValueError` saying which pickled `class` state lacks it.
fn item<'py>(state: &Bound<'py, PyDict>, class: &str, key: &str) -> PyResult<Bound<'py, PyAny>> {
    state
        .get_item(key)?
        .ok_or_else(|| PyValueError::new_err(format!("a pickled {class} state lacks `{key}`")))
}

/// `state[key]` as a `T`, or a `ValueError` saying that the pickled `class` state's `key` must
/// be `what` (a crafted state gets the message a user can act on, not pyo3's conversion error).
fn field<T>(state: &Bound<'_, PyDict>, class: &str, key: &str, what: &str) -> PyResult<T>
where
    T: for<'a, 'py> FromPyObject<'a, 'py>,
{
    let value = item(state, class, key)?;
    value.extract::<T>().map_err(|_| {
        let given = value.get_type().name().map_or_else(|_| "?".to_owned(), |n| n.to_string());
        PyValueError::new_err(format!(
            "a pickled {class} state's `{key}` must be {what}, got a value of type {given}"
        ))
    })
}

/// The state of a `Simulator`: `config` (TOML), `base_dir`, and once reset `seed`, `map_file`
/// and `actions` (float64 `(steps, 2)`).
pub fn sim_state<'py>(py: Python<'py>, sim: &Sim) -> PyResult<Bound<'py, PyDict>> {
    let state = PyDict::new(py);
    let config = sim.config();
    state.set_item("config", config.to_toml_string().map_err(Error)?)?;
    state.set_item("base_dir", config.base_dir.clone())?;
    if let Some(log) = sim.episode_log() {
        state.set_item("seed", log.seed)?;
        state.set_item("map_file", log.map_file.clone())?;
        let values: Vec<f64> = log.actions.iter().flat_map(|a| action_values(*a)).collect();
        let n = log.actions.len();
        let actions = Array::from_shape_vec((n, 2), values)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        state.set_item("actions", actions.into_pyarray(py))?;
    }
    Ok(state)
}

/// The configuration of a pickled `Simulator` state.
pub fn sim_config(state: &Bound<'_, PyDict>) -> PyResult<Config> {
    let text: String = field(state, "Simulator", "config", "the configuration as TOML text")?;
    let base_dir: Option<std::path::PathBuf> =
        field(state, "Simulator", "base_dir", "a folder path or None")?;
    let mut config = Config::from_toml_str(&text, "a pickled Simulator", None).map_err(Error)?;
    config.base_dir = base_dir;
    Ok(config)
}

/// The episode log of a pickled `Simulator` state in action mode `mode`, or None when it was
/// pickled before any reset. A crafted state is checked as a step would check its actions:
/// float64 `(rows, 2)`, one row per robot and step, with at most `max_steps × robots` rows (an
/// episode never runs longer, so the replay is bounded), and in the `discrete` and `frontier`
/// modes whole-number indices with a second column of 0, as pickling writes them; the replay
/// then checks their range.
pub fn sim_episode_log(
    state: &Bound<'_, PyDict>,
    mode: ActionMode,
    max_steps: u32,
    robots: usize,
) -> PyResult<Option<EpisodeLog>> {
    if state.get_item("seed")?.is_none() {
        return Ok(None);
    }
    let seed: u64 = field(state, "Simulator", "seed", "an integer in [0, 2^64)")?;
    let actions = item(state, "Simulator", "actions")?;
    let actions = actions
        .cast::<PyArray2<f64>>()
        .map_err(|_| {
            PyValueError::new_err(
                "a pickled Simulator state's `actions` must be a float64 array of shape (steps, 2)",
            )
        })?
        .readonly();
    let rows = actions.as_array();
    let (steps, columns) = rows.dim();
    if columns != 2 {
        return Err(PyValueError::new_err(format!(
            "a pickled Simulator state's `actions` must have shape (steps, 2), got ({steps}, {columns})"
        )));
    }
    let most = u64::from(max_steps).saturating_mul(u64::try_from(robots).unwrap_or(u64::MAX));
    if u64::try_from(steps).unwrap_or(u64::MAX) > most {
        return Err(PyValueError::new_err(format!(
            "a pickled Simulator state's log holds {steps} actions, more than the episode's \
             episode.max_steps = {max_steps} steps of {robots} robot(s) allow"
        )));
    }
    if steps % robots.max(1) != 0 {
        return Err(PyValueError::new_err(format!(
            "a pickled Simulator state's log of {steps} actions does not hold whole steps of \
             {robots} robot(s)"
        )));
    }
    let mut log = Vec::with_capacity(steps);
    for (row, r) in rows.rows().into_iter().enumerate() {
        let step = row / robots.max(1);
        let values = [r[0], r[1]];
        if matches!(mode, ActionMode::Discrete | ActionMode::Frontier)
            && !(values[0].fract() == 0.0 && values[0].abs() < 2f64.powi(53) && values[1] == 0.0)
        {
            return Err(PyValueError::new_err(format!(
                "a pickled Simulator state's action at step {step} is not a {mode} index: \
                 {values:?} (a whole number and 0)"
            )));
        }
        log.push(action_from_values(mode, values));
    }
    Ok(Some(EpisodeLog {
        seed,
        map_file: field(state, "Simulator", "map_file", "a map file path or None")?,
        actions: log,
    }))
}

/// The state of a `VectorSimulator`: `config` (TOML), `base_dir`, `num_envs`, `threads`.
pub fn batch_state<'py>(py: Python<'py>, batch: &SimBatch) -> PyResult<Bound<'py, PyDict>> {
    let config = batch.sims()[0].config();
    let state = PyDict::new(py);
    state.set_item("config", config.to_toml_string().map_err(Error)?)?;
    state.set_item("base_dir", config.base_dir.clone())?;
    state.set_item("num_envs", batch.len())?;
    state.set_item("threads", batch.threads())?;
    Ok(state)
}

/// The configuration, number of worlds and threads of a pickled `VectorSimulator` state.
pub fn batch_parts(state: &Bound<'_, PyDict>) -> PyResult<(Config, usize, usize)> {
    let class = "VectorSimulator";
    let text: String = field(state, class, "config", "the configuration as TOML text")?;
    let mut config =
        Config::from_toml_str(&text, "a pickled VectorSimulator", None).map_err(Error)?;
    config.base_dir = field(state, class, "base_dir", "a folder path or None")?;
    let num_envs = field(state, class, "num_envs", "an integer >= 1")?;
    let threads = field(state, class, "threads", "an integer in [0, 256]")?;
    Ok((config, num_envs, threads))
}

/// An action as two numbers, as a pickled episode log stores it (indices exactly: they are
/// validated to be small).
fn action_values(action: Action) -> [f64; 2] {
    match action {
        Action::Velocity(v) | Action::Waypoint(v) => v,
        #[allow(clippy::cast_precision_loss)] // |i| < 2^53: an index into a short table
        Action::Discrete(i) | Action::Frontier(i) => [i as f64, 0.0],
    }
}

/// The inverse of [`action_values`] for the action mode `mode`.
fn action_from_values(mode: ActionMode, [a, b]: [f64; 2]) -> Action {
    #[allow(clippy::cast_possible_truncation)] // written from an i64 index by action_values
    let index = a as i64;
    match mode {
        ActionMode::Velocity => Action::Velocity([a, b]),
        ActionMode::Waypoint => Action::Waypoint([a, b]),
        ActionMode::Discrete => Action::Discrete(index),
        ActionMode::Frontier => Action::Frontier(index),
    }
}
