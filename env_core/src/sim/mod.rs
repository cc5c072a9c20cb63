//! The step: actions → physics → lidar and mapping → reward → frontiers → observation.

mod action;
mod coverage;
mod episode;
mod explorable;
mod fleet;
mod layout;
mod maps;
mod navigate;
mod observation;
mod paint;
mod privileged;
mod spawn;
mod state;
mod step;
mod timing;
mod view;
mod world;

pub use action::{Action, DISCRETE_ACTIONS};
pub use layout::{Dtype, FieldSpec, InfoField, InfoRow, InfoValue, Layout, StepReport, INFO};
pub use navigate::{Goal, Navigator};
pub use observation::{
    Observation, ObservationMut, ObservationShape, FEATURE_LIMIT, FRONTIER_FEATURES, STATE_FEATURES,
};
pub use paint::MAP_CHANNELS;
pub use state::{EndReason, EpisodeLog, Sim, StepInfo, StepResult};
pub use timing::StageTimes;
pub use view::{BeliefView, StepId};
