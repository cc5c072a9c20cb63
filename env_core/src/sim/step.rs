//! The simulator of one environment and its step, stage by stage.
//!
//! A [`Sim`] owns its parts: the [`World`] (ground truth, region labels), the [`Fleet`]
//! (physics, poses, odometry), the lidar with its random stream, the [`MapSet`] (the team's map
//! or one per robot, merging, overlap), the [`Coverage`] of the explorable area, and the
//! navigator of the goal-directed action modes. [`Sim::step`] runs the stages in order, each a call with the
//! parts it needs, timed into [`StageTimes`]:
//!
//! 1. navigation: goal-directed actions → motion, from a [`BeliefView`] only;
//! 2. physics: the fleet moves, contacts counted;
//! 3. lidar: every robot scans into its map; maps in range merge;
//! 4. coverage: explorable cells made known, from the changed cells;
//! 5. frontier and clusters: each map's detector and clusters;
//! 6. reward and episode end.

use std::time::Instant;

use rand::SeedableRng;
use rand_pcg::Pcg64;

use crate::config::{Config, MapSharing};
use crate::error::{CoreError, Result};
use crate::frontier::{FrontierClusters, FrontierSet};
use crate::map::BeliefMap;
use crate::sensor::{Lidar, Scan};
use crate::world::GroundTruth;

use super::action::Action;
use super::coverage::Coverage;
use super::fleet::Fleet;
use super::maps::{check_memory, DetectParams, MapSet};
use super::navigate::{Goal, Navigator};
use super::spawn::spawn_poses;
use super::timing::{elapsed, timed, StageTimes};
use super::view::{BeliefView, StepId};
use super::world::World;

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

/// How the current episode came about: its reset and every action since. The simulator is
/// deterministic, so replaying the log on a simulator of the same configuration rebuilds the
/// episode bit for bit ([`Sim::replay`]); this is what a copy of a running environment
/// carries, a few bytes per step instead of every map, detector table and rapier body.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EpisodeLog {
    /// Seed of the reset.
    pub seed: u64,
    /// Map file given to the reset, if one was.
    pub map_file: Option<std::path::PathBuf>,
    /// The actions of every step, one per robot, step after step.
    pub actions: Vec<Action>,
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
    pub(crate) world: World,
    pub(crate) fleet: Fleet,
    lidar: Lidar,
    /// The sensor-noise stream of the episode (also drew the spawn).
    rng: Pcg64,
    pub(crate) scans: Vec<Scan>,
    pub(crate) maps: MapSet,
    coverage: Coverage,
    /// Turns `frontier` and `waypoint` actions into motion.
    navigator: Option<Box<dyn Navigator>>,
    phase: Phase,
    pub(crate) steps: u32,
    /// Process-wide number of the current episode (see [`StepId`]).
    episode_serial: u64,
    entropy_at_reset: u64,
    info: StepInfo,
    /// The current episode's reset and actions (None before the first reset).
    log: Option<EpisodeLog>,
    /// Where each robot's goal-directed action of the last step sent it, metres.
    goals: Vec<Option<[f64; 2]>>,
}

/// Source of [`StepId::episode`]: one number per reset in this process.
static EPISODES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

impl Sim {
    /// A simulator for a validated configuration; call [`Sim::reset`] before stepping.
    pub fn new(config: Config) -> Result<Self> {
        config.validate()?;
        crate::map::SensorModel::check_reachable(&config.map)?;
        if !config.world.source.is_map_file() {
            check_memory(&config, config.world.grid_spec()?.len())?;
        }
        let world = World::new(&config)?;
        check_memory(&config, world.truth.spec().len())?;
        let truth = &world.truth;
        Ok(Self {
            fleet: Fleet::new(truth, config.episode.dt),
            lidar: Lidar::new(&config.lidar),
            maps: MapSet::new(&config, truth),
            coverage: Coverage::default(),
            scans: Vec::new(),
            rng: Pcg64::seed_from_u64(0),
            phase: Phase::NeedsReset,
            steps: 0,
            episode_serial: 0,
            entropy_at_reset: 0,
            info: StepInfo::default(),
            navigator: None,
            log: None,
            goals: Vec::new(),
            world,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.config
    }
    /// The ground truth of the current episode (for analysis and rendering; what robots
    /// decide on is a [`BeliefView`]).
    pub fn truth(&self) -> &GroundTruth {
        &self.world.truth
    }
    /// The team's belief map; robot 0's own map when each robot keeps one.
    pub fn belief(&self) -> &BeliefMap {
        &self.maps.maps[0].belief
    }
    /// Frontier cells of [`Sim::belief`].
    pub fn frontier(&self) -> &FrontierSet {
        &self.maps.maps[0].frontier
    }
    /// Frontier clusters of [`Sim::belief`].
    pub fn clusters(&self) -> &FrontierClusters {
        &self.maps.maps[0].clusters
    }
    /// The map `robot` builds and decides on: its own with a map per robot, else the team's.
    /// (A robot index out of range reads robot 0's.)
    pub fn belief_of(&self, robot: usize) -> &BeliefMap {
        &self.maps.maps[self.map_index(robot)].belief
    }
    /// Frontier cells of [`Sim::belief_of`] `robot`.
    pub fn frontier_of(&self, robot: usize) -> &FrontierSet {
        &self.maps.maps[self.map_index(robot)].frontier
    }
    /// Frontier clusters of [`Sim::belief_of`] `robot`.
    pub fn clusters_of(&self, robot: usize) -> &FrontierClusters {
        &self.maps.maps[self.map_index(robot)].clusters
    }
    /// The safe-region grid of [`Sim::belief_of`] `robot` (`frontier.model = "safe_region"`:
    /// the same scans cut at `frontier.safe_range`), on which its frontiers are detected.
    pub fn safe_belief_of(&self, robot: usize) -> Option<&BeliefMap> {
        self.maps.maps[self.map_index(robot)].safe_belief()
    }
    /// Floods of A(f) the safe-region model ran in the last step, over all maps.
    pub fn safe_gain_floods(&self) -> usize {
        self.maps.maps.iter().map(super::maps::RobotMap::safe_gain_floods).sum()
    }
    /// Number of belief maps: 1 with a team map, else one per robot.
    pub fn map_count(&self) -> usize {
        self.maps.maps.len()
    }
    /// Which map `robot` uses (an index below [`Sim::map_count`]): the same for every robot
    /// with a team map.
    pub fn map_index(&self, robot: usize) -> usize {
        self.maps.index_of(robot)
    }
    /// How the robots share maps (`"team"` whenever there is one map).
    pub fn sharing(&self) -> MapSharing {
        self.maps.sharing()
    }
    /// Last scan of each robot.
    pub fn scans(&self) -> &[Scan] {
        &self.scans
    }
    /// Robot poses `[x, y, theta]`.
    pub fn poses(&self) -> &[[f64; 3]] {
        &self.fleet.poses
    }
    /// The map file the current world was loaded from (`None`: a generated world).
    pub fn map_file(&self) -> Option<&std::path::Path> {
        self.world.map_file.as_deref()
    }
    /// Region label per cell (`world::Region` as u8, row-major), when the world has them.
    pub fn regions(&self) -> Option<&[u8]> {
        self.world.regions.as_deref()
    }
    /// Explorable mask of the current world (row-major).
    pub fn explorable(&self) -> &[bool] {
        &self.coverage.explorable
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
    /// Which state the simulator is in: the episode (process-wide, new at every reset) and
    /// its step.
    pub fn step_id(&self) -> StepId {
        StepId { episode: self.episode_serial, step: self.steps }
    }

    /// What a navigator or policy may read: the belief side of the simulator, never the
    /// ground truth.
    pub fn view(&self) -> BeliefView<'_> {
        BeliefView {
            maps: &self.maps.maps,
            poses: &self.fleet.poses,
            id: self.step_id(),
            robot_radius: self.config.robot.radius,
            lidar_range: self.config.lidar.max_range,
            max_frontiers: self.config.observation.max_frontiers,
            action_mode: self.config.action.mode,
        }
    }

    /// An error unless an episode has been started and `robot` is one of its robots: what
    /// reads the episode's state (observations, scans, policies) checks this first.
    pub fn check_robot(&self, robot: usize) -> Result<()> {
        if self.phase == Phase::NeedsReset {
            return Err(CoreError::State("no episode yet: call reset() first".into()));
        }
        let n = self.fleet.poses.len();
        if robot >= n {
            return Err(CoreError::Index(format!(
                "robot index {robot} out of range; this environment has {n} robot(s)"
            )));
        }
        Ok(())
    }

    /// Set the navigator that turns `frontier` and `waypoint` actions into motion.
    pub fn set_navigator(&mut self, navigator: Box<dyn Navigator>) {
        self.navigator = Some(navigator);
    }

    /// The clusters behind the rows of `robot`'s frontier table (see
    /// [`BeliefView::frontier_rows`]).
    pub fn frontier_rows(&self, robot: usize) -> Vec<usize> {
        self.view().frontier_rows(robot)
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

    /// Whether the episode has ended (a further step is an error).
    pub fn is_done(&self) -> bool {
        self.phase == Phase::Done
    }

    /// Start an episode: world (for generators), spawn, an initial scan, frontiers.
    ///
    /// Same seed, same episode: the world (unless `world.seed` fixes it), the spawn and the
    /// sensor noise all come from streams seeded by `seed`.
    pub fn reset(&mut self, seed: u64) -> Result<()> {
        self.reset_on_map(seed, None)
    }

    /// [`Sim::reset`], on the map file `map_file` when given (whatever the scenario's world
    /// source; a relative path is taken as it is, from the working folder), resampled to
    /// `world.resolution` and kept for later resets. Without it, the scenario's world.
    pub fn reset_on_map(&mut self, seed: u64, map_file: Option<&std::path::Path>) -> Result<()> {
        self.phase = Phase::NeedsReset;
        self.log = None;
        self.world.reset(&self.config, seed, map_file)?;
        if self.world.truth.spec() != *self.maps.maps[0].belief.spec() {
            check_memory(&self.config, self.world.truth.spec().len())?;
            self.maps = MapSet::new(&self.config, &self.world.truth);
        }
        self.rng = Pcg64::seed_from_u64(seed);
        let poses = spawn_poses(&self.world.truth, &self.config.robot, &mut self.rng)?;
        let n = poses.len();
        self.coverage.reset(&self.world.truth, &poses, self.maps.is_team());
        let (dt, radius) = (self.config.episode.dt, self.config.robot.radius);
        self.fleet.reset(&self.world.truth, dt, radius, poses);
        self.steps = 0;
        self.goals = vec![None; n];
        self.episode_serial = EPISODES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.maps.reset(self.world.truth.spec().len(), n, self.config.observation.global_size);
        self.scans = vec![Scan::default(); n];
        let mut times = StageTimes::default();
        self.sense_and_detect(&mut times);
        self.entropy_at_reset = self.maps.entropy_fixed();
        self.info = self.make_info(0.0, 0, times);
        self.phase = Phase::Running;
        self.log = Some(EpisodeLog {
            seed,
            map_file: map_file.map(std::path::Path::to_path_buf),
            actions: Vec::new(),
        });
        Ok(())
    }

    /// The reset and the actions of the current episode; None before the first reset or
    /// after a failed one.
    pub fn episode_log(&self) -> Option<&EpisodeLog> {
        self.log.as_ref()
    }

    /// Rebuild the episode of `log`: reset as it did, then step its actions. On a simulator
    /// of the same configuration (and navigator) the result is the logged episode exactly.
    pub fn replay(&mut self, log: &EpisodeLog) -> Result<()> {
        self.reset_on_map(log.seed, log.map_file.as_deref())?;
        let robots = self.fleet.poses.len();
        if log.actions.len() % robots != 0 {
            return Err(CoreError::State(format!(
                "an episode log of {} actions does not hold whole steps of {robots} robot(s)",
                log.actions.len()
            )));
        }
        for actions in log.actions.chunks(robots) {
            self.step(actions)?;
        }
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
        if actions.len() != self.fleet.poses.len() {
            return Err(CoreError::Action(format!(
                "expected one action per robot ({}), got {}",
                self.fleet.poses.len(),
                actions.len()
            )));
        }
        let checked = actions.iter().map(|&a| self.check_action(a)).collect::<Result<Vec<_>>>()?;
        if let Some(log) = &mut self.log {
            log.actions.extend_from_slice(actions);
        }
        let t0 = Instant::now();
        let mut times = StageTimes::default();
        let motion = timed(&mut times.navigation, || self.navigate(&checked));
        let collisions =
            timed(&mut times.physics, || self.fleet.drive(&motion, &self.config.robot));
        let entropy_before = self.maps.maps[0].belief.entropy_fixed();
        self.sense_and_detect(&mut times);
        self.steps += 1;
        let (reward, robot_rewards, gain) = self.reward(entropy_before);
        times.total = elapsed(t0);
        self.info = self.make_info(gain, collisions, times);
        let e = &self.config.episode;
        let no_frontier = e.end_without_frontiers
            && self.maps.maps.iter().all(|m| m.exact_clusters().as_slice().is_empty());
        let terminated = no_frontier || self.info.explored_fraction >= e.explored_threshold;
        let truncated = !terminated && self.steps >= e.max_steps;
        if terminated || truncated {
            self.phase = Phase::Done;
        }
        Ok(StepResult { reward, robot_rewards, terminated, truncated, info: self.info.clone() })
    }

    /// The navigation stage: normalized `(v, ω)` per robot; goal-directed actions go through
    /// the navigator (checked to be set), which sees only the belief view of the last step.
    fn navigate(&mut self, actions: &[Action]) -> Vec<[f64; 2]> {
        let motion: Vec<[f64; 2]> = actions.iter().filter_map(|a| a.motion()).collect();
        self.goals = vec![None; actions.len()];
        if motion.len() == actions.len() {
            return motion;
        }
        let Some(mut navigator) = self.navigator.take() else { return motion };
        let view = self.view();
        let mut goals = vec![None; actions.len()];
        let motion = actions
            .iter()
            .enumerate()
            .map(|(i, &a)| {
                let goal = goal_of(&view, i, a);
                goals[i] = match goal {
                    Goal::Frontier { goal, .. } => Some(goal),
                    Goal::Point(p) => Some(p),
                    Goal::None => None,
                };
                let [v, w] = navigator.drive(&view, i, goal);
                // A navigator's output is clipped like a velocity action; NaN stops.
                let clip = |x: f64| if x.is_finite() { x.clamp(-1.0, 1.0) } else { 0.0 };
                [clip(v), clip(w)]
            })
            .collect();
        self.navigator = Some(navigator);
        self.goals = goals;
        motion
    }

    /// Positions of each robot since reset, one per step.
    pub fn trails(&self) -> &[Vec<[f64; 2]>] {
        &self.fleet.trails
    }

    /// Where each robot's goal-directed action (`frontier`, `waypoint`) of the last step sent
    /// it; None for velocity and discrete actions and empty frontier rows.
    pub fn goals(&self) -> &[Option<[f64; 2]>] {
        &self.goals
    }

    /// The lidar, coverage, frontier and cluster stages (also the initial scan of a reset).
    fn sense_and_detect(&mut self, times: &mut StageTimes) {
        timed(&mut times.lidar, || {
            self.maps.sense(
                &self.world.truth,
                &self.fleet.poses,
                self.config.robot.radius,
                self.config.map.comm_range,
                &mut self.lidar,
                &mut self.rng,
                &mut self.scans,
            );
        });
        timed(&mut times.coverage, || self.coverage.update(&self.maps));
        let params = DetectParams {
            detector: self.config.frontier.detector,
            beam_offsets: self.lidar.offsets(),
            max_range: self.lidar.max_range(),
            gain_radius: self.config.gain_radius(),
            min_cluster_cells: self.config.frontier.min_cluster_cells,
            global_size: self.config.observation.global_size,
        };
        (times.frontier, times.clusters) = self.maps.detect(&self.scans, &params);
    }

    /// The reward stage: the team's reward, each robot's, and the information gain (m²).
    /// Entropy can rise in a step (a free cell hit turns uncertain): a signed difference.
    fn reward(&self, entropy_before: u64) -> (f64, Vec<f64>, f64) {
        let gain = if self.maps.is_team() {
            crate::map::entropy_difference_bits(entropy_before, self.maps.entropy_fixed())
                * self.world.truth.spec().cell_area()
        } else {
            self.maps.robot_gains.iter().sum()
        };
        let r = &self.config.reward;
        let collided = &self.fleet.collided;
        let reward = gain
            - r.time_penalty
            - r.collision_penalty * f64::from(u32::from(collided.iter().any(|&c| c)));
        let robot_rewards = self
            .maps
            .robot_gains
            .iter()
            .zip(collided)
            .map(|(g, &c)| g - r.time_penalty - r.collision_penalty * f64::from(u8::from(c)))
            .collect();
        (reward, robot_rewards, gain)
    }

    fn make_info(&self, gain: f64, collisions: u32, times: StageTimes) -> StepInfo {
        let known = self.coverage.known_cells(&self.maps);
        let shared = self.maps.observers.shared_cells();
        #[allow(clippy::cast_precision_loss)] // cell counts < 2²⁶
        let (overlap_area, overlap_fraction) = (
            shared as f64 * self.world.truth.spec().cell_area(),
            if known == 0 { 0.0 } else { shared as f64 / known as f64 },
        );
        let maps = &self.maps.maps;
        StepInfo {
            explored_fraction: self.coverage.explored_fraction(),
            entropy_bits: maps.iter().map(|m| m.belief.entropy_bits()).sum(),
            information_gain: gain,
            robot_gains: if self.steps == 0 {
                vec![0.0; self.fleet.poses.len()]
            } else {
                self.maps.robot_gains.clone()
            },
            collisions,
            total_collisions: self.fleet.total_collisions,
            path_length: self.fleet.path_length.clone(),
            overlap_area,
            overlap_fraction,
            frontier_cells: maps.iter().map(|m| m.frontier.len()).sum(),
            frontier_clusters: maps.iter().map(|m| m.clusters.as_slice().len()).sum(),
            changed_cells: maps.iter().map(|m| m.belief.changed().len()).sum(),
            merged_cells: self.maps.merged_cells,
            step: self.steps,
            times,
        }
    }
}

/// Where a checked goal-directed action sends `robot`.
fn goal_of(view: &BeliefView<'_>, robot: usize, action: Action) -> Goal {
    match action {
        Action::Frontier(k) => usize::try_from(k)
            .ok()
            .and_then(|k| view.frontier_rows(robot).get(k).copied())
            .map_or(Goal::None, |j| {
                let c = &view.clusters_of(robot).as_slice()[j];
                Goal::Frontier { cluster: j, goal: c.goal, centroid: c.centroid }
            }),
        Action::Waypoint([x, y]) => {
            let p = view.poses()[robot];
            let r = view.lidar_range();
            let (sin, cos) = p[2].sin_cos();
            Goal::Point([p[0] + r * (cos * x - sin * y), p[1] + r * (sin * x + cos * y)])
        }
        Action::Velocity(_) | Action::Discrete(_) => Goal::None,
    }
}
