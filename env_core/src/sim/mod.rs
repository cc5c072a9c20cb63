//! The step: actions → physics → lidar and mapping → reward → frontiers → observation.

mod action;
mod layout;
mod maps;
mod navigate;
mod observation;
mod spawn;
mod step;

pub use action::{Action, DISCRETE_ACTIONS};
pub use layout::{Dtype, FieldSpec, InfoField, InfoRow, InfoValue, Layout, StepReport, INFO};
pub use navigate::{Goal, Navigator};
pub use observation::{
    Observation, ObservationMut, ObservationShape, FEATURE_LIMIT, FRONTIER_FEATURES, MAP_CHANNELS,
    STATE_FEATURES,
};
pub use step::{
    Sim, StageTimes, StepInfo, StepResult, CROP_BLOCKS, GAIN_BLOCKS, GLOBAL_BLOCKS, PLAN_BLOCKS,
    ROUTE_BLOCKS,
};
