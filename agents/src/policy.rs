//! Baseline policies.

use std::collections::HashMap;

use env_core::config::ActionMode;
use env_core::sim::{Action, PLAN_BLOCKS};
use env_core::Sim;

use crate::assignment::{assign, nearest, random_choice, Target, Utility};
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
        to_action(sim.config().action.mode, self.velocity(sim, robot))
    }

    /// Normalized `(v, ω)` for `robot`.
    pub fn velocity(&mut self, sim: &Sim, robot: usize) -> [f64; 2] {
        if sim.info().step == 0 {
            // The first decision of an episode.
            self.reached.clear();
        }
        let pose = sim.poses()[robot];
        let (grid, reach) = planning(sim);
        let (bx, by) = grid.dims();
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
                let command = follow(pose, &path);
                self.last_path = path;
                command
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

/// The planning grid of `sim`'s belief for its robots, and how many blocks around a goal still
/// count as reaching it (goals hug walls that inflation blocks).
fn planning(sim: &Sim) -> (PlanningGrid, usize) {
    let spec = *sim.belief().spec();
    let radius = sim.config().robot.radius;
    let grid = PlanningGrid::new(sim.belief().blocks(PLAN_BLOCKS), &spec, radius, MARGIN);
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let reach = ((radius + MARGIN) / grid.side()).ceil() as usize + 1;
    (grid, reach)
}

/// Pure pursuit along `path` (start first): steer at the first point `LOOKAHEAD` away.
fn follow(pose: [f64; 3], path: &[[f64; 2]]) -> [f64; 2] {
    let target = path
        .iter()
        .find(|p| (p[0] - pose[0]).hypot(p[1] - pose[1]) >= LOOKAHEAD)
        .copied()
        .unwrap_or(path[path.len() - 1]);
    steer(pose, target)
}

/// A normalized `(v, ω)` as an action of `mode`.
fn to_action(mode: ActionMode, [v, w]: [f64; 2]) -> Action {
    match mode {
        ActionMode::Velocity => Action::Velocity([v, w]),
        ActionMode::Discrete => Action::Discrete(to_discrete(v, w)),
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

/// How [`FrontierTeam`] picks each robot's frontier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Choice {
    /// Visser & Slamet's Algorithm 1 with this utility (`A/dⁿ` or `A·e^(−λd)`).
    Utility(Utility),
    /// Each robot its nearest frontier by planned path (Yamauchi); frontiers may be shared.
    Nearest,
    /// A uniformly drawn reachable frontier per robot, from a seeded stream.
    Random(u64),
}

/// A team policy: every step, assign frontier clusters to robots (re-assignment on every step)
/// and drive each robot along its planned path to its cluster's goal.
#[derive(Debug, Clone)]
pub struct FrontierTeam {
    choice: Choice,
    rng: u64,
    /// Re-assign only robots that reached their goal or lost their frontier (the classic
    /// comparison); the default re-assigns every robot on every step.
    pub on_arrival: bool,
    /// Goal each robot is heading for (kept between steps with `on_arrival`).
    goals: Vec<Option<[f64; 2]>>,
    /// The cluster (index into `Sim::clusters`) each robot was assigned at the last decision.
    pub last_assignment: Vec<Option<usize>>,
    /// Each robot's planned path at the last decision (block centres), for display.
    pub last_paths: Vec<Vec<[f64; 2]>>,
}

impl FrontierTeam {
    /// A team policy with this way of choosing.
    pub fn new(choice: Choice) -> Self {
        let rng = match choice {
            Choice::Random(seed) => seed | 1,
            _ => 1,
        };
        Self {
            choice,
            rng,
            on_arrival: false,
            goals: Vec::new(),
            last_assignment: Vec::new(),
            last_paths: Vec::new(),
        }
    }

    /// One action per robot, in the simulator's action mode.
    pub fn act(&mut self, sim: &Sim) -> Vec<Action> {
        let mode = sim.config().action.mode;
        self.velocities(sim).into_iter().map(|vw| to_action(mode, vw)).collect()
    }

    /// Normalized `(v, ω)` per robot.
    pub fn velocities(&mut self, sim: &Sim) -> Vec<[f64; 2]> {
        let (grid, reach) = planning(sim);
        let (bx, by) = grid.dims();
        let clusters = sim.clusters().as_slice();
        // The block each cluster's goal is reached at: the traversable block nearest the goal
        // within a robot radius of it (goals hug walls that inflation blocks).
        let goal_blocks: Vec<Option<usize>> = clusters
            .iter()
            .map(|c| {
                let (gx, gy) = grid.block_of(c.goal)?;
                let mut best: Option<(f64, usize)> = None;
                for y in gy.saturating_sub(reach)..=(gy + reach).min(by - 1) {
                    for x in gx.saturating_sub(reach)..=(gx + reach).min(bx - 1) {
                        if grid.is_traversable((x, y)) {
                            let p = grid.center((x, y));
                            let d = (p[0] - c.goal[0]).hypot(p[1] - c.goal[1]);
                            if best.is_none_or(|(bd, _)| d < bd) {
                                best = Some((d, y * bx + x));
                            }
                        }
                    }
                }
                best.map(|(_, b)| b)
            })
            .collect();
        let poses = sim.poses();
        let costs: Vec<Option<crate::navigation::CostMap<'_>>> =
            poses.iter().map(|p| grid.block_of([p[0], p[1]]).map(|s| grid.costs_from(s))).collect();
        let robots: Vec<[f64; 2]> = poses.iter().map(|p| [p[0], p[1]]).collect();
        let targets: Vec<Target> = clusters.iter().map(Target::from_cluster).collect();
        let path_cost = |i: usize, j: usize| -> Option<f64> {
            let b = goal_blocks[j]?;
            costs[i].as_ref()?.cost_to(b)
        };
        // With `on_arrival`, a robot keeps the cluster whose goal is (within a metre) the one it
        // was heading for, until it stands at it; only the others are assigned, among the
        // clusters nobody keeps.
        if sim.info().step == 0 || self.goals.len() != robots.len() {
            self.goals = vec![None; robots.len()];
        }
        let kept: Vec<Option<usize>> = (0..robots.len())
            .map(|i| {
                if !self.on_arrival {
                    return None;
                }
                let g = self.goals[i]?;
                let j = clusters
                    .iter()
                    .enumerate()
                    .map(|(j, c)| (j, (c.goal[0] - g[0]).hypot(c.goal[1] - g[1])))
                    .filter(|&(_, d)| d < 1.0)
                    .min_by(|a, b| a.1.total_cmp(&b.1))?
                    .0;
                let b = goal_blocks[j]?;
                let arrived = grid.block_of(robots[i]).is_some_and(|s| s.1 * bx + s.0 == b);
                (!arrived && path_cost(i, j).is_some()).then_some(j)
            })
            .collect();
        let free_robots: Vec<usize> = (0..robots.len()).filter(|&i| kept[i].is_none()).collect();
        let free_targets: Vec<usize> =
            (0..targets.len()).filter(|j| !kept.contains(&Some(*j))).collect();
        let sub_robots: Vec<[f64; 2]> = free_robots.iter().map(|&i| robots[i]).collect();
        let sub_targets: Vec<Target> = free_targets.iter().map(|&j| targets[j]).collect();
        let mut sub_cost = |i: usize, j: usize| path_cost(free_robots[i], free_targets[j]);
        let sub = match self.choice {
            Choice::Utility(u) => assign(&sub_robots, &sub_targets, u, &mut sub_cost),
            Choice::Nearest => nearest(&sub_robots, &sub_targets, &mut sub_cost),
            Choice::Random(_) => {
                random_choice(&mut self.rng, &sub_robots, &sub_targets, &mut sub_cost)
            }
        };
        let mut assignment = kept;
        for (k, &i) in free_robots.iter().enumerate() {
            assignment[i] = sub[k].map(|j| free_targets[j]);
        }
        for (i, a) in assignment.iter().enumerate() {
            self.goals[i] = a.map(|j| clusters[j].goal);
        }
        self.last_paths.clear();
        let mut out = Vec::with_capacity(poses.len());
        for (i, pose) in poses.iter().enumerate() {
            let path = assignment[i]
                .and_then(|j| goal_blocks[j])
                .and_then(|b| costs[i].as_ref()?.path_to(b))
                .unwrap_or_default();
            let command = if path.len() > 1 {
                follow(*pose, &path)
            } else if let Some(j) = assignment[i] {
                // At the goal block: face the frontier to look at it.
                steer(*pose, clusters[j].centroid)
            } else {
                [0.0, 1.0]
            };
            self.last_paths.push(path);
            out.push(command);
        }
        self.last_assignment = assignment;
        out
    }
}
