//! The simulator of one environment and its step, stage by stage.

use std::time::Instant;

use rand::SeedableRng;
use rand_pcg::Pcg64;

use rayon::prelude::*;

use crate::config::{Config, DetectorKind, MapSharing};
use crate::error::{CoreError, Result};
use crate::frontier::{FrontierClusters, FrontierSet};
use crate::map::{BeliefMap, CellState, Observers, SensorModel, UNKNOWN};
use crate::physics::Physics;
use crate::sensor::{Lidar, Scan, TeamScan};
use crate::world::GroundTruth;

use super::action::{to_command, Action};
use super::maps::{merge_pair, DetectParams, RobotMap};
use super::navigate::{Goal, Navigator};
use super::spawn::spawn_poses;

/// Index of the crop-sized block counts of [`Sim::belief`] (also the planning grid of `agents`).
pub const CROP_BLOCKS: usize = 0;
/// Index of the block counts behind the whole-map view.
pub const GLOBAL_BLOCKS: usize = 1;
/// Index of the block counts behind the gain estimate A(f).
pub const GAIN_BLOCKS: usize = 2;
/// Index of the block counts of the navigation planning grid (blocks of about half a robot
/// radius, used by the `agents` crate).
pub const PLAN_BLOCKS: usize = 3;
/// Index of the block counts of the coarse route grid (blocks of at least a robot diameter:
/// Keidar & Kaminka's robot-sized planning cells), for long-range route costs.
pub const ROUTE_BLOCKS: usize = 4;

/// Wall-clock time of each stage of the last step, in nanoseconds. With a map per robot,
/// `frontier` and `clusters` are summed over the maps (for `wfd_ip` the maps' work runs
/// concurrently, so their sum can exceed the stage's share of `total`), and `lidar` includes
/// merging maps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StageTimes {
    /// Turning goal-directed actions into motion (the navigator; 0 in the motion modes).
    pub navigation: u64,
    /// Rapier step.
    pub physics: u64,
    /// Lidar traversal fused with the belief update.
    pub lidar: u64,
    /// Reward and episode bookkeeping over the changed cells.
    pub reward: u64,
    /// Frontier detector.
    pub frontier: u64,
    /// Frontier clustering and features.
    pub clusters: u64,
    /// The whole step.
    pub total: u64,
}

/// Everything a step reports besides the observation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepInfo {
    /// Known fraction of the explorable area (free space reachable from the spawn).
    pub explored_fraction: f64,
    /// Total map entropy in bits (summed over the robots' maps when each keeps its own).
    pub entropy_bits: f64,
    /// Information gain of the step in m² (the reward before penalties).
    pub information_gain: f64,
    /// The gain each robot's own scan made, m²: with a team map scans are applied in robot
    /// order, each credited with the entropy it removed; with a map per robot, the entropy the
    /// step removed from the robot's own map (its scan and any merge). They sum to
    /// `information_gain`.
    pub robot_gains: Vec<f64>,
    /// Robots in contact with a wall or a robot after this step.
    pub collisions: u32,
    /// Collisions summed over the episode.
    pub total_collisions: u64,
    /// Distance travelled per robot since reset, metres.
    pub path_length: Vec<f64>,
    /// Area observed by the scans of two or more distinct robots since reset, m² (0 for one
    /// robot). A scan observes the cells its replay into the belief touches.
    pub overlap_area: f64,
    /// `overlap_area` as a fraction of the area observed by any robot (the known cells).
    pub overlap_fraction: f64,
    /// Frontier cells (summed over the robots' maps when each keeps its own).
    pub frontier_cells: usize,
    /// Frontier clusters of at least `frontier.min_cluster_cells` cells (summed over the
    /// robots' maps when each keeps its own).
    pub frontier_clusters: usize,
    /// Cells whose log-odds the step changed (summed over the robots' maps when each keeps
    /// its own; a merged cell counts in each map it changed).
    pub changed_cells: usize,
    /// Cell values changed by merging robots' maps this step, counted once per map changed
    /// (`map.sharing = "comm_range"`; 0 otherwise).
    pub merged_cells: usize,
    /// Steps since reset.
    pub step: u32,
    /// Stage timings of the step.
    pub times: StageTimes,
}

/// What `step` returns.
#[derive(Debug, Clone, PartialEq)]
pub struct StepResult {
    /// Reward of the step (shared by the team): the team's gain minus penalties.
    pub reward: f64,
    /// Reward of each robot: its own gain minus its penalties (time, its own collision).
    pub robot_rewards: Vec<f64>,
    /// The episode ended: no frontier left or the explored threshold reached.
    pub terminated: bool,
    /// The episode hit `episode.max_steps`.
    pub truncated: bool,
    /// Metrics of the step.
    pub info: StepInfo,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    NeedsReset,
    Running,
    Done,
}

/// One environment: a world, its robots, their belief map(s) and the frontier detector(s).
///
/// With `map.sharing = "team"` all robots write into one map. With `"individual"` and
/// `"comm_range"` every robot has its own map, frontier detector, frontier set, clusters and
/// whole-map view (see [`Sim::belief_of`]); its scans update only its own map, and its
/// observation, frontier table, action mask and goal-directed actions read only it. With
/// `"comm_range"` two robots within `map.comm_range` merge their maps at the end of a step,
/// after all scans (rule in `sim::maps`). One robot has one map in every mode.
#[derive(Debug)]
pub struct Sim {
    pub(crate) config: Config,
    /// A map file is loaded once; generated worlds are made at each reset.
    loaded: Option<GroundTruth>,
    pub(crate) truth: GroundTruth,
    explorable: Vec<bool>,
    explorable_cells: u64,
    explored_cells: u64,
    physics: Physics,
    lidar: Lidar,
    /// The team's map, or one map per robot (`map.sharing`).
    pub(crate) maps: Vec<RobotMap>,
    /// Whether some robot's map knows each cell (only with a map per robot), and how many do.
    known_any: Vec<bool>,
    known_cells: u64,
    /// `merged[i * n + j]`: how far robot `i`'s map has merged robot `j`'s log.
    merged: Vec<usize>,
    /// Which robot observed each cell first, and which cells several did (teams only).
    observers: Observers,
    pub(crate) scans: Vec<Scan>,
    rng: Pcg64,
    phase: Phase,
    pub(crate) steps: u32,
    pub(crate) poses: Vec<[f64; 3]>,
    pub(crate) last_command: Vec<[f64; 2]>,
    pub(crate) collided: Vec<bool>,
    path_length: Vec<f64>,
    robot_gains: Vec<f64>,
    /// Cells changed by merges in the last step.
    merged_cells: usize,
    total_collisions: u64,
    entropy_at_reset: u64,
    info: StepInfo,
    /// Region label per cell (`world::Region`), for generators that make them.
    regions: Option<Vec<u8>>,
    /// Turns `frontier` and `waypoint` actions into motion.
    navigator: Option<Box<dyn Navigator>>,
    /// Process-wide number of the current episode (see [`Sim::episode_serial`]).
    episode_serial: u64,
}

/// Source of [`Sim::episode_serial`]: one number per reset in this process.
static EPISODES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

impl Sim {
    /// A simulator for a validated configuration; call [`Sim::reset`] before stepping.
    pub fn new(config: Config) -> Result<Self> {
        config.validate()?;
        let loaded = config.world.load_map(config.base_dir.as_deref())?;
        let (truth, regions) = match &loaded {
            Some(t) => (t.clone(), None),
            None => config.world.generate(config.world.seed.unwrap_or(0))?,
        };
        let mut sim = Self {
            explorable: Vec::new(),
            explorable_cells: 0,
            explored_cells: 0,
            physics: Physics::new(&truth, config.episode.dt),
            lidar: Lidar::new(&config.lidar),
            maps: new_maps(&config, &truth),
            known_any: Vec::new(),
            known_cells: 0,
            merged: Vec::new(),
            observers: Observers::default(),
            scans: Vec::new(),
            rng: Pcg64::seed_from_u64(0),
            phase: Phase::NeedsReset,
            steps: 0,
            poses: Vec::new(),
            last_command: Vec::new(),
            collided: Vec::new(),
            path_length: Vec::new(),
            robot_gains: Vec::new(),
            merged_cells: 0,
            total_collisions: 0,
            entropy_at_reset: 0,
            info: StepInfo::default(),
            navigator: None,
            episode_serial: 0,
            regions,
            truth,
            loaded,
            config,
        };
        sim.phase = Phase::NeedsReset;
        Ok(sim)
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.config
    }
    /// The ground truth of the current episode.
    pub fn truth(&self) -> &GroundTruth {
        &self.truth
    }
    /// The team's belief map; robot 0's own map when each robot keeps one.
    pub fn belief(&self) -> &BeliefMap {
        &self.maps[0].belief
    }
    /// Frontier cells of [`Sim::belief`].
    pub fn frontier(&self) -> &FrontierSet {
        &self.maps[0].frontier
    }
    /// Frontier clusters of [`Sim::belief`].
    pub fn clusters(&self) -> &FrontierClusters {
        &self.maps[0].clusters
    }
    /// The map `robot` builds and decides on: its own with a map per robot, else the team's.
    /// (A robot index out of range reads robot 0's.)
    pub fn belief_of(&self, robot: usize) -> &BeliefMap {
        &self.maps[self.map_index(robot)].belief
    }
    /// Frontier cells of [`Sim::belief_of`] `robot`.
    pub fn frontier_of(&self, robot: usize) -> &FrontierSet {
        &self.maps[self.map_index(robot)].frontier
    }
    /// Frontier clusters of [`Sim::belief_of`] `robot`.
    pub fn clusters_of(&self, robot: usize) -> &FrontierClusters {
        &self.maps[self.map_index(robot)].clusters
    }
    /// Number of belief maps: 1 with a team map, else one per robot.
    pub fn map_count(&self) -> usize {
        self.maps.len()
    }
    /// Which map `robot` uses (an index below [`Sim::map_count`]): the same for every robot
    /// with a team map. Planners that keep state per map key it by this.
    pub fn map_index(&self, robot: usize) -> usize {
        if robot < self.maps.len() {
            robot
        } else {
            0
        }
    }
    /// How the robots share maps.
    pub fn sharing(&self) -> MapSharing {
        if self.maps.len() > 1 {
            self.config.map.sharing
        } else {
            MapSharing::Team
        }
    }
    /// Last scan of each robot.
    pub fn scans(&self) -> &[Scan] {
        &self.scans
    }
    /// Robot poses `[x, y, theta]`.
    pub fn poses(&self) -> &[[f64; 3]] {
        &self.poses
    }
    /// Region label per cell (`world::Region` as u8, row-major), when the world has them.
    pub fn regions(&self) -> Option<&[u8]> {
        self.regions.as_deref()
    }
    /// Explorable mask of the current world (row-major).
    pub fn explorable(&self) -> &[bool] {
        &self.explorable
    }
    /// Info of the last reset or step.
    pub fn info(&self) -> &StepInfo {
        &self.info
    }
    /// Entropy (fixed point) right after the last reset.
    pub fn entropy_at_reset_fixed(&self) -> u64 {
        self.entropy_at_reset
    }
    /// Beam angles of the lidar relative to the heading.
    pub fn lidar_offsets(&self) -> Vec<f64> {
        self.lidar.offsets().to_vec()
    }
    /// An error unless an episode has been started and `robot` is one of its robots: what
    /// reads the episode's state (observations, scans, policies) checks this first.
    pub fn check_robot(&self, robot: usize) -> Result<()> {
        if self.phase == Phase::NeedsReset {
            return Err(CoreError::State("no episode yet: call reset() first".into()));
        }
        let n = self.poses.len();
        if robot >= n {
            return Err(CoreError::Action(format!(
                "robot index {robot} out of range; this environment has {n} robot(s)"
            )));
        }
        Ok(())
    }

    /// A number that identifies the current episode of this simulator within the process
    /// (every reset of every simulator takes a new one; 0 before the first reset). For caches
    /// kept outside the simulator, such as a navigator's planning grid: never part of an
    /// episode's results, which depend on seeds and actions only.
    pub fn episode_serial(&self) -> u64 {
        self.episode_serial
    }

    /// Set the navigator that turns `frontier` and `waypoint` actions into motion.
    pub fn set_navigator(&mut self, navigator: Box<dyn Navigator>) {
        self.navigator = Some(navigator);
    }

    /// Whether a navigator is set.
    pub fn has_navigator(&self) -> bool {
        self.navigator.is_some()
    }

    /// The clusters behind the rows of `robot`'s frontier table (indices into
    /// [`Sim::clusters_of`] `robot`): nearest goal first (Euclidean), ties to the lower index,
    /// at most `observation.max_frontiers`.
    pub fn frontier_rows(&self, robot: usize) -> Vec<usize> {
        let Some(pose) = self.poses.get(robot) else { return Vec::new() };
        let mut order: Vec<(f64, usize)> = self
            .clusters_of(robot)
            .as_slice()
            .iter()
            .enumerate()
            .map(|(i, c)| ((c.goal[0] - pose[0]).hypot(c.goal[1] - pose[1]), i))
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        order.truncate(self.config.observation.max_frontiers);
        order.into_iter().map(|(_, i)| i).collect()
    }

    /// Which actions of the `frontier` mode select a cluster for `robot` (`true`) rather than
    /// an empty row of its table: `observation.max_frontiers` entries, what `MaskablePPO`'s
    /// `action_masks` wants.
    pub fn action_mask(&self, robot: usize) -> Result<Vec<bool>> {
        self.check_robot(robot)?;
        // The table holds the nearest clusters, as many as fit: no need to sort them here.
        let k = self.config.observation.max_frontiers;
        let rows = self.clusters_of(robot).as_slice().len().min(k);
        Ok((0..k).map(|row| row < rows).collect())
    }

    /// `action` after checking it against the action mode (see [`Action::checked`]); in a
    /// goal-directed mode also that a navigator is set.
    pub fn check_action(&self, action: Action) -> Result<Action> {
        let mode = self.config.action.mode;
        let a = action.checked(mode, self.config.observation.max_frontiers)?;
        if mode.is_goal_directed() && self.navigator.is_none() {
            return Err(CoreError::State(format!(
                "the `{}` action mode needs a navigator to turn goals into motion: set one with \
                 Sim::set_navigator (the agents crate provides one; the Python package sets it)",
                mode.name()
            )));
        }
        Ok(a)
    }

    /// Where a checked goal-directed action sends `robot`.
    fn goal_of(&self, robot: usize, action: Action) -> Goal {
        match action {
            Action::Frontier(k) => usize::try_from(k)
                .ok()
                .and_then(|k| self.frontier_rows(robot).get(k).copied())
                .map_or(Goal::None, |j| {
                    let c = &self.clusters_of(robot).as_slice()[j];
                    Goal::Frontier { cluster: j, goal: c.goal, centroid: c.centroid }
                }),
            Action::Waypoint([x, y]) => {
                let p = self.poses[robot];
                let r = self.config.lidar.max_range;
                let (sin, cos) = p[2].sin_cos();
                Goal::Point([p[0] + r * (cos * x - sin * y), p[1] + r * (sin * x + cos * y)])
            }
            Action::Velocity(_) | Action::Discrete(_) => Goal::None,
        }
    }

    /// Whether the episode has ended (a further step is an error).
    pub fn is_done(&self) -> bool {
        self.phase == Phase::Done
    }

    /// Start an episode: world (for generators), spawn, an initial scan, frontiers.
    ///
    /// Same seed, same episode: the world (unless `world.seed` fixes it), the spawn and the
    /// sensor noise all come from streams seeded by `seed`.
    pub fn reset(&mut self, seed: u64) -> Result<()> {
        self.phase = Phase::NeedsReset;
        if self.loaded.is_none() {
            let world_seed = self.config.world.seed.unwrap_or(seed);
            (self.truth, self.regions) = self.config.world.generate(world_seed)?;
            if self.truth.spec() != *self.maps[0].belief.spec() {
                self.maps = new_maps(&self.config, &self.truth);
            }
        } else if let Some(t) = &self.loaded {
            self.truth.clone_from(t);
        }
        self.rng = Pcg64::seed_from_u64(seed);
        let poses = spawn_poses(&self.truth, &self.config.robot, &mut self.rng)?;
        self.physics = Physics::new(&self.truth, self.config.episode.dt);
        for p in &poses {
            self.physics.add_robot(*p, self.config.robot.radius);
        }
        let spec = self.truth.spec();
        let seeds: Vec<(usize, usize)> =
            poses.iter().filter_map(|p| spec.world_to_cell(p[0], p[1])).collect();
        self.explorable = self.truth.reachable_from(&seeds);
        self.explorable_cells = self.explorable.iter().filter(|&&e| e).count() as u64;
        self.explored_cells = 0;
        let n = poses.len();
        self.poses = poses;
        self.last_command = vec![[0.0; 2]; n];
        self.collided = vec![false; n];
        self.path_length = vec![0.0; n];
        self.total_collisions = 0;
        self.steps = 0;
        self.episode_serial = EPISODES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.observers.reset(spec.len(), n);
        let g = self.config.observation.global_size;
        for m in &mut self.maps {
            m.reset(g);
        }
        self.known_any.clear();
        if self.maps.len() > 1 {
            self.known_any.resize(spec.len(), false);
        }
        self.known_cells = 0;
        self.merged.clear();
        if self.sharing() == MapSharing::CommRange {
            self.merged.resize(n * n, 0);
        }
        self.scans = vec![Scan::default(); n];
        let times = self.sense_and_detect();
        self.entropy_at_reset = self.maps.iter().map(|m| m.belief.entropy_fixed()).sum();
        self.info = self.make_info(0.0, 0, times);
        self.phase = Phase::Running;
        Ok(())
    }

    /// Advance one control period with one action per robot.
    pub fn step(&mut self, actions: &[Action]) -> Result<StepResult> {
        match self.phase {
            Phase::NeedsReset => {
                return Err(CoreError::State("step() called before reset()".into()));
            }
            Phase::Done => {
                return Err(CoreError::State(
                    "step() called after the episode ended; call reset() first".into(),
                ));
            }
            Phase::Running => {}
        }
        if actions.len() != self.poses.len() {
            return Err(CoreError::Action(format!(
                "expected one action per robot ({}), got {}",
                self.poses.len(),
                actions.len()
            )));
        }
        let checked = actions.iter().map(|&a| self.check_action(a)).collect::<Result<Vec<_>>>()?;
        let t0 = Instant::now();
        let mut normalized: Vec<[f64; 2]> = checked.iter().filter_map(|a| a.motion()).collect();
        if normalized.len() != checked.len() {
            // Goal-directed: the navigator (checked to be set) plans from the current belief.
            normalized.clear();
            let mut navigator = self.navigator.take();
            if let Some(nav) = navigator.as_mut() {
                for (i, &a) in checked.iter().enumerate() {
                    let goal = self.goal_of(i, a);
                    let [v, w] = nav.drive(self, i, goal);
                    // A navigator's output is clipped like a velocity action; NaN stops.
                    let clip = |x: f64| if x.is_finite() { x.clamp(-1.0, 1.0) } else { 0.0 };
                    normalized.push([clip(v), clip(w)]);
                }
            }
            self.navigator = navigator;
        }
        let navigation = elapsed(t0);
        let commands: Vec<(f64, f64)> =
            normalized.iter().map(|&n| to_command(n, &self.config.robot)).collect();
        self.last_command.copy_from_slice(&normalized);
        let t_physics = Instant::now();
        self.physics.step(&commands);
        let mut collisions = 0;
        for i in 0..self.poses.len() {
            let p = self.physics.pose(i);
            self.path_length[i] += (p[0] - self.poses[i][0]).hypot(p[1] - self.poses[i][1]);
            self.poses[i] = p;
            self.collided[i] = self.physics.contacts(i) > 0;
            collisions += u32::from(self.collided[i]);
        }
        self.total_collisions += u64::from(collisions);
        let physics = elapsed(t_physics);
        let before = self.maps[0].belief.entropy_fixed();
        let mut times = self.sense_and_detect();
        times.physics = physics;
        times.navigation = navigation;
        self.steps += 1;
        // Entropy can rise in a step (a free cell hit turns uncertain): a signed difference.
        let gain = if self.maps.len() == 1 {
            crate::map::entropy_difference_bits(before, self.maps[0].belief.entropy_fixed())
                * self.truth.spec().cell_area()
        } else {
            self.robot_gains.iter().sum()
        };
        let r = &self.config.reward;
        let reward = gain
            - r.time_penalty
            - r.collision_penalty * f64::from(u32::from(self.collided.iter().any(|&c| c)));
        let robot_rewards = self
            .robot_gains
            .iter()
            .zip(&self.collided)
            .map(|(g, &c)| g - r.time_penalty - r.collision_penalty * f64::from(u8::from(c)))
            .collect();
        times.total = elapsed(t0);
        self.info = self.make_info(gain, collisions, times);
        let e = &self.config.episode;
        let no_frontier =
            e.end_without_frontiers && self.maps.iter().all(|m| m.clusters.as_slice().is_empty());
        let terminated = no_frontier || self.info.explored_fraction >= e.explored_threshold;
        let truncated = !terminated && self.steps >= e.max_steps;
        if terminated || truncated {
            self.phase = Phase::Done;
        }
        Ok(StepResult { reward, robot_rewards, terminated, truncated, info: self.info.clone() })
    }

    /// Scan from every robot into its belief map (the team's or its own), merge maps of
    /// robots in range, then bring frontiers and clusters of every map up to date.
    fn sense_and_detect(&mut self) -> StageTimes {
        let t = Instant::now();
        for m in &mut self.maps {
            m.belief.begin_step();
        }
        let team = self.maps.len() == 1;
        let map_before: Vec<u64> = self.maps.iter().map(|m| m.belief.entropy_fixed()).collect();
        let radius = self.config.robot.radius;
        self.robot_gains.clear();
        let area = self.truth.spec().cell_area();
        for i in 0..self.poses.len() {
            let k = self.map_index(i);
            let belief = &mut self.maps[k].belief;
            let before = belief.entropy_fixed();
            let discs: Vec<([f64; 2], f64)> = self
                .poses
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, p)| ([p[0], p[1]], radius))
                .collect();
            // Robot ids fit u16 (at most 64 robots); scans of a single robot are not marked.
            match u16::try_from(i) {
                Ok(robot) if self.observers.is_tracking() => {
                    let mut target = TeamScan { belief, observers: &mut self.observers, robot };
                    self.lidar.scan(
                        &self.truth,
                        &mut target,
                        self.poses[i],
                        &discs,
                        &mut self.rng,
                        &mut self.scans[i],
                    );
                }
                _ => self.lidar.scan(
                    &self.truth,
                    belief,
                    self.poses[i],
                    &discs,
                    &mut self.rng,
                    &mut self.scans[i],
                ),
            }
            if team {
                self.robot_gains.push(
                    crate::map::entropy_difference_bits(
                        before,
                        self.maps[0].belief.entropy_fixed(),
                    ) * area,
                );
            }
        }
        let merged_cells = self.merge_in_range();
        if !team {
            for (m, &before) in self.maps.iter().zip(&map_before) {
                self.robot_gains.push(
                    crate::map::entropy_difference_bits(before, m.belief.entropy_fixed()) * area,
                );
            }
        }
        self.merged_cells = merged_cells;
        let lidar = elapsed(t);
        let t = Instant::now();
        if team {
            for c in self.maps[0].belief.changed() {
                if c.before == UNKNOWN && self.explorable[c.index as usize] {
                    self.explored_cells += 1;
                }
            }
        } else {
            // A cell is explored when the first robot's map learns it (scan or merge).
            for m in &self.maps {
                for c in m.belief.changed() {
                    let i = c.index as usize;
                    if c.before == UNKNOWN && !self.known_any[i] {
                        self.known_any[i] = true;
                        self.known_cells += 1;
                        self.explored_cells += u64::from(self.explorable[i]);
                    }
                }
            }
        }
        let reward = elapsed(t);
        let params = DetectParams {
            beam_offsets: self.lidar.offsets(),
            max_range: self.lidar.max_range(),
            gain_radius: self.config.gain_radius(),
            min_cluster_cells: self.config.frontier.min_cluster_cells,
            global_size: self.config.observation.global_size,
        };
        let (frontier, clusters) = if team {
            self.maps[0].detect(&self.scans, &params)
        } else {
            // Each map sees its own robot's scan. Algorithm 6.2 runs the per-map WFD-INC
            // instances in parallel; each touches only its own map, so any schedule gives the
            // same result.
            let scans = &self.scans;
            let times: Vec<(u64, u64)> = if self.config.frontier.detector == DetectorKind::WfdIp {
                self.maps
                    .par_iter_mut()
                    .enumerate()
                    .map(|(k, m)| m.detect(&scans[k..=k], &params))
                    .collect()
            } else {
                self.maps
                    .iter_mut()
                    .enumerate()
                    .map(|(k, m)| m.detect(&scans[k..=k], &params))
                    .collect()
            };
            times.iter().fold((0, 0), |(f, c), &(a, b)| (f + a, c + b))
        };
        StageTimes { navigation: 0, physics: 0, lidar, reward, frontier, clusters, total: 0 }
    }

    /// With `map.sharing = "comm_range"`: log this step's changes of every map, then merge the
    /// maps of every pair of robots (in index order) within `map.comm_range`, repeated until
    /// no merge changes a cell. Returns the cells changed by merges.
    fn merge_in_range(&mut self) -> usize {
        if self.sharing() != MapSharing::CommRange {
            return 0;
        }
        for m in &mut self.maps {
            m.log_changes();
        }
        let n = self.maps.len();
        let range = self.config.map.comm_range;
        let pairs: Vec<(usize, usize)> = (0..n)
            .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
            .filter(|&(i, j)| {
                let (p, q) = (self.poses[i], self.poses[j]);
                (p[0] - q[0]).hypot(p[1] - q[1]) <= range
            })
            .collect();
        // Passes until nothing changes: a chain of robots in range relays what its ends learned
        // (robot 1 between 0 and 2 passes 2's news on to 0), so every pair in range ends the
        // step with equal maps. A pass only reads log entries added since the last one.
        let mut changed = 0;
        loop {
            let mut pass = 0;
            for &(i, j) in &pairs {
                let (head, tail) = self.maps.split_at_mut(j);
                let (mut ij, mut ji) = (self.merged[i * n + j], self.merged[j * n + i]);
                pass += merge_pair(&mut head[i], &mut tail[0], &mut ij, &mut ji);
                self.merged[i * n + j] = ij;
                self.merged[j * n + i] = ji;
            }
            changed += pass;
            if pass == 0 {
                return changed;
            }
        }
    }

    fn make_info(&self, gain: f64, collisions: u32, times: StageTimes) -> StepInfo {
        #[allow(clippy::cast_precision_loss)]
        let explored_fraction = if self.explorable_cells == 0 {
            1.0
        } else {
            self.explored_cells as f64 / self.explorable_cells as f64
        };
        // Observed by any robot = touched by some scan = known (a touched cell never returns
        // to the unknown sentinel).
        let known = if self.maps.len() == 1 {
            self.truth.spec().len() as u64
                - self.maps[0].belief.state_counts()[CellState::Unknown as usize]
        } else {
            self.known_cells
        };
        let shared = self.observers.shared_cells();
        #[allow(clippy::cast_precision_loss)] // cell counts < 2²⁶
        let (overlap_area, overlap_fraction) = (
            shared as f64 * self.truth.spec().cell_area(),
            if known == 0 { 0.0 } else { shared as f64 / known as f64 },
        );
        StepInfo {
            explored_fraction,
            entropy_bits: self.maps.iter().map(|m| m.belief.entropy_bits()).sum(),
            information_gain: gain,
            robot_gains: if self.steps == 0 {
                vec![0.0; self.poses.len()]
            } else {
                self.robot_gains.clone()
            },
            collisions,
            total_collisions: self.total_collisions,
            path_length: self.path_length.clone(),
            overlap_area,
            overlap_fraction,
            frontier_cells: self.maps.iter().map(|m| m.frontier.len()).sum(),
            frontier_clusters: self.maps.iter().map(|m| m.clusters.as_slice().len()).sum(),
            changed_cells: self.maps.iter().map(|m| m.belief.changed().len()).sum(),
            merged_cells: self.merged_cells,
            step: self.steps,
            times,
        }
    }
}

pub(super) fn elapsed(t: Instant) -> u64 {
    u64::try_from(t.elapsed().as_nanos()).unwrap_or(u64::MAX)
}

/// The team's map, or one per robot (`map.sharing`; one robot has one map either way).
fn new_maps(config: &Config, truth: &GroundTruth) -> Vec<RobotMap> {
    let n = match config.map.sharing {
        MapSharing::Team => 1,
        MapSharing::Individual | MapSharing::CommRange => config.robot.count.max(1),
    };
    (0..n).map(|_| RobotMap::new(new_belief(config, truth), config)).collect()
}

fn new_belief(config: &Config, truth: &GroundTruth) -> BeliefMap {
    let spec = truth.spec();
    let crop = config.crop_block_cells();
    let global = spec.width().max(spec.height()).div_ceil(config.observation.global_size).max(1);
    // Gain blocks: about 8 blocks across the gain radius bounds A(f) to ~200 block reads.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let gain = ((config.gain_radius() / 8.0 / spec.resolution()).round() as usize).max(1);
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let plan = ((config.robot.radius / 2.0 / spec.resolution()).floor() as usize).max(1);
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let route = ((2.0 * config.robot.radius / spec.resolution() - 1e-9).ceil() as usize).max(plan);
    BeliefMap::new(spec, SensorModel::new(&config.map), &[crop, global, gain, plan, route])
}
