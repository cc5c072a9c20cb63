//! Baseline policies.

use std::collections::HashMap;

use env_core::config::ActionMode;
use env_core::sim::{Action, PLAN_BLOCKS};
use env_core::Sim;

use crate::navigation::{steer, PlanningGrid};

/// Yamauchi's nearest frontier: drive along the shortest planned path to the nearest
/// frontier cluster goal, re-planned every step from the current belief map.
///
/// A goal whose block the robot reached without the frontier going away (a frontier seen
/// through a gap too narrow to pass, say) is not chosen again in this episode.
#[derive(Debug, Clone, Default)]
pub struct NearestFrontier {
    /// Path of the last decision (block centres), for display.
    pub last_path: Vec<[f64; 2]>,
    /// Goals reached while their frontier stayed: skipped for the rest of the episode.
    reached: Vec<[f64; 2]>,
}

/// How far ahead on the path the follower steers, metres.
const LOOKAHEAD: f64 = 0.35;
/// Goals this close to a reached goal are skipped, metres.
const REACHED_RADIUS: f64 = 0.5;
/// Clearance kept from walls beyond the robot radius, metres.
const MARGIN: f64 = 0.1;

impl NearestFrontier {
    /// A new policy.
    pub fn new() -> Self {
        Self::default()
    }

    /// The action for `robot`, in the simulator's action mode. With no reachable frontier the
    /// robot turns in place, which scans around it and often reveals one.
    pub fn act(&mut self, sim: &Sim, robot: usize) -> Action {
        let [v, w] = self.velocity(sim, robot);
        match sim.config().action.mode {
            ActionMode::Velocity => Action::Velocity([v, w]),
            ActionMode::Discrete => Action::Discrete(to_discrete(v, w)),
        }
    }

    /// Normalized `(v, ω)` for `robot`.
    pub fn velocity(&mut self, sim: &Sim, robot: usize) -> [f64; 2] {
        if sim.info().step == 0 {
            // The first decision of an episode.
            self.reached.clear();
        }
        let pose = sim.poses()[robot];
        let spec = *sim.belief().spec();
        let radius = sim.config().robot.radius;
        let grid = PlanningGrid::new(sim.belief().blocks(PLAN_BLOCKS), &spec, radius, MARGIN);
        let (bx, by) = grid.dims();
        // Goals hug walls that inflation blocks: accept traversable blocks within a robot
        // radius of the goal cell.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let reach = ((radius + MARGIN) / grid.side()).ceil() as usize + 1;
        // Goal block → goal it serves (the first cluster in canonical order wins a block).
        let mut goals: HashMap<usize, [f64; 2]> = HashMap::new();
        for c in sim.clusters().as_slice() {
            let skipped = self
                .reached
                .iter()
                .any(|r| (r[0] - c.goal[0]).hypot(r[1] - c.goal[1]) < REACHED_RADIUS);
            let Some((gx, gy)) = grid.block_of(c.goal) else { continue };
            if skipped {
                continue;
            }
            for y in gy.saturating_sub(reach)..=(gy + reach).min(by - 1) {
                for x in gx.saturating_sub(reach)..=(gx + reach).min(bx - 1) {
                    if grid.is_traversable((x, y)) {
                        goals.entry(y * bx + x).or_insert(c.goal);
                    }
                }
            }
        }
        let start = grid.block_of([pose[0], pose[1]]);
        let path = start.and_then(|s| grid.shortest_path_to(s, |b| goals.contains_key(&b)));
        match (path, start) {
            (Some(path), Some(_)) if path.len() > 1 => {
                let target = path
                    .iter()
                    .find(|p| (p[0] - pose[0]).hypot(p[1] - pose[1]) >= LOOKAHEAD)
                    .copied()
                    .unwrap_or(path[path.len() - 1]);
                self.last_path = path;
                steer(pose, target)
            }
            (Some(path), Some(s)) => {
                // Standing at a goal whose frontier is still there: do not come back.
                if let Some(g) = goals.get(&(s.1 * bx + s.0)) {
                    self.reached.push(*g);
                }
                self.last_path = path;
                [0.0, 1.0]
            }
            _ => {
                self.last_path.clear();
                [0.0, 1.0]
            }
        }
    }
}

/// The discrete primitive closest to a normalized velocity command.
pub fn to_discrete(v: f64, w: f64) -> i64 {
    if v < 0.25 {
        if w >= 0.0 {
            3
        } else {
            4
        }
    } else if w > 0.3 {
        1
    } else if w < -0.3 {
        2
    } else {
        0
    }
}
