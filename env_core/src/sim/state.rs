//! The simulator's state: its parts and the episode's bookkeeping, what a step reports, and
//! the read access to all of it.
//!
//! A [`Sim`] owns its parts: the [`World`] (ground truth, region labels), the [`Fleet`]
//! (physics, poses, odometry), the lidar with its random stream, the [`MapSet`] (the team's map
//! or one per robot, merging, overlap), the [`Coverage`] of the explorable area, and the
//! navigator of the goal-directed action modes. Episodes start in `episode.rs`; the step and
//! its stages are in `step.rs`.

use rand_pcg::Pcg64;

use crate::config::{Config, MapSharing};
use crate::error::{CoreError, Result};
use crate::frontier::{FrontierClusters, FrontierSet};
use crate::map::BeliefMap;
use crate::sensor::{Lidar, PoseNoise, Scan};
use crate::world::GroundTruth;

use super::action::Action;
use super::coverage::Coverage;
use super::fleet::Fleet;
use super::maps::MapSet;
use super::navigate::Navigator;
use super::timing::StageTimes;
use super::view::{BeliefView, StepId};
use super::world::World;

/// Why the episode ended in a step, or that it goes on: the `end_reason` info field, whose
/// value is the code ([`EndReason::code`]) and whose names are [`EndReason::NAMES`].
///
/// When both termination conditions hold in the same step, no frontier left wins (the map is
/// done as far as the robots can tell, whatever the threshold); a termination in the step that
/// reaches `episode.max_steps` is a termination, not the budget.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum EndReason {
    /// 0: the episode goes on (and after a reset).
    #[default]
    Running,
    /// 1: terminated: no frontier cluster borders an unknown explorable cell: none a robot can
    /// still learn from is left (`episode.end_without_frontiers`).
    NoFrontierLeft,
    /// 2: terminated: the explored fraction reached `episode.explored_threshold`.
    ExploredThreshold,
    /// 3: truncated: the episode used its `episode.max_steps`.
    Budget,
}

impl EndReason {
    /// Every reason, by code.
    pub const ALL: [EndReason; 4] =
        [Self::Running, Self::NoFrontierLeft, Self::ExploredThreshold, Self::Budget];
    /// The reasons' names, indexed by code.
    pub const NAMES: [&'static str; 4] =
        ["running", "no_frontier_left", "explored_threshold", "budget"];

    /// The integer the `end_reason` info field reports.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The reason's name (`"no_frontier_left"`, …).
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// Whether the reason is a termination (`terminated`), not the budget or running.
    pub fn is_termination(self) -> bool {
        matches!(self, Self::NoFrontierLeft | Self::ExploredThreshold)
    }
}

/// Everything a step reports besides the observation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepInfo {
    /// Known fraction of the explorable area (the free cells the lidar observes from the poses
    /// a robot reaches, see `sim::explorable`).
    pub explored_fraction: f64,
    /// Total map entropy in bits (summed over the robots' maps when each keeps its own); the
    /// info's `entropy`.
    pub entropy: f64,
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
    /// Distance travelled per robot since reset, metres (the info's `path_length` is their
    /// sum).
    pub robot_path_lengths: Vec<f64>,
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
    /// Why the episode ended in this step ([`EndReason::Running`]: it did not).
    pub end_reason: EndReason,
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
    /// The episode ended: no frontier left or the explored threshold reached (which one:
    /// `info.end_reason`).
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

/// Where the simulator is in its episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Phase {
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
    pub(super) lidar: Lidar,
    /// The sensor-noise stream of the episode (also drew the spawn).
    pub(super) rng: Pcg64,
    /// The estimated poses the belief is built from (`[pose_noise]`; its own stream).
    pub(super) pose_noise: PoseNoise,
    pub(crate) scans: Vec<Scan>,
    pub(crate) maps: MapSet,
    pub(super) coverage: Coverage,
    /// Turns `frontier` and `waypoint` actions into motion.
    pub(super) navigator: Option<Box<dyn Navigator>>,
    pub(super) phase: Phase,
    pub(crate) steps: u32,
    /// Process-wide number of the current episode (see [`StepId`]).
    pub(super) episode_serial: u64,
    pub(super) entropy_at_reset: u64,
    pub(super) info: StepInfo,
    /// The current episode's reset and actions (None before the first reset).
    pub(super) log: Option<EpisodeLog>,
    /// Where each robot's goal-directed action of the last step sent it, metres.
    pub(super) goals: Vec<Option<[f64; 2]>>,
}

impl Sim {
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
    /// Frontier clusters of [`Sim::belief`] (as the policy sees them, `RobotMap::table`).
    pub fn clusters(&self) -> &FrontierClusters {
        self.maps.maps[0].table()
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
    /// Frontier clusters of [`Sim::belief_of`] `robot` (as the policy sees them).
    pub fn clusters_of(&self, robot: usize) -> &FrontierClusters {
        self.maps.maps[self.map_index(robot)].table()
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
    /// The poses `[x, y, theta]` the robots' scans were last mapped from: the true poses
    /// plus the `[pose_noise]` error (the true poses themselves when it is off).
    pub fn estimated_poses(&self) -> &[[f64; 3]] {
        self.pose_noise.estimates().unwrap_or(&self.fleet.poses)
    }
    /// The map file the current world was loaded from (`None`: a generated world).
    pub fn map_file(&self) -> Option<&std::path::Path> {
        self.world.map_file.as_deref()
    }
    /// The dataset maps skipped because they did not load (`world.skip_bad_maps`), each with
    /// its error, in the order they were met; empty otherwise.
    pub fn skipped_maps(&self) -> &[(std::path::PathBuf, String)] {
        self.world.skipped()
    }
    /// Region label per cell (`world::Region` as u8, row-major), when the world has them.
    pub fn regions(&self) -> Option<&[u8]> {
        self.world.regions.as_deref()
    }
    /// Explorable mask of the current world (row-major).
    pub fn explorable(&self) -> &[bool] {
        self.coverage.explorable()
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
    /// ground truth. Its poses are the estimates the maps were built from
    /// ([`Sim::estimated_poses`]): a robot plans where it believes it is.
    pub fn view(&self) -> BeliefView<'_> {
        BeliefView {
            maps: &self.maps.maps,
            poses: self.estimated_poses(),
            id: self.step_id(),
            robot_radius: self.config.robot.radius,
            lidar_range: self.config.lidar.max_range,
            step_length: self.config.robot.max_linear_speed * self.config.episode.dt,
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

    /// Positions of each robot since reset, one per step.
    pub fn trails(&self) -> &[Vec<[f64; 2]>] {
        &self.fleet.trails
    }

    /// Where each robot's goal-directed action (`frontier`, `waypoint`) of the last step sent
    /// it; None for velocity and discrete actions and empty frontier rows.
    pub fn goals(&self) -> &[Option<[f64; 2]>] {
        &self.goals
    }
}
