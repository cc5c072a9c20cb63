//! Python bindings of frontier-gym: the compiled module `frontier_gym._core`.
//!
//! Thin on purpose: every class holds its Rust value in an `inner` field and only converts and
//! validates; the simulation lives in `env_core`, the policies in `agents`.
// pyo3 hands extracted arguments (arrays, paths) over by value.
#![allow(clippy::needless_pass_by_value)]

mod actions;
mod convert;
mod errors;
mod schema;

use env_core::batch::{BatchBuffers, Command, SimBatch};
use env_core::render::{Image, RenderOptions};
use env_core::sim::{Action, Dtype, FieldSpec, InfoValue, Layout, Observation, StepReport, INFO};
use env_core::{Config, CoreError, Sim};
use numpy::ndarray::Array;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyArray4, PyArrayDyn, PyArrayMethods,
    PyReadonlyArray1, PyReadonlyArray3, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use agents::navigation::GridNavigator;
use errors::{guard, ActionError, ConfigError, Error, InternalError, MapFileError, StateError};

/// Largest image side `render` draws (an 8192² RGB image is 192 MiB).
const MAX_RENDER_SIDE: usize = 8192;

fn load_config(config: &str, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Config> {
    let table = overrides.map(|d| convert::dict_to_table(d, "")).transpose()?;
    Ok(Config::load(config, table).map_err(Error)?)
}

fn grid<T: numpy::Element>(
    py: Python<'_>,
    h: usize,
    w: usize,
    v: Vec<T>,
) -> Bound<'_, PyArray2<T>> {
    // The vector is built with exactly h·w elements by every caller.
    Array::from_shape_vec((h, w), v)
        .map_or_else(|_| PyArray2::zeros(py, [h, w], false), |a| a.into_pyarray(py))
}

/// One environment's simulator: world, robots, belief map, frontiers.
///
/// Arrays of cells have shape `(height, width)`: axis 0 is `iy` (south → north), axis 1 is
/// `ix` (west → east); images from `render` are flipped so that north is up.
#[pyclass(module = "frontier_gym._core", name = "Simulator")]
pub struct PySim {
    inner: Sim,
    obs: Observation,
}

#[pymethods]
impl PySim {
    /// `config`: a shipped scenario name or a path to a TOML file; `overrides`: nested dicts
    /// named after the TOML tables.
    #[new]
    #[pyo3(signature = (config = "office", overrides = None))]
    fn new(py: Python<'_>, config: &str, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let config = load_config(config, overrides)?;
        let mut inner = py.detach(|| guard(|| Sim::new(config)))?;
        inner.set_navigator(Box::new(GridNavigator::new()));
        Ok(Self { inner, obs: Observation::default() })
    }

    /// Start an episode from `seed`; on the map file `map_file` when given (ROS YAML, PGM or
    /// PNG, resampled to `world.resolution`; relative to the working folder), else on the
    /// scenario's world.
    #[pyo3(signature = (seed, map_file = None))]
    fn reset(
        &mut self,
        py: Python<'_>,
        seed: u64,
        map_file: Option<std::path::PathBuf>,
    ) -> PyResult<()> {
        let inner = &mut self.inner;
        py.detach(|| guard(|| inner.reset_on_map(seed, map_file.as_deref())))
    }

    /// The seed of the current episode's reset, or None before the first reset.
    #[getter]
    fn episode_seed(&self) -> Option<u64> {
        self.inner.episode_log().map(|log| log.seed)
    }

    /// The map file the current world was loaded from, or None for a generated world.
    #[getter]
    fn map_file(&self) -> Option<std::path::PathBuf> {
        self.inner.map_file().map(std::path::Path::to_path_buf)
    }

    /// Write the current ground truth as a ROS `map_server` map: the YAML at `yaml_path` and
    /// the PGM beside it (same name, `.pgm`), trinary, at the world's resolution and origin.
    fn save_world(&self, py: Python<'_>, yaml_path: std::path::PathBuf) -> PyResult<()> {
        let truth = self.inner.truth();
        py.detach(|| guard(|| env_core::world::save_ros_map(truth, &yaml_path)))
    }

    /// Step with one action per robot in the action mode: `(robots, 2)` numbers in [-1, 1]
    /// for `velocity` and `waypoint` (clipped), `(robots,)` integers for `discrete` and
    /// `frontier`; with `one_robot` (one-robot scenarios only), robot 0's action alone:
    /// `(2,)` or one integer. Returns `(reward, terminated, truncated, info)`.
    #[pyo3(signature = (actions, one_robot = false))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        one_robot: bool,
    ) -> PyResult<(f64, bool, bool, Bound<'py, PyDict>)> {
        let config = self.inner.config();
        let robots = config.robot.count;
        if one_robot && robots != 1 {
            return Err(ActionError::new_err(format!(
                "one_robot=True takes one robot's action, but this environment has {robots} \
                 robots: pass one action per robot"
            )));
        }
        let rows =
            if one_robot { actions::Rows::One } else { actions::Rows::Each(robots, "robot") };
        let acts = actions::actions_from(
            actions,
            config.action.mode,
            rows,
            config.observation.max_frontiers,
        )?;
        let inner = &mut self.inner;
        let r = py.detach(|| {
            guard(|| {
                inner.step(&acts).map_err(|e| match e {
                    // Name the robot whose action was rejected (only on the error path).
                    CoreError::Action(m) if robots > 1 => {
                        match acts.iter().position(|&a| inner.check_action(a).is_err()) {
                            Some(i) => CoreError::Action(format!("robot {i}: {m}")),
                            None => CoreError::Action(m),
                        }
                    }
                    other => other,
                })
            })
        })?;
        let info =
            info_dict(py, &StepReport { info: &r.info, robot_rewards: Some(&r.robot_rewards) })?;
        Ok((r.reward, r.terminated, r.truncated, info))
    }

    /// The observation arrays and info fields of this configuration: a list of dicts with
    /// `kind` (`"observation"` or `"info"`), `name`, `dtype` (numpy name), `shape`, `low`,
    /// `high`, `per_robot`, `step_only` and `doc`.
    fn layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        layout_list(py, &self.inner.layout())
    }

    /// Which `frontier` actions of `robot` select a cluster: bool `(K,)`, false for the empty
    /// rows of its frontier table (what `MaskablePPO`'s `action_masks` wants).
    #[pyo3(signature = (robot = 0))]
    fn action_mask<'py>(
        &self,
        py: Python<'py>,
        robot: i64,
    ) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let robot = self.robot(robot)?;
        Ok(self.inner.action_mask(robot).map_err(Error)?.into_pyarray(py))
    }

    /// Observation of `robot`: dict of fresh arrays `map`, `global_map`, `frontiers`, `state`.
    #[pyo3(signature = (robot = 0))]
    fn observe<'py>(&mut self, py: Python<'py>, robot: i64) -> PyResult<Bound<'py, PyDict>> {
        let robot = self.robot(robot)?;
        self.inner.observe(robot, &mut self.obs).map_err(Error)?;
        let s = self.inner.observation_shape();
        let d = PyDict::new(py);
        let map = Array::from_shape_vec(s.map, std::mem::take(&mut self.obs.map))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let global = Array::from_shape_vec(s.global_map, std::mem::take(&mut self.obs.global_map))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let frontiers = Array::from_shape_vec(s.frontiers, std::mem::take(&mut self.obs.frontiers))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        d.set_item("map", map.into_pyarray(py))?;
        d.set_item("global_map", global.into_pyarray(py))?;
        d.set_item("frontiers", frontiers.into_pyarray(py))?;
        d.set_item("state", std::mem::take(&mut self.obs.state).into_pyarray(py))?;
        Ok(d)
    }

    /// Shapes of the observation arrays, as a dict of tuples.
    fn observation_shape<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.observation_shape();
        let d = PyDict::new(py);
        d.set_item("map", (s.map[0], s.map[1], s.map[2]))?;
        d.set_item("global_map", (s.global_map[0], s.global_map[1], s.global_map[2]))?;
        d.set_item("frontiers", (s.frontiers[0], s.frontiers[1]))?;
        d.set_item("state", (s.state,))?;
        Ok(d)
    }

    /// Info of the last reset or step (same keys as `step` returns).
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        info_dict(py, &StepReport { info: self.inner.info(), robot_rewards: None })
    }

    /// Wall-clock seconds of each stage of the last step: `navigation`, `physics`, `lidar`, `coverage`,
    /// `frontier`, `clusters`, `total` (kept out of `info`, which replays bit for bit).
    fn timings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = &self.inner.info().times;
        let d = PyDict::new(py);
        #[allow(clippy::cast_precision_loss)]
        let s = |ns: u64| ns as f64 * 1e-9;
        d.set_item("navigation", s(t.navigation))?;
        d.set_item("physics", s(t.physics))?;
        d.set_item("lidar", s(t.lidar))?;
        d.set_item("coverage", s(t.coverage))?;
        d.set_item("frontier", s(t.frontier))?;
        d.set_item("clusters", s(t.clusters))?;
        d.set_item("total", s(t.total))?;
        Ok(d)
    }

    /// Log-odds per cell of `robot`'s map (the team's map when robots share one), int16
    /// `(height, width)`, in units of 1/128 nat; -32768 = unknown.
    #[pyo3(signature = (robot = 0))]
    fn belief_logodds<'py>(
        &self,
        py: Python<'py>,
        robot: i64,
    ) -> PyResult<Bound<'py, PyArray2<i16>>> {
        let b = self.belief_of(robot)?;
        let s = b.spec();
        Ok(grid(py, s.height(), s.width(), b.logodds().to_vec()))
    }

    /// Occupancy probability per cell of `robot`'s map, float32 `(height, width)`; 0.5 for
    /// unknown cells.
    #[pyo3(signature = (robot = 0))]
    fn belief_probability<'py>(
        &self,
        py: Python<'py>,
        robot: i64,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let b = self.belief_of(robot)?;
        let s = b.spec();
        #[allow(clippy::cast_possible_truncation)]
        let v = b
            .logodds()
            .iter()
            .map(|&l| env_core::map::SensorModel::probability(l) as f32)
            .collect();
        Ok(grid(py, s.height(), s.width(), v))
    }

    /// Cell states of `robot`'s map, uint8 `(height, width)`: 0 unknown, 1 free, 2 occupied,
    /// 3 uncertain.
    #[pyo3(signature = (robot = 0))]
    fn cell_states<'py>(&self, py: Python<'py>, robot: i64) -> PyResult<Bound<'py, PyArray2<u8>>> {
        let b = self.belief_of(robot)?;
        let s = b.spec();
        Ok(grid(py, s.height(), s.width(), (0..s.len()).map(|i| b.state(i) as u8).collect()))
    }

    /// Cell states of `robot`'s safe-region grid (`frontier.model = "safe_region"`: the scans
    /// cut at `frontier.safe_range`, on which the frontiers are found), as `cell_states`; None
    /// with the standard model.
    #[pyo3(signature = (robot = 0))]
    fn safe_region_states<'py>(
        &self,
        py: Python<'py>,
        robot: i64,
    ) -> PyResult<Option<Bound<'py, PyArray2<u8>>>> {
        let robot = robot_index(robot, self.inner.config().robot.count)?;
        Ok(self.inner.safe_belief_of(robot).map(|b| {
            let s = b.spec();
            grid(py, s.height(), s.width(), (0..s.len()).map(|i| b.state(i) as u8).collect())
        }))
    }

    /// Ground-truth occupancy, bool `(height, width)`.
    fn ground_truth<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<bool>> {
        let t = self.inner.truth();
        let s = t.spec();
        grid(py, s.height(), s.width(), t.occupied().to_vec())
    }

    /// Region label per cell, uint8 `(height, width)`: 0 wall, 1 lobby, 2 corridor, 3 room; None
    /// for worlds without labels (only the hotel and warehouse generators make them).
    fn region_labels<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<u8>>> {
        let s = self.inner.truth().spec();
        self.inner.regions().map(|r| grid(py, s.height(), s.width(), r.to_vec()))
    }

    /// Explorable cells (free space reachable from the spawn), bool `(height, width)`.
    fn explorable<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<bool>> {
        let s = self.inner.truth().spec();
        grid(py, s.height(), s.width(), self.inner.explorable().to_vec())
    }

    /// Frontier cells of `robot`'s map as int64 `(n, 2)` rows `[ix, iy]`, ascending by flat
    /// index.
    #[pyo3(signature = (robot = 0))]
    fn frontier_cells<'py>(
        &self,
        py: Python<'py>,
        robot: i64,
    ) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let spec = self.belief_of(robot)?.spec();
        let robot = robot_index(robot, self.inner.config().robot.count)?;
        let cells = self.inner.frontier_of(robot).sorted();
        let n = cells.len();
        Ok(grid(py, n, 2, cells_xy(spec, &cells)))
    }

    /// Frontier clusters of `robot`'s map, ordered by smallest cell index: list of dicts with
    /// `cells` (n, 2), `length` (m), `centroid`, `goal` (x, y in m), `goal_cell` (ix, iy) and
    /// `gain` (m²).
    #[pyo3(signature = (robot = 0))]
    fn frontier_clusters<'py>(&self, py: Python<'py>, robot: i64) -> PyResult<Bound<'py, PyList>> {
        let spec = self.belief_of(robot)?.spec();
        let robot = robot_index(robot, self.inner.config().robot.count)?;
        let list = PyList::empty(py);
        for c in self.inner.clusters_of(robot).as_slice() {
            let d = PyDict::new(py);
            d.set_item("cells", grid(py, c.cells.len(), 2, cells_xy(spec, &c.cells)))?;
            d.set_item("length", c.length)?;
            d.set_item("centroid", (c.centroid[0], c.centroid[1]))?;
            d.set_item("goal", (c.goal[0], c.goal[1]))?;
            d.set_item("goal_cell", spec.cell(c.goal_cell as usize))?;
            d.set_item("gain", c.gain)?;
            list.append(d)?;
        }
        Ok(list)
    }

    /// Robot poses, float64 `(robots, 3)`: x, y in metres, theta in radians.
    fn poses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let p = self.inner.poses();
        grid(py, p.len(), 3, p.iter().flatten().copied().collect())
    }

    /// Last scan of `robot`: `(ranges float32, angles float64 relative to the heading,
    /// returned bool)`.
    #[pyo3(signature = (robot = 0))]
    #[allow(clippy::type_complexity)]
    fn scan<'py>(
        &self,
        py: Python<'py>,
        robot: i64,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<bool>>)>
    {
        let robot = self.robot(robot)?;
        let s = &self.inner.scans()[robot];
        Ok((
            s.ranges.clone().into_pyarray(py),
            self.inner.lidar_offsets().into_pyarray(py),
            s.returned.clone().into_pyarray(py),
        ))
    }

    /// RGB image uint8 `(h, w, 3)`, north up (robot 0's map when each robot keeps one).
    #[pyo3(signature = (show_truth = false, show_scan = true, max_side = 800))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        show_truth: bool,
        show_scan: bool,
        max_side: usize,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        if !(16..=MAX_RENDER_SIDE).contains(&max_side) {
            return Err(PyValueError::new_err(format!(
                "max_side must be in [16, {MAX_RENDER_SIDE}] pixels, got {max_side}"
            )));
        }
        let img = self.inner.render(RenderOptions { show_truth, show_scan, max_side });
        Array::from_shape_vec((img.height, img.width, 3), img.rgb)
            .map(|a| a.into_pyarray(py))
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Total entropy of `robot`'s map recomputed from every cell, in bits (O(map); for checks).
    #[pyo3(signature = (robot = 0))]
    fn recompute_entropy(&self, robot: i64) -> PyResult<f64> {
        Ok(env_core::map::fixed_to_bits(self.belief_of(robot)?.recompute_entropy_fixed()))
    }

    /// Total entropy of `robot`'s map as maintained incrementally, in bits.
    #[pyo3(signature = (robot = 0))]
    fn map_entropy(&self, robot: i64) -> PyResult<f64> {
        Ok(self.belief_of(robot)?.entropy_bits())
    }

    /// `"team"`, `"individual"` or `"comm_range"` (`map.sharing`; one robot always has one
    /// map, reported as `"team"`).
    #[getter]
    fn map_sharing(&self) -> &'static str {
        self.inner.sharing().name()
    }

    /// Entropy right after the last reset, in bits.
    fn entropy_at_reset(&self) -> f64 {
        env_core::map::fixed_to_bits(self.inner.entropy_at_reset_fixed())
    }

    /// Frontier cells of `robot`'s map by the definition, scanning the whole map: `(n, 2)` like
    /// `frontier_cells` (O(map); the oracle for tests).
    #[pyo3(signature = (robot = 0))]
    fn reference_frontier_cells<'py>(
        &self,
        py: Python<'py>,
        robot: i64,
    ) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let b = self.belief_of(robot)?;
        let cells = env_core::frontier::reference_cells(b);
        Ok(grid(py, cells.len(), 2, cells_xy(b.spec(), &cells)))
    }

    /// Pickling: the configuration and the current episode's log (its reset and actions).
    /// Unpickling builds a simulator of that configuration and replays the log, so a copy of a
    /// running episode continues exactly as the original would (the simulator is
    /// deterministic); a copy taken before any reset is a fresh simulator.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        let py = slf.py();
        let this = slf.borrow();
        let state = PyDict::new(py);
        let config = this.inner.config();
        state.set_item("config", config.to_toml_string().map_err(Error)?)?;
        state.set_item("base_dir", config.base_dir.clone())?;
        if let Some(log) = this.inner.episode_log() {
            state.set_item("seed", log.seed)?;
            state.set_item("map_file", log.map_file.clone())?;
            let values: Vec<f64> = log.actions.iter().flat_map(|a| action_values(*a)).collect();
            let n = log.actions.len();
            let actions = Array::from_shape_vec((n, 2), values)
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            state.set_item("actions", actions.into_pyarray(py))?;
        }
        Ok((slf.getattr("_from_state")?, (state,)))
    }

    /// The simulator a pickled state describes (see `__reduce__`).
    #[staticmethod]
    fn _from_state(py: Python<'_>, state: &Bound<'_, PyDict>) -> PyResult<Self> {
        let item = |key: &str| -> PyResult<Bound<'_, PyAny>> {
            state.get_item(key)?.ok_or_else(|| {
                PyValueError::new_err(format!("a pickled Simulator state lacks `{key}`"))
            })
        };
        let text: String = item("config")?.extract()?;
        let base_dir: Option<std::path::PathBuf> = item("base_dir")?.extract()?;
        let mut config =
            Config::from_toml_str(&text, "a pickled Simulator", None).map_err(Error)?;
        config.base_dir = base_dir;
        let mode = config.action.mode;
        let mut inner = py.detach(|| guard(|| Sim::new(config)))?;
        inner.set_navigator(Box::new(GridNavigator::new()));
        if let Some(seed) = state.get_item("seed")? {
            let actions = item("actions")?;
            let actions = actions.cast::<PyArray2<f64>>()?.readonly();
            let log = env_core::sim::EpisodeLog {
                seed: seed.extract()?,
                map_file: item("map_file")?.extract()?,
                actions: actions
                    .as_array()
                    .rows()
                    .into_iter()
                    .map(|r| action_from_values(mode, [r[0], r[1]]))
                    .collect(),
            };
            py.detach(|| guard(|| inner.replay(&log)))?;
        }
        Ok(Self { inner, obs: Observation::default() })
    }

    /// The effective configuration as TOML text.
    #[getter]
    fn config_toml(&self) -> PyResult<String> {
        Ok(self.inner.config().to_toml_string().map_err(Error)?)
    }
    /// Scenario name.
    #[getter]
    fn name(&self) -> String {
        self.inner.config().name.clone()
    }
    /// `"velocity"`, `"discrete"`, `"frontier"` or `"waypoint"`.
    #[getter]
    fn action_mode(&self) -> &'static str {
        self.inner.config().action.mode.name()
    }
    /// Rows K of the frontier table: the size of the `frontier` action space.
    #[getter]
    fn max_frontiers(&self) -> usize {
        self.inner.config().observation.max_frontiers
    }
    /// Names of the discrete actions, in index order.
    #[getter]
    #[allow(clippy::unused_self)] // a property of the environment, like the others
    fn discrete_actions(&self) -> Vec<&'static str> {
        env_core::sim::DISCRETE_ACTIONS.iter().map(|(n, _)| *n).collect()
    }
    /// Number of robots.
    #[getter]
    fn num_robots(&self) -> usize {
        self.inner.config().robot.count
    }
    /// `(height, width)` of the grid in cells.
    #[getter]
    fn shape(&self) -> (usize, usize) {
        let s = self.inner.belief().spec();
        (s.height(), s.width())
    }
    /// Cell side in metres.
    #[getter]
    fn resolution(&self) -> f64 {
        self.inner.belief().spec().resolution()
    }
    /// World position `(x, y)` of the lower-left corner of cell (0, 0).
    #[getter]
    fn origin(&self) -> (f64, f64) {
        let o = self.inner.belief().spec().origin();
        (o[0], o[1])
    }
    /// `episode.max_steps`.
    #[getter]
    fn max_steps(&self) -> u32 {
        self.inner.config().episode.max_steps
    }
    /// Frontier detector backend name (`frontier.detector`).
    #[getter]
    fn detector(&self) -> &'static str {
        self.inner.config().frontier.detector.name()
    }
    /// Frontier model name (`frontier.model`: `standard` or `safe_region`).
    #[getter]
    fn frontier_model(&self) -> &'static str {
        self.inner.config().frontier.model.name()
    }
    /// Whether the episode has ended.
    #[getter]
    fn done(&self) -> bool {
        self.inner.is_done()
    }
}

impl PySim {
    /// `robot` as an index into the robots of the running episode.
    fn robot(&self, robot: i64) -> PyResult<usize> {
        let index = robot_index(robot, self.inner.config().robot.count)?;
        self.inner.check_robot(index).map_err(Error)?;
        Ok(index)
    }

    /// The map `robot` builds; readable before the first reset (all unknown).
    fn belief_of(&self, robot: i64) -> PyResult<&env_core::map::BeliefMap> {
        let robot = robot_index(robot, self.inner.config().robot.count)?;
        Ok(self.inner.belief_of(robot))
    }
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
fn action_from_values(mode: env_core::config::ActionMode, [a, b]: [f64; 2]) -> Action {
    use env_core::config::ActionMode;
    #[allow(clippy::cast_possible_truncation)] // written from an i64 index by action_values
    let index = a as i64;
    match mode {
        ActionMode::Velocity => Action::Velocity([a, b]),
        ActionMode::Waypoint => Action::Waypoint([a, b]),
        ActionMode::Discrete => Action::Discrete(index),
        ActionMode::Frontier => Action::Frontier(index),
    }
}

/// A robot index from Python, checked against the `n` robots: an `IndexError` naming the
/// range otherwise (negative indices do not count from the end: a robot index is an id).
fn robot_index(robot: i64, n: usize) -> PyResult<usize> {
    usize::try_from(robot).ok().filter(|&r| r < n).ok_or_else(|| {
        PyIndexError::new_err(format!(
            "robot index {robot} out of range: this environment has {n} robot(s), indices \
             0 to {}",
            n - 1
        ))
    })
}

fn cells_xy(spec: &env_core::GridSpec, cells: &[u32]) -> Vec<i64> {
    cells
        .iter()
        .flat_map(|&c| {
            let (x, y) = spec.cell(c as usize);
            [i64::try_from(x).unwrap_or(-1), i64::try_from(y).unwrap_or(-1)]
        })
        .collect()
}

/// The info dict of a step or reset: every field of the layout ([`INFO`]) that the report
/// has, per-robot fields as lists.
fn info_dict<'py>(py: Python<'py>, report: &StepReport<'_>) -> PyResult<Bound<'py, PyDict>> {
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
fn layout_list<'py>(py: Python<'py>, layout: &Layout) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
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
fn info_fields(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let list = PyList::empty(py);
    for f in &INFO {
        list.append(field_dict(py, "info", &f.spec(1))?)?;
    }
    Ok(list)
}

/// The nearest-frontier baseline (Yamauchi) for one robot: the team policy's nearest choice,
/// re-planned every step.
#[pyclass(module = "frontier_gym._core", name = "NearestFrontierPolicy")]
pub struct PyNearestFrontier {
    inner: agents::NearestFrontier,
}

#[pymethods]
impl PyNearestFrontier {
    #[new]
    fn new() -> Self {
        Self { inner: agents::NearestFrontier::new() }
    }

    /// The action for `robot` in `sim`'s action mode: float64 `(2,)` for velocity and
    /// waypoint, an int for discrete and frontier.
    #[pyo3(signature = (sim, robot = 0))]
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        sim: &PySim,
        robot: i64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let robot = sim.robot(robot)?;
        match self.inner.act(&sim.inner.view(), robot) {
            Action::Velocity(v) | Action::Waypoint(v) => Ok(v.to_vec().into_pyarray(py).into_any()),
            Action::Discrete(i) | Action::Frontier(i) => Ok(i.into_pyobject(py)?.into_any()),
        }
    }

    /// The path of the last decision, float64 `(n, 2)` block centres in metres.
    fn last_path<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let p = self.inner.last_path();
        grid(py, p.len(), 2, p.iter().flatten().copied().collect())
    }

    /// Goals given up in this episode: reached without the frontier going away, or no
    /// progress towards them for a bounded number of steps.
    fn given_up(&self) -> usize {
        self.inner.given_up()
    }
}

/// Many single-robot worlds stepped in parallel in Rust, with the GIL released, into numpy
/// buffers allocated once (`buffers()` returns the same arrays every call).
#[pyclass(module = "frontier_gym._core", name = "VectorSimulator")]
pub struct PyVecSim {
    inner: SimBatch,
    map: Py<PyArray4<u8>>,
    global_map: Py<PyArray4<u8>>,
    frontiers: Py<PyArray3<f32>>,
    state: Py<PyArray2<f32>>,
    reward: Py<PyArray1<f64>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    /// The `float64` info fields of the layout, in order: `(n,)` or `(n, robots)`.
    info_floats: Vec<(&'static str, Py<PyArrayDyn<f64>>)>,
    /// The `int64` info fields of the layout, in order: `(n,)`.
    info_ints: Vec<(&'static str, Py<PyArrayDyn<i64>>)>,
}

/// The shape of a batch's buffer for an info field: `(n,)` plus the field's own shape.
fn info_shape(n: usize, field: &FieldSpec) -> Vec<usize> {
    std::iter::once(n).chain(field.shape.iter().copied()).collect()
}

#[pymethods]
impl PyVecSim {
    /// `num_envs` worlds of one scenario (name or path, with overrides), stepped on `threads`
    /// threads (0: one per core).
    #[new]
    #[pyo3(signature = (config = "office", num_envs = 1, threads = 0, overrides = None))]
    fn new(
        py: Python<'_>,
        config: &str,
        num_envs: usize,
        threads: usize,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        Self::build(py, &load_config(config, overrides)?, num_envs, threads)
    }

    /// Pickling: the configuration, the number of worlds and threads. A copy is a fresh
    /// `VectorSimulator` of the same worlds (reset it); unlike `Simulator`, running episodes are
    /// not carried over.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        let py = slf.py();
        let this = slf.borrow();
        let config = this.inner.sims()[0].config();
        let state = PyDict::new(py);
        state.set_item("config", config.to_toml_string().map_err(Error)?)?;
        state.set_item("base_dir", config.base_dir.clone())?;
        state.set_item("num_envs", this.inner.len())?;
        state.set_item("threads", this.inner.threads())?;
        Ok((slf.getattr("_from_state")?, (state,)))
    }

    /// The `VectorSimulator` a pickled state describes (see `__reduce__`).
    #[staticmethod]
    fn _from_state(py: Python<'_>, state: &Bound<'_, PyDict>) -> PyResult<Self> {
        let item = |key: &str| -> PyResult<Bound<'_, PyAny>> {
            state.get_item(key)?.ok_or_else(|| {
                PyValueError::new_err(format!("a pickled VectorSimulator state lacks `{key}`"))
            })
        };
        let text: String = item("config")?.extract()?;
        let mut config =
            Config::from_toml_str(&text, "a pickled VectorSimulator", None).map_err(Error)?;
        config.base_dir = item("base_dir")?.extract()?;
        Self::build(py, &config, item("num_envs")?.extract()?, item("threads")?.extract()?)
    }

    /// The output arrays: `map`, `global_map`, `frontiers`, `state`, `reward`, `terminated`,
    /// `truncated`, and `info`, a dict of one array per info field of `layout()` (`(n,)`, or
    /// `(n, robots)` for per-robot fields). Overwritten by every call.
    fn buffers<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("map", self.map.bind(py))?;
        d.set_item("global_map", self.global_map.bind(py))?;
        d.set_item("frontiers", self.frontiers.bind(py))?;
        d.set_item("state", self.state.bind(py))?;
        d.set_item("reward", self.reward.bind(py))?;
        d.set_item("terminated", self.terminated.bind(py))?;
        d.set_item("truncated", self.truncated.bind(py))?;
        // In layout order, whatever the dtype.
        let info = PyDict::new(py);
        let (mut floats, mut ints) = (self.info_floats.iter(), self.info_ints.iter());
        for field in &INFO {
            let array = if field.dtype == Dtype::I64 {
                ints.next().map(|(_, a)| a.bind(py).clone().into_any())
            } else {
                floats.next().map(|(_, a)| a.bind(py).clone().into_any())
            };
            if let Some(array) = array {
                info.set_item(field.name, array)?;
            }
        }
        d.set_item("info", info)?;
        Ok(d)
    }

    /// The observation arrays and info fields of one world (see `Simulator.layout`).
    fn layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        layout_list(py, &self.inner.sims()[0].layout())
    }

    /// Number of worlds.
    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.len()
    }
    /// Threads the worlds are stepped on.
    #[getter]
    fn threads(&self) -> usize {
        self.inner.threads()
    }
    /// `"velocity"`, `"discrete"`, `"frontier"` or `"waypoint"`.
    #[getter]
    fn action_mode(&self) -> &'static str {
        self.inner.sims()[0].config().action.mode.name()
    }
    /// Rows K of the frontier table: the size of the `frontier` action space.
    #[getter]
    fn max_frontiers(&self) -> usize {
        self.inner.sims()[0].config().observation.max_frontiers
    }
    /// Names of the discrete actions, in index order.
    #[getter]
    #[allow(clippy::unused_self)] // a property of the environment, like the others
    fn discrete_actions(&self) -> Vec<&'static str> {
        env_core::sim::DISCRETE_ACTIONS.iter().map(|(n, _)| *n).collect()
    }

    /// The `frontier` action masks of every world: bool `(n, K)` (see
    /// `Simulator.action_mask`); all false for a world that needs a reset.
    fn action_masks<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<bool>> {
        let k = self.inner.sims()[0].config().observation.max_frontiers;
        let v: Vec<bool> = self
            .inner
            .sims()
            .iter()
            .flat_map(|s| s.action_mask(0).unwrap_or_else(|_| vec![false; k]))
            .collect();
        grid(py, self.inner.len(), k, v)
    }

    /// One call for all worlds: world `i` steps with `actions[i]` (one action per world in
    /// the action mode, as `Simulator.step` takes per robot), except where `reset_mask[i]`
    /// (then it starts an episode from `reset_seeds[i]`, uint64, and its action is ignored)
    /// or `skip_mask[i]` (left alone, its rows not written). Masks are bool `(n,)`.
    #[pyo3(signature = (actions, reset_seeds = None, reset_mask = None, skip_mask = None))]
    fn step(
        &mut self,
        py: Python<'_>,
        actions: &Bound<'_, PyAny>,
        reset_seeds: Option<PyReadonlyArray1<'_, u64>>,
        reset_mask: Option<PyReadonlyArray1<'_, bool>>,
        skip_mask: Option<PyReadonlyArray1<'_, bool>>,
    ) -> PyResult<()> {
        let n = self.inner.len();
        let config = self.inner.sims()[0].config();
        let acts = actions::actions_from(
            actions,
            config.action.mode,
            actions::Rows::Each(n, "world"),
            config.observation.max_frontiers,
        )?;
        let resets = self.resets(reset_seeds.as_ref(), reset_mask.as_ref())?;
        let skip = mask_of("skip_mask", skip_mask.as_ref(), n)?;
        let mut commands = Vec::with_capacity(n);
        for (i, &a) in acts.iter().enumerate() {
            commands.push(match (resets[i], skip.as_ref().is_some_and(|m| m[i])) {
                (Some(_), true) => {
                    return Err(PyValueError::new_err(format!(
                        "world {i} is in both reset_mask and skip_mask; choose one"
                    )))
                }
                (Some(seed), false) => Command::Reset(seed),
                (None, true) => Command::Skip,
                (None, false) => Command::Step(a),
            });
        }
        // Release the arguments: one of them may be a view of a buffer the step writes.
        drop((reset_seeds, reset_mask, skip_mask));
        self.run(py, &commands)
    }

    /// Start new episodes: world `i` from `seeds[i]` (uint64 `(n,)`, any value in
    /// [0, 2**64)) where `mask[i]` (bool `(n,)`; default: every world); the others are left
    /// alone.
    #[pyo3(signature = (seeds, mask = None))]
    fn reset(
        &mut self,
        py: Python<'_>,
        seeds: PyReadonlyArray1<'_, u64>,
        mask: Option<PyReadonlyArray1<'_, bool>>,
    ) -> PyResult<()> {
        let resets = self.resets(Some(&seeds), mask.as_ref())?;
        let commands: Vec<Command> =
            resets.into_iter().map(|r| r.map_or(Command::Skip, Command::Reset)).collect();
        drop((seeds, mask));
        self.run(py, &commands)
    }

    /// RGB image uint8 `(h, w, 3)` of world `i`, north up.
    #[pyo3(signature = (i, show_truth = false))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        i: usize,
        show_truth: bool,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let sim = self
            .inner
            .sims()
            .get(i)
            .ok_or_else(|| PyValueError::new_err(format!("world index {i} out of range")))?;
        let img = sim.render(RenderOptions { show_truth, ..RenderOptions::default() });
        Array::from_shape_vec((img.height, img.width, 3), img.rgb)
            .map(|a| a.into_pyarray(py))
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }
}

/// A bool `(n,)` mask's values, checked for length.
fn mask_of(
    name: &str,
    mask: Option<&PyReadonlyArray1<'_, bool>>,
    n: usize,
) -> PyResult<Option<Vec<bool>>> {
    let Some(mask) = mask else { return Ok(None) };
    if mask.len() != n {
        return Err(PyValueError::new_err(format!(
            "{name} must be a bool array of shape ({n},), got shape {}",
            actions::shape_text(mask.shape())
        )));
    }
    Ok(Some(mask.as_array().to_vec()))
}

impl PyVecSim {
    fn build(py: Python<'_>, config: &Config, num_envs: usize, threads: usize) -> PyResult<Self> {
        let mut inner = py.detach(|| guard(|| SimBatch::new(config, num_envs, threads)))?;
        inner.set_navigators(|| Box::new(GridNavigator::new()));
        let s = inner.shape();
        let n = num_envs;
        let layout = inner.sims()[0].layout();
        let (mut info_floats, mut info_ints) = (Vec::new(), Vec::new());
        for f in &layout.info {
            let shape = info_shape(n, f);
            if f.dtype == Dtype::I64 {
                info_ints.push((f.name, PyArrayDyn::zeros(py, shape, false).unbind()));
            } else {
                info_floats.push((f.name, PyArrayDyn::zeros(py, shape, false).unbind()));
            }
        }
        Ok(Self {
            map: PyArray4::zeros(py, [n, s.map[0], s.map[1], s.map[2]], false).unbind(),
            global_map: PyArray4::zeros(
                py,
                [n, s.global_map[0], s.global_map[1], s.global_map[2]],
                false,
            )
            .unbind(),
            frontiers: PyArray3::zeros(py, [n, s.frontiers[0], s.frontiers[1]], false).unbind(),
            state: PyArray2::zeros(py, [n, s.state], false).unbind(),
            reward: PyArray1::zeros(py, [n], false).unbind(),
            terminated: PyArray1::from_vec(py, vec![false; n]).unbind(),
            truncated: PyArray1::from_vec(py, vec![false; n]).unbind(),
            info_floats,
            info_ints,
            inner,
        })
    }

    /// The seed each world resets with, if it does: `seeds[i]` where `mask[i]` (every world
    /// when no mask is given but seeds are).
    fn resets(
        &self,
        seeds: Option<&PyReadonlyArray1<'_, u64>>,
        mask: Option<&PyReadonlyArray1<'_, bool>>,
    ) -> PyResult<Vec<Option<u64>>> {
        let n = self.inner.len();
        let mask = mask_of("reset_mask", mask, n)?;
        let Some(seeds) = seeds else {
            if mask.is_some_and(|m| m.contains(&true)) {
                return Err(PyValueError::new_err(
                    "reset_mask selects worlds to reset but no reset_seeds were given",
                ));
            }
            return Ok(vec![None; n]);
        };
        if seeds.len() != n {
            return Err(PyValueError::new_err(format!(
                "reset seeds must be a uint64 array of shape ({n},), got shape {}",
                actions::shape_text(seeds.shape())
            )));
        }
        let seeds = seeds.as_array();
        Ok((0..n).map(|i| mask.as_ref().is_none_or(|m| m[i]).then_some(seeds[i])).collect())
    }

    fn run(&mut self, py: Python<'_>, commands: &[Command]) -> PyResult<()> {
        // `try_readwrite`: a buffer still borrowed (passed back in as an argument) is an
        // error, not a panic.
        let mut map = self.map.bind(py).try_readwrite()?;
        let mut global = self.global_map.bind(py).try_readwrite()?;
        let mut frontiers = self.frontiers.bind(py).try_readwrite()?;
        let mut state = self.state.bind(py).try_readwrite()?;
        let mut reward = self.reward.bind(py).try_readwrite()?;
        let mut terminated = self.terminated.bind(py).try_readwrite()?;
        let mut truncated = self.truncated.bind(py).try_readwrite()?;
        let mut floats = self
            .info_floats
            .iter()
            .map(|(_, a)| a.bind(py).try_readwrite())
            .collect::<Result<Vec<_>, _>>()?;
        let mut ints = self
            .info_ints
            .iter()
            .map(|(_, a)| a.bind(py).try_readwrite())
            .collect::<Result<Vec<_>, _>>()?;
        let mut out = BatchBuffers {
            map: map.as_slice_mut()?,
            global_map: global.as_slice_mut()?,
            frontiers: frontiers.as_slice_mut()?,
            state: state.as_slice_mut()?,
            reward: reward.as_slice_mut()?,
            terminated: terminated.as_slice_mut()?,
            truncated: truncated.as_slice_mut()?,
            info_floats: floats.iter_mut().map(|a| a.as_slice_mut()).collect::<Result<_, _>>()?,
            info_ints: ints.iter_mut().map(|a| a.as_slice_mut()).collect::<Result<_, _>>()?,
        };
        let inner = &mut self.inner;
        py.detach(|| guard(|| inner.step(commands, &mut out)))
    }
}

/// Team baselines: every step, frontier clusters assigned to robots and followed along planned
/// paths. `choice`: `"utility"` (Visser & Slamet's Algorithm 1 with `A/d^n`), `"exponential"`
/// (`A·e^(−λd)`), `"nearest"` (Yamauchi) or `"random"` (seeded); `reassign`: `"every_step"`
/// (default) or `"on_arrival"` (a robot keeps its frontier until it reaches it or it vanishes);
/// `hysteresis`: re-assigning every step, keep the current frontier unless another one's
/// utility is more than this fraction higher.
#[pyclass(module = "frontier_gym._core", name = "TeamPolicy")]
pub struct PyTeamPolicy {
    inner: agents::FrontierTeam,
}

#[pymethods]
impl PyTeamPolicy {
    #[new]
    #[pyo3(signature = (choice = "utility", n = 1.0, lam = 0.5, seed = 0, reassign = "every_step", hysteresis = 0.0))]
    fn new(
        choice: &str,
        n: f64,
        lam: f64,
        seed: u64,
        reassign: &str,
        hysteresis: f64,
    ) -> PyResult<Self> {
        let finite = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(v)
            } else {
                Err(PyValueError::new_err(format!("{name} must be a finite number ≥ 0, got {v}")))
            }
        };
        let choice = match choice {
            "utility" => agents::Choice::Utility(agents::Utility::Power { n: finite("n", n)? }),
            "exponential" => agents::Choice::Utility(agents::Utility::Exponential { lambda: finite("lam", lam)? }),
            "nearest" => agents::Choice::Nearest,
            "random" => agents::Choice::Random(seed),
            other => {
                return Err(PyValueError::new_err(format!(
                    "choice must be one of 'utility', 'exponential', 'nearest', 'random', got {other:?}"
                )))
            }
        };
        let mut inner = agents::FrontierTeam::new(choice);
        inner.hysteresis = finite("hysteresis", hysteresis)?;
        inner.on_arrival = match reassign {
            "every_step" => false,
            "on_arrival" => true,
            other => {
                return Err(PyValueError::new_err(format!(
                    "reassign must be 'every_step' or 'on_arrival', got {other:?}"
                )))
            }
        };
        Ok(Self { inner })
    }

    /// One action per robot in `sim`'s action mode: float64 `(robots, 2)` for velocity and
    /// waypoint, int64 `(robots,)` for discrete and frontier.
    fn act<'py>(&mut self, py: Python<'py>, sim: &PySim) -> PyResult<Bound<'py, PyAny>> {
        sim.robot(0)?;
        let actions = self.inner.act(&sim.inner.view());
        if matches!(actions.first(), Some(Action::Discrete(_) | Action::Frontier(_))) {
            let v: Vec<i64> = actions
                .iter()
                .map(|a| match a {
                    Action::Discrete(i) | Action::Frontier(i) => *i,
                    Action::Velocity(_) | Action::Waypoint(_) => 0,
                })
                .collect();
            return Ok(v.into_pyarray(py).into_any());
        }
        let v: Vec<f64> = actions
            .iter()
            .flat_map(|a| match a {
                Action::Velocity(v) | Action::Waypoint(v) => *v,
                Action::Discrete(_) | Action::Frontier(_) => [0.0; 2],
            })
            .collect();
        Ok(grid(py, actions.len(), 2, v).into_any())
    }

    /// The cluster index (into `Simulator.frontier_clusters()`) of each robot at the last
    /// decision, or None.
    fn last_assignment(&self) -> Vec<Option<usize>> {
        self.inner.last_assignment.clone()
    }

    /// Goals given up in this episode: no progress towards them for a bounded number of steps.
    fn given_up(&self) -> usize {
        self.inner.given_up()
    }
}

/// Names of the shipped scenarios, the default first.
#[pyfunction]
fn builtin_scenarios() -> Vec<&'static str> {
    Config::builtin_names().collect()
}

/// Names of the frontier detector backends (values of `frontier.detector`); with
/// `exact_only`, only those whose cells always equal the definition.
#[pyfunction]
#[pyo3(signature = (exact_only = false))]
fn frontier_detectors(exact_only: bool) -> Vec<&'static str> {
    env_core::config::DetectorKind::ALL
        .iter()
        .filter(|d| !exact_only || d.is_exact())
        .map(|d| d.name())
        .collect()
}

/// Number of robots of a scenario (name or path), without building its world.
#[pyfunction]
fn scenario_robots(config: &str) -> PyResult<usize> {
    Ok(load_config(config, None)?.robot.count)
}

/// The TOML text of a shipped scenario.
#[pyfunction]
fn scenario_text(name: &str) -> PyResult<&'static str> {
    Ok(Config::builtin_text(name).map_err(Error)?)
}

/// Validate a scenario (name or path) with overrides; returns the effective TOML text.
#[pyfunction]
#[pyo3(signature = (config = "office", overrides = None))]
fn validate_config(config: &str, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<String> {
    Ok(load_config(config, overrides)?.to_toml_string().map_err(Error)?)
}

/// The map files of `split` (`"all"`, `"train"`, `"test"`) in the dataset folder `map_dir`,
/// file names sorted, as `world.generator = "dataset"` draws from them (split by the FNV-1a
/// hash of the file name against `test_fraction`).
#[pyfunction]
#[pyo3(signature = (map_dir, split = "all", test_fraction = env_core::world::DEFAULT_TEST_FRACTION))]
fn dataset_maps(
    map_dir: std::path::PathBuf,
    split: &str,
    test_fraction: f64,
) -> PyResult<Vec<String>> {
    let split: env_core::world::MapSplit = split.parse().map_err(Error)?;
    Ok(env_core::world::split_names(&map_dir, split, test_fraction).map_err(Error)?)
}

/// The colours of `render`: `{"legend": [(name, (r, g, b)), ...], "robots": [(r, g, b), ...]}`
/// (robot `i` has `robots[i % len(robots)]`).
#[pyfunction]
fn render_palette(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    let legend: Vec<(&str, (u8, u8, u8))> =
        env_core::render::LEGEND.iter().map(|&(n, [r, g, b])| (n, (r, g, b))).collect();
    let robots: Vec<(u8, u8, u8)> =
        env_core::render::ROBOT_COLOURS.iter().map(|&[r, g, b]| (r, g, b)).collect();
    d.set_item("legend", legend)?;
    d.set_item("robots", robots)?;
    Ok(d)
}

/// Write an RGB uint8 `(h, w, 3)` array as PNG.
#[pyfunction]
fn save_png(
    py: Python<'_>,
    path: std::path::PathBuf,
    image: PyReadonlyArray3<'_, u8>,
) -> PyResult<()> {
    let shape = image.shape().to_vec();
    if shape[2] != 3 || shape[0] == 0 || shape[1] == 0 {
        return Err(PyValueError::new_err(format!(
            "image must have shape (h, w, 3) with h, w > 0, got {shape:?}"
        )));
    }
    let rgb: Vec<u8> = image.as_array().iter().copied().collect();
    let img = Image { width: shape[1], height: shape[0], rgb };
    py.detach(|| guard(|| img.write_png(&path)))
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySim>()?;
    m.add_class::<PyNearestFrontier>()?;
    m.add_class::<PyVecSim>()?;
    m.add_class::<PyTeamPolicy>()?;
    m.add_function(wrap_pyfunction!(builtin_scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_text, m)?)?;
    m.add_function(wrap_pyfunction!(frontier_detectors, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_robots, m)?)?;
    m.add_function(wrap_pyfunction!(validate_config, m)?)?;
    m.add_function(wrap_pyfunction!(save_png, m)?)?;
    m.add_function(wrap_pyfunction!(render_palette, m)?)?;
    m.add_function(wrap_pyfunction!(dataset_maps, m)?)?;
    m.add_function(wrap_pyfunction!(info_fields, m)?)?;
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
