//! `agents`: navigation on the belief map and baseline exploration policies for frontier-gym.
//!
//! - [`navigation`]: a coarse planning grid of robot-sized blocks read from the belief map's
//!   block counts (Keidar & Kaminka's speed-up), 8-connected Dijkstra, and a path follower
//!   producing `(v, ω)`.
//! - [`assignment`]: multi-robot frontier assignment (Visser & Slamet's Algorithm 1), nearest
//!   and random frontier, as pure functions over positions, gains and path costs.
//! - [`policy`]: baseline policies acting through the same actions an RL policy uses.
#![warn(missing_docs)]

pub mod assignment;
pub mod navigation;
pub mod policy;

pub use assignment::{assign, Target, Utility};
pub use policy::{Choice, FrontierTeam, NearestFrontier};
