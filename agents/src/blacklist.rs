//! Giving up goals that cannot be reached or observed, after a bounded effort.
//!
//! As ROS `explore_lite` does, a goal is given up (blacklisted) when the robot heading for it
//! made no progress for [`PROGRESS_TIMEOUT`] steps: progress is a decrease of the planned
//! distance to the goal by at least [`PROGRESS_STEP`]. A goal behind a passage the plan keeps
//! failing to get through is given up this way. Unlike `explore_lite`, switching goals
//! does not restart the clock: each robot keeps one clock per goal it chose within the last
//! [`SWITCH_WINDOW`] steps, so a robot turning back and forth between two goals gives up the
//! one it does not get nearer to.
//!
//! A robot that stands (moves less than [`STAND_DISTANCE`] a step) while it heads for a goal
//! gives the goal up sooner, after [`STAND_TIMEOUT`] such steps in a row: at the goal or at
//! the block it looks at the goal from, that is time enough to turn and look, and what it has
//! not seen by then it will not see from there; anywhere else it is not getting there. Route
//! costs that wobble as teammates move could pass for progress and keep it standing for good.
//!
//! When every goal left is given up, the policy starts over ([`Blacklist::start_over`]: a
//! second round of bounded efforts) rather than stand still for the rest of the episode;
//! [`Blacklist::given_up`] keeps counting across rounds.
//!
//! Goals are world points, not cluster indices (those change every step): a goal is
//! identified with a tracked or blacklisted one when it lies within [`GOAL_RADIUS`] of it,
//! and a tracked goal follows the cluster goal it is matched with as that moves. Everything
//! lives in vectors scanned in insertion order (deterministic), and is cleared at the first
//! decision of each episode.

use env_core::sim::BeliefView;

/// Steps without progress after which a goal is given up (15 s at the default 0.1 s step;
/// `explore_lite`'s `progress_timeout` defaults to 30 s).
pub const PROGRESS_TIMEOUT: u32 = 150;
/// Decrease of the planned distance to a goal that counts as progress, metres.
pub const PROGRESS_STEP: f64 = 0.1;
/// Goals closer than this to each other are the same goal, metres.
pub const GOAL_RADIUS: f64 = 0.5;
/// Steps in a row a robot stands while heading for a goal before it gives the goal up (3 s at
/// the default 0.1 s step: a half turn at the default 1.5 rad/s takes 2.1 s).
pub const STAND_TIMEOUT: u32 = 30;
/// Metres a step within which a robot stands (it turns in place, or waits).
pub const STAND_DISTANCE: f64 = 0.005;
/// A goal the robot did not head for during this many steps starts afresh when chosen again.
pub const SWITCH_WINDOW: u32 = 30;

/// One robot's effort towards one goal.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Effort {
    goal: [f64; 2],
    /// Smallest planned distance to the goal so far, metres.
    best: f64,
    /// Step of the last progress.
    progress_at: u32,
    /// Step the robot last headed for it.
    chosen_at: u32,
    /// Step since which it stands, if it does.
    standing_since: Option<u32>,
}

/// Given-up goals and the efforts that lead to giving up, for one team (module docs).
#[derive(Debug, Clone, Default)]
pub struct Blacklist {
    episode: u64,
    goals: Vec<[f64; 2]>,
    /// Goals given up in this episode, over all rounds.
    count: usize,
    /// Per robot, its efforts of the last [`SWITCH_WINDOW`] steps.
    efforts: Vec<Vec<Effort>>,
}

fn near(a: [f64; 2], b: [f64; 2]) -> bool {
    (a[0] - b[0]).hypot(a[1] - b[1]) < GOAL_RADIUS
}

impl Blacklist {
    /// Follow `view`'s episode: everything is forgotten at a new one (or at step 0).
    pub fn sync(&mut self, view: &BeliefView<'_>) {
        let id = view.id();
        if id.episode != self.episode || id.step == 0 || self.efforts.len() != view.robots() {
            self.episode = id.episode;
            self.goals.clear();
            self.count = 0;
            self.efforts = vec![Vec::new(); view.robots()];
        }
    }

    /// Whether `goal` is within [`GOAL_RADIUS`] of a given-up goal.
    pub fn contains(&self, goal: [f64; 2]) -> bool {
        self.goals.iter().any(|&g| near(g, goal))
    }

    /// Give `goal` up now (a goal reached whose frontier stayed, say).
    pub fn give_up(&mut self, goal: [f64; 2]) {
        if !self.contains(goal) {
            self.goals.push(goal);
            self.count += 1;
        }
        for e in &mut self.efforts {
            e.retain(|x| !near(x.goal, goal));
        }
    }

    /// `robot` heads for `goal` at `step`, `distance` metres away by its plan, standing since
    /// the last step (`standing`) or not; returns whether the goal was given up now (no
    /// progress for [`PROGRESS_TIMEOUT`] steps, or standing for [`STAND_TIMEOUT`] in a row).
    pub fn report(
        &mut self,
        robot: usize,
        step: u32,
        goal: [f64; 2],
        distance: f64,
        standing: bool,
    ) -> bool {
        let Some(efforts) = self.efforts.get_mut(robot) else { return false };
        efforts.retain(|e| step.saturating_sub(e.chosen_at) <= SWITCH_WINDOW);
        let since = standing.then_some(step);
        let Some(k) = efforts.iter().position(|e| near(e.goal, goal)) else {
            efforts.push(Effort {
                goal,
                best: distance,
                progress_at: step,
                chosen_at: step,
                standing_since: since,
            });
            return false;
        };
        let e = &mut efforts[k];
        e.goal = goal;
        e.chosen_at = step;
        if distance < e.best - PROGRESS_STEP {
            e.best = distance;
            e.progress_at = step;
        }
        e.standing_since = since.and(e.standing_since.or(since));
        let stood = e.standing_since.is_some_and(|t| step.saturating_sub(t) >= STAND_TIMEOUT);
        if stood || step.saturating_sub(e.progress_at) >= PROGRESS_TIMEOUT {
            self.give_up(goal);
            return true;
        }
        false
    }

    /// `robot` spent this step giving way to a teammate: its clocks stop for the step.
    pub fn hold(&mut self, robot: usize) {
        if let Some(efforts) = self.efforts.get_mut(robot) {
            for e in efforts {
                e.progress_at = e.progress_at.saturating_add(1);
                e.chosen_at = e.chosen_at.saturating_add(1);
                e.standing_since = e.standing_since.map(|t| t.saturating_add(1));
            }
        }
    }

    /// Goals given up in this episode (over all rounds).
    pub fn given_up(&self) -> usize {
        self.count
    }

    /// Forget the given-up goals (every goal left is one of them): a new round of efforts.
    pub fn start_over(&mut self) {
        self.goals.clear();
    }

    /// A new round ([`Self::start_over`]) when there are `goals` and every one is given up:
    /// the only work left is to try them again.
    pub fn start_over_if_all_given_up(&mut self, goals: impl IntoIterator<Item = [f64; 2]>) {
        let mut goals = goals.into_iter().peekable();
        if goals.peek().is_some() && goals.all(|g| self.contains(g)) {
            self.start_over();
        }
    }

    /// The goals given up in this round, metres, in the order they were given up.
    pub fn goals(&self) -> &[[f64; 2]] {
        &self.goals
    }
}
