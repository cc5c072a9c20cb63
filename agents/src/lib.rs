//! `agents`: navigation on the belief map and baseline exploration policies for frontier-gym.
//!
//! - [`navigation`]: planning grids read from the belief map's block counts and updated from
//!   each step's changed cells — a fine one (blocks of half a robot radius, clearance
//!   penalties) that paths are followed on, a coarse one of robot-sized blocks (Keidar &
//!   Kaminka's speed-up) for route costs —, 8-connected A* and Dijkstra over reusable stamped
//!   scratch, pure pursuit, and [`navigation::GridNavigator`], the navigator of the
//!   goal-directed action modes.
//! - [`assignment`]: multi-robot frontier assignment (Visser & Slamet's Algorithm 1), nearest
//!   and random frontier, as pure functions over positions, gains and path costs.
//! - [`blacklist`]: goals given up after a bounded effort without progress (as ROS
//!   `explore_lite` does).
//! - [`policy`]: baseline policies acting through the same actions an RL policy uses.
//!
//! Everything here reads a simulator through [`env_core::sim::BeliefView`]: the belief maps,
//! frontier clusters and poses, never the ground truth.
#![warn(missing_docs)]

pub mod assignment;
pub mod blacklist;
pub mod navigation;
pub mod policy;

pub use assignment::{assign, Target, Utility};
pub use blacklist::Blacklist;
pub use navigation::Traffic;
pub use policy::{Choice, FrontierTeam, NearestFrontier};
