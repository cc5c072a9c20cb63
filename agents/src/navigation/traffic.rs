//! The team's traffic rule: robots plan around each other and give way by priority.

use env_core::sim::{BeliefView, StepId};

use super::clearance::keep_off_walls;
use super::grid::PlanningGrid;
use super::pursuit::{face, follow, pursuit_target};
use super::search::{RobotDisc, Search};

/// Radius, in robot radii, of the disc around another robot that planned paths keep clear of
/// (its centre-to-centre distance: 2 radii touch, 3 leave a gap of one radius).
pub const KEEP_APART: f64 = 3.0;
/// Extra cost per block of a path through the disc of a robot of lower priority (which gives
/// way): about five blocks' worth of detour per block inside.
pub const ROBOT_PENALTY: u32 = 50;
/// A robot gives way to a robot of higher priority within this many robot radii.
pub const YIELD_DISTANCE: f64 = 8.0;
/// How far along the higher-priority robot's path, in robot radii, a robot must not stand.
pub const YIELD_HORIZON: f64 = 15.0;
/// Steps a robot that gave way keeps waiting once the path ahead of it is clear, while the
/// robot it gave way to is still within [`YIELD_DISTANCE`] and its own path leads back into
/// the other's (half a second: long enough not to step back into the lane it just left).
pub const YIELD_HOLD: u32 = 5;

/// The traffic rule of a team: robots plan around each other, and a robot gives way by
/// priority (the lower index has priority).
///
/// - *Planning*: robot `i` treats every robot `j < i` as an impassable disc of
///   [`KEEP_APART`] radii (it may only move out of one it stands in) and every robot `j > i`
///   as a cost ([`ROBOT_PENALTY`] per block inside its disc). Paths go around teammates
///   where there is room; where there is none (a corridor one robot wide), the
///   higher-priority robot plans through the other, and the assignment's route costs see the
///   same discs, so a lower-priority robot is sent to frontiers it can reach without passing
///   one of higher priority.
/// - *Giving way*: when a robot `j` of higher priority is within [`YIELD_DISTANCE`] radii and
///   the first [`YIELD_HORIZON`] radii of its path (planned earlier in the same step: robots
///   are planned in robot order) pass within [`KEEP_APART`] radii of robot `i`, robot `i`
///   drives to the nearest block clear of those paths (every point of it, so that standing
///   anywhere in it ends the conflict; Dijkstra over its discs), or, if none is reachable, to
///   the reachable block farthest from them. Once clear, for [`YIELD_HOLD`] steps it follows
///   its own path only where that path's first [`YIELD_HORIZON`] radii keep clear of those
///   paths (it leaves the other's way) or it turns in place, and otherwise waits, turned to
///   face where its own path leads ([`Traffic::giving_way`]). One robot always has the right
///   of way, so a head-on meeting in a corridor resolves: the lower-priority robot backs off
///   to a side branch, a wider place or the far end of the other's path, and the other
///   passes.
/// - *Guard*: a robot never drives forward into a robot standing less than [`KEEP_APART`]
///   radii ahead of it in its lane (two radii either side of its heading); it turns instead.
///
/// Chosen over pure re-planning (two robots each planning around the other still meet
/// head-on where there is no room) and over waiting alone (two waiting robots wait forever):
/// a total priority order always leaves one robot free to move. Deterministic: it reads
/// poses and this step's paths in robot order only.
#[derive(Debug, Clone, Default)]
pub struct Traffic {
    at: StepId,
    /// Each robot's path planned this step (block centres, start first), empty until planned.
    paths: Vec<Vec<[f64; 2]>>,
    /// Step until which each robot keeps waiting after giving way.
    hold_until: Vec<u32>,
    /// Robot-steps spent giving way since reset.
    pub yield_steps: u64,
    search: Search,
}

impl Traffic {
    /// Follow `view`: a new step forgets the paths of the last, a new episode everything.
    pub fn begin(&mut self, view: &BeliefView<'_>) {
        let now = view.id();
        let n = view.robots();
        if now.episode != self.at.episode || self.paths.len() != n {
            self.hold_until = vec![0; n];
            self.paths = vec![Vec::new(); n];
            self.yield_steps = 0;
        } else if now != self.at {
            self.paths.iter_mut().for_each(Vec::clear);
        }
        self.at = now;
    }

    /// The other robots as `robot`'s planner sees them (rule in the type's docs).
    pub fn discs(view: &BeliefView<'_>, robot: usize) -> Vec<RobotDisc> {
        let radius = KEEP_APART * view.robot_radius();
        view.poses()
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != robot)
            .map(|(j, p)| RobotDisc {
                center: [p[0], p[1]],
                radius,
                penalty: if j < robot { None } else { Some(ROBOT_PENALTY) },
            })
            .collect()
    }

    /// Record the path `robot` follows this step (for the robots after it).
    pub fn record(&mut self, robot: usize, path: &[[f64; 2]]) {
        if let Some(p) = self.paths.get_mut(robot) {
            p.clear();
            p.extend_from_slice(path);
        }
    }

    /// The first [`YIELD_HORIZON`] radii of `robot`'s path this step.
    fn ahead(&self, robot: usize, radius: f64) -> &[[f64; 2]] {
        first_stretch(&self.paths[robot], YIELD_HORIZON * radius)
    }

    /// The poses and paths ahead of the robots in `robots` (the lanes kept clear of).
    fn lanes(&self, view: &BeliefView<'_>, robots: &[usize]) -> Vec<[f64; 2]> {
        let r = view.robot_radius();
        let mut lanes = Vec::new();
        for &j in robots {
            let q = view.poses()[j];
            lanes.push([q[0], q[1]]);
            lanes.extend_from_slice(self.ahead(j, r));
        }
        lanes
    }

    /// The robots of higher priority than `robot` within [`YIELD_DISTANCE`] radii of it.
    fn near(&self, view: &BeliefView<'_>, robot: usize) -> Vec<usize> {
        let r = view.robot_radius();
        let p = view.poses()[robot];
        (0..robot.min(self.paths.len()))
            .filter(|&j| {
                let q = view.poses()[j];
                (q[0] - p[0]).hypot(q[1] - p[1]) < YIELD_DISTANCE * r
            })
            .collect()
    }

    /// The robots `robot` must give way to now: higher priority, near, and their path ahead
    /// passes it.
    fn conflicts(&self, view: &BeliefView<'_>, robot: usize) -> Vec<usize> {
        let r = view.robot_radius();
        let p = view.poses()[robot];
        let mut near = self.near(view, robot);
        near.retain(|&j| near_path(self.ahead(j, r), [p[0], p[1]]) < KEEP_APART * r);
        near
    }

    /// If `robot` has to give way this step, the path it follows instead (start first; one
    /// block or empty: stand still), planned on `grid` (its fine planning grid). `None`: it
    /// may follow `own`, the path it planned to its goal (start first).
    pub fn give_way(
        &mut self,
        view: &BeliefView<'_>,
        robot: usize,
        grid: &PlanningGrid,
        own: &[[f64; 2]],
    ) -> Option<Vec<[f64; 2]>> {
        self.begin(view);
        let conflicts = self.conflicts(view, robot);
        let r = view.robot_radius();
        let step = view.step();
        if conflicts.is_empty() {
            if step >= self.hold_until[robot] {
                return None;
            }
            let near = self.near(view, robot);
            // Its own way, if it turns in place or leads away from the lanes it gave way to
            // (the start is its block's centre, not where it stands).
            let lanes = self.lanes(view, &near);
            let away = own.len() <= 1
                || first_stretch(own, YIELD_HORIZON * r)[1..]
                    .iter()
                    .all(|&q| near_path(&lanes, q) >= KEEP_APART * r);
            if near.is_empty() || away {
                return None;
            }
            self.yield_steps += 1;
            return Some(Vec::new());
        }
        self.yield_steps += 1;
        self.hold_until[robot] = step + YIELD_HOLD;
        let pose = view.poses()[robot];
        let start = grid.block_of([pose[0], pose[1]])?;
        let lanes = self.lanes(view, &conflicts);
        self.search.keep_clear_of(&Self::discs(view, robot));
        // Clear: every point of the block, so the robot standing anywhere in it is clear (its
        // own block, where it is in conflict, never is). Ties to the block settled first; the
        // farthest block from the lanes as the fallback.
        let margin = KEEP_APART * r + grid.side() * std::f64::consts::FRAC_1_SQRT_2;
        let farthest = std::cell::Cell::new((f64::NEG_INFINITY, start.1 * grid.dims().0 + start.0));
        let clear = |b: usize| {
            let d = near_path(&lanes, grid.center_of(b));
            if d > farthest.get().0 {
                farthest.set((d, b));
            }
            d >= margin
        };
        let costs = grid.costs_until(start, clear, std::mem::take(&mut self.search));
        let target = costs.goal.unwrap_or(farthest.get().1);
        let path = costs.path_to(target).unwrap_or_default();
        self.search = costs.into_scratch();
        Some(path)
    }

    /// The command of a robot at `pose` giving way along `way` (what [`Traffic::give_way`]
    /// returned): follow it, or, where it stands (one block or none), turn in place to face
    /// where its own path `own` leads, so that it drives off at once when its way is clear.
    pub fn giving_way(pose: [f64; 3], way: &[[f64; 2]], own: &[[f64; 2]]) -> [f64; 2] {
        if way.len() > 1 {
            follow(pose, way)
        } else if let Some(target) = pursuit_target(pose, own).filter(|_| own.len() > 1) {
            face(pose, target)
        } else {
            [0.0, 0.0]
        }
    }

    /// `command` for `robot`, with the forward speed dropped when a robot stands in its lane
    /// less than [`KEEP_APART`] radii ahead.
    pub fn guard(view: &BeliefView<'_>, robot: usize, command: [f64; 2]) -> [f64; 2] {
        keep_off_walls(view, robot, Self::keep_off_robots(view, robot, command))
    }

    /// [`Traffic::guard`]'s rule for the robots alone.
    fn keep_off_robots(view: &BeliefView<'_>, robot: usize, command: [f64; 2]) -> [f64; 2] {
        if command[0] <= 0.0 {
            return command;
        }
        let r = view.robot_radius();
        let p = view.poses()[robot];
        let (sin, cos) = p[2].sin_cos();
        let blocked = view.poses().iter().enumerate().any(|(j, q)| {
            let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
            let along = cos * dx + sin * dy;
            let across = (cos * dy - sin * dx).abs();
            j != robot && along > 0.0 && along < KEEP_APART * r && across < 2.0 * r
        });
        if blocked {
            [0.0, command[1]]
        } else {
            command
        }
    }
}

/// The start of `path` up to the first point more than `length` metres along it.
fn first_stretch(path: &[[f64; 2]], length: f64) -> &[[f64; 2]] {
    let mut along = 0.0;
    for k in 1..path.len() {
        along += (path[k][0] - path[k - 1][0]).hypot(path[k][1] - path[k - 1][1]);
        if along > length {
            return &path[..=k];
        }
    }
    path
}

/// Distance from `p` to the nearest point of `path` (infinite for an empty path).
fn near_path(path: &[[f64; 2]], p: [f64; 2]) -> f64 {
    path.iter().map(|q| (q[0] - p[0]).hypot(q[1] - p[1])).fold(f64::INFINITY, f64::min)
}
