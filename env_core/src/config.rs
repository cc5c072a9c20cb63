//! The scenario schema: one TOML document per scenario, validated field by field.
//!
//! Every table rejects unknown keys, every number is range-checked, and every error names the
//! dotted field (`lidar.beams`) with the allowed range. Shipped scenarios are compiled in and
//! loadable by name ([`Config::builtin`]); overrides are merged table by table before
//! validation, so they obey the same rules as the file.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{CoreError, Result};
use crate::world::{CaveParams, HotelParams, OpenFieldParams, RoomsParams, WarehouseParams};

/// The shipped scenarios: `(name, TOML text)`. The first is the default.
pub const BUILTIN_SCENARIOS: &[(&str, &str)] = &[
    ("office", include_str!("../../configs/office.toml")),
    ("cave", include_str!("../../configs/cave.toml")),
    ("open_field", include_str!("../../configs/open_field.toml")),
    ("hotel", include_str!("../../configs/hotel.toml")),
    ("warehouse", include_str!("../../configs/warehouse.toml")),
];

/// A whole scenario.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// Human-readable name (defaults to the scenario name or file stem).
    pub name: String,
    /// Ground truth: generator or map file.
    pub world: WorldConfig,
    /// The robot body and its limits.
    pub robot: RobotConfig,
    /// The 2D range sensor.
    pub lidar: LidarConfig,
    /// The belief map's sensor model and thresholds.
    pub map: MapConfig,
    /// Frontier detection.
    pub frontier: FrontierConfig,
    /// Reward terms.
    pub reward: RewardConfig,
    /// Episode length and end conditions.
    pub episode: EpisodeConfig,
    /// What the agent sees.
    pub observation: ObservationConfig,
    /// How the agent acts.
    pub action: ActionConfig,
    /// Folder that relative paths (map files) are resolved against; set by the loader.
    #[serde(skip)]
    pub base_dir: Option<PathBuf>,
}

/// Where the ground truth comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GeneratorKind {
    /// Rooms and corridors, doors connecting every room.
    Rooms,
    /// Cellular-automaton caves.
    Cave,
    /// An open field with box and disc obstacles.
    OpenField,
    /// A hotel floor: lobby, central corridor, east/west corridors, rooms (region labels).
    Hotel,
    /// A warehouse floor: loading dock, rack rows and aisles, cross aisles, an office block
    /// (region labels).
    Warehouse,
    /// A map file (ROS `map_server` YAML + PGM/PNG, or a plain PGM/PNG).
    File,
}

/// `[world]`
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldConfig {
    /// Generator or `file`.
    pub generator: GeneratorKind,
    /// Width in metres (generators).
    pub width: f64,
    /// Height in metres (generators).
    pub height: f64,
    /// Belief-map cell size in metres; ground truth uses the same grid.
    pub resolution: f64,
    /// Fixed world seed: the same world every episode. Unset: each episode seed makes its world.
    pub seed: Option<u64>,
    /// Map file for `generator = "file"`, relative to the scenario file.
    pub map_file: Option<PathBuf>,
    /// `[world.rooms]`
    pub rooms: RoomsParams,
    /// `[world.cave]`
    pub cave: CaveParams,
    /// `[world.open_field]`
    pub open_field: OpenFieldParams,
    /// `[world.hotel]`
    pub hotel: HotelParams,
    /// `[world.warehouse]`
    pub warehouse: WarehouseParams,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            generator: GeneratorKind::Rooms,
            width: 20.0,
            height: 20.0,
            resolution: 0.05,
            seed: None,
            map_file: None,
            rooms: RoomsParams::default(),
            cave: CaveParams::default(),
            open_field: OpenFieldParams::default(),
            hotel: HotelParams::default(),
            warehouse: WarehouseParams::default(),
        }
    }
}

/// Where a robot starts.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum Spawn {
    /// `"random"`: a uniformly drawn free pose with `spawn_clearance` around it.
    Keyword(String),
    /// `[x, y, theta]` in metres and radians.
    Pose([f64; 3]),
}

/// `[robot]`
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotConfig {
    /// Number of robots.
    pub count: usize,
    /// Disc radius in metres.
    pub radius: f64,
    /// Largest forward speed in m/s (action 1.0).
    pub max_linear_speed: f64,
    /// Largest turn rate in rad/s (action 1.0).
    pub max_angular_speed: f64,
    /// Start poses: `"random"` or a list of `[x, y, theta]`, one per robot.
    pub spawn: Vec<Spawn>,
    /// Free space required around a random spawn, in metres.
    pub spawn_clearance: f64,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            count: 1,
            radius: 0.2,
            max_linear_speed: 0.6,
            max_angular_speed: 1.5,
            spawn: vec![Spawn::Keyword("random".into())],
            spawn_clearance: 0.5,
        }
    }
}

/// `[lidar]`
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct LidarConfig {
    /// Number of beams.
    pub beams: usize,
    /// Field of view in degrees, centred on the heading.
    pub fov_deg: f64,
    /// Maximum range in metres.
    pub max_range: f64,
    /// Standard deviation of the Gaussian range noise in metres (0 = exact).
    pub noise_std: f64,
}

impl Default for LidarConfig {
    fn default() -> Self {
        Self { beams: 360, fov_deg: 360.0, max_range: 8.0, noise_std: 0.01 }
    }
}

/// Which entropy the map and the reward use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EntropyKind {
    /// Binary Shannon entropy of each cell, in bits (unknown cell = 1 bit). Default.
    Binary,
    /// Only the `−p·log₂p` term, as written in Visser & Slamet's Eq. 1.1 (kept for comparison).
    Paper,
}

/// `[map]`: inverse sensor model and cell-state thresholds, as probabilities of occupancy.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct MapConfig {
    /// Occupancy probability a beam end-point reports.
    pub p_hit: f64,
    /// Occupancy probability a traversed cell reports.
    pub p_miss: f64,
    /// Clamp: lowest probability a cell can reach.
    pub p_min: f64,
    /// Clamp: highest probability a cell can reach.
    pub p_max: f64,
    /// Observed cells below this are free (open space).
    pub free_threshold: f64,
    /// Observed cells above this are occupied.
    pub occupied_threshold: f64,
    /// Entropy definition.
    pub entropy: EntropyKind,
    /// Who shares which belief map (one team map, one map per robot, or per-robot maps merged
    /// when robots meet).
    pub sharing: MapSharing,
    /// With `sharing = "comm_range"`: robots at most this far apart (metres, centre to centre)
    /// merge their maps at the end of a step.
    pub comm_range: f64,
}

/// `map.sharing`: how the robots' scans are shared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MapSharing {
    /// One belief map for the team: every scan updates it.
    #[default]
    Team,
    /// One belief map per robot, each updated by its own robot's scans only.
    Individual,
    /// One map per robot, and two robots within `map.comm_range` exchange what each learned
    /// since they last met (per cell the more confident log-odds; see `Sim`).
    CommRange,
}

impl MapSharing {
    /// The configuration value (`map.sharing = "…"`).
    pub fn name(self) -> &'static str {
        match self {
            MapSharing::Team => "team",
            MapSharing::Individual => "individual",
            MapSharing::CommRange => "comm_range",
        }
    }
}

impl Default for MapConfig {
    fn default() -> Self {
        Self {
            p_hit: 0.7,
            p_miss: 0.3,
            p_min: 0.03,
            p_max: 0.97,
            free_threshold: 0.4,
            occupied_threshold: 0.6,
            entropy: EntropyKind::Binary,
            sharing: MapSharing::Team,
            comm_range: 10.0,
        }
    }
}

/// Which frontier detector runs inside the step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DetectorKind {
    /// Scan every cell with the definition (Keidar & Kaminka's baseline; the test oracle).
    Naive,
    /// Re-test the definition around the cells whose state changed: exact, O(changed).
    Local,
    /// Wavefront Frontier Detector (Keidar & Kaminka §3.3): BFS over known free space. Exact.
    Wfd,
    /// Incremental WFD (Keidar & Kaminka §6.2) with Algorithm 4.5 maintenance. Exact.
    WfdInc,
    /// Incremental-parallel WFD (Keidar & Kaminka §6.3, Algorithm 6.2): one WFD-INC instance
    /// per map hypothesis (here each robot's own map), the instances run in parallel. Exact.
    WfdIp,
    /// Fast Frontier Detector (Alg. 4.1–4.5) with the changed-cell active area: exact.
    Ffd,
    /// Fast Frontier Detector to the letter of the paper (bounding-box active area): not exact
    /// in this simulator (see `frontier::FfdDetector`).
    FfdPaper,
}

impl DetectorKind {
    /// Every backend, in the order benchmarks and tables list them.
    pub const ALL: &'static [DetectorKind] = &[
        DetectorKind::Naive,
        DetectorKind::Wfd,
        DetectorKind::WfdInc,
        DetectorKind::WfdIp,
        DetectorKind::Ffd,
        DetectorKind::FfdPaper,
        DetectorKind::Local,
    ];

    /// The configuration value (`frontier.detector = "…"`).
    pub fn name(self) -> &'static str {
        match self {
            DetectorKind::Naive => "naive",
            DetectorKind::Local => "local",
            DetectorKind::Wfd => "wfd",
            DetectorKind::WfdInc => "wfd_inc",
            DetectorKind::WfdIp => "wfd_ip",
            DetectorKind::Ffd => "ffd",
            DetectorKind::FfdPaper => "ffd_paper",
        }
    }

    /// Whether the backend's frontier cells always equal the definition (tests check it after
    /// every step); an inexact one reports precision and recall in the detector benchmark.
    pub fn is_exact(self) -> bool {
        self != DetectorKind::FfdPaper
    }
}

/// `[frontier]`
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrontierConfig {
    /// Detector backend.
    pub detector: DetectorKind,
    /// Clusters smaller than this many cells are ignored by observations and termination.
    pub min_cluster_cells: usize,
    /// Radius in metres around a cluster's goal whose unknown area is its gain estimate A(f).
    pub gain_radius: f64,
}

impl Default for FrontierConfig {
    fn default() -> Self {
        Self { detector: DetectorKind::Local, min_cluster_cells: 5, gain_radius: 0.0 }
    }
}

/// `[reward]`: information gain in m², minus optional penalties.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    /// Subtracted once per step in which the robot touches a wall or another robot.
    pub collision_penalty: f64,
    /// Subtracted every step.
    pub time_penalty: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self { collision_penalty: 0.0, time_penalty: 0.0 }
    }
}

/// `[episode]`
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct EpisodeConfig {
    /// Truncate after this many steps.
    pub max_steps: u32,
    /// Terminate when this fraction of the explorable area is known.
    pub explored_threshold: f64,
    /// Control period in seconds (one step).
    pub dt: f64,
    /// Terminate when no frontier cluster is left.
    pub end_without_frontiers: bool,
}

impl Default for EpisodeConfig {
    fn default() -> Self {
        Self { max_steps: 2000, explored_threshold: 0.95, dt: 0.1, end_without_frontiers: true }
    }
}

/// `[observation]`
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObservationConfig {
    /// Side of the ego-centric crop, in pixels.
    pub crop_size: usize,
    /// Metres per crop pixel (a whole multiple of the map resolution).
    pub crop_resolution: f64,
    /// Side of the downsampled whole-map view, in pixels.
    pub global_size: usize,
    /// Rows of the frontier table (K).
    pub max_frontiers: usize,
}

impl Default for ObservationConfig {
    fn default() -> Self {
        Self { crop_size: 64, crop_resolution: 0.25, global_size: 64, max_frontiers: 16 }
    }
}

/// How actions are interpreted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionMode {
    /// `Box(2)` in [-1, 1]: forward speed and turn rate as fractions of their limits.
    Velocity,
    /// `Discrete(5)`: forward, forward-left, forward-right, turn left, turn right (see
    /// `sim::DISCRETE_ACTIONS`).
    Discrete,
    /// `Discrete(K)`: a row of the observation's frontier table (K = `observation.max_frontiers`);
    /// a navigator plans the way to that cluster's goal and drives the robot along it for one
    /// step. Empty rows (see the table's `valid` column, or `action_masks`) turn the robot in
    /// place.
    Frontier,
    /// `Box(2)` in [-1, 1]: a point in the robot's frame, as fractions of the lidar range
    /// (x ahead, y to the left); a navigator drives the robot towards the nearest reachable
    /// place for one step.
    Waypoint,
}

impl ActionMode {
    /// Every mode, in documentation order.
    pub const ALL: [ActionMode; 4] =
        [ActionMode::Velocity, ActionMode::Discrete, ActionMode::Frontier, ActionMode::Waypoint];

    /// The mode's name in configuration files.
    pub fn name(self) -> &'static str {
        match self {
            ActionMode::Velocity => "velocity",
            ActionMode::Discrete => "discrete",
            ActionMode::Frontier => "frontier",
            ActionMode::Waypoint => "waypoint",
        }
    }

    /// Whether a navigator turns the actions into motion (`frontier`, `waypoint`).
    pub fn is_goal_directed(self) -> bool {
        matches!(self, ActionMode::Frontier | ActionMode::Waypoint)
    }
}

/// `[action]`
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActionConfig {
    /// Action interpretation.
    pub mode: ActionMode,
}

impl Default for ActionConfig {
    fn default() -> Self {
        Self { mode: ActionMode::Velocity }
    }
}

fn check(field: &str, ok: bool, allowed: &str, got: impl std::fmt::Display) -> Result<()> {
    if ok {
        Ok(())
    } else {
        Err(CoreError::config(field, format!("must be {allowed}, got {got}")))
    }
}

fn finite_in(field: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
    check(field, v.is_finite() && v >= lo && v <= hi, &format!("in [{lo}, {hi}]"), v)
}

fn positive_up_to(field: &str, v: f64, hi: f64) -> Result<()> {
    check(field, v.is_finite() && v > 0.0 && v <= hi, &format!("in (0, {hi}]"), v)
}

impl Config {
    /// Names of the shipped scenarios.
    pub fn builtin_names() -> impl Iterator<Item = &'static str> {
        BUILTIN_SCENARIOS.iter().map(|(n, _)| *n)
    }

    /// The text of a shipped scenario.
    pub fn builtin_text(name: &str) -> Result<&'static str> {
        BUILTIN_SCENARIOS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t).ok_or_else(|| {
            CoreError::NotFound {
                what: format!(
                    "scenario `{name}` (shipped scenarios: {}; or give a path to a .toml file)",
                    Self::builtin_names().collect::<Vec<_>>().join(", ")
                ),
            }
        })
    }

    /// A shipped scenario by name, with overrides.
    pub fn builtin(name: &str, overrides: Option<toml::Table>) -> Result<Self> {
        let mut c = Self::from_toml_str(Self::builtin_text(name)?, name, overrides)?;
        if c.name.is_empty() {
            name.clone_into(&mut c.name);
        }
        Ok(c)
    }

    /// A scenario file, with overrides; relative map paths resolve against its folder.
    pub fn from_file(path: &Path, overrides: Option<toml::Table>) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => {
                CoreError::NotFound { what: format!("scenario file {}", path.display()) }
            }
            _ => CoreError::Io { path: path.to_owned(), source: e },
        })?;
        let mut c = Self::from_toml_str(&text, &path.display().to_string(), overrides)?;
        c.base_dir = path.parent().map(Path::to_path_buf);
        if c.name.is_empty() {
            c.name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        }
        Ok(c)
    }

    /// A name of a shipped scenario, or a path to a `.toml` file.
    pub fn load(name_or_path: &str, overrides: Option<toml::Table>) -> Result<Self> {
        let looks_like_path =
            Path::new(name_or_path).extension().is_some_and(|e| e.eq_ignore_ascii_case("toml"))
                || name_or_path.contains('/')
                || name_or_path.contains('\\');
        if looks_like_path {
            Self::from_file(Path::new(name_or_path), overrides)
        } else {
            Self::builtin(name_or_path, overrides)
        }
    }

    /// Parse TOML text, merge overrides into it, deserialize and validate.
    pub fn from_toml_str(text: &str, origin: &str, overrides: Option<toml::Table>) -> Result<Self> {
        let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            CoreError::ConfigSyntax { origin: origin.to_owned(), message: e.message().to_owned() }
        })?;
        if let Some(o) = overrides {
            merge(&mut table, o);
        }
        Self::from_table(table, origin)
    }

    /// Deserialize and validate a TOML table.
    pub fn from_table(table: toml::Table, origin: &str) -> Result<Self> {
        // The path of a failing field (`lidar.beams`) comes with the error, for wrong types too.
        let config: Self =
            serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
                let field = e.path().to_string();
                let message = e.into_inner().message().to_owned();
                if field.is_empty() || field == "." {
                    CoreError::ConfigSyntax { origin: origin.to_owned(), message }
                } else {
                    CoreError::Config { field, message }
                }
            })?;
        config.validate()?;
        Ok(config)
    }

    /// This configuration as TOML text (round-trips through [`Config::from_toml_str`]).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// Check every range; the first violation is returned, naming its field.
    pub fn validate(&self) -> Result<()> {
        let w = &self.world;
        finite_in("world.resolution", w.resolution, 0.005, 1.0)?;
        if w.generator == GeneratorKind::File {
            check("world.map_file", w.map_file.is_some(), "set when generator = \"file\"", "none")?;
        } else {
            finite_in("world.width", w.width, 2.0, 2000.0)?;
            finite_in("world.height", w.height, 2.0, 2000.0)?;
            let cells = (w.width / w.resolution).ceil() * (w.height / w.resolution).ceil();
            #[allow(clippy::cast_precision_loss)]
            let max = crate::geometry::MAX_CELLS as f64;
            check("world", cells <= max, &format!("at most {max} cells"), cells)?;
        }
        w.rooms.validate("world.rooms")?;
        w.cave.validate("world.cave")?;
        w.open_field.validate("world.open_field")?;
        w.hotel.validate("world.hotel")?;
        w.warehouse.validate("world.warehouse")?;

        let r = &self.robot;
        check("robot.count", (1..=64).contains(&r.count), "in [1, 64]", r.count)?;
        positive_up_to("robot.radius", r.radius, 5.0)?;
        check(
            "robot.radius",
            r.radius >= w.resolution,
            "at least one cell (world.resolution)",
            r.radius,
        )?;
        positive_up_to("robot.max_linear_speed", r.max_linear_speed, 20.0)?;
        positive_up_to("robot.max_angular_speed", r.max_angular_speed, 20.0)?;
        finite_in("robot.spawn_clearance", r.spawn_clearance, 0.0, 20.0)?;
        check(
            "robot.spawn",
            r.spawn.len() == 1 || r.spawn.len() == r.count,
            "one entry for all robots or one per robot",
            format!("{} entries for {} robots", r.spawn.len(), r.count),
        )?;
        for (i, s) in r.spawn.iter().enumerate() {
            match s {
                Spawn::Keyword(k) => {
                    check(
                        &format!("robot.spawn[{i}]"),
                        k == "random",
                        "\"random\" or [x, y, theta]",
                        k,
                    )?;
                }
                Spawn::Pose(p) => check(
                    &format!("robot.spawn[{i}]"),
                    p.iter().all(|v| v.is_finite()),
                    "finite [x, y, theta]",
                    format!("{p:?}"),
                )?,
            }
        }

        let l = &self.lidar;
        check("lidar.beams", (1..=8192).contains(&l.beams), "in [1, 8192]", l.beams)?;
        positive_up_to("lidar.fov_deg", l.fov_deg, 360.0)?;
        positive_up_to("lidar.max_range", l.max_range, 100.0)?;
        finite_in("lidar.noise_std", l.noise_std, 0.0, 1.0)?;

        let m = &self.map;
        finite_in("map.p_hit", m.p_hit, 0.5001, 0.999)?;
        finite_in("map.p_miss", m.p_miss, 0.001, 0.4999)?;
        finite_in("map.p_min", m.p_min, 0.001, m.p_miss)?;
        finite_in("map.p_max", m.p_max, m.p_hit, 0.999)?;
        finite_in("map.free_threshold", m.free_threshold, m.p_miss.max(m.p_min), 0.5)?;
        finite_in("map.occupied_threshold", m.occupied_threshold, 0.5, m.p_hit.min(m.p_max))?;
        positive_up_to("map.comm_range", m.comm_range, 10_000.0)?;

        let f = &self.frontier;
        check(
            "frontier.min_cluster_cells",
            f.min_cluster_cells >= 1,
            "at least 1",
            f.min_cluster_cells,
        )?;
        finite_in("frontier.gain_radius", f.gain_radius, 0.0, 100.0)?;

        finite_in("reward.collision_penalty", self.reward.collision_penalty, 0.0, 1e6)?;
        finite_in("reward.time_penalty", self.reward.time_penalty, 0.0, 1e6)?;

        let e = &self.episode;
        check("episode.max_steps", e.max_steps >= 1, "at least 1", e.max_steps)?;
        finite_in("episode.explored_threshold", e.explored_threshold, 0.01, 1.0)?;
        finite_in("episode.dt", e.dt, 0.001, 1.0)?;

        let o = &self.observation;
        check(
            "observation.crop_size",
            (8..=512).contains(&o.crop_size),
            "in [8, 512]",
            o.crop_size,
        )?;
        positive_up_to("observation.crop_resolution", o.crop_resolution, 10.0)?;
        let ratio = o.crop_resolution / w.resolution;
        check(
            "observation.crop_resolution",
            (ratio - ratio.round()).abs() < 1e-6 && ratio.round() >= 1.0,
            &format!("a whole multiple of world.resolution ({})", w.resolution),
            o.crop_resolution,
        )?;
        check(
            "observation.global_size",
            (8..=1024).contains(&o.global_size),
            "in [8, 1024]",
            o.global_size,
        )?;
        check(
            "observation.max_frontiers",
            (1..=256).contains(&o.max_frontiers),
            "in [1, 256]",
            o.max_frontiers,
        )?;
        Ok(())
    }

    /// Crop pixel side in map cells.
    pub fn crop_block_cells(&self) -> usize {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // validated ≥ 1
        let k = (self.observation.crop_resolution / self.world.resolution).round() as usize;
        k
    }

    /// The gain radius in metres: `frontier.gain_radius`, or the lidar range when 0.
    pub fn gain_radius(&self) -> f64 {
        if self.frontier.gain_radius > 0.0 {
            self.frontier.gain_radius
        } else {
            self.lidar.max_range
        }
    }

    /// Resolve the map file path against the scenario's folder.
    pub fn map_path(&self) -> Option<PathBuf> {
        let p = self.world.map_file.as_ref()?;
        Some(match &self.base_dir {
            Some(base) if p.is_relative() => base.join(p),
            _ => p.clone(),
        })
    }
}

/// Merge `over` into `base` recursively: tables merge key by key, anything else replaces.
pub fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        text.parse().unwrap()
    }

    #[test]
    fn every_builtin_scenario_loads() {
        for name in Config::builtin_names() {
            let c = Config::builtin(name, None).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(c.name, name);
        }
    }

    #[test]
    fn unknown_keys_are_rejected_with_their_name() {
        let err = Config::builtin("office", Some(table("[lidar]\nbeamz = 3"))).unwrap_err();
        assert!(err.to_string().contains("beamz"), "{err}");
        let err = Config::builtin("office", Some(table("[lidr]\nbeams = 3"))).unwrap_err();
        assert!(err.to_string().contains("lidr"), "{err}");
    }

    #[test]
    fn out_of_range_values_name_the_field_and_the_range() {
        let err = Config::builtin("office", Some(table("[lidar]\nbeams = 0"))).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("lidar.beams") && msg.contains("[1, 8192]"), "{msg}");
        let err = Config::builtin("office", Some(table("[map]\np_hit = 0.3"))).unwrap_err();
        assert!(err.to_string().contains("map.p_hit"), "{err}");
        let err = Config::builtin("office", Some(table("[observation]\ncrop_resolution = 0.07")))
            .unwrap_err();
        assert!(err.to_string().contains("whole multiple"), "{err}");
    }

    #[test]
    fn wrong_types_name_the_field() {
        let err = Config::builtin("office", Some(table("[lidar]\nbeams = \"many\""))).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("`lidar.beams`") && msg.contains("invalid type"), "{msg}");
        let err =
            Config::builtin("office", Some(table("[world.rooms]\ndoor_width = true"))).unwrap_err();
        assert!(err.to_string().contains("`world.rooms.door_width`"), "{err}");
    }

    #[test]
    fn warehouse_parameters_are_validated_through_the_config() {
        let c = Config::builtin("warehouse", None).unwrap();
        assert_eq!((c.world.generator, c.robot.count), (GeneratorKind::Warehouse, 4));
        let err = Config::builtin("warehouse", Some(table("[world.warehouse]\nracks_max = 2")))
            .unwrap_err()
            .to_string();
        assert!(err.contains("world.warehouse.racks_max") && err.contains("[10, 500]"), "{err}");
        let err = Config::builtin("warehouse", Some(table("[world.warehouse]\nracks = 3")))
            .unwrap_err()
            .to_string();
        assert!(err.contains("racks"), "{err}");
        let err = Config::builtin("warehouse", Some(table("[world.warehouse]\nrack_depth = -1")))
            .unwrap_err()
            .to_string();
        assert!(err.contains("world.warehouse.rack_depth"), "{err}");
    }

    #[test]
    fn overrides_merge_into_nested_tables() {
        let c = Config::builtin("office", Some(table("[lidar]\nbeams = 180"))).unwrap();
        assert_eq!(c.lidar.beams, 180);
        let base = Config::builtin("office", None).unwrap();
        assert_eq!(
            c.lidar.max_range.to_bits(),
            base.lidar.max_range.to_bits(),
            "untouched keys stay"
        );
    }

    #[test]
    fn unknown_scenario_lists_the_shipped_ones() {
        let err = Config::load("ofice", None).unwrap_err();
        assert!(matches!(err, CoreError::NotFound { .. }));
        assert!(err.to_string().contains("office"), "{err}");
    }

    #[test]
    fn detector_names_are_their_config_values() {
        for &d in DetectorKind::ALL {
            let c = Config::builtin(
                "office",
                Some(table(&format!("[frontier]\ndetector = \"{}\"", d.name()))),
            )
            .unwrap();
            assert_eq!(c.frontier.detector, d);
        }
    }

    #[test]
    fn map_sharing_is_validated_with_its_field_and_values() {
        let c = Config::builtin("office", Some(table("[map]\nsharing = \"comm_range\""))).unwrap();
        assert_eq!(c.map.sharing, MapSharing::CommRange);
        assert_eq!(Config::builtin("office", None).unwrap().map.sharing, MapSharing::Team);
        let err = Config::builtin("office", Some(table("[map]\nsharing = \"radio\"")))
            .unwrap_err()
            .to_string();
        assert!(err.contains("map.sharing") && err.contains("individual"), "{err}");
        let err = Config::builtin("office", Some(table("[map]\ncomm_range = 0.0")))
            .unwrap_err()
            .to_string();
        assert!(err.contains("map.comm_range") && err.contains("(0, "), "{err}");
    }

    #[test]
    fn toml_round_trip() {
        let c = Config::builtin("cave", None).unwrap();
        let again = Config::from_toml_str(&c.to_toml_string(), "round-trip", None).unwrap();
        assert_eq!(c, again);
    }
}
