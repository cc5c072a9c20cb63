//! Baseline policies.

use std::collections::HashMap;

use env_core::config::{ActionMode, PREVIOUS_GOAL_TOLERANCE};
use env_core::frontier::FrontierCluster;
use env_core::sim::{Action, BeliefView, StepId};
use rand::SeedableRng;
use rand_pcg::Pcg64;

use crate::assignment::{assign_with_bonus, nearest, random_choice, Target, Utility};
use crate::blacklist::{Blacklist, STAND_DISTANCE};
use crate::navigation::{
    face, follow, view_distance, CostMap, Planner, PlanningGrid, RobotDisc, Search, Traffic,
};

/// Yamauchi's nearest frontier for one robot: drive along the shortest planned path to the
/// nearest frontier cluster goal, re-planned every step from the current belief map.
///
/// This is [`FrontierTeam`] with [`Choice::Nearest`] (the `nearest` agent of evaluation and
/// the benchmark), asked for one robot's action: the same planning, goal blocks, give-up rule
/// ([`crate::blacklist`]), traffic rule and facing of the frontier at its goal. The team's
/// decision is made once per step and kept, so one policy asked for every robot in turn
/// decides once; separate policies per robot each decide for the whole team and take their
/// robot's action (nearest frontiers may be shared, so the decisions agree).
#[derive(Debug, Clone)]
pub struct NearestFrontier {
    team: FrontierTeam,
    /// The step the kept decision was made at, and its actions.
    decided: Option<(StepId, Vec<Action>)>,
    /// The robot last asked about.
    robot: usize,
}

impl Default for NearestFrontier {
    fn default() -> Self {
        Self::new()
    }
}

impl NearestFrontier {
    /// A new policy.
    pub fn new() -> Self {
        Self { team: FrontierTeam::new(Choice::Nearest), decided: None, robot: 0 }
    }

    /// The action for `robot`, in the simulator's action mode. With no reachable frontier the
    /// robot turns in place, which scans around it and often reveals one.
    ///
    /// # Panics
    /// If `robot` is not a robot of the view.
    pub fn act(&mut self, view: &BeliefView<'_>, robot: usize) -> Action {
        let id = view.id();
        if self.decided.as_ref().is_some_and(|(at, _)| *at != id) {
            self.decided = None;
        }
        self.robot = robot;
        let (_, actions) = self.decided.get_or_insert_with(|| (id, self.team.act(view)));
        actions[robot]
    }

    /// Path of the last decision for the robot last asked about (block centres), for display;
    /// empty in the `frontier` mode, where the simulator's navigator plans.
    pub fn last_path(&self) -> &[[f64; 2]] {
        self.team.last_paths.get(self.robot).map_or(&[], Vec::as_slice)
    }

    /// Goals given up in this episode (no progress towards them, or the frontier not going
    /// away at them, for a bounded number of steps).
    pub fn given_up(&self) -> usize {
        self.team.given_up()
    }
}

/// The block of the fine grid each cluster's goal is reached at: the traversable block nearest
/// the goal within reach, or the nearest one that sees it ([`PlanningGrid::view_block`]); none
/// for a goal given up.
fn fine_goal_blocks(
    fine: &PlanningGrid,
    view: &BeliefView<'_>,
    map: usize,
    clusters: &[FrontierCluster],
    blacklist: &Blacklist,
) -> Vec<Option<usize>> {
    let (radius, sight) = (view.robot_radius(), view_distance(view));
    let belief = view.belief_of(map);
    clusters
        .iter()
        .map(|c| {
            (!blacklist.contains(c.goal)).then(|| fine.view_block(belief, c.goal, radius, sight))?
        })
        .collect()
}

/// The block of the coarse grid `grid` each cluster's goal is reached at: the traversable block
/// nearest the goal within reach, else the one nearest the fine grid's block of the goal
/// (`fine_goals`, which sees it); none for a goal given up.
fn coarse_goal_blocks(
    grid: &PlanningGrid,
    fine: &PlanningGrid,
    fine_goals: &[Option<usize>],
    view: &BeliefView<'_>,
    clusters: &[FrontierCluster],
    blacklist: &Blacklist,
) -> Vec<Option<usize>> {
    let reach = grid.reach_for(view.robot_radius());
    clusters
        .iter()
        .zip(fine_goals)
        .map(|(c, &f)| {
            if blacklist.contains(c.goal) {
                return None;
            }
            grid.reachable_block_near(c.goal, reach)
                .or_else(|| grid.reachable_block_near(fine.center_of(f?), reach))
        })
        .collect()
}

/// The action that carries out a decision in the view's action mode: the velocity command
/// itself, its nearest discrete primitive, the row of `robot`'s frontier table showing the
/// chosen cluster (or the row whose goal is nearest to it when it is not among the K shown),
/// or a waypoint on the planned path.
fn to_action(
    view: &BeliefView<'_>,
    robot: usize,
    [v, w]: [f64; 2],
    cluster: Option<usize>,
    path: &[[f64; 2]],
) -> Action {
    match view.action_mode() {
        ActionMode::Velocity => Action::Velocity([v, w]),
        ActionMode::Discrete => Action::Discrete(to_discrete(v, w)),
        ActionMode::Frontier => {
            let rows = view.frontier_rows(robot);
            let clusters = view.clusters_of(robot).as_slice();
            let row = cluster.and_then(|j| {
                rows.iter().position(|&r| r == j).or_else(|| {
                    let g = clusters[j].goal;
                    let d = |r: &usize| {
                        let h = clusters[*r].goal;
                        (h[0] - g[0]).hypot(h[1] - g[1])
                    };
                    (0..rows.len()).min_by(|&a, &b| d(&rows[a]).total_cmp(&d(&rows[b])))
                })
            });
            // No cluster: row 0 (an empty row turns in place when there is none).
            Action::Frontier(i64::try_from(row.unwrap_or(0)).unwrap_or(0))
        }
        ActionMode::Waypoint => {
            let pose = view.poses()[robot];
            let range = view.lidar_range();
            // A point a little ahead on the path, within the waypoint box (± the range).
            let target = path
                .iter()
                .find(|p| (p[0] - pose[0]).hypot(p[1] - pose[1]) >= WAYPOINT_AHEAD)
                .or(path.last())
                .copied();
            match target {
                Some(p) => {
                    let (sin, cos) = pose[2].sin_cos();
                    let (dx, dy) = (p[0] - pose[0], p[1] - pose[1]);
                    Action::Waypoint([
                        ((cos * dx + sin * dy) / range).clamp(-1.0, 1.0),
                        ((-sin * dx + cos * dy) / range).clamp(-1.0, 1.0),
                    ])
                }
                // Nothing planned: a point just to the left makes the navigator turn.
                None => Action::Waypoint([0.0, 0.0]),
            }
        }
    }
}

/// How far along the path the waypoint of the `waypoint` mode is placed, metres.
const WAYPOINT_AHEAD: f64 = 1.0;

/// Path costs between robots and goal blocks for one decision, planned on demand: A* for the
/// few pairs an assignment asks about, one full Dijkstra for a robot once it asks about
/// more than `astar_queries` goals (nearest and random choice ask about all of them, so
/// they start with Dijkstra).
struct PathOracle<'g> {
    grid: &'g PlanningGrid,
    search: &'g mut Search,
    /// Scratch for the full Dijkstra searches, taken and given back (see `Drop`).
    spare: &'g mut Vec<Search>,
    astar_queries: usize,
    starts: Vec<Option<usize>>,
    /// Per robot, the other robots its routes keep clear of ([`Traffic::discs`]).
    discs: Vec<Vec<RobotDisc>>,
    queries: Vec<usize>,
    costs: HashMap<(usize, usize), Option<f64>>,
    full: Vec<Option<CostMap<'g>>>,
    /// Blocks reachable from a robot's start, learned from a search of that robot that failed:
    /// it exhausted the start's component (around that robot's discs), so later queries of
    /// the robot into or out of it need no search to fail.
    components: Vec<(usize, Vec<bool>)>,
}

impl Drop for PathOracle<'_> {
    fn drop(&mut self) {
        self.spare.extend(self.full.drain(..).flatten().map(CostMap::into_scratch));
    }
}

/// A* queries per robot before the oracle switches to one Dijkstra for that robot, for
/// Algorithm 1 (which asks about one pair per robot, typically).
const ASTAR_QUERIES: usize = 4;

impl<'g> PathOracle<'g> {
    fn new(
        grid: &'g PlanningGrid,
        search: &'g mut Search,
        spare: &'g mut Vec<Search>,
        view: &BeliefView<'_>,
        astar_queries: usize,
    ) -> Self {
        let (bx, _) = grid.dims();
        let starts: Vec<Option<usize>> = view
            .poses()
            .iter()
            .map(|p| grid.block_of([p[0], p[1]]).map(|(x, y)| y * bx + x))
            .collect();
        let n = starts.len();
        Self {
            grid,
            search,
            spare,
            astar_queries,
            starts,
            discs: (0..n).map(|i| Traffic::discs(view, i)).collect(),
            queries: vec![0; n],
            costs: HashMap::new(),
            full: (0..n).map(|_| None).collect(),
            components: Vec::new(),
        }
    }

    /// Whether `robot` reaches block `b`, as far as the searches so far tell: true unless a
    /// full Dijkstra of the robot missed it or a failed search bounded the robot's component
    /// without it.
    fn reaches(&self, robot: usize, b: usize) -> bool {
        if let Some(costs) = &self.full[robot] {
            return costs.cost_to(b).is_some();
        }
        let Some(start) = self.starts[robot] else { return false };
        !self.components.iter().any(|(r, c)| *r == robot && c[start] && !c[b])
    }

    fn cost(&mut self, robot: usize, goal: usize) -> Option<f64> {
        let start = self.starts[robot]?;
        if let Some(&c) = self.costs.get(&(robot, goal)) {
            return c;
        }
        if self.full[robot].is_none() && self.queries[robot] >= self.astar_queries {
            let (bx, _) = self.grid.dims();
            let mut scratch = self.spare.pop().unwrap_or_default();
            scratch.keep_clear_of(&self.discs[robot]);
            self.full[robot] = Some(self.grid.costs_from((start % bx, start / bx), scratch));
        }
        if let Some(costs) = &self.full[robot] {
            return costs.cost_to(goal);
        }
        if self.components.iter().any(|(r, c)| *r == robot && c[start] && !c[goal]) {
            return None;
        }
        self.queries[robot] += 1;
        self.search.keep_clear_of(&self.discs[robot]);
        let route = self.grid.astar(self.search, start, goal, None, false);
        if route.is_none() {
            let n = self.grid.dims().0 * self.grid.dims().1;
            self.components.push((robot, (0..n).map(|b| self.search.reached(b)).collect()));
        }
        let cost = route.map(|r| r.cost);
        self.costs.insert((robot, goal), cost);
        cost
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
///
/// With a team map the assignment is one run over the team's clusters. When each robot keeps
/// its own map (`map.sharing`), every robot runs the assignment on its own map's clusters and
/// planning grids, with every robot's position known, and takes its own row of the result
/// (Visser & Slamet's "until robot `r_c` is assigned"); it plans and drives on its own map.
///
/// Robots keep to the [`Traffic`] rule: route costs and paths keep clear of teammates by
/// priority (so a robot is not assigned a frontier only reachable through a robot of higher
/// priority), a robot in the way of a higher-priority one gives way, and none drives into a
/// robot just ahead. Goals without progress for
/// [`PROGRESS_TIMEOUT`](crate::blacklist::PROGRESS_TIMEOUT) steps are given up for the
/// episode ([`crate::blacklist`]; not with the random choice, which changes goals by design).
#[derive(Debug, Clone)]
pub struct FrontierTeam {
    choice: Choice,
    /// The random choice's stream (seeded from `Choice::Random`).
    rng: Pcg64,
    /// Re-assign only robots that reached their goal or lost their frontier (the classic
    /// comparison); the default re-assigns every robot on every step.
    pub on_arrival: bool,
    /// Re-assigning every step, a robot keeps its cluster unless another one's utility is
    /// more than this fraction higher (0: Algorithm 1 as published, every step from scratch).
    pub hysteresis: f64,
    /// With the utility choice, robots left without a frontier (more robots than frontiers)
    /// are assigned again among all of them, so that no robot idles while work is left (the
    /// default); `false` leaves them idle, as Algorithm 1 is published.
    pub share_frontiers: bool,
    /// Goal each robot is heading for (kept between steps with `on_arrival`).
    goals: Vec<Option<[f64; 2]>>,
    /// The cluster (index into `BeliefView::clusters_of` the robot) each robot was assigned at the
    /// last decision.
    pub last_assignment: Vec<Option<usize>>,
    /// Each robot's planned path at the last decision (block centres), for display.
    pub last_paths: Vec<Vec<[f64; 2]>>,
    /// Where each robot stood at its last decision, and when (a robot that stands while it
    /// heads for a goal gives the goal up sooner, see [`crate::blacklist`]).
    last_positions: Vec<([f64; 2], StepId)>,
    planner: Planner,
    search: Search,
    /// Scratch of the full Dijkstra searches of a decision, kept for the next one.
    spare: Vec<Search>,
    /// The same two for the fine grid's route costs (clusters the coarse grid does not reach).
    fine_search: Search,
    fine_spare: Vec<Search>,
    /// Where each robot drives for its cluster at the last decision: the cluster's goal, or
    /// the block that sees it when the robot reaches none near the goal.
    approach: Vec<Option<[f64; 2]>>,
    /// The traffic rule's state (this step's paths, who is waiting).
    pub traffic: Traffic,
    blacklist: Blacklist,
    /// Gains replacing the clusters' A(f) at the next decisions, one per cluster of the team map
    /// in its order (a learned gain, or a privileged teacher's); None: the clusters' own.
    pub gains: Option<Vec<f64>>,
    /// Record, at each decision, every robot's route cost to every cluster of its map in
    /// [`FrontierTeam::last_costs`] (off by default: the choices need fewer of them).
    pub record_costs: bool,
    /// With `record_costs`: per robot, the route cost (m, the utility's d) from it to each
    /// cluster of its map at the last decision, in `BeliefView::clusters_of` order; None
    /// where it reaches none.
    pub last_costs: Vec<Vec<Option<f64>>>,
}

impl FrontierTeam {
    /// A team policy with this way of choosing.
    pub fn new(choice: Choice) -> Self {
        let rng = match choice {
            Choice::Random(seed) => seed,
            _ => 0,
        };
        Self {
            choice,
            rng: Pcg64::seed_from_u64(rng),
            on_arrival: false,
            hysteresis: 0.0,
            share_frontiers: true,
            goals: Vec::new(),
            last_assignment: Vec::new(),
            last_paths: Vec::new(),
            last_positions: Vec::new(),
            planner: Planner::default(),
            search: Search::default(),
            spare: Vec::new(),
            fine_search: Search::default(),
            fine_spare: Vec::new(),
            approach: Vec::new(),
            traffic: Traffic::default(),
            blacklist: Blacklist::default(),
            gains: None,
            record_costs: false,
            last_costs: Vec::new(),
        }
    }

    /// Goals given up in this episode (no progress for a bounded effort).
    pub fn given_up(&self) -> usize {
        self.blacklist.given_up()
    }

    /// The goals given up in this episode, metres, in the order they were given up.
    pub fn given_up_goals(&self) -> &[[f64; 2]] {
        self.blacklist.goals()
    }

    /// One action per robot, in the simulator's action mode. In the `frontier` mode the
    /// action is the chosen cluster's row and the simulator's navigator plans the path, so the
    /// decision is the assignment alone.
    pub fn act(&mut self, view: &BeliefView<'_>) -> Vec<Action> {
        if view.action_mode() == ActionMode::Frontier {
            let assignment = self.decide(view);
            self.last_paths = vec![Vec::new(); assignment.len()];
            return (0..assignment.len())
                .map(|i| to_action(view, i, [0.0, 0.0], assignment[i], &[]))
                .collect();
        }
        let commands = self.velocities(view);
        commands
            .into_iter()
            .enumerate()
            .map(|(i, vw)| to_action(view, i, vw, self.last_assignment[i], &self.last_paths[i]))
            .collect()
    }

    /// Normalized `(v, ω)` per robot.
    ///
    /// Path costs for the assignment come from the planner's coarse grid of robot-sized blocks
    /// (Keidar & Kaminka's speed-up); a robot that reaches no cluster there (only through a
    /// passage narrower than two robot diameters) gets its nearest cluster by the fine grid.
    /// Each robot then follows the planner's path for one step, in robot order, or gives way
    /// ([`Traffic`]).
    pub fn velocities(&mut self, view: &BeliefView<'_>) -> Vec<[f64; 2]> {
        let assignment = self.decide(view);
        self.last_paths.clear();
        self.traffic.begin(view);
        let mut out = Vec::with_capacity(assignment.len());
        for (i, pose) in view.poses().iter().enumerate() {
            let clusters = view.clusters_of(i).as_slice();
            let discs = Traffic::discs(view, i);
            let from = [pose[0], pose[1]];
            let mut path = assignment[i]
                .map(|j| {
                    let goal = self.approach.get(i).copied().flatten().unwrap_or(clusters[j].goal);
                    self.planner.path_among(view, i, from, goal, None, &discs)
                })
                .unwrap_or_default();
            let grid = self.planner.fine.get(view, i);
            if path.len() <= 1 {
                // Wedged where no move leads out: first back out to a traversable block.
                if let Some(escape) = grid.escape_path(from, view.robot_radius()) {
                    path = escape;
                }
            }
            if let Some(way) = self.traffic.give_way(view, i, grid, &path) {
                self.blacklist.hold(i);
                let command = Traffic::giving_way(*pose, &way, &path);
                self.traffic.record(i, &way);
                self.last_paths.push(way);
                out.push(Traffic::guard(view, i, command));
                continue;
            }
            self.traffic.record(i, &path);
            let command = if path.len() > 1 {
                follow(*pose, &path)
            } else if let Some(j) = assignment[i] {
                // At the goal: face the frontier to look at it.
                face(*pose, clusters[j].centroid)
            } else {
                [0.0, 1.0]
            };
            self.last_paths.push(path);
            out.push(Traffic::guard(view, i, command));
        }
        out
    }

    /// The decision of this step: the cluster (index into `BeliefView::clusters_of` the robot) of
    /// each robot, also kept in [`FrontierTeam::last_assignment`].
    pub fn decide(&mut self, view: &BeliefView<'_>) -> Vec<Option<usize>> {
        let robots = view.poses().len();
        if view.step() == 0 || self.goals.len() != robots {
            self.goals = vec![None; robots];
        }
        self.blacklist.sync(view);
        let assignment = if view.map_count() == 1 {
            self.planner.sync(view, 0);
            self.assign(view, 0, None)
        } else {
            (0..robots)
                .map(|r| {
                    self.planner.sync(view, r);
                    self.assign(view, r, Some(r))[r]
                })
                .collect()
        };
        self.last_assignment.clone_from(&assignment);
        assignment
    }

    /// Algorithm 1 on the map of robot `map` (its clusters and grids); `only`: keep the goal of
    /// this robot alone (its own map's run), else of every robot (the team map's run).
    fn assign(
        &mut self,
        view: &BeliefView<'_>,
        map: usize,
        only: Option<usize>,
    ) -> Vec<Option<usize>> {
        let fine = self.planner.fine.get(view, map);
        let grid = self.planner.coarse.get(view, map);
        let (bx, _) = grid.dims();
        let clusters = view.clusters_of(map).as_slice();
        // The block each cluster's goal is reached at: the traversable block nearest the goal
        // within a robot radius of it (goals hug walls that inflation blocks), else one that
        // sees it. Given-up goals have none; once every goal is given up, a new round starts.
        self.blacklist.start_over_if_all_given_up(clusters.iter().map(|c| c.goal));
        let fine_goals = fine_goal_blocks(fine, view, map, clusters, &self.blacklist);
        let goal_blocks =
            coarse_goal_blocks(grid, fine, &fine_goals, view, clusters, &self.blacklist);
        let poses = view.poses();
        let astar_queries = match self.choice {
            Choice::Utility(_) => ASTAR_QUERIES,
            Choice::Nearest | Choice::Random(_) => 0,
        };
        let mut oracle =
            PathOracle::new(grid, &mut self.search, &mut self.spare, view, astar_queries);
        // Where the coarse grid reaches no goal (through an aisle or a door narrower than two
        // robot diameters), the fine grid's route: A* for the few such pairs of a decision.
        let mut fine_oracle =
            PathOracle::new(fine, &mut self.fine_search, &mut self.fine_spare, view, ASTAR_QUERIES);
        let belief = view.belief_of(map);
        let sight = view_distance(view);
        let robots: Vec<[f64; 2]> = poses.iter().map(|p| [p[0], p[1]]).collect();
        let mut targets: Vec<Target> = clusters.iter().map(Target::from_cluster).collect();
        if let Some(gains) = self.gains.as_ref().filter(|g| g.len() == targets.len()) {
            for (t, &g) in targets.iter_mut().zip(gains) {
                t.gain = g;
            }
        }
        let blacklist = &self.blacklist;
        // The route of robot i to cluster j: its cost and where it ends. The coarse grid's to
        // the goal's block, else the fine grid's; when neither reaches it, the fine grid's to
        // the nearest block the robot does reach that sees the goal.
        let mut route = |i: usize, j: usize| -> Option<(f64, [f64; 2])> {
            let goal = clusters[j].goal;
            if let Some(c) = goal_blocks[j].and_then(|b| oracle.cost(i, b)) {
                return Some((c, goal));
            }
            if let Some(c) = fine_goals[j].and_then(|b| fine_oracle.cost(i, b)) {
                return Some((c, goal));
            }
            if blacklist.contains(goal) {
                return None;
            }
            let reached = |b: usize| fine_oracle.reaches(i, b);
            let b = fine.sight_block(belief, goal, sight, &reached)?;
            Some((fine_oracle.cost(i, b)?, fine.center_of(b)))
        };
        let mut path_cost = |i: usize, j: usize| route(i, j).map(|(c, _)| c);
        // With `on_arrival`, a robot keeps the cluster whose goal is (within a metre, the rule
        // the observation's previous-goal column marks by) the one it was heading for, until
        // it stands at it; only the others are assigned, among the clusters nobody keeps.
        let previous = previous_clusters(&self.goals, clusters);
        let kept: Vec<Option<usize>> = (0..robots.len())
            .map(|i| {
                if !self.on_arrival {
                    return None;
                }
                let j = previous[i]?;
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
        let keep_bonus = (1.0 + self.hysteresis.max(0.0)).ln();
        let bonus = |i: usize, j: usize| {
            if previous[free_robots[i]] == Some(free_targets[j]) {
                keep_bonus
            } else {
                0.0
            }
        };
        let sub = choose(
            self.choice,
            self.share_frontiers,
            &mut self.rng,
            &sub_robots,
            &sub_targets,
            &bonus,
            &mut sub_cost,
        );
        let mut assignment = kept;
        for (k, &i) in free_robots.iter().enumerate() {
            assignment[i] = sub[k].map(|j| free_targets[j]);
        }
        // The planned distance and end of each assignment (known to the oracles: planned).
        let planned: Vec<Option<(f64, [f64; 2])>> =
            (0..robots.len()).map(|i| assignment[i].and_then(|j| route(i, j))).collect();
        // After the decision, so that recording changes none of it.
        let costs: Vec<(usize, Vec<Option<f64>>)> = if self.record_costs {
            (0..robots.len())
                .filter(|&i| only.is_none_or(|r| r == i))
                .map(|i| (i, (0..clusters.len()).map(|j| route(i, j).map(|(c, _)| c)).collect()))
                .collect()
        } else {
            Vec::new()
        };
        // The Dijkstra scratch back to the pools.
        drop(oracle);
        drop(fine_oracle);
        if self.record_costs {
            self.last_costs.resize(robots.len(), Vec::new());
            for (i, c) in costs {
                self.last_costs[i] = c;
            }
        }
        self.record(view, clusters, only, &planned, &mut assignment);
        assignment
    }

    /// Keeps each decided robot's goal and where its route ends (`approach`), and reports its
    /// progress to the blacklist, which may give the goal up now (no goal this step, a new
    /// choice at the next). `only`: as [`FrontierTeam::assign`].
    fn record(
        &mut self,
        view: &BeliefView<'_>,
        clusters: &[FrontierCluster],
        only: Option<usize>,
        planned: &[Option<(f64, [f64; 2])>],
        assignment: &mut [Option<usize>],
    ) {
        if self.approach.len() != assignment.len() {
            self.approach = vec![None; assignment.len()];
        }
        let track = !matches!(self.choice, Choice::Random(_));
        if self.last_positions.len() != assignment.len() {
            self.last_positions = vec![([f64::NAN; 2], StepId::default()); assignment.len()];
        }
        for (i, a) in assignment.iter_mut().enumerate() {
            if only.is_none_or(|r| r == i) {
                self.approach[i] = planned[i].map(|(_, p)| p);
                let (p, now) = (view.poses()[i], view.id());
                let standing = self.last_positions.get(i).is_some_and(|&(q, at)| {
                    at.episode == now.episode
                        && at.step + 1 == now.step
                        && (p[0] - q[0]).hypot(p[1] - q[1]) < STAND_DISTANCE
                });
                self.last_positions[i] = ([p[0], p[1]], now);
                if let (true, Some(j), Some((d, _))) = (track, *a, planned[i]) {
                    if self.blacklist.report(i, view.step(), clusters[j].goal, d, standing) {
                        *a = None;
                    }
                }
                self.goals[i] = a.map(|j| clusters[j].goal);
            }
        }
    }
}

/// The cluster each robot headed for at the last decision (`goals`), if it is still there: the
/// one whose goal lies nearest the old goal within [`PREVIOUS_GOAL_TOLERANCE`] (clusters move as
/// they shrink).
fn previous_clusters(
    goals: &[Option<[f64; 2]>],
    clusters: &[FrontierCluster],
) -> Vec<Option<usize>> {
    goals
        .iter()
        .map(|g| {
            let g = (*g)?;
            let near = clusters
                .iter()
                .enumerate()
                .map(|(j, c)| (j, (c.goal[0] - g[0]).hypot(c.goal[1] - g[1])))
                .filter(|&(_, d)| d < PREVIOUS_GOAL_TOLERANCE)
                .min_by(|a, b| a.1.total_cmp(&b.1))?;
            Some(near.0)
        })
        .collect()
}

/// The choice of `choice` among `targets` for `robots` (`bonus`: the hysteresis term of the
/// utility; `cost`: the planned path cost, None when unreachable).
fn choose(
    choice: Choice,
    share_frontiers: bool,
    rng: &mut Pcg64,
    robots: &[[f64; 2]],
    targets: &[Target],
    bonus: &dyn Fn(usize, usize) -> f64,
    cost: &mut dyn FnMut(usize, usize) -> Option<f64>,
) -> Vec<Option<usize>> {
    match choice {
        Choice::Utility(u) => {
            let mut sub = assign_with_bonus(robots, targets, u, bonus, cost);
            // Algorithm 1 leaves the robots beyond the number of frontiers idle; with
            // `share_frontiers` they are assigned again, among every frontier, round by
            // round, until each has one or none is reachable.
            while share_frontiers && sub.iter().any(Option::is_none) {
                let idle: Vec<usize> = (0..sub.len()).filter(|&k| sub[k].is_none()).collect();
                let idle_robots: Vec<[f64; 2]> = idle.iter().map(|&k| robots[k]).collect();
                let idle_bonus = |a: usize, j: usize| bonus(idle[a], j);
                let mut idle_cost = |a: usize, j: usize| cost(idle[a], j);
                let again =
                    assign_with_bonus(&idle_robots, targets, u, &idle_bonus, &mut idle_cost);
                if again.iter().all(Option::is_none) {
                    break;
                }
                for (a, &k) in idle.iter().enumerate() {
                    sub[k] = again[a];
                }
            }
            sub
        }
        Choice::Nearest => nearest(robots, targets, cost),
        Choice::Random(_) => random_choice(rng, robots, targets, cost),
    }
}
