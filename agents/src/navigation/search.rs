//! Searches over a planning grid: A* (one goal, octile heuristic) and Dijkstra (all blocks,
//! or the nearest of many goals) in reusable [`Search`] scratch, so that no search does work
//! over the whole grid to start; and the [`Planner`] that runs them on a simulator's grids.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use env_core::map::BlockLevel;
use env_core::sim::BeliefView;

use super::grid::{flat, PlanningGrid, SyncedGrid, HARD_PENALTY};

impl PlanningGrid {
    /// Neighbours of block `u` reachable in one move and the move's cost (straight 10,
    /// diagonal 14, plus the entered block's penalty); no corner cutting between two
    /// impassable blocks, and no move from a traversable block into one within a robot
    /// radius of a wall ([`HARD_PENALTY`]): a path leaves the walls, it does not squeeze past.
    fn moves<'s>(
        &'s self,
        u: usize,
        robots: &'s [RobotDisc],
    ) -> impl Iterator<Item = (usize, u32)> + 's {
        let (ux, uy) = (u % self.bx, u / self.bx);
        let cu = self.center_of(u);
        env_core::geometry::NEIGHBORS8.into_iter().filter_map(move |(dx, dy)| {
            let vx = ux.checked_add_signed(dx).filter(|&v| v < self.bx)?;
            let vy = uy.checked_add_signed(dy).filter(|&v| v < self.by)?;
            let mut extra = self.penalty[vy * self.bx + vx]?;
            // Blocks within a robot radius of a wall are for leaving only: entered from
            // another such block (a robot that stands near a wall), never from open ground.
            if extra >= HARD_PENALTY && self.penalty[u].is_some_and(|p| p < HARD_PENALTY) {
                return None;
            }
            let diagonal = dx != 0 && dy != 0;
            if diagonal
                && self.penalty[uy * self.bx + vx].is_none()
                && self.penalty[vy * self.bx + ux].is_none()
            {
                return None;
            }
            let v = vy * self.bx + vx;
            if !robots.is_empty() {
                let cv = self.center_of(v);
                for r in robots {
                    let dv = (cv[0] - r.center[0]).hypot(cv[1] - r.center[1]);
                    if dv >= r.radius {
                        continue;
                    }
                    match r.penalty {
                        Some(p) => extra += p,
                        // Inside an impassable disc only moves away from its centre: a robot
                        // that stands too close can still back off.
                        None if dv <= (cu[0] - r.center[0]).hypot(cu[1] - r.center[1]) => {
                            return None
                        }
                        None => {}
                    }
                }
            }
            Some((v, extra + if diagonal { 14 } else { 10 }))
        })
    }

    /// Octile distance between two blocks in cost units (admissible: every move costs at least
    /// its length).
    fn octile(&self, a: usize, b: usize) -> u32 {
        let dx = (a % self.bx).abs_diff(b % self.bx);
        let dy = (a / self.bx).abs_diff(b / self.bx);
        let (lo, hi) = (dx.min(dy), dx.max(dy));
        u32::try_from(10 * hi + 4 * lo).unwrap_or(u32::MAX)
    }

    /// Costs from `start` to every block (one full Dijkstra): what a planner that compares
    /// many goals for one robot needs. The search runs in `scratch` (reused: no per-block
    /// work to start it), which the result owns until [`CostMap::into_scratch`].
    pub fn costs_from(&self, start: (usize, usize), scratch: Search) -> CostMap<'_> {
        self.dijkstra(start, None, scratch)
    }

    /// Dijkstra from `start` until the first block with `is_goal` is settled (its
    /// [`CostMap::goal`]); ties between equally near goals go to the one settled first.
    pub fn costs_until(
        &self,
        start: (usize, usize),
        is_goal: impl Fn(usize) -> bool,
        scratch: Search,
    ) -> CostMap<'_> {
        self.dijkstra(start, Some(&is_goal), scratch)
    }

    fn dijkstra(
        &self,
        start: (usize, usize),
        is_goal: Option<&dyn Fn(usize) -> bool>,
        mut search: Search,
    ) -> CostMap<'_> {
        let s = start.1 * self.bx + start.0;
        // Costs in integer units (straight 10, diagonal 14) keep the order exact. The heap's
        // middle key (A*'s heuristic) is unused: entries order by cost, then block.
        search.begin(self.bx * self.by);
        let robots = std::mem::take(&mut search.robots);
        search.set(s, 0, u32::MAX);
        search.heap.push(Reverse((0u32, 0, s)));
        let mut goal = None;
        while let Some(Reverse((d, _, u))) = search.heap.pop() {
            if d > search.dist(u) {
                continue;
            }
            if is_goal.is_some_and(|g| g(u)) {
                goal = Some(u);
                break;
            }
            for (v, step) in self.moves(u, &robots) {
                let nd = d + step;
                if nd < search.dist(v) {
                    #[allow(clippy::cast_possible_truncation)] // blocks < MAX_CELLS
                    search.set(v, nd, u as u32);
                    search.heap.push(Reverse((nd, 0, v)));
                }
            }
        }
        search.robots = robots;
        CostMap { grid: self, start: s, search, goal }
    }

    /// A* from `start` to `goal` (flat indices) with the octile heuristic.
    ///
    /// Returns the route to `goal` if it is reachable. Otherwise, with `best_effort`, the route
    /// to the settled block nearest to `goal` by the heuristic (ties to the cheaper one);
    /// without it, `None`. `window` (inclusive block bounds `[x0, y0, x1, y1]`) limits the
    /// search, so an unreachable goal costs at most the window.
    pub fn astar(
        &self,
        search: &mut Search,
        start: usize,
        goal: usize,
        window: Option<[usize; 4]>,
        best_effort: bool,
    ) -> Option<Route> {
        let inside = |b: usize| {
            window.is_none_or(|[x0, y0, x1, y1]| {
                let (x, y) = (b % self.bx, b / self.bx);
                (x0..=x1).contains(&x) && (y0..=y1).contains(&y)
            })
        };
        self.astar_within(search, start, goal, &inside, best_effort)
    }

    /// [`PlanningGrid::astar`] through the blocks for which `inside` holds (and the start).
    pub fn astar_within(
        &self,
        search: &mut Search,
        start: usize,
        goal: usize,
        inside: &dyn Fn(usize) -> bool,
        best_effort: bool,
    ) -> Option<Route> {
        search.begin(self.bx * self.by);
        let robots = std::mem::take(&mut search.robots);
        search.set(start, 0, u32::MAX);
        let h0 = self.octile(start, goal);
        search.heap.push(Reverse((h0, h0, start)));
        let mut best = (h0, 0, start);
        let mut found = false;
        // Among equal f, the entry nearer the goal first: far fewer expansions on open ground.
        while let Some(Reverse((f, h, u))) = search.heap.pop() {
            let g = search.dist(u);
            if f > g.saturating_add(h) {
                continue; // a stale entry
            }
            if u == goal {
                found = true;
                best = (0, g, u);
                break;
            }
            if (h, g) < (best.0, best.1) {
                best = (h, g, u);
            }
            for (v, step) in self.moves(u, &robots) {
                let nd = g + step;
                if nd < search.dist(v) && inside(v) {
                    #[allow(clippy::cast_possible_truncation)] // blocks < MAX_CELLS
                    search.set(v, nd, u as u32);
                    let hv = self.octile(v, goal);
                    search.heap.push(Reverse((nd.saturating_add(hv), hv, v)));
                }
            }
        }
        search.robots = robots;
        if !found && !best_effort {
            return None;
        }
        let end = best.2;
        let mut blocks = vec![end];
        let mut at = end;
        while at != start {
            at = search.prev(at) as usize;
            blocks.push(at);
        }
        blocks.reverse();
        Some(Route {
            points: blocks.iter().map(|&b| self.center_of(b)).collect(),
            cost: f64::from(search.dist(end)) / 10.0 * self.side,
            reached: found,
        })
    }
}

/// A planned route.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// Block centres from the start block to the end block, metres.
    pub points: Vec<[f64; 2]>,
    /// Planned cost in metres, penalties included.
    pub cost: f64,
    /// Whether the route ends at the goal (rather than as near to it as the search got).
    pub reached: bool,
}

/// Reusable scratch of [`PlanningGrid::astar`]: distances are valid only where stamped with
/// the current search, so starting a search costs nothing per block. It also carries the
/// other robots the searches keep clear of ([`Search::keep_clear_of`]).
#[derive(Debug, Clone, Default)]
pub struct Search {
    stamp: Vec<u32>,
    current: u32,
    dist: Vec<u32>,
    prev: Vec<u32>,
    heap: BinaryHeap<Reverse<(u32, u32, usize)>>,
    robots: Vec<RobotDisc>,
}

/// Another robot as the planner sees it: blocks whose centre lies within `radius` of `center`
/// cost `penalty` more to enter, or, with `None`, may be entered only moving away from the
/// centre (impassable, but a robot already inside can leave).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotDisc {
    /// The robot's position, metres.
    pub center: [f64; 2],
    /// Radius of the disc kept clear, metres.
    pub radius: f64,
    /// Extra cost per block entered inside the disc; `None`: impassable.
    pub penalty: Option<u32>,
}

impl Search {
    /// The robots later searches in this scratch keep clear of (replacing the last set).
    /// Each adds its own test per move, so a few robots cost a few comparisons per move.
    pub fn keep_clear_of(&mut self, robots: &[RobotDisc]) {
        self.robots.clear();
        self.robots.extend_from_slice(robots);
    }

    fn begin(&mut self, n: usize) {
        if self.stamp.len() != n || self.current == u32::MAX {
            self.stamp = vec![0; n];
            self.dist = vec![u32::MAX; n];
            self.prev = vec![u32::MAX; n];
            self.current = 0;
        }
        self.current += 1;
        self.heap.clear();
    }
    fn dist(&self, b: usize) -> u32 {
        if self.stamp[b] == self.current {
            self.dist[b]
        } else {
            u32::MAX
        }
    }
    /// Whether the last search reached block `b`. After an unbounded A* that did not find its
    /// goal, these are exactly the blocks reachable from its start.
    pub fn reached(&self, b: usize) -> bool {
        self.stamp.get(b).is_some_and(|&s| s == self.current)
    }
    fn prev(&self, b: usize) -> u32 {
        self.prev[b]
    }
    fn set(&mut self, b: usize, d: u32, p: u32) {
        self.stamp[b] = self.current;
        self.dist[b] = d;
        self.prev[b] = p;
    }
}

/// The result of a Dijkstra search from one block (it owns the search's scratch).
#[derive(Debug, Clone)]
pub struct CostMap<'a> {
    grid: &'a PlanningGrid,
    start: usize,
    search: Search,
    /// The goal block the search stopped at, if it had a goal.
    pub goal: Option<usize>,
}

impl CostMap<'_> {
    /// Planned cost to block `b` (flat index) in metres, penalties included; `None` if
    /// unreachable (or not settled by a search that stopped at a goal).
    pub fn cost_to(&self, b: usize) -> Option<f64> {
        if !self.search.reached(b) {
            return None;
        }
        let d = self.search.dist(b);
        (d != u32::MAX).then(|| f64::from(d) / 10.0 * self.grid.side)
    }

    /// The scratch back, for the next search.
    pub fn into_scratch(self) -> Search {
        self.search
    }

    /// Block centres from the start to `b`, start first.
    pub fn path_to(&self, b: usize) -> Option<Vec<[f64; 2]>> {
        self.cost_to(b)?;
        let mut at = b;
        let mut path = vec![self.grid.center_of(at)];
        while at != self.start {
            at = self.search.prev(at) as usize;
            path.push(self.grid.center_of(at));
        }
        path.reverse();
        Some(path)
    }
}

/// The planning grids of one simulator, kept in step with it: the fine grid ([`BlockLevel::Plan`],
/// clearance-aware) that paths are followed on, and the coarse grid of robot-sized blocks
/// ([`BlockLevel::Route`], Keidar & Kaminka's speed-up: about 16 × fewer blocks) that route costs
/// for comparing many goals come from.
#[derive(Debug, Clone)]
pub struct Planner {
    /// The fine grid (clearance-aware, for following).
    pub fine: SyncedGrid,
    /// The coarse grid (route costs).
    pub coarse: SyncedGrid,
    fine_search: Search,
}

impl Default for Planner {
    fn default() -> Self {
        Self {
            fine: SyncedGrid::over(BlockLevel::Plan),
            coarse: SyncedGrid::over(BlockLevel::Route),
            fine_search: Search::default(),
        }
    }
}

/// How far from a goal no robot reaches [`PlanningGrid::view_block`] looks for a block that
/// sees it: the lidar range, at most [`MAX_VIEW_DISTANCE`].
pub fn view_distance(view: &BeliefView<'_>) -> f64 {
    view.lidar_range().min(MAX_VIEW_DISTANCE)
}

/// Metres: a wedge or a slit's pocket is looked into from close by, and the search for a
/// view block stays bounded (`O(blocks within it)` per goal out of reach).
pub const MAX_VIEW_DISTANCE: f64 = 2.5;

impl Planner {
    /// Both grids of `robot`'s map brought up to date with `view`.
    pub fn sync(&mut self, view: &BeliefView<'_>, robot: usize) {
        self.fine.get(view, robot);
        self.coarse.get(view, robot);
    }

    /// The fine path (block centres, start first) from `from` to the traversable block nearest
    /// `goal` (goals hug walls that inflation blocks), to the nearest block that sees it when
    /// none is near or the robot reaches no near one ([`PlanningGrid::view_block`], within
    /// [`view_distance`]), or as near to it as the search gets.
    /// `window_pad` (metres) bounds the search to the box around the two points, so an
    /// unreachable goal costs at most that box (`None`: the whole map). Empty if `from` is
    /// off the map. Planned on the map `robot` decides on (`BeliefView::belief_of`).
    pub fn path(
        &mut self,
        view: &BeliefView<'_>,
        robot: usize,
        from: [f64; 2],
        goal: [f64; 2],
        window_pad: Option<f64>,
    ) -> Vec<[f64; 2]> {
        self.path_among(view, robot, from, goal, window_pad, &[])
    }

    /// [`Planner::path`] keeping clear of `robots` (see [`Traffic::discs`](super::Traffic::discs)).
    pub fn path_among(
        &mut self,
        view: &BeliefView<'_>,
        robot: usize,
        from: [f64; 2],
        goal: [f64; 2],
        window_pad: Option<f64>,
        robots: &[RobotDisc],
    ) -> Vec<[f64; 2]> {
        self.fine_search.keep_clear_of(robots);
        let radius = view.robot_radius();
        let fine = self.fine.get(view, robot);
        let Some((sx, sy)) = fine.block_of(from) else { return Vec::new() };
        let belief = view.belief_of(robot);
        let sight = view_distance(view);
        let g = fine
            .view_block(belief, goal, radius, sight)
            .unwrap_or_else(|| flat(fine, fine.clamped_block_of(goal)));
        let window = window_pad.map(|p| fine.window(from, goal, p));
        let start = sy * fine.dims().0 + sx;
        if let Some(route) = fine.astar(&mut self.fine_search, start, g, window, false) {
            return route.points;
        }
        // The failed search reached every block the robot can: the nearest of them that sees
        // the goal, else as near the goal as the search got.
        let search = &self.fine_search;
        let target = fine.sight_block(belief, goal, sight, &|b| search.reached(b)).unwrap_or(g);
        fine.astar(&mut self.fine_search, start, target, window, true)
            .map(|r| r.points)
            .unwrap_or_default()
    }
}
