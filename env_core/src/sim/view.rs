//! What navigators and policies may read: the belief, never the truth.
//!
//! A [`BeliefView`] borrows the parts of a simulator that a robot's decision may depend on:
//! each robot's belief map (with the cells the last step changed), frontier cells and
//! clusters, the robots' poses, and a few parameters. The ground truth is not reachable from
//! it, so "planners use the belief map only" is a property of the types, not a comment.

use crate::config::ActionMode;
use crate::frontier::{FrontierClusters, FrontierSet};
use crate::map::BeliefMap;

use super::maps::RobotMap;

/// Identifies the state a view shows: the episode (a process-wide number, new at every reset
/// of every simulator) and the steps taken in it. Caches kept outside the simulator (a
/// navigator's planning grid) key on it to notice resets and skipped steps; it is never part
/// of an episode's results.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct StepId {
    /// Process-wide number of the episode (0 before the first reset).
    pub episode: u64,
    /// Steps since reset.
    pub step: u32,
}

/// A read-only view of a simulator's belief side (module docs). Built by
/// [`Sim::view`](super::Sim::view).
#[derive(Debug, Clone, Copy)]
pub struct BeliefView<'a> {
    pub(crate) maps: &'a [RobotMap],
    pub(crate) poses: &'a [[f64; 3]],
    pub(crate) id: StepId,
    pub(crate) robot_radius: f64,
    pub(crate) lidar_range: f64,
    pub(crate) step_length: f64,
    pub(crate) max_frontiers: usize,
    pub(crate) action_mode: ActionMode,
}

impl<'a> BeliefView<'a> {
    /// Which state this is.
    pub fn id(&self) -> StepId {
        self.id
    }
    /// Steps since reset.
    pub fn step(&self) -> u32 {
        self.id.step
    }
    /// Robot poses `[x, y, theta]`.
    pub fn poses(&self) -> &'a [[f64; 3]] {
        self.poses
    }
    /// Number of robots.
    pub fn robots(&self) -> usize {
        self.poses.len()
    }
    /// Robot radius, metres.
    pub fn robot_radius(&self) -> f64 {
        self.robot_radius
    }
    /// Lidar range, metres (the scale of waypoint actions).
    pub fn lidar_range(&self) -> f64 {
        self.lidar_range
    }
    /// The farthest a robot drives in one step, metres (`max_linear_speed × dt`).
    pub fn step_length(&self) -> f64 {
        self.step_length
    }
    /// Rows K of the frontier table.
    pub fn max_frontiers(&self) -> usize {
        self.max_frontiers
    }
    /// The action mode the simulator steps in.
    pub fn action_mode(&self) -> ActionMode {
        self.action_mode
    }
    /// Number of belief maps: 1 with a team map, else one per robot.
    pub fn map_count(&self) -> usize {
        self.maps.len()
    }
    /// Which map `robot` uses (an index below [`BeliefView::map_count`]; robot 0's for an
    /// index out of range).
    pub fn map_index(&self, robot: usize) -> usize {
        if robot < self.maps.len() {
            robot
        } else {
            0
        }
    }
    /// The map `robot` builds and decides on; [`BeliefMap::changed`] lists the cells the last
    /// step changed in it.
    pub fn belief_of(&self, robot: usize) -> &'a BeliefMap {
        &self.maps[self.map_index(robot)].belief
    }
    /// Frontier cells of [`BeliefView::belief_of`] `robot`.
    pub fn frontier_of(&self, robot: usize) -> &'a FrontierSet {
        &self.maps[self.map_index(robot)].frontier
    }
    /// Frontier clusters of [`BeliefView::belief_of`] `robot` as the policy sees them (with the
    /// safe-region model, the belief's own when the safe grid has none left).
    pub fn clusters_of(&self, robot: usize) -> &'a FrontierClusters {
        self.maps[self.map_index(robot)].table()
    }

    /// The clusters behind the rows of `robot`'s frontier table (indices into
    /// [`BeliefView::clusters_of`] `robot`): nearest goal first (Euclidean), ties to the lower
    /// index, at most [`BeliefView::max_frontiers`].
    pub fn frontier_rows(&self, robot: usize) -> Vec<usize> {
        let Some(pose) = self.poses.get(robot) else { return Vec::new() };
        let mut order: Vec<(f64, usize)> = self
            .clusters_of(robot)
            .as_slice()
            .iter()
            .enumerate()
            .map(|(i, c)| ((c.goal[0] - pose[0]).hypot(c.goal[1] - pose[1]), i))
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        order.truncate(self.max_frontiers);
        order.into_iter().map(|(_, i)| i).collect()
    }
}
