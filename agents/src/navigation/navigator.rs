//! The navigator of the goal-directed action modes: plan, then pure pursuit along the path for
//! one step.

use env_core::sim::{BeliefView, Goal};

use super::pursuit::{face, follow};
use super::search::Planner;
use super::traffic::Traffic;

/// The navigator of the goal-directed action modes: a [`Planner`] path towards the goal, then
/// one step of pure pursuit along it.
///
/// - Frontier goal: towards the traversable block nearest the cluster's goal (goals hug walls
///   that inflation blocks); if it cannot be reached, as near as the search gets. At the goal
///   it turns to face the cluster's centroid.
/// - Point goal: towards the point's block, or the reachable block nearest to it within a
///   window of the lidar range around the robot and the point; at it, the robot stops.
/// - No goal: turn in place.
///
/// Robots keep to the team's [`Traffic`] rule: paths keep clear of the other robots by
/// priority, a robot in the way of a higher-priority one gives way, and none drives into a
/// robot just ahead.
#[derive(Debug, Clone, Default)]
pub struct GridNavigator {
    planner: Planner,
    /// The traffic rule's state (this step's paths, who is waiting).
    pub traffic: Traffic,
    /// Each robot's path at its last call (block centres), for display.
    pub last_paths: Vec<Vec<[f64; 2]>>,
}

impl GridNavigator {
    /// A navigator with no state yet.
    pub fn new() -> Self {
        Self::default()
    }
}

impl env_core::sim::Navigator for GridNavigator {
    fn drive(&mut self, view: &BeliefView<'_>, robot: usize, goal: Goal) -> [f64; 2] {
        let pose = view.poses()[robot];
        let from = [pose[0], pose[1]];
        if self.last_paths.len() != view.poses().len() {
            self.last_paths = vec![Vec::new(); view.poses().len()];
        }
        self.traffic.begin(view);
        let discs = Traffic::discs(view, robot);
        let (path, arrive) = match goal {
            Goal::None => (Vec::new(), [0.0, 1.0]),
            Goal::Frontier { goal, centroid, .. } => (
                self.planner.path_among(view, robot, from, goal, None, &discs),
                face(pose, centroid),
            ),
            Goal::Point(p) => {
                let pad = view.lidar_range();
                (self.planner.path_among(view, robot, from, p, Some(pad), &discs), [0.0, 0.0])
            }
        };
        let grid = self.planner.fine.get(view, robot);
        let path = if path.len() > 1 || matches!(goal, Goal::None) {
            path
        } else {
            // Wedged where no move leads out: first back out to a traversable block.
            grid.escape_path(from, view.robot_radius()).unwrap_or(path)
        };
        if let Some(way) = self.traffic.give_way(view, robot, grid, &path) {
            let command = Traffic::giving_way(pose, &way, &path);
            self.traffic.record(robot, &way);
            self.last_paths[robot] = way;
            return Traffic::guard(view, robot, command);
        }
        let command = if path.len() > 1 { follow(pose, &path) } else { arrive };
        self.traffic.record(robot, &path);
        self.last_paths[robot] = path;
        Traffic::guard(view, robot, command)
    }
}
