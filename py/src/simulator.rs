//! `Simulator`: one environment's simulator, its episodes, observations and read access.

use env_core::render::RenderOptions;
use env_core::sim::{Observation, StepReport};
use env_core::{Config, CoreError, Sim};
use numpy::ndarray::Array;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyArray4};
use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use agents::navigation::GridNavigator;

use crate::convert::{grid, Int};
use crate::errors::{guard, ActionError, Error};
use crate::layout::{info_dict, layout_list};
use crate::lending::{self, detached, Held};
use crate::render::{image_array, MAX_RENDER_SIDE};
use crate::{actions, pickling, scenarios};

/// One environment's simulator: world, robots, belief map, frontiers.
///
/// Arrays of cells have shape `(height, width)`: axis 0 is `iy` (south → north), axis 1 is
/// `ix` (west → east); images from `render` are flipped so that north is up.
#[pyclass(module = "frontier_gym._core", name = "Simulator")]
pub struct PySim {
    pub(crate) inner: Held<Sim>,
    obs: Observation,
}

#[pymethods]
impl PySim {
    /// `config`: a shipped scenario name or a path to a TOML file; `overrides`: nested dicts
    /// named after the TOML tables.
    #[new]
    #[pyo3(signature = (config = "office", overrides = None))]
    fn new(py: Python<'_>, config: &str, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let inner = build(py, scenarios::load_config(config, overrides)?)?;
        Ok(Self::holding(inner))
    }

    /// Start an episode from `seed`; on the map file `map_file` when given (ROS YAML, PGM or
    /// PNG, resampled to `world.resolution`; relative to the working folder), else on the
    /// scenario's world.
    #[pyo3(signature = (seed, map_file = None))]
    fn reset(
        slf: &Bound<'_, Self>,
        seed: Int,
        map_file: Option<std::path::PathBuf>,
    ) -> PyResult<()> {
        let seed = seed.within("seed", 0, u64::MAX)?;
        detached(slf, held, |sim| sim.reset_on_map(seed, map_file.as_deref()))
    }

    /// The seed of the current episode's reset, or None before the first reset.
    #[getter]
    fn episode_seed(&self) -> PyResult<Option<u64>> {
        Ok(self.sim()?.episode_log().map(|log| log.seed))
    }

    /// The map file the current world was loaded from, or None for a generated world.
    #[getter]
    fn map_file(&self) -> PyResult<Option<std::path::PathBuf>> {
        Ok(self.sim()?.map_file().map(std::path::Path::to_path_buf))
    }

    /// The maps of the dataset folder skipped because they did not load
    /// (`world.skip_bad_maps = true`; `--skip-bad-maps`): `(path, error)` pairs in the order
    /// they were met, each map once; empty otherwise.
    fn skipped_maps(&self) -> PyResult<Vec<(std::path::PathBuf, String)>> {
        Ok(self.sim()?.skipped_maps().to_vec())
    }

    /// Write the current ground truth as a ROS `map_server` map: the YAML at `yaml_path` and
    /// the PGM beside it (same name, `.pgm`), trinary, at the world's resolution and origin.
    fn save_world(slf: &Bound<'_, Self>, yaml_path: std::path::PathBuf) -> PyResult<()> {
        detached(slf, held, |sim| env_core::world::save_ros_map(sim.truth(), &yaml_path))
    }

    /// Step with one action per robot in the action mode: `(robots, 2)` numbers in [-1, 1]
    /// for `velocity` and `waypoint` (clipped), `(robots,)` integers for `discrete` and
    /// `frontier`; with `one_robot` (one-robot scenarios only), robot 0's action alone:
    /// `(2,)` or one integer. Returns `(reward, terminated, truncated, info)`.
    #[pyo3(signature = (actions, one_robot = false))]
    fn step<'py>(
        slf: &Bound<'py, Self>,
        actions: &Bound<'py, PyAny>,
        one_robot: bool,
    ) -> PyResult<(f64, bool, bool, Bound<'py, PyDict>)> {
        let py = slf.py();
        // No borrow is held while the actions are read: reading them may run Python code,
        // and so other threads.
        let (mode, robots, max_frontiers) = {
            let this = lending::borrow(slf)?;
            let config = this.sim()?.config();
            (config.action.mode, config.robot.count, config.observation.max_frontiers)
        };
        if one_robot && robots != 1 {
            return Err(ActionError::new_err(format!(
                "one_robot=True takes one robot's action, but this environment has {robots} \
                 robots: pass one action per robot"
            )));
        }
        let rows =
            if one_robot { actions::Rows::One } else { actions::Rows::Each(robots, "robot") };
        let acts = actions::actions_from(actions, mode, rows, max_frontiers)?;
        let r = detached(slf, held, |sim| {
            sim.step(&acts).map_err(|e| match e {
                // Name the robot whose action was rejected (only on the error path).
                CoreError::Action(m) if acts.len() > 1 => {
                    match acts.iter().position(|&a| sim.check_action(a).is_err()) {
                        Some(i) => CoreError::Action(format!("robot {i}: {m}")),
                        None => CoreError::Action(m),
                    }
                }
                other => other,
            })
        })?;
        let info =
            info_dict(py, &StepReport { info: &r.info, robot_rewards: Some(&r.robot_rewards) })?;
        Ok((r.reward, r.terminated, r.truncated, info))
    }

    /// Check one robot's action as `step` would, without stepping: an `ActionError` (naming
    /// what is wrong and what is allowed) for an action `step` refuses. For callers that
    /// collect actions one robot at a time, such as the AEC form of the `PettingZoo` env.
    fn check_action(&self, action: &Bound<'_, PyAny>) -> PyResult<()> {
        let sim = self.sim()?;
        let config = sim.config();
        let (mode, rows) = (config.action.mode, config.observation.max_frontiers);
        for &a in &actions::actions_from(action, mode, actions::Rows::One, rows)? {
            sim.check_action(a).map_err(Error)?;
        }
        Ok(())
    }

    /// One robot's action, the observation arrays and the info fields of this configuration:
    /// a list of dicts with `kind` (`"action"`, first, then `"observation"` and `"info"`),
    /// `name`, `dtype` (numpy name), `shape`, `low`, `high`, `per_robot`, `step_only` and `doc`.
    fn layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        layout_list(py, &self.sim()?.layout())
    }

    /// Which `frontier` actions of `robot` select a cluster: bool `(K,)`, false for the empty
    /// rows of its frontier table (what `MaskablePPO`'s `action_masks` wants).
    #[pyo3(signature = (robot = Int(0)), text_signature = "($self, robot = 0)")]
    fn action_mask<'py>(
        &self,
        py: Python<'py>,
        robot: Int,
    ) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let robot = self.robot(robot)?;
        Ok(self.sim()?.action_mask(robot).map_err(Error)?.into_pyarray(py))
    }

    /// Observation of `robot`: dict of fresh arrays `map`, `global_map`, `frontiers`, `state`.
    #[pyo3(signature = (robot = Int(0)), text_signature = "($self, robot = 0)")]
    fn observe<'py>(&mut self, py: Python<'py>, robot: Int) -> PyResult<Bound<'py, PyDict>> {
        let robot = self.robot(robot)?;
        self.inner.get()?.observe(robot, &mut self.obs).map_err(Error)?;
        let s = self.sim()?.observation_shape();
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
        let s = self.sim()?.observation_shape();
        let d = PyDict::new(py);
        d.set_item("map", (s.map[0], s.map[1], s.map[2]))?;
        d.set_item("global_map", (s.global_map[0], s.global_map[1], s.global_map[2]))?;
        d.set_item("frontiers", (s.frontiers[0], s.frontiers[1]))?;
        d.set_item("state", (s.state,))?;
        Ok(d)
    }

    /// Info of the last reset or step (same keys as `step` returns).
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        info_dict(py, &StepReport { info: self.sim()?.info(), robot_rewards: None })
    }

    /// Wall-clock seconds of each stage of the last step: `navigation`, `physics`, `lidar`, `coverage`,
    /// `frontier`, `clusters`, `total` (kept out of `info`, which replays bit for bit).
    fn timings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = &self.sim()?.info().times;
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
    #[pyo3(signature = (robot = Int(0)), text_signature = "($self, robot = 0)")]
    fn belief_logodds<'py>(
        &self,
        py: Python<'py>,
        robot: Int,
    ) -> PyResult<Bound<'py, PyArray2<i16>>> {
        let b = self.belief_of(robot)?;
        let s = b.spec();
        Ok(grid(py, s.height(), s.width(), b.logodds().to_vec()))
    }

    /// Occupancy probability per cell of `robot`'s map, float32 `(height, width)`; 0.5 for
    /// unknown cells.
    #[pyo3(signature = (robot = Int(0)), text_signature = "($self, robot = 0)")]
    fn belief_probability<'py>(
        &self,
        py: Python<'py>,
        robot: Int,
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
    #[pyo3(signature = (robot = Int(0)), text_signature = "($self, robot = 0)")]
    fn cell_states<'py>(&self, py: Python<'py>, robot: Int) -> PyResult<Bound<'py, PyArray2<u8>>> {
        let b = self.belief_of(robot)?;
        let s = b.spec();
        Ok(grid(py, s.height(), s.width(), (0..s.len()).map(|i| b.state(i) as u8).collect()))
    }

    /// Cell states (as `cell_states`) of `robot`'s map in a `side` × `side` window around each
    /// of `points` (`(x, y)` in metres), uint8 `(len(points), side, side)`: the window of a point
    /// in cell `(ix, iy)` (clamped to the map) covers rows `iy - side/2 …` and columns
    /// `ix - side/2 …`; cells beyond the map are unknown (0). `O(points × side²)`, whatever the
    /// map's size: for agents that read the belief around a few goals every step.
    #[pyo3(signature = (points, side, robot = Int(0)), text_signature = "($self, points, side, robot = 0)")]
    fn cell_state_windows<'py>(
        &self,
        py: Python<'py>,
        points: Vec<[f64; 2]>,
        side: Int,
        robot: Int,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let side = usize::from(side.within("side", 1u16, 4096)?);
        let out = self.window_states(&points, side, robot)?;
        let array = Array::from_shape_vec((points.len(), side, side), out)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(array.into_pyarray(py))
    }

    /// The windows of `cell_state_windows` (side `blocks · block` cells) pooled to blocks:
    /// float32 `(len(points), 4, blocks, blocks)`, entry `[k, s, i, j]` the fraction of block
    /// `(i, j)`'s `block` × `block` cells that are in state `s` (0 unknown, 1 free, 2 occupied,
    /// 3 uncertain; cells beyond the map unknown). What a learned gain reads around each goal,
    /// without handing the cells to Python: `O(points × (blocks · block)²)`.
    #[pyo3(
        signature = (points, blocks, block, robot = Int(0)),
        text_signature = "($self, points, blocks, block, robot = 0)"
    )]
    fn cell_state_fractions<'py>(
        &self,
        py: Python<'py>,
        points: Vec<[f64; 2]>,
        blocks: Int,
        block: Int,
        robot: Int,
    ) -> PyResult<Bound<'py, PyArray4<f32>>> {
        let blocks = usize::from(blocks.within("blocks", 1u16, 1024)?);
        let block = usize::from(block.within("block", 1u16, 256)?);
        let side = blocks * block;
        if side > 4096 {
            return Err(PyValueError::new_err(format!(
                "blocks × block must be at most 4096 cells, got {blocks} × {block} = {side}"
            )));
        }
        let k = points.len();
        let counts = self.window_counts(&points, blocks, block, robot)?;
        // As numpy's mean over a block: the exact count over the cells, in f64, then rounded.
        let n = f64::from(u32::try_from(block * block).unwrap_or(u32::MAX));
        #[allow(clippy::cast_possible_truncation)]
        let fractions = counts.iter().map(|&m| (f64::from(m) / n) as f32).collect();
        let array = Array::from_shape_vec((k, 4, blocks, blocks), fractions)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(array.into_pyarray(py))
    }

    /// Cell states of `robot`'s safe-region grid (`frontier.model = "safe_region"`: the scans
    /// cut at `frontier.safe_range`, on which the frontiers are found), as `cell_states`; None
    /// with the standard model.
    #[pyo3(signature = (robot = Int(0)), text_signature = "($self, robot = 0)")]
    fn safe_region_states<'py>(
        &self,
        py: Python<'py>,
        robot: Int,
    ) -> PyResult<Option<Bound<'py, PyArray2<u8>>>> {
        let robot = robot_index(robot, self.sim()?.config().robot.count)?;
        Ok(self.sim()?.safe_belief_of(robot).map(|b| {
            let s = b.spec();
            grid(py, s.height(), s.width(), (0..s.len()).map(|i| b.state(i) as u8).collect())
        }))
    }

    /// Ground-truth occupancy, bool `(height, width)`.
    fn ground_truth<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<bool>>> {
        let t = self.sim()?.truth();
        let s = t.spec();
        Ok(grid(py, s.height(), s.width(), t.occupied().to_vec()))
    }

    /// Region label per cell, uint8 `(height, width)`: 0 wall, 1 lobby, 2 corridor, 3 room; None
    /// for worlds without labels (only the hotel and warehouse generators make them).
    fn region_labels<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<u8>>>> {
        let s = self.sim()?.truth().spec();
        Ok(self.sim()?.regions().map(|r| grid(py, s.height(), s.width(), r.to_vec())))
    }

    /// Explorable cells (the free cells the lidar observes from the poses a robot reaches from the
    /// spawn), bool `(height, width)`.
    fn explorable<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<bool>>> {
        let s = self.sim()?.truth().spec();
        Ok(grid(py, s.height(), s.width(), self.sim()?.explorable().to_vec()))
    }

    /// Privileged: for each of `points` (`(x, y)` pairs in metres, e.g. the clusters' goals),
    /// the area in m² of the cells unknown on `robot`'s map that a full turn of the lidar there
    /// would observe in the ground truth (each beam up to its range and the first wall). Reads
    /// the truth, so it is for teachers and analysis, never for what a policy observes.
    #[pyo3(signature = (points, robot = Int(0)), text_signature = "($self, points, robot = 0)")]
    fn revealed_area<'py>(
        slf: &Bound<'py, Self>,
        points: Vec<[f64; 2]>,
        robot: Int,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let robot = lending::borrow(slf)?.robot(robot)?;
        let areas = detached(slf, held, |sim| sim.revealed_area(robot, &points))?;
        Ok(areas.into_pyarray(slf.py()))
    }

    /// Frontier cells of `robot`'s map as int64 `(n, 2)` rows `[ix, iy]`, ascending by flat
    /// index.
    #[pyo3(signature = (robot = Int(0)), text_signature = "($self, robot = 0)")]
    fn frontier_cells<'py>(
        &self,
        py: Python<'py>,
        robot: Int,
    ) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let spec = self.belief_of(robot)?.spec();
        let robot = robot_index(robot, self.sim()?.config().robot.count)?;
        let cells = self.sim()?.frontier_of(robot).sorted();
        let n = cells.len();
        Ok(grid(py, n, 2, cells_xy(spec, &cells)))
    }

    /// Frontier clusters of `robot`'s map, ordered by smallest cell index: list of dicts with
    /// `cells` (n, 2), `length` (m), `centroid`, `goal` (x, y in m), `goal_cell` (ix, iy) and
    /// `gain` (m²).
    #[pyo3(signature = (robot = Int(0)), text_signature = "($self, robot = 0)")]
    fn frontier_clusters<'py>(&self, py: Python<'py>, robot: Int) -> PyResult<Bound<'py, PyList>> {
        let spec = self.belief_of(robot)?.spec();
        let robot = robot_index(robot, self.sim()?.config().robot.count)?;
        let list = PyList::empty(py);
        for c in self.sim()?.clusters_of(robot).as_slice() {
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

    /// The clusters behind the rows of `robot`'s frontier table, as indices into
    /// `frontier_clusters(robot)`: nearest goal first (Euclidean), ties to the lower index, at
    /// most `max_frontiers` (row `k` of the observation's `frontiers` is cluster `rows[k]`).
    #[pyo3(signature = (robot = Int(0)), text_signature = "($self, robot = 0)")]
    fn frontier_rows(&self, robot: Int) -> PyResult<Vec<usize>> {
        let robot = robot_index(robot, self.sim()?.config().robot.count)?;
        Ok(self.sim()?.frontier_rows(robot))
    }

    /// Robot poses, float64 `(robots, 3)`: x, y in metres, theta in radians.
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let p = self.sim()?.poses();
        Ok(grid(py, p.len(), 3, p.iter().flatten().copied().collect()))
    }

    /// The poses the robots' last scans were mapped from, float64 `(robots, 3)`: the true
    /// poses plus the `pose_noise` error (equal to `poses()` when it is off).
    fn estimated_poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let p = self.sim()?.estimated_poses();
        Ok(grid(py, p.len(), 3, p.iter().flatten().copied().collect()))
    }

    /// Last scan of `robot`: `(ranges float32, angles float64 relative to the heading,
    /// returned bool)`.
    #[pyo3(signature = (robot = Int(0)), text_signature = "($self, robot = 0)")]
    #[allow(clippy::type_complexity)]
    fn scan<'py>(
        &self,
        py: Python<'py>,
        robot: Int,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<bool>>)>
    {
        let robot = self.robot(robot)?;
        let s = &self.sim()?.scans()[robot];
        Ok((
            s.ranges.clone().into_pyarray(py),
            self.sim()?.lidar_offsets().into_pyarray(py),
            s.returned.clone().into_pyarray(py),
        ))
    }

    /// RGB image uint8 `(h, w, 3)`, north up (robot 0's map when each robot keeps one).
    #[pyo3(signature = (show_truth = false, show_scan = true, max_side = Int(800)), text_signature = "($self, show_truth = False, show_scan = True, max_side = 800)")]
    fn render<'py>(
        &self,
        py: Python<'py>,
        show_truth: bool,
        show_scan: bool,
        max_side: Int,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let max_side = usize::try_from(max_side.0)
            .ok()
            .filter(|side| (16..=MAX_RENDER_SIDE).contains(side))
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "max_side must be in [16, {MAX_RENDER_SIDE}] pixels, got {}",
                    max_side.shown()
                ))
            })?;
        image_array(py, self.sim()?.render(RenderOptions { show_truth, show_scan, max_side }))
    }

    /// Total entropy of `robot`'s map recomputed from every cell, in bits (O(map); for checks).
    #[pyo3(signature = (robot = Int(0)), text_signature = "($self, robot = 0)")]
    fn recompute_entropy(&self, robot: Int) -> PyResult<f64> {
        Ok(env_core::map::fixed_to_bits(self.belief_of(robot)?.recompute_entropy_fixed()))
    }

    /// Total entropy of `robot`'s map as maintained incrementally, in bits.
    #[pyo3(signature = (robot = Int(0)), text_signature = "($self, robot = 0)")]
    fn map_entropy(&self, robot: Int) -> PyResult<f64> {
        Ok(self.belief_of(robot)?.entropy_bits())
    }

    /// `"team"`, `"individual"` or `"comm_range"` (`map.sharing`; one robot always has one
    /// map, reported as `"team"`).
    #[getter]
    fn map_sharing(&self) -> PyResult<&'static str> {
        Ok(self.sim()?.sharing().name())
    }

    /// Entropy right after the last reset, in bits.
    #[getter]
    fn entropy_at_reset(&self) -> PyResult<f64> {
        Ok(env_core::map::fixed_to_bits(self.sim()?.entropy_at_reset_fixed()))
    }

    /// Frontier cells of `robot`'s map by the definition, scanning the whole map: `(n, 2)` like
    /// `frontier_cells` (O(map); the oracle for tests).
    #[pyo3(signature = (robot = Int(0)), text_signature = "($self, robot = 0)")]
    fn reference_frontier_cells<'py>(
        &self,
        py: Python<'py>,
        robot: Int,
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
        let this = lending::borrow(slf)?;
        let state = pickling::sim_state(slf.py(), this.sim()?)?;
        Ok((slf.getattr("_from_state")?, (state,)))
    }

    /// The simulator a pickled state describes (see `__reduce__`).
    #[staticmethod]
    fn _from_state(py: Python<'_>, state: &Bound<'_, PyDict>) -> PyResult<Self> {
        let config = pickling::sim_config(state)?;
        let (mode, max_steps, robots) =
            (config.action.mode, config.episode.max_steps, config.robot.count);
        let mut inner = build(py, config)?;
        if let Some(log) = pickling::sim_episode_log(state, mode, max_steps, robots)? {
            py.detach(|| guard(|| inner.replay(&log)))?;
        }
        Ok(Self::holding(inner))
    }

    /// The effective configuration as TOML text.
    #[getter]
    fn config_toml(&self) -> PyResult<String> {
        Ok(self.sim()?.config().to_toml_string().map_err(Error)?)
    }
    /// Scenario name.
    #[getter]
    fn name(&self) -> PyResult<String> {
        Ok(self.sim()?.config().name.clone())
    }
    /// `"velocity"`, `"discrete"`, `"frontier"` or `"waypoint"`.
    #[getter]
    fn action_mode(&self) -> PyResult<&'static str> {
        Ok(scenarios::action_mode(self.sim()?.config()))
    }
    /// Rows K of the frontier table: the size of the `frontier` action space.
    #[getter]
    fn max_frontiers(&self) -> PyResult<usize> {
        Ok(scenarios::max_frontiers(self.sim()?.config()))
    }
    /// Names of the discrete actions, in index order.
    #[getter]
    #[allow(clippy::unused_self)] // a property of the environment, like the others
    fn discrete_actions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, scenarios::discrete_actions())
    }
    /// Number of robots.
    #[getter]
    fn num_robots(&self) -> PyResult<usize> {
        Ok(self.sim()?.config().robot.count)
    }
    /// `(height, width)` of the grid in cells.
    #[getter]
    fn shape(&self) -> PyResult<(usize, usize)> {
        let s = self.sim()?.belief().spec();
        Ok((s.height(), s.width()))
    }
    /// Cell side in metres.
    #[getter]
    fn resolution(&self) -> PyResult<f64> {
        Ok(self.sim()?.belief().spec().resolution())
    }
    /// World position `(x, y)` of the lower-left corner of cell (0, 0).
    #[getter]
    fn origin(&self) -> PyResult<(f64, f64)> {
        let o = self.sim()?.belief().spec().origin();
        Ok((o[0], o[1]))
    }
    /// `episode.max_steps`.
    #[getter]
    fn max_steps(&self) -> PyResult<u32> {
        Ok(self.sim()?.config().episode.max_steps)
    }
    /// Frontier detector backend name (`frontier.detector`).
    #[getter]
    fn detector(&self) -> PyResult<&'static str> {
        Ok(self.sim()?.config().frontier.detector.name())
    }
    /// Frontier model name (`frontier.model`: `standard` or `safe_region`).
    #[getter]
    fn frontier_model(&self) -> PyResult<&'static str> {
        Ok(self.sim()?.config().frontier.model.name())
    }
    /// Whether the episode has ended.
    #[getter]
    fn done(&self) -> PyResult<bool> {
        Ok(self.sim()?.is_done())
    }
}

/// The simulator a `Simulator` holds.
fn held(sim: &mut PySim) -> &mut Held<Sim> {
    &mut sim.inner
}

impl PySim {
    fn holding(sim: Sim) -> Self {
        Self { inner: Held::new(sim, "Simulator"), obs: Observation::default() }
    }

    /// The simulator, or a `StateError` while another thread's call works on it.
    pub(crate) fn sim(&self) -> PyResult<&Sim> {
        self.inner.get()
    }

    /// `robot` as an index into the robots of the running episode.
    pub(crate) fn robot(&self, robot: Int) -> PyResult<usize> {
        let index = robot_index(robot, self.sim()?.config().robot.count)?;
        self.sim()?.check_robot(index).map_err(Error)?;
        Ok(index)
    }

    /// The map `robot` builds; readable before the first reset (all unknown).
    fn belief_of(&self, robot: Int) -> PyResult<&env_core::map::BeliefMap> {
        let robot = robot_index(robot, self.sim()?.config().robot.count)?;
        Ok(self.sim()?.belief_of(robot))
    }

    /// Per point, state and block of its window (as `cell_state_fractions` lays them out), the
    /// number of the block's cells in that state; cells beyond the map count as unknown.
    fn window_counts(
        &self,
        points: &[[f64; 2]],
        blocks: usize,
        block: usize,
        robot: Int,
    ) -> PyResult<Vec<u32>> {
        let b = self.belief_of(robot)?;
        let spec = b.spec();
        let (w, h, res, [ox, oy]) = (spec.width(), spec.height(), spec.resolution(), spec.origin());
        let side = blocks * block;
        let plane = blocks * blocks;
        let mut counts = vec![0u32; points.len() * 4 * plane];
        for (k, p) in points.iter().enumerate() {
            let (ix, iy) = window_cell(p, k, [ox, oy], res, w, h)?;
            let out = &mut counts[k * 4 * plane..(k + 1) * 4 * plane];
            // Columns of the window on the map: c in [c0, c1).
            let c0 = (side / 2).saturating_sub(ix);
            let c1 = side.min(w + side / 2 - ix);
            for r in 0..side {
                let Some(y) = (iy + r).checked_sub(side / 2).filter(|&y| y < h) else { continue };
                let row = (r / block) * blocks;
                for bc in (c0 / block)..c1.div_ceil(block) {
                    for c in (bc * block).max(c0)..(bc * block + block).min(c1) {
                        let state = b.state(y * w + ix + c - side / 2) as usize;
                        out[state * plane + row + bc] += 1;
                    }
                }
            }
            // Unknown: whatever of each block is not known (off the map included).
            let n = u32::try_from(block * block).unwrap_or(u32::MAX);
            for i in 0..plane {
                out[i] = n - out[plane + i] - out[2 * plane + i] - out[3 * plane + i];
            }
        }
        Ok(counts)
    }

    /// The cell states of `robot`'s map in a `side` × `side` window around each point, row by
    /// row, window after window (see `cell_state_windows`).
    fn window_states(&self, points: &[[f64; 2]], side: usize, robot: Int) -> PyResult<Vec<u8>> {
        let b = self.belief_of(robot)?;
        let spec = b.spec();
        let (w, h, res, [ox, oy]) = (spec.width(), spec.height(), spec.resolution(), spec.origin());
        let mut out = vec![0u8; points.len() * side * side];
        for (k, p) in points.iter().enumerate() {
            // The window's first row and column may lie off the map (negative), where the
            // cells stay unknown.
            let (ix, iy) = window_cell(p, k, [ox, oy], res, w, h)?;
            let window = &mut out[k * side * side..(k + 1) * side * side];
            for r in 0..side {
                let Some(y) = (iy + r).checked_sub(side / 2).filter(|&y| y < h) else { continue };
                for c in 0..side {
                    if let Some(x) = (ix + c).checked_sub(side / 2).filter(|&x| x < w) {
                        window[r * side + c] = b.state(y * w + x) as u8;
                    }
                }
            }
        }
        Ok(out)
    }
}

/// The cell `(ix, iy)` of window point `p` (at index `k` of the caller's points), clamped to the
/// `w` × `h` map of origin `origin` and resolution `res`.
fn window_cell(
    p: &[f64; 2],
    k: usize,
    origin: [f64; 2],
    res: f64,
    w: usize,
    h: usize,
) -> PyResult<(usize, usize)> {
    if !(p[0].is_finite() && p[1].is_finite()) {
        return Err(PyValueError::new_err(format!(
            "points must be finite (x, y) pairs in metres, got {p:?} at index {k}"
        )));
    }
    // Clamped to [0, n - 1] first, and maps hold fewer than 2²⁶ cells: the casts are exact.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss, clippy::cast_precision_loss)]
    let cell =
        |v: f64, o: f64, n: usize| ((v - o) / res).floor().clamp(0.0, (n - 1) as f64) as usize;
    Ok((cell(p[0], origin[0], w), cell(p[1], origin[1], h)))
}

/// A simulator of `config` with the baselines' navigator (for the `frontier` and `waypoint`
/// actions).
fn build(py: Python<'_>, config: Config) -> PyResult<Sim> {
    let mut inner = py.detach(|| guard(|| Sim::new(config)))?;
    inner.set_navigator(Box::new(GridNavigator::new()));
    Ok(inner)
}

/// A robot index from Python, checked against the `n` robots: an `IndexError` naming the
/// range otherwise (negative indices do not count from the end: a robot index is an id).
fn robot_index(robot: Int, n: usize) -> PyResult<usize> {
    usize::try_from(robot.0).ok().filter(|&r| r < n).ok_or_else(|| {
        PyIndexError::new_err(format!(
            "robot index {} out of range: this environment has {n} robot(s), indices \
             0 to {}",
            robot.shown(),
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
