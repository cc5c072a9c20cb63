//! The seam between the goal-directed action modes and a path planner.
//!
//! In the `frontier` and `waypoint` modes an action names a place, not a motion. The simulator
//! turns it into a [`Goal`] and asks its [`Navigator`] for one step's `(v, ω)`. The planner
//! itself lives outside this crate (the `agents` crate's navigator plans on the belief map);
//! a simulator in a goal-directed mode needs one set with
//! [`Sim::set_navigator`](super::Sim::set_navigator).

use super::view::BeliefView;

/// Where a goal-directed action sends a robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Goal {
    /// A frontier cluster: drive to its `goal` (a free cell next to it), then face its
    /// `centroid`.
    Frontier {
        /// Index into [`BeliefView::clusters_of`] the robot.
        cluster: usize,
        /// The cluster's goal, metres.
        goal: [f64; 2],
        /// The cluster's centroid, metres.
        centroid: [f64; 2],
    },
    /// A point in the world, metres: drive to the reachable place nearest to it.
    Point([f64; 2]),
    /// Nothing to go to (an empty row of the frontier table): turn in place, which scans
    /// around the robot.
    None,
}

/// Turns goals into motion, one step at a time, from the belief map only.
///
/// Called once per robot per step, in robot order, before the physics step, with a
/// [`BeliefView`] of the state the step starts from (the last step's maps and poses): the
/// ground truth is out of its reach. A navigator may keep state between calls (an
/// incrementally maintained planning grid, say), keyed by [`BeliefView::id`] so it notices
/// resets and skipped steps.
pub trait Navigator: Send + Sync + std::fmt::Debug {
    /// Normalized `(v, ω)` in [-1, 1] that moves `robot` towards `goal` for one step.
    fn drive(&mut self, view: &BeliefView<'_>, robot: usize, goal: Goal) -> [f64; 2];
}
