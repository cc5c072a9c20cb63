//! The one specification of what a step takes and hands out: one robot's action, every
//! observation array and every info field with its name, dtype, shape, bounds and meaning, and
//! the code that writes a step's [`StepInfo`] into a row of info buffers.
//!
//! The Python package builds its action and observation spaces, the vector env's buffers and
//! both envs' info from this list, so a new info field is a [`StepInfo`] member plus one
//! [`INFO`] entry.

use super::action::DISCRETE_ACTIONS;
use super::observation::{FEATURE_LIMIT, FRONTIER_FEATURES, STATE_FEATURES};
use super::paint::MAP_CHANNELS;
use super::state::{Sim, StepInfo};
use crate::config::ActionMode;

/// Element type of an array or info field, named as numpy names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dtype {
    /// `uint8`.
    U8,
    /// `float32`.
    F32,
    /// `float64`.
    F64,
    /// `int64`.
    I64,
}

impl Dtype {
    /// The numpy name.
    pub fn name(self) -> &'static str {
        match self {
            Dtype::U8 => "uint8",
            Dtype::F32 => "float32",
            Dtype::F64 => "float64",
            Dtype::I64 => "int64",
        }
    }
}

/// One observation array or info field of a configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldSpec {
    /// Key in the observation or info dict.
    pub name: &'static str,
    /// Element type.
    pub dtype: Dtype,
    /// Shape of one robot's array (observations), or `[]` for a scalar and `[robots]` for a
    /// per-robot info field.
    pub shape: Vec<usize>,
    /// Smallest and largest value (infinite where unbounded).
    pub low: f64,
    /// See `low`.
    pub high: f64,
    /// One value per robot (info fields).
    pub per_robot: bool,
    /// Reported by steps only: absent from the info of a reset (0 in the vector env's rows).
    pub step_only: bool,
    /// One line on what it means.
    pub doc: &'static str,
}

/// The action, observation arrays and info fields of one configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// One robot's action in the configured mode, named `action`: two `float32` numbers in
    /// [-1, 1] (`velocity`, `waypoint`) or one `int64` index in [0, high] (`discrete`,
    /// `frontier`), shape `[]`.
    pub action: FieldSpec,
    /// `map`, `global_map`, `frontiers`, `state`, in that order.
    pub observation: Vec<FieldSpec>,
    /// The info fields, in [`INFO`] order.
    pub info: Vec<FieldSpec>,
}

/// One value of an info field, read from a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InfoValue<'a> {
    /// A `float64` scalar.
    Float(f64),
    /// An `int64` scalar.
    Int(i64),
    /// One `float64` per robot.
    PerRobot(&'a [f64]),
}

/// What a step reports, as the info readers see it.
#[derive(Debug, Clone, Copy)]
pub struct StepReport<'a> {
    /// The step's (or reset's) metrics.
    pub info: &'a StepInfo,
    /// Each robot's reward, `None` after a reset.
    pub robot_rewards: Option<&'a [f64]>,
}

/// The static part of an info field's spec and how to read it from a step.
#[derive(Debug, Clone, Copy)]
pub struct InfoField {
    /// Key in the info dict.
    pub name: &'static str,
    /// `Float`, `Int` or `PerRobot` values (`PerRobot` are `float64`).
    pub dtype: Dtype,
    /// See [`FieldSpec::per_robot`].
    pub per_robot: bool,
    /// See [`FieldSpec::step_only`].
    pub step_only: bool,
    /// Bounds of the values.
    pub low: f64,
    /// See `low`.
    pub high: f64,
    /// One line on what it means.
    pub doc: &'static str,
    /// The field's value in a step; `None` for a step-only field after a reset.
    pub read: for<'a> fn(&StepReport<'a>) -> Option<InfoValue<'a>>,
}

impl InfoField {
    /// The field's spec for `robots` robots: shape `[]`, or `[robots]` per robot.
    pub fn spec(&self, robots: usize) -> FieldSpec {
        FieldSpec {
            name: self.name,
            dtype: self.dtype,
            shape: if self.per_robot { vec![robots] } else { Vec::new() },
            low: self.low,
            high: self.high,
            per_robot: self.per_robot,
            step_only: self.step_only,
            doc: self.doc,
        }
    }
}

const INF: f64 = f64::INFINITY;

#[allow(clippy::cast_possible_wrap)] // counts of cells, steps and contacts are far below 2⁶³
const fn count(v: u64) -> InfoValue<'static> {
    InfoValue::Int(v as i64)
}

macro_rules! scalar {
    ($name:literal, $dtype:ident, $low:expr, $high:expr, $doc:literal, |$i:ident| $value:expr) => {
        InfoField {
            name: $name,
            dtype: Dtype::$dtype,
            per_robot: false,
            step_only: false,
            low: $low,
            high: $high,
            doc: $doc,
            read: |r| {
                let $i = r.info;
                Some($value)
            },
        }
    };
}

/// Every info field, in the order they are reported. Wall-clock stage timings stay out (see
/// [`StepInfo::times`]): they differ between identical runs, and info replays bit for bit.
pub const INFO: [InfoField; 16] = [
    scalar!(
        "explored_fraction",
        F64,
        0.0,
        1.0,
        "Known fraction of the explorable area (the free cells the lidar observes from the poses a robot reaches).",
        |i| InfoValue::Float(i.explored_fraction)
    ),
    scalar!(
        "entropy",
        F64,
        0.0,
        INF,
        "Total map entropy in bits (summed over the robots' maps when each keeps its own).",
        |i| InfoValue::Float(i.entropy)
    ),
    scalar!(
        "information_gain",
        F64,
        -INF,
        INF,
        "Entropy removed by the step in m² (the reward before penalties); 0 after reset.",
        |i| InfoValue::Float(i.information_gain)
    ),
    InfoField {
        name: "robot_gains",
        dtype: Dtype::F64,
        per_robot: true,
        step_only: false,
        low: -INF,
        high: INF,
        doc: "Gain of each robot's own scan in m² (scans applied in robot order); sums to \
              information_gain.",
        read: |r| Some(InfoValue::PerRobot(&r.info.robot_gains)),
    },
    InfoField {
        name: "robot_rewards",
        dtype: Dtype::F64,
        per_robot: true,
        step_only: true,
        low: -INF,
        high: INF,
        doc: "Each robot's own gain minus its penalties (time, its own collision).",
        read: |r| r.robot_rewards.map(InfoValue::PerRobot),
    },
    scalar!(
        "collisions",
        I64,
        0.0,
        INF,
        "Robots in contact with a wall or another robot after this step.",
        |i| count(u64::from(i.collisions))
    ),
    scalar!("total_collisions", I64, 0.0, INF, "Collisions summed over the episode.", |i| count(
        i.total_collisions
    )),
    scalar!(
        "path_length",
        F64,
        0.0,
        INF,
        "Distance travelled since reset in metres, summed over robots.",
        |i| InfoValue::Float(i.robot_path_lengths.iter().sum())
    ),
    scalar!(
        "overlap_area",
        F64,
        0.0,
        INF,
        "Area observed by the scans of two or more distinct robots since reset, m² (0 for one \
         robot).",
        |i| InfoValue::Float(i.overlap_area)
    ),
    scalar!(
        "overlap_fraction",
        F64,
        0.0,
        1.0,
        "overlap_area as a fraction of the area observed by any robot (the known cells).",
        |i| InfoValue::Float(i.overlap_fraction)
    ),
    scalar!(
        "frontier_cells",
        I64,
        0.0,
        INF,
        "Frontier cells (summed over the robots' maps when each keeps its own).",
        |i| count(i.frontier_cells as u64)
    ),
    scalar!(
        "frontier_clusters",
        I64,
        0.0,
        INF,
        "Clusters with at least frontier.min_cluster_cells cells (summed over the maps).",
        |i| count(i.frontier_clusters as u64)
    ),
    scalar!(
        "changed_cells",
        I64,
        0.0,
        INF,
        "Cells whose log-odds the step changed (summed over the robots' maps).",
        |i| count(i.changed_cells as u64)
    ),
    scalar!(
        "merged_cells",
        I64,
        0.0,
        INF,
        "Cell values changed by merging robots' maps this step (map.sharing = \"comm_range\").",
        |i| count(i.merged_cells as u64)
    ),
    scalar!("step", I64, 0.0, INF, "Steps since reset.", |i| count(u64::from(i.step))),
    scalar!(
        "end_reason",
        I64,
        0.0,
        3.0,
        "Why the episode ended in this step: 0 running, 1 no frontier left, 2 explored \
         threshold reached, 3 step budget (truncated); names in END_REASONS, by code. No \
         frontier left wins when both terminations hold.",
        |i| count(u64::from(i.end_reason.code()))
    ),
];

/// One world's share of a batch's info buffers: one slice per [`INFO`] field, `float64`
/// fields in `floats`, `int64` ones in `ints`, each of the field's width (1, or the robots).
#[derive(Debug)]
pub struct InfoRow<'a> {
    /// The `float64` fields' slices, in [`INFO`] order.
    pub floats: Vec<&'a mut [f64]>,
    /// The `int64` fields' slices, in [`INFO`] order.
    pub ints: Vec<&'a mut [i64]>,
}

impl InfoRow<'_> {
    /// Write a step's info fields; step-only fields of a reset are written as 0.
    ///
    /// The row must hold the fields of [`INFO`] in order: `floats` the `float64` ones,
    /// `ints` the `int64` ones, each of the field's width (the layout the bindings allocate
    /// from [`Sim::layout`]).
    pub fn write(&mut self, report: &StepReport<'_>) {
        let (mut f, mut k) = (0, 0);
        for field in &INFO {
            let value = (field.read)(report);
            if field.dtype == Dtype::I64 {
                self.ints[k][0] = match value {
                    Some(InfoValue::Int(v)) => v,
                    _ => 0,
                };
                k += 1;
            } else {
                let out = &mut *self.floats[f];
                match value {
                    Some(InfoValue::Float(v)) => out[0] = v,
                    Some(InfoValue::PerRobot(v)) => out.copy_from_slice(v),
                    Some(InfoValue::Int(_)) | None => out.fill(0.0),
                }
                f += 1;
            }
        }
    }
}

impl Sim {
    /// The observation arrays and info fields of this simulator's configuration: shapes from
    /// the crop size, whole-map size, frontier table rows and robot count.
    pub fn layout(&self) -> Layout {
        let shape = self.observation_shape();
        let array = |name, dtype, shape: &[usize], low, high, doc| FieldSpec {
            name,
            dtype,
            shape: shape.to_vec(),
            low,
            high,
            per_robot: false,
            step_only: false,
            doc,
        };
        debug_assert_eq!(shape.map[0], MAP_CHANNELS);
        debug_assert!(shape.frontiers[1] >= FRONTIER_FEATURES);
        debug_assert_eq!(shape.state, STATE_FEATURES);
        let observation = vec![
            array(
                "map",
                Dtype::U8,
                &shape.map,
                0.0,
                255.0,
                "Ego-centric crop (C, S, S) of the robot's belief map, axis 1 south → north, \
                 axis 2 west → east; channels free, occupied, unknown, frontier, robots.",
            ),
            array(
                "global_map",
                Dtype::U8,
                &shape.global_map,
                0.0,
                255.0,
                "The whole belief map downsampled to (C, G, G), same channels and orientation.",
            ),
            array(
                "frontiers",
                Dtype::F32,
                &shape.frontiers,
                f64::from(-FEATURE_LIMIT),
                f64::from(FEATURE_LIMIT),
                "One row per frontier cluster, nearest first: valid, goal_dx, goal_dy, \
                 goal_distance, length, gain, centroid_dx, centroid_dy (with \
                 observation.previous_goal, then previous: 1 in the row of the goal the last \
                 action drove to; with observation.teammate_goals, then teammate: 1 − d/R for a \
                 teammate's goal at distance d, 0 beyond R); zero rows after the last.",
            ),
            array(
                "state",
                Dtype::F32,
                &[shape.state],
                -1.0,
                1.0,
                "cos θ, sin θ, v, ω, x, y, collided, elapsed.",
            ),
        ];
        let robots = self.config.robot.count;
        let info = INFO.iter().map(|f| f.spec(robots)).collect();
        Layout { action: self.action_spec(), observation, info }
    }

    /// One robot's action in the configured mode (see [`Layout::action`]).
    fn action_spec(&self) -> FieldSpec {
        let pair = |doc| ("action", Dtype::F32, vec![2], -1.0, 1.0, doc);
        let index = |rows: usize, doc| {
            #[allow(clippy::cast_precision_loss)] // a few hundred rows at most
            let high = rows.saturating_sub(1) as f64;
            ("action", Dtype::I64, vec![], 0.0, high, doc)
        };
        let (name, dtype, shape, low, high, doc) = match self.config.action.mode {
            ActionMode::Velocity => {
                pair("Forward speed and turn rate as fractions of robot.max_linear_speed and max_angular_speed.")
            }
            ActionMode::Waypoint => {
                pair("A point in the robot's frame as fractions of the lidar range; the navigator drives there.")
            }
            ActionMode::Discrete => index(
                DISCRETE_ACTIONS.len(),
                "A motion primitive: forward, forward_left, forward_right, turn_left, turn_right.",
            ),
            ActionMode::Frontier => index(
                self.config.observation.max_frontiers,
                "A row of the frontier table; the navigator drives to its cluster's goal.",
            ),
        };
        FieldSpec { name, dtype, shape, low, high, per_robot: false, step_only: false, doc }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report_values(report: &StepReport<'_>, robots: usize) {
        for f in &INFO {
            match (f.read)(report) {
                Some(InfoValue::Float(_)) => {
                    assert!(f.dtype == Dtype::F64 && !f.per_robot, "{}", f.name);
                }
                Some(InfoValue::Int(_)) => {
                    assert!(f.dtype == Dtype::I64 && !f.per_robot, "{}", f.name);
                }
                Some(InfoValue::PerRobot(v)) => {
                    assert!(f.dtype == Dtype::F64 && f.per_robot, "{}", f.name);
                    assert_eq!(v.len(), robots, "{}", f.name);
                }
                None => assert!(f.step_only && report.robot_rewards.is_none(), "{}", f.name),
            }
        }
    }

    #[test]
    fn every_field_reads_its_declared_dtype_and_width() {
        let mut sim = Sim::new(
            crate::Config::load(
                "office",
                Some(toml::from_str("[robot]\ncount = 2\nspawn = [\"random\"]").unwrap()),
            )
            .unwrap(),
        )
        .unwrap();
        sim.reset(3).unwrap();
        report_values(&StepReport { info: sim.info(), robot_rewards: None }, 2);
        let r = sim.step(&[super::super::Action::Velocity([1.0, 0.0]); 2]).unwrap();
        report_values(&StepReport { info: &r.info, robot_rewards: Some(&r.robot_rewards) }, 2);
        let names: Vec<_> = INFO.iter().map(|f| f.name).collect();
        let mut unique = names.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), names.len(), "duplicate info names");
    }

    #[test]
    fn the_row_writer_fills_every_field_from_the_step() {
        let mut sim = Sim::new(crate::Config::load("office", None).unwrap()).unwrap();
        sim.reset(5).unwrap();
        let r = sim.step(&[super::super::Action::Velocity([1.0, 0.5])]).unwrap();
        let layout = sim.layout();
        let width = |f: &FieldSpec| f.shape.iter().product::<usize>();
        let mut floats: Vec<Vec<f64>> = Vec::new();
        let mut ints: Vec<Vec<i64>> = Vec::new();
        for f in &layout.info {
            match f.dtype {
                Dtype::I64 => ints.push(vec![-1; width(f)]),
                _ => floats.push(vec![f64::NAN; width(f)]),
            }
        }
        let mut row = InfoRow {
            floats: floats.iter_mut().map(Vec::as_mut_slice).collect(),
            ints: ints.iter_mut().map(Vec::as_mut_slice).collect(),
        };
        row.write(&StepReport { info: &r.info, robot_rewards: Some(&r.robot_rewards) });
        let at = |name| {
            layout.info.iter().filter(|f| f.dtype != Dtype::I64).position(|f| f.name == name)
        };
        let step =
            layout.info.iter().filter(|f| f.dtype == Dtype::I64).position(|f| f.name == "step");
        assert_eq!(ints[step.unwrap()], vec![1]);
        assert_eq!(floats[at("entropy").unwrap()], vec![r.info.entropy]);
        assert_eq!(floats[at("robot_rewards").unwrap()], r.robot_rewards);
        assert!(floats.iter().flatten().all(|v| v.is_finite()));
        for f in &layout.info {
            assert!(f.low <= f.high && !f.doc.is_empty(), "{}", f.name);
        }
    }

    #[test]
    fn observation_specs_follow_the_configuration() {
        let config = crate::Config::load(
            "office",
            Some(toml::from_str("[observation]\ncrop_size = 24\nmax_frontiers = 6").unwrap()),
        )
        .unwrap();
        let sim = Sim::new(config).unwrap();
        let layout = sim.layout();
        let names: Vec<_> = layout.observation.iter().map(|f| f.name).collect();
        assert_eq!(names, ["map", "global_map", "frontiers", "state"]);
        assert_eq!(layout.observation[0].shape, [MAP_CHANNELS, 24, 24]);
        assert_eq!(layout.observation[2].shape, [6, FRONTIER_FEATURES]);
        // The bound is the clipping limit itself, not a copy of its value.
        assert_eq!(layout.observation[2].high.to_bits(), f64::from(FEATURE_LIMIT).to_bits());
    }
}
