//! The scenario schema: one TOML document per scenario, validated field by field.
//!
//! Every table rejects unknown keys, every number is range-checked, and every error names the
//! dotted field (`lidar.beams`) with the allowed range. Shipped scenarios are compiled in and
//! loadable by name ([`Config::builtin`]); overrides are merged table by table before
//! validation, so they obey the same rules as the file.
//!
//! Each table is declared once (`config_table!`): a key's doc, default, range and unit sit
//! in one line, from which the struct, its `Default`, its range checks and its rows of
//! [`config_schema`] are made, so the range validation applies is the range the schema
//! prints. Rules across tables are checked by [`Config::validate`] and stated in words in
//! the schema.
//!
//! `[world]` holds the chosen `generator` and only that generator's parameter table
//! (`[world.rooms]`), or `map_file` for `generator = "file"` ([`WorldConfig`], in
//! `world::source`); a table or key of a source not chosen is an error naming it.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{CoreError, Result};
use crate::schema::{above, check, closed, config_enum, config_table, of, plain, range, Field};
use crate::world::{read_bounded, WorldTable};
pub use crate::world::{GeneratorKind, WorldConfig, WorldSource};

/// Largest scenario file read, in bytes: 1 MiB (a scenario is a few hundred bytes; the bound
/// keeps a huge or endless file from being read whole).
pub const MAX_SCENARIO_FILE_BYTES: u64 = 1 << 20;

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
    /// The error of the pose the belief map is built from (off by default).
    pub pose_noise: PoseNoiseConfig,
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

/// Where a robot starts.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Spawn {
    /// `"random"`: a uniformly drawn free pose with `spawn_clearance` around it.
    Keyword(String),
    /// `[x, y, theta]` in metres and radians.
    Pose([f64; 3]),
}

/// A string or three numbers, with an error that says so (serde's untagged enums only say
/// that no variant matched).
impl<'de> Deserialize<'de> for Spawn {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct SpawnVisitor;
        impl<'de> serde::de::Visitor<'de> for SpawnVisitor {
            type Value = Spawn;

            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("\"random\" or a pose [x, y, theta] (three numbers)")
            }

            fn visit_str<E: serde::de::Error>(self, s: &str) -> std::result::Result<Spawn, E> {
                Ok(Spawn::Keyword(s.to_owned()))
            }

            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<Spawn, A::Error> {
                let mut pose = Vec::with_capacity(3);
                while let Some(v) = seq.next_element::<f64>()? {
                    pose.push(v);
                    if pose.len() > 3 {
                        break;
                    }
                }
                <[f64; 3]>::try_from(pose.as_slice()).map(Spawn::Pose).map_err(|_| {
                    serde::de::Error::invalid_length(
                        pose.len(),
                        &"a pose [x, y, theta] of three numbers",
                    )
                })
            }
        }
        d.deserialize_any(SpawnVisitor)
    }
}

config_enum! {
    /// `robot.spawn_region`: where random spawns on map files are drawn.
    pub enum SpawnRegion in "robot.spawn_region" {
        /// In the largest region a robot of `robot.radius` can move in (the most cells where
        /// it fits, 4-connected), every robot of a team in the same one. Default.
        Largest = "largest",
        /// Anywhere free, as generated worlds draw them.
        Anywhere = "anywhere",
    }
}

config_table! {
    /// `[robot]`
    #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields, default)]
    pub struct RobotConfig(r, c: &Config) {
        /// Number of robots.
        count: usize = 1, range(1..=64);
        /// Disc radius in metres.
        radius: f64 = 0.2,
            range(above(0.0, 5.0)).unit("m").also("at least world.resolution").then(check(
                "robot.radius",
                r.radius >= c.world.resolution,
                "at least one cell (world.resolution)",
                r.radius,
            ));
        /// Largest forward speed in m/s (action 1.0).
        max_linear_speed: f64 = 0.6, range(above(0.0, 20.0)).unit("m/s");
        /// Largest turn rate in rad/s (action 1.0).
        max_angular_speed: f64 = 1.5, range(above(0.0, 20.0)).unit("rad/s");
        /// Start poses: `"random"` or a list of `[x, y, theta]`, one per robot. A random pose
        /// is drawn uniformly with `spawn_clearance` around it and two radii plus
        /// `spawn_clearance` from the robots drawn before; on map files and map folders in the
        /// largest region a robot can move in (`spawn_region`), on generated worlds anywhere
        /// free.
        spawn: Vec<Spawn> = vec![Spawn::Keyword("random".into())],
            plain().unit("m, m, rad").also(
                "\"random\" for all robots, or one entry per robot; poses at least 2 × radius apart",
            );
        /// Free space required around a random spawn, in metres.
        spawn_clearance: f64 = 0.5, range(0.0..=20.0).unit("m");
        /// Where random spawns on map files and map folders are drawn: `"largest"`, in the
        /// largest 4-connected region of cells where a disc of `radius` fits (computed once
        /// per map), every robot of a team in it; `"anywhere"` free. Generated worlds, whose
        /// generators keep one region, draw anywhere free either way.
        spawn_region: SpawnRegion = SpawnRegion::Largest;
    }
}

config_table! {
    /// `[lidar]`
    #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields, default)]
    pub struct LidarConfig(l) {
        /// Number of beams.
        beams: usize = 360, range(1..=8192);
        /// Field of view in degrees, centred on the heading.
        fov_deg: f64 = 360.0, range(above(0.0, 360.0)).unit("deg");
        /// Maximum range in metres.
        max_range: f64 = 8.0, range(0.01..=100.0).unit("m").says(" metres");
        /// Standard deviation of the Gaussian range noise in metres (0 = exact).
        noise_std: f64 = 0.01, range(0.0..=1.0).unit("m");
    }
}

config_table! {
    /// `[pose_noise]`: the error of the pose the belief map is built from (see
    /// `sensor::pose_noise`): an odometry drift, a random walk whose variance grows with the
    /// distance driven and the angle turned, plus a per-step jitter. The robots move and the
    /// lidar measures in the true world either way. All zero (the default): the true pose.
    #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields, default)]
    pub struct PoseNoiseConfig(p) {
        /// Translation drift: standard deviation of the position error, per axis, accumulated
        /// over one metre driven (its variance grows by `translation²` per metre).
        translation: f64 = 0.0, range(0.0..=1.0).unit("m/√m");
        /// Rotation drift: standard deviation of the heading error accumulated over one radian
        /// turned (its variance grows by `rotation²` per radian).
        rotation: f64 = 0.0, range(0.0..=1.0).unit("rad/√rad");
        /// Heading drift while driving: standard deviation of the heading error accumulated over
        /// one metre driven (its variance grows by `heading_drift²` per metre).
        heading_drift: f64 = 0.0, range(0.0..=1.0).unit("rad/√m");
        /// Jitter: standard deviation of an independent Gaussian on x and on y of each step's
        /// estimate (not accumulated).
        jitter_xy: f64 = 0.0, range(0.0..=1.0).unit("m");
        /// Jitter: standard deviation of an independent Gaussian on the heading of each step's
        /// estimate (not accumulated).
        jitter_theta: f64 = 0.0, range(0.0..=0.5).unit("rad");
    }
}

impl PoseNoiseConfig {
    /// Whether any parameter is non-zero: the belief map is then built from estimated poses.
    pub fn is_on(&self) -> bool {
        [self.translation, self.rotation, self.heading_drift, self.jitter_xy, self.jitter_theta]
            .iter()
            .any(|&v| v != 0.0)
    }
}

config_enum! {
    /// Which entropy the map and the reward use.
    pub enum EntropyKind in "map.entropy" {
        /// Binary Shannon entropy of each cell, in bits (unknown cell = 1 bit). Default.
        Binary = "binary",
        /// Only the `−p·log₂p` term, as written in Visser & Slamet's Eq. 1.1 (kept for
        /// comparison).
        Paper = "paper",
    }
}

config_table! {
    /// `[map]`: inverse sensor model and cell-state thresholds, as probabilities of occupancy.
    #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields, default)]
    pub struct MapConfig(m) {
        /// Occupancy probability a beam end-point reports.
        p_hit: f64 = 0.7, range(0.5001..=0.999);
        /// Occupancy probability a traversed cell reports.
        p_miss: f64 = 0.3, range(0.001..=0.4999);
        /// Clamp: lowest probability a cell can reach.
        p_min: f64 = 0.03, range(closed(0.001, of("p_miss", m.p_miss)));
        /// Clamp: highest probability a cell can reach.
        p_max: f64 = 0.97, range(closed(of("p_hit", m.p_hit), 0.999));
        /// Observed cells below this are free (open space).
        free_threshold: f64 = 0.4,
            range(closed(of("max(p_miss, p_min)", m.p_miss.max(m.p_min)), 0.5));
        /// Observed cells above this are occupied.
        occupied_threshold: f64 = 0.6,
            range(closed(0.5, of("min(p_hit, p_max)", m.p_hit.min(m.p_max))));
        /// Entropy definition.
        entropy: EntropyKind = EntropyKind::Binary;
        /// Who shares which belief map (one team map, one map per robot, or per-robot maps merged
        /// when robots meet).
        sharing: MapSharing = MapSharing::Team;
        /// With `sharing = "comm_range"`: robots at most this far apart (metres, centre to centre)
        /// merge their maps at the end of a step.
        comm_range: f64 = 10.0, range(above(0.0, 10_000.0)).unit("m");
    }
}

config_enum! {
    /// `map.sharing`: how the robots' scans are shared.
    #[derive(Default)]
    pub enum MapSharing in "map.sharing" {
        /// One belief map for the team: every scan updates it.
        #[default]
        Team = "team",
        /// One belief map per robot, each updated by its own robot's scans only.
        Individual = "individual",
        /// One map per robot, and two robots within `map.comm_range` exchange what each
        /// learned since they last met (per cell the more confident log-odds; see `Sim`).
        CommRange = "comm_range",
    }
}

config_enum! {
    /// Which frontier detector runs inside the step; [`DetectorKind::ALL`] lists them in the
    /// order benchmarks and tables do.
    pub enum DetectorKind in "frontier.detector" {
        /// Scan every cell with the definition (Keidar & Kaminka's baseline; the test oracle).
        Naive = "naive",
        /// Wavefront Frontier Detector (Keidar & Kaminka §3.3): BFS over known free space.
        /// Exact.
        Wfd = "wfd",
        /// Incremental WFD (Keidar & Kaminka §6.2) with Algorithm 4.5 maintenance. Exact.
        WfdInc = "wfd_inc",
        /// Incremental-parallel WFD (Keidar & Kaminka §6.3, Algorithm 6.2): one WFD-INC
        /// instance per map hypothesis (here each robot's own map), the instances run in
        /// parallel. Exact.
        WfdIp = "wfd_ip",
        /// Fast Frontier Detector (Alg. 4.1–4.5) with the changed-cell active area: exact.
        Ffd = "ffd",
        /// Fast Frontier Detector to the letter of the paper (bounding-box active area): not
        /// exact in this simulator (see `frontier::FfdDetector`).
        FfdPaper = "ffd_paper",
        /// Re-test the definition around the cells whose state changed: exact, O(changed).
        Local = "local",
    }
}

impl DetectorKind {
    /// Whether the backend's frontier cells always equal the definition (tests check it after
    /// every step); an inexact one reports precision and recall in the detector benchmark.
    pub fn is_exact(self) -> bool {
        self != DetectorKind::FfdPaper
    }
}

config_enum! {
    /// `frontier.model`: which frontiers observations, frontier actions and the baselines see.
    #[derive(Default)]
    pub enum FrontierModel in "frontier.model" {
        /// Unknown cells with a free edge-neighbour on the belief map; A(f) is the unknown area
        /// within `frontier.gain_radius` of the goal.
        #[default]
        Standard = "standard",
        /// Visser & Slamet's safe regions (their §1.2.1): a second grid built from the same
        /// scans cut at `frontier.safe_range`; frontiers are the definition on that grid, and
        /// A(f) is the free space of the belief map beyond the safe region reachable from the
        /// frontier within `frontier.gain_radius` of its goal.
        SafeRegion = "safe_region",
    }
}

config_table! {
    /// `[frontier]`
    #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields, default)]
    pub struct FrontierConfig(f, c: &Config) {
        /// Detector backend.
        detector: DetectorKind = DetectorKind::Ffd;
        /// Clusters smaller than this many cells are ignored by observations and termination (an
        /// episode may end with a few explorable cells unknown behind smaller ones; 1 counts all).
        min_cluster_cells: usize = 5, range(1..).unit("cells");
        /// Radius in metres around a cluster's goal that bounds its gain estimate A(f) (0: the
        /// lidar range).
        gain_radius: f64 = 0.0, range(0.0..=100.0).unit("m");
        /// Which frontiers the policy sees (`standard` or `safe_region`); termination always reads
        /// the standard definition.
        model: FrontierModel = FrontierModel::Standard,
            plain().also("not \"safe_region\" with map.sharing = \"comm_range\"");
        /// The safety distance `r_safe` of the `safe_region` model, metres (at most the lidar
        /// range).
        safe_range: f64 = 3.0,
            // Up to the lidar range only where it is used: a short lidar with the standard model
            // keeps the default 3 m.
            range(above(
                0.0,
                if f.model == FrontierModel::SafeRegion {
                    of("lidar.max_range", c.lidar.max_range)
                } else {
                    100.0.into()
                },
            ))
            .unit("m")
            .says(" metres (up to lidar.max_range with the safe_region model)")
            .also("at most lidar.max_range with model = \"safe_region\"");
    }
}

config_table! {
    /// `[reward]`: information gain in m², minus optional penalties.
    #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields, default)]
    pub struct RewardConfig(w) {
        /// Subtracted once per step in which the robot touches a wall or another robot.
        collision_penalty: f64 = 0.0, range(0.0..=1e6);
        /// Subtracted every step.
        time_penalty: f64 = 0.0, range(0.0..=1e6);
    }
}

config_table! {
    /// `[episode]`
    #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields, default)]
    pub struct EpisodeConfig(e) {
        /// Truncate after this many steps.
        max_steps: u32 = 2000, range(1..).unit("steps");
        /// Terminate when this fraction of the explorable area is known; 0 turns it off (only
        /// no frontier left and `max_steps` end an episode).
        explored_threshold: f64 = 0.95, range(0.0..=1.0).also("0 = off");
        /// Control period in seconds (one step).
        dt: f64 = 0.1, range(0.001..=1.0).unit("s");
        /// Terminate when no frontier cluster borders an unknown cell of the explorable area.
        end_without_frontiers: bool = true;
    }
}

config_table! {
    /// `[observation]`
    #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields, default)]
    pub struct ObservationConfig(o, c: &Config) {
        /// Side of the ego-centric crop, in pixels.
        crop_size: usize = 64, range(8..=512).unit("px");
        /// Metres per crop pixel (a whole multiple of the map resolution).
        crop_resolution: f64 = 0.25,
            range(above(0.0, 10.0))
                .unit("m")
                .also("a whole multiple of world.resolution")
                .then(whole_cells(o.crop_resolution, c.world.resolution));
        /// Side of the downsampled whole-map view, in pixels.
        global_size: usize = 64, range(8..=1024).unit("px");
        /// Rows of the frontier table (K).
        max_frontiers: usize = 16, range(1..=256).unit("rows");
        /// A ninth column of the frontier table: 1 in the row whose goal is the one the robot's
        /// last action drove to (within [`PREVIOUS_GOAL_TOLERANCE`], 1 m), 0 elsewhere (`frontier`
        /// action mode). A policy choosing a row at every step sees what it chose before.
        previous_goal: bool = false,
            plain().also("true only with action.mode = \"frontier\"");
        /// One more column of the frontier table (after `previous` when both are on): how near
        /// the row's goal is to a teammate's, `1 − d/R` for the nearest goal a teammate's last
        /// action drove to at distance `d` (R the lidar range), 0 beyond R, with no teammate or
        /// before its first goal (`frontier` action mode). A policy shared by a team sees which
        /// clusters the others are already heading for.
        teammate_goals: bool = false,
            plain().also("true only with action.mode = \"frontier\"");
    }
}

/// How near (metres) a row's goal must be to the last step's goal to be marked as it by
/// `observation.previous_goal` (clusters re-form every step and their goals move; the
/// baselines keep a cluster by the same rule).
pub const PREVIOUS_GOAL_TOLERANCE: f64 = 1.0;

/// `observation.crop_resolution` is a whole number (at least one) of map cells.
fn whole_cells(crop_resolution: f64, resolution: f64) -> Result<()> {
    let ratio = crop_resolution / resolution;
    check(
        "observation.crop_resolution",
        (ratio - ratio.round()).abs() < 1e-6 && ratio.round() >= 1.0,
        &format!("a whole multiple of world.resolution ({resolution})"),
        crop_resolution,
    )
}

config_enum! {
    /// How actions are interpreted.
    pub enum ActionMode in "action.mode" {
        /// `Box(2)` in [-1, 1]: forward speed and turn rate as fractions of their limits.
        Velocity = "velocity",
        /// `Discrete(5)`: forward, forward-left, forward-right, turn left, turn right (see
        /// `sim::DISCRETE_ACTIONS`).
        Discrete = "discrete",
        /// `Discrete(K)`: a row of the observation's frontier table
        /// (K = `observation.max_frontiers`); a navigator plans the way to that cluster's goal
        /// and drives the robot along it for one step. Empty rows (see the table's `valid`
        /// column, or `action_masks`) turn the robot in place.
        Frontier = "frontier",
        /// `Box(2)` in [-1, 1]: a point in the robot's frame, as fractions of the lidar range
        /// (x ahead, y to the left); a navigator drives the robot towards the nearest
        /// reachable place for one step.
        Waypoint = "waypoint",
    }
}

impl ActionMode {
    /// Whether a navigator turns the actions into motion (`frontier`, `waypoint`).
    pub fn is_goal_directed(self) -> bool {
        matches!(self, ActionMode::Frontier | ActionMode::Waypoint)
    }
}

config_table! {
    /// `[action]`
    #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields, default)]
    pub struct ActionConfig(a) {
        /// Action interpretation.
        mode: ActionMode = ActionMode::Velocity;
    }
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
        let origin = path.display().to_string();
        let bad = |message: String| CoreError::ConfigSyntax { origin: origin.clone(), message };
        let bytes = read_bounded(path, MAX_SCENARIO_FILE_BYTES, "scenario file", bad)?;
        let text = String::from_utf8(bytes).map_err(|_| bad("not UTF-8 text".to_owned()))?;
        let mut c = Self::from_toml_str(&text, &origin, overrides)?;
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
            switch_world_source(&mut table, &o);
            merge(&mut table, o);
        }
        Self::from_table(table, origin)
    }

    /// Deserialize and validate a TOML table.
    pub fn from_table(mut table: toml::Table, origin: &str) -> Result<Self> {
        require_tables(&table, &schema_tables(), "")?;
        // `[world]` is read on its own: which of its keys may be given depends on
        // `world.generator`, and the errors of that choice name the key they concern (inside
        // serde they could only name `world`).
        let world = table.remove("world");
        let mut config: Self = deserialize_at(toml::Value::Table(table), "", origin)?;
        if let Some(world) = world {
            let table: WorldTable = deserialize_at(world, "world", origin)?;
            config.world = WorldConfig::try_from(table)?;
        }
        config.validate()?;
        Ok(config)
    }

    /// This configuration as TOML text (round-trips through [`Config::from_toml_str`]); an
    /// error names the field TOML cannot hold (a `world.seed` above `i64::MAX`, a map path
    /// that is not UTF-8).
    pub fn to_toml_string(&self) -> Result<String> {
        toml::to_string(self).map_err(|e| {
            // The document serializer reports no path; the value serializer writes field by
            // field, so serializing again through it finds the field.
            let mut scratch = String::new();
            let field =
                serde_path_to_error::serialize(self, toml::ser::ValueSerializer::new(&mut scratch))
                    .err()
                    .map(|e| e.path().to_string())
                    .filter(|p| !p.is_empty() && p != ".")
                    .unwrap_or_else(|| "config".to_owned());
            CoreError::config(field, format!("cannot be written as TOML: {e}"))
        })
    }

    /// Check every range; the first violation is returned, naming its field.
    pub fn validate(&self) -> Result<()> {
        self.world.validate()?;

        let r = &self.robot;
        r.check_fields("robot", self)?;
        check(
            "robot.spawn",
            r.spawn.len() == 1 || r.spawn.len() == r.count,
            "one entry for all robots or one per robot",
            format!("{} entries for {} robots", r.spawn.len(), r.count),
        )?;
        // One pose for the whole team would stack the robots on one point.
        check(
            "robot.spawn",
            r.count == 1 || r.spawn.len() == r.count || !matches!(r.spawn[0], Spawn::Pose(_)),
            "one pose per robot, or \"random\" for all",
            format!("one pose for {} robots", r.count),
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
        // Two discs placed overlapping start inside each other: rapier pushes them apart in
        // the first step, an unasked-for jump.
        let poses: Vec<(usize, [f64; 3])> = r
            .spawn
            .iter()
            .enumerate()
            .filter_map(|(i, s)| if let Spawn::Pose(p) = s { Some((i, *p)) } else { None })
            .collect();
        for (k, &(i, a)) in poses.iter().enumerate() {
            for &(j, b) in &poses[k + 1..] {
                let gap = (a[0] - b[0]).hypot(a[1] - b[1]);
                check(
                    &format!("robot.spawn[{j}]"),
                    gap >= 2.0 * r.radius,
                    &format!(
                        "at least two robot radii ({} m) from robot.spawn[{i}] = {a:?}",
                        2.0 * r.radius
                    ),
                    format!("{b:?}, {gap:.3} m away"),
                )?;
            }
        }

        self.lidar.check_fields("lidar")?;
        self.pose_noise.check_fields("pose_noise")?;
        self.map.check_fields("map")?;
        let f = &self.frontier;
        f.check_fields("frontier", self)?;
        check(
            "frontier.model",
            !(f.model == FrontierModel::SafeRegion && self.map.sharing == MapSharing::CommRange),
            "\"standard\" with map.sharing = \"comm_range\" (safe-region grids are not merged)",
            "\"safe_region\"",
        )?;
        self.reward.check_fields("reward")?;
        self.episode.check_fields("episode")?;
        let o = &self.observation;
        o.check_fields("observation", self)?;
        check(
            "observation.previous_goal",
            !o.previous_goal || self.action.mode == ActionMode::Frontier,
            "true only with action.mode = \"frontier\" (it marks the row chosen last)",
            o.previous_goal,
        )?;
        check(
            "observation.teammate_goals",
            !o.teammate_goals || self.action.mode == ActionMode::Frontier,
            "true only with action.mode = \"frontier\" (it marks the teammates' goals)",
            o.teammate_goals,
        )?;
        self.action.check_fields("action")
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

    /// The map file of `generator = "file"`, resolved against the scenario's folder.
    pub fn map_path(&self) -> Option<PathBuf> {
        self.world.map_path(self.base_dir.as_deref())
    }
}

/// Every key a scenario file accepts, by dotted path (`lidar.beams`,
/// `world.rooms.door_width`), in file order: `name`, `[world]` (`world.generator`, the grid,
/// the map files' keys, then every generator's table), `[robot]` … `[action]`. Each row's
/// range is the one [`Config::validate`] checks, read from the same table; the default is the
/// value the loader uses when the key is not given.
pub fn config_schema() -> Vec<Field> {
    let d = Config::default();
    let mut rows = vec![plain().row(
        "",
        &[],
        "name",
        &["Human-readable name (defaults to the scenario name or file stem)."],
        &d.name,
    )];
    rows.extend(WorldConfig::schema());
    rows.extend(RobotConfig::schema_rows("robot", &d));
    rows.extend(LidarConfig::schema_rows("lidar"));
    rows.extend(PoseNoiseConfig::schema_rows("pose_noise"));
    rows.extend(MapConfig::schema_rows("map"));
    rows.extend(FrontierConfig::schema_rows("frontier", &d));
    rows.extend(RewardConfig::schema_rows("reward"));
    rows.extend(EpisodeConfig::schema_rows("episode"));
    rows.extend(ObservationConfig::schema_rows("observation", &d));
    rows.extend(ActionConfig::schema_rows("action"));
    rows
}

/// Deserializes `value`, the table at `prefix` (`""`: the document), naming the failing field
/// by its dotted path (`lidar.beams`), for wrong types too.
fn deserialize_at<T: serde::de::DeserializeOwned>(
    value: toml::Value,
    prefix: &str,
    origin: &str,
) -> Result<T> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let message = e.into_inner().message().to_owned();
        let field = match (prefix, path.as_str()) {
            (prefix, "" | ".") => prefix.to_owned(),
            ("", path) => path.to_owned(),
            (prefix, path) => format!("{prefix}.{path}"),
        };
        if field.is_empty() {
            CoreError::ConfigSyntax { origin: origin.to_owned(), message }
        } else if let Some(rest) = message.strip_prefix("unknown field `") {
            // serde names the key in the message; the path already ends with it.
            let allowed = rest.split_once("`, ").map_or("", |(_, allowed)| allowed).to_owned();
            CoreError::UnknownField { field, allowed }
        } else {
            CoreError::Config { field, message }
        }
    })
}

/// The tables of the schema, nested as in a scenario file (values are the defaults; only
/// which keys hold tables matters): the tables of [`Config`] and every generator's table.
fn schema_tables() -> toml::Table {
    let mut tables = toml::Table::try_from(Config::default()).unwrap_or_default();
    let mut world = toml::Table::new();
    for name in GeneratorKind::NAMES.iter().filter(|&&n| n != "file" && n != "dataset") {
        world.insert((*name).to_owned(), toml::Value::Table(toml::Table::new()));
    }
    tables.insert("world".to_owned(), toml::Value::Table(world));
    tables
}

/// serde reads a struct from an array as well, field by field in declaration order
/// (`lidar = [1, 2]` would set `beams` and `fov_deg`): every table of the schema must be
/// given as a table.
fn require_tables(given: &toml::Table, schema: &toml::Table, path: &str) -> Result<()> {
    for (key, value) in given {
        let Some(toml::Value::Table(inner)) = schema.get(key) else { continue };
        let field = if path.is_empty() { key.clone() } else { format!("{path}.{key}") };
        match value {
            toml::Value::Table(t) => require_tables(t, inner, &field)?,
            other => {
                let text = other.to_string();
                let text = if text.chars().count() > 40 {
                    format!("{}…", text.chars().take(40).collect::<String>())
                } else {
                    text
                };
                return Err(CoreError::config(
                    &field,
                    format!(
                        "must be a table (`[{field}]` in a scenario file, a dict in Python), \
                         got {} {text}",
                        other.type_str()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// An override that changes `world.generator` replaces the world source as a whole: the
/// base's parameter table of its own generator (or its map file) is dropped before merging,
/// so `cave` with `world.generator = "file"` keeps the cave's lidar and robot, not its
/// `[world.cave]` table (which only the cave generator reads).
fn switch_world_source(base: &mut toml::Table, over: &toml::Table) {
    let Some(toml::Value::Table(over_world)) = over.get("world") else { return };
    let Some(generator) = over_world.get("generator") else { return };
    let Some(toml::Value::Table(world)) = base.get_mut("world") else { return };
    if world.get("generator") == Some(generator) {
        return;
    }
    let source_keys: Vec<&str> =
        GeneratorKind::NAMES.iter().copied().filter(|&n| n != "file").chain(["map_file"]).collect();
    world.retain(|key, _| !source_keys.contains(&key));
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
    use std::fmt::Display;
    use std::ops::Bound;

    use super::*;
    use crate::schema::in_range;

    fn table(text: &str) -> toml::Table {
        text.parse().unwrap()
    }

    #[test]
    fn an_override_of_the_generator_replaces_the_scenarios_world_source() {
        let over = table("[world]\ngenerator = \"rooms\"\n");
        let c = Config::builtin("cave", Some(over)).expect("cave's [world.cave] is dropped");
        assert_eq!(c.world.generator(), GeneratorKind::Rooms);
        assert_eq!(c.lidar.beams, Config::builtin("cave", None).unwrap().lidar.beams);
        // Parameters of the new generator given with it are kept; of another, rejected.
        let over = table("[world]\ngenerator = \"rooms\"\n[world.cave]\nfill = 0.5\n");
        let e = Config::builtin("cave", Some(over)).unwrap_err().to_string();
        assert!(e.contains("world.cave"), "{e}");
        // The same generator again keeps the scenario's table.
        let over = table("[world]\ngenerator = \"cave\"\n");
        assert_eq!(
            Config::builtin("cave", Some(over)).unwrap(),
            Config::builtin("cave", None).unwrap()
        );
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
        assert_eq!((c.world.generator(), c.robot.count), (GeneratorKind::Warehouse, 4));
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
    fn every_shipped_scenario_round_trips_through_toml() {
        for name in Config::builtin_names() {
            let c = Config::builtin(name, None).unwrap();
            let text = c.to_toml_string().unwrap();
            let again = Config::from_toml_str(&text, "round-trip", None)
                .unwrap_or_else(|e| panic!("{name}: {e}\n{text}"));
            assert_eq!(c, again, "{name}");
            assert_eq!(again.to_toml_string().unwrap(), text, "{name}: the text is stable");
            // The effective configuration names its generator and only that generator's table.
            let generator = c.world.generator().name();
            let table: toml::Table = text.parse().unwrap();
            let world = table["world"].as_table().unwrap();
            assert_eq!(world["generator"].as_str(), Some(generator), "{name}");
            for other in GeneratorKind::NAMES {
                assert_eq!(world.contains_key(*other), *other == generator, "{name}: {other}");
            }
        }
    }

    #[test]
    fn every_file_in_configs_is_shipped_and_loads_from_its_path() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
        let mut files: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
            .collect();
        files.sort();
        let mut shipped: Vec<String> = Config::builtin_names().map(str::to_owned).collect();
        shipped.sort();
        assert_eq!(files, shipped, "every scenario file is compiled in, and only those");
        for name in &files {
            let from_file = Config::from_file(&dir.join(format!("{name}.toml")), None).unwrap();
            let builtin = Config::builtin(name, None).unwrap();
            assert_eq!(Config { base_dir: None, ..from_file }, builtin, "{name}");
        }
    }

    #[test]
    fn a_map_file_world_round_trips_through_toml() {
        let c = Config::from_toml_str(
            "[world]\ngenerator = \"file\"\nmap_file = \"maps/lab.yaml\"\nresolution = 0.05",
            "test",
            None,
        )
        .unwrap();
        let WorldSource::File { map_file } = &c.world.source else {
            panic!("expected a map file, got {:?}", c.world.source);
        };
        assert_eq!(map_file, Path::new("maps/lab.yaml"));
        let again = Config::from_toml_str(&c.to_toml_string().unwrap(), "round-trip", None);
        assert_eq!(again.unwrap(), c);
    }

    #[cfg(unix)]
    #[test]
    fn a_value_toml_cannot_hold_is_an_error_naming_its_field() {
        use std::os::unix::ffi::OsStrExt;
        let mut c = Config::builtin("office", None).unwrap();
        let map_file = PathBuf::from(std::ffi::OsStr::from_bytes(b"\xffmap.pgm"));
        c.world.source = WorldSource::File { map_file };
        match c.to_toml_string().unwrap_err() {
            CoreError::Config { field, message } => {
                assert_eq!(field, "world.map_file");
                assert!(message.contains("cannot be written as TOML"), "{message}");
            }
            other => panic!("expected a config error, got {other}"),
        }
    }

    fn field_and_message(err: CoreError) -> (String, String) {
        match err {
            CoreError::Config { field, message } => (field, message),
            other => panic!("expected a config error, got {other}"),
        }
    }

    #[test]
    fn only_the_chosen_generators_parameters_are_read_and_validated() {
        // The chosen generator's table is validated, naming its field...
        let err = Config::builtin("office", Some(table("[world.rooms]\ndoor_width = 9.0")));
        let (field, message) = field_and_message(err.unwrap_err());
        assert_eq!(field, "world.rooms.door_width");
        assert!(message.contains("(0, 3] metres, got 9"), "{message}");
        let err = Config::builtin("cave", Some(table("[world.cave]\nfill = 1.0")));
        assert_eq!(field_and_message(err.unwrap_err()).0, "world.cave.fill");
        // ...and absent tables are the generator's defaults.
        let c = Config::builtin("office", None).unwrap();
        assert_eq!(c.world.source, WorldSource::Rooms(crate::world::RoomsParams::default()));
        let c = Config::builtin("open_field", Some(table("[world.open_field]\nobstacles = 3")));
        let WorldSource::OpenField(p) = c.unwrap().world.source else { panic!("open field") };
        assert_eq!(
            (p.obstacles, p.min_size),
            (3, 0.4),
            "the override merges into the file's table"
        );
    }

    #[test]
    fn a_table_of_a_generator_not_chosen_is_an_error_naming_it() {
        // Rejected whatever its values: it would be ignored, so it is most likely a mistake.
        for (scenario, extra, field, generator) in [
            ("office", "[world.cave]\nfill = 0.3", "world.cave", "rooms"),
            ("office", "[world.warehouse]\nracks_max = 1", "world.warehouse", "rooms"),
            ("hotel", "[world.hotel]\n[world.open_field]", "world.open_field", "hotel"),
        ] {
            let err = Config::builtin(scenario, Some(table(extra))).unwrap_err();
            let (got, message) = field_and_message(err);
            assert_eq!(got, field, "{scenario} + {extra}");
            let wanted = field.trim_start_matches("world.");
            assert!(
                message.contains(&format!("world.generator = \"{wanted}\""))
                    && message.contains(&format!("got world.generator = \"{generator}\"")),
                "{message}"
            );
        }
        // A map file takes no generator table.
        let text = "[world]\ngenerator = \"file\"\nmap_file = \"m.pgm\"\n[world.rooms]";
        let err = Config::from_toml_str(text, "test", None).unwrap_err();
        assert_eq!(field_and_message(err).0, "world.rooms");
    }

    #[test]
    fn map_file_is_read_only_with_the_file_generator() {
        let err = Config::builtin("office", Some(table("[world]\nmap_file = \"m.pgm\"")));
        let (field, message) = field_and_message(err.unwrap_err());
        assert_eq!(field, "world.map_file");
        assert!(message.contains("world.generator = \"file\"") && message.contains("\"rooms\""));
        let err = Config::from_toml_str("[world]\ngenerator = \"file\"", "test", None);
        let (field, message) = field_and_message(err.unwrap_err());
        assert_eq!(field, "world.map_file");
        assert_eq!(message, "must be set when generator = \"file\", got none");
        let c =
            Config::from_toml_str("[world]\ngenerator = \"file\"\nmap_file = \"m.pgm\"", "t", None);
        assert_eq!(c.unwrap().map_path(), Some(PathBuf::from("m.pgm")));
    }

    #[test]
    fn world_keys_keep_their_dotted_paths() {
        // Unknown keys are named by their whole path, with the keys their table allows.
        let unknown = |err: CoreError| match err {
            CoreError::UnknownField { field, allowed } => (field, allowed),
            other => panic!("expected an unknown field, got {other}"),
        };
        let err = Config::builtin("office", Some(table("[world]\nwidht = 3.0"))).unwrap_err();
        let (field, allowed) = unknown(err);
        assert_eq!(field, "world.widht");
        assert!(allowed.contains("`width`"), "{allowed}");
        let err = Config::builtin("office", Some(table("[world.rooms]\nroom_mni = 3.0")));
        assert_eq!(unknown(err.unwrap_err()).0, "world.rooms.room_mni");
        let err = Config::from_toml_str("world = 3", "test", None).unwrap_err();
        assert_eq!(field_and_message(err).0, "world");
        let err = Config::builtin("office", Some(table("[world]\ngenerator = \"maze\"")));
        let (field, message) = field_and_message(err.unwrap_err());
        assert_eq!(field, "world.generator");
        assert!(
            message.contains("`maze`") && message.contains("`open_field`, `hotel`"),
            "{message}"
        );
        let err = Config::builtin("office", Some(table("[world]\nwidth = 1.0"))).unwrap_err();
        assert_eq!(
            err.to_string(),
            "invalid config field `world.width`: must be in [2, 2000], got 1"
        );
    }

    /// `ALL`, `NAMES`, `name()`, `Display`, `FromStr` and serde agree for one enum.
    fn check_names<T>(all: &[T], names: &[&str], field: &str)
    where
        T: Copy
            + PartialEq
            + std::fmt::Debug
            + Display
            + std::str::FromStr<Err = CoreError>
            + Serialize
            + serde::de::DeserializeOwned,
    {
        #[derive(Debug, Serialize, Deserialize)]
        struct Doc<T> {
            value: T,
        }
        assert_eq!(all.len(), names.len(), "{field}");
        for (&v, &name) in all.iter().zip(names) {
            assert_eq!(v.to_string(), name, "{field}");
            assert_eq!(name.parse::<T>().unwrap(), v, "{field}");
            let text = toml::to_string(&Doc { value: v }).unwrap();
            assert_eq!(text.trim(), format!("value = \"{name}\""), "{field}");
            assert_eq!(toml::from_str::<Doc<T>>(&text).unwrap().value, v, "{field}");
        }
        let unique: std::collections::HashSet<&&str> = names.iter().collect();
        assert_eq!(unique.len(), names.len(), "{field}: names are distinct");
        let listed = names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ");
        let (got, message) = field_and_message("nope".parse::<T>().unwrap_err());
        assert_eq!(got, field);
        assert_eq!(message, format!("unknown value `nope`, expected one of {listed}"));
        // serde's wording (as its derive had): "expected `a` or `b`" for two names.
        let err = toml::from_str::<Doc<T>>("value = \"nope\"").unwrap_err().to_string();
        assert!(err.contains("unknown variant `nope`, expected "), "{err}");
        assert!(names.iter().all(|n| err.contains(&format!("`{n}`"))), "{err}");
        let err = toml::from_str::<Doc<T>>("value = 3").unwrap_err().to_string();
        assert!(err.contains(&format!("expected one of {listed}")), "{err}");
    }

    #[test]
    fn enum_names_round_trip_through_all_name_and_serde() {
        check_names(MapSharing::ALL, MapSharing::NAMES, "map.sharing");
        check_names(EntropyKind::ALL, EntropyKind::NAMES, "map.entropy");
        check_names(DetectorKind::ALL, DetectorKind::NAMES, "frontier.detector");
        check_names(ActionMode::ALL, ActionMode::NAMES, "action.mode");
        check_names(GeneratorKind::ALL, GeneratorKind::NAMES, "world.generator");
        assert_eq!(
            DetectorKind::NAMES,
            ["naive", "wfd", "wfd_inc", "wfd_ip", "ffd", "ffd_paper", "local"],
            "the order benchmarks and tables list the detectors in"
        );
        assert_eq!(
            GeneratorKind::NAMES,
            ["rooms", "cave", "open_field", "hotel", "warehouse", "floorplan", "file", "dataset"]
        );
        assert_eq!(MapSharing::default(), MapSharing::Team);
    }

    #[test]
    fn every_generator_value_selects_its_source() {
        for &g in GeneratorKind::ALL {
            let extra = match g {
                GeneratorKind::File => "\nmap_file = \"m.pgm\"",
                GeneratorKind::Dataset => "\nmap_dir = \"maps\"",
                _ => "",
            };
            let text = format!("[world]\ngenerator = \"{g}\"{extra}");
            let c = Config::from_toml_str(&text, "test", None).unwrap();
            assert_eq!(c.world.generator(), g);
            assert_eq!(c.world.source.generator(), g);
        }
    }

    #[test]
    fn range_errors_print_the_range_the_unit_and_the_value() {
        let message = |r: Result<()>| field_and_message(r.unwrap_err()).1;
        assert_eq!(message(in_range("a", 3.0, 0.0..=2.5, "")), "must be in [0, 2.5], got 3");
        assert_eq!(
            message(in_range("a", 0.0, above(0.0, 2.0), " metres")),
            "must be in (0, 2] metres, got 0"
        );
        let open = (Bound::Excluded(0.0), Bound::Excluded(1.0));
        assert_eq!(message(in_range("a", 1.0, open, "")), "must be in (0, 1), got 1");
        assert_eq!(message(in_range("a", 0_u32, 1.., "")), "must be at least 1, got 0");
        assert_eq!(message(in_range("a", 9.0, ..=8.0, " cells")), "must be at most 8 cells, got 9");
        assert_eq!(message(in_range("a", f64::NAN, 0.0..=1.0, "")), "must be in [0, 1], got NaN");
        assert!(in_range("a", f64::INFINITY, 0.0..=1e6, "").is_err());
        assert!(in_range("a", 2.0, 2.0..=2.0, "").is_ok());
        assert!(in_range("a", 64_usize, 1..=64, "").is_ok());
        assert_eq!(
            field_and_message(in_range("lidar.beams", 0, 1..=8, "").unwrap_err()).0,
            "lidar.beams"
        );
    }
}
