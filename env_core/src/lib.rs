//! `env_core`: the pure-Rust simulation of frontier-gym.
//!
//! One step of the environment flows through the stages below, each its own module:
//!
//! 1. [`config`]: the scenario schema (TOML), validated field by field.
//! 2. [`world`]: the ground-truth occupancy grid, from generators or map files, and its
//!    walls merged into rectangles for the physics.
//! 3. [`physics`]: rapier2d disc robots driven by differential-drive velocities.
//! 4. [`sensor`]: the 2D lidar, one grid traversal per beam that also feeds the belief map.
//! 5. [`map`]: the log-odds belief grid, the list of cells the step changed, incremental
//!    entropy and per-block counts.
//! 6. [`frontier`]: frontier detectors behind one trait, and canonical frontier clusters.
//! 7. [`sim`]: the step itself, reward, episode end and observations.
//! 8. [`render`]: RGB images of the belief map.
//! 9. [`batch`]: many simulators stepped in parallel into preallocated buffers (vector envs).
//!
//! Geometry conventions live in [`geometry`]; every fallible call returns [`CoreError`].
//! [`config::config_schema`] lists every scenario key with its type, default, range and unit
//! ([`schema::Field`]), read from the tables that validate them.
#![warn(missing_docs)]

pub mod batch;
pub mod config;
pub mod error;
pub mod frontier;
pub mod geometry;
pub mod map;
pub mod physics;
pub mod render;
pub mod schema;
pub mod sensor;
pub mod sim;
pub mod world;

pub use config::Config;
pub use error::{CoreError, Result};
pub use geometry::GridSpec;
pub use sim::{Action, Sim, StepResult};
