//! Planning on grids of blocks kept in step with the belief map, and following the path.
//!
//! - [`PlanningGrid`]: per block of the belief's planning block counts, whether a robot may
//!   drive through and at what extra cost (near walls). Built once per episode, then updated
//!   from each step's changed cells: O(changed cells), plus the inflation window of a block
//!   whose wall status flipped.
//! - [`SyncedGrid`]: a planning grid that follows one simulator's episode, rebuilding only on
//!   a new episode or a skipped step.
//! - [`Search`]: reusable scratch for A* (one goal, octile heuristic) and Dijkstra (all
//!   blocks, or the nearest of many goals); reuse means no per-search work over the whole grid.
//! - [`GridNavigator`]: the navigator of the `frontier` and `waypoint` action modes (an
//!   [`env_core::sim::Navigator`]): plan, then pure pursuit along the path for one step.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use env_core::map::{BlockCounts, BlockLevel, CellCounts, ChangedCell};
use env_core::sim::{BeliefView, Goal, StepId};
use env_core::GridSpec;

/// Extra cost of a block within the robot radius of a wall (a straight step costs 10).
pub const HARD_PENALTY: u32 = 200;
/// Extra cost of a block within radius + margin of a wall.
pub const SOFT_PENALTY: u32 = 20;
/// Clearance kept from walls beyond the robot radius where possible, metres.
pub const MARGIN: f64 = 0.1;
/// How far ahead on the path the follower steers, metres.
pub const LOOKAHEAD: f64 = 0.35;

/// Costs of driving through the belief map's blocks.
///
/// A block is *passable* when it holds at least one free cell and no occupied or uncertain cell.
/// Passable blocks closer to a wall than the robot radius cost [`HARD_PENALTY`] extra, those
/// closer than radius + margin [`SOFT_PENALTY`] (off the grid counts as wall): paths keep
/// their distance where they can, and a robot that ended up near a wall can still plan its way
/// out. Unknown cells inside an otherwise free block are allowed: frontier goals sit right next
/// to unknown space.
#[derive(Debug, Clone)]
pub struct PlanningGrid {
    bx: usize,
    by: usize,
    side: f64,
    origin: [f64; 2],
    /// Cells per block side and cells per map row: a changed cell's block.
    block_cells: usize,
    map_width: usize,
    /// Inflation radii in blocks: robot radius, and radius + margin.
    hard_r: usize,
    soft_r: usize,
    /// Whether a block holds an occupied cell.
    wall: Vec<bool>,
    /// Wall blocks within `hard_r` / `soft_r` (Chebyshev) of each block.
    near_hard: Vec<u32>,
    near_soft: Vec<u32>,
    /// Extra cost per block entered, or `None` if impassable.
    penalty: Vec<Option<u32>>,
}

impl PlanningGrid {
    /// Build from `blocks` (counts over `spec`) for a robot of `radius` metres keeping `margin`
    /// metres more where it can. O(blocks + wall blocks × inflation window).
    pub fn new(blocks: &BlockCounts, spec: &GridSpec, radius: f64, margin: f64) -> Self {
        let (bx, by) = (blocks.blocks_x(), blocks.blocks_y());
        #[allow(clippy::cast_precision_loss)]
        let side = blocks.block_cells() as f64 * spec.resolution();
        // A free block's centre is half a block from its edges: inflate walls by the rest of the
        // clearance (for blocks of a robot diameter, nothing: Keidar's robot-sized cells).
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let blocks_for = |d: f64| ((d - side / 2.0).max(0.0) / side - 1e-9).ceil() as usize;
        let n = bx * by;
        let mut grid = Self {
            bx,
            by,
            side,
            origin: spec.origin(),
            block_cells: blocks.block_cells(),
            map_width: spec.width(),
            hard_r: blocks_for(radius),
            soft_r: blocks_for(radius + margin),
            wall: vec![false; n],
            near_hard: vec![0; n],
            near_soft: vec![0; n],
            penalty: vec![None; n],
        };
        let counts = blocks.as_slice();
        for (b, c) in counts.iter().enumerate() {
            if c.occupied > 0 {
                grid.wall[b] = true;
                grid.spread(b, true);
            }
        }
        for (b, c) in counts.iter().enumerate() {
            grid.penalty[b] = grid.penalty_of(c, b);
        }
        grid
    }

    /// Bring the grid up to date after the cells in `changed` changed (the belief's
    /// changed-cell list of one step), reading the new counts from `blocks`.
    pub fn update(&mut self, blocks: &BlockCounts, changed: &[ChangedCell]) {
        let counts = blocks.as_slice();
        for c in changed {
            let i = c.index as usize;
            let (ix, iy) = (i % self.map_width, i / self.map_width);
            let b = (iy / self.block_cells) * self.bx + ix / self.block_cells;
            let wall = counts[b].occupied > 0;
            if wall == self.wall[b] {
                self.penalty[b] = self.penalty_of(&counts[b], b);
            } else {
                // The wall's inflation window changes: re-derive every penalty in it.
                self.wall[b] = wall;
                self.spread(b, wall);
                let (x, y) = (b % self.bx, b / self.bx);
                let r = self.soft_r;
                for wy in y.saturating_sub(r)..=(y + r).min(self.by - 1) {
                    for wx in x.saturating_sub(r)..=(x + r).min(self.bx - 1) {
                        let w = wy * self.bx + wx;
                        self.penalty[w] = self.penalty_of(&counts[w], w);
                    }
                }
            }
        }
    }

    /// Add (or remove) wall block `b` to the neighbourhood counts around it.
    fn spread(&mut self, b: usize, add: bool) {
        let (x, y) = (b % self.bx, b / self.bx);
        let r = self.soft_r;
        for wy in y.saturating_sub(r)..=(y + r).min(self.by - 1) {
            for wx in x.saturating_sub(r)..=(x + r).min(self.bx - 1) {
                let w = wy * self.bx + wx;
                let hard = wx.abs_diff(x) <= self.hard_r && wy.abs_diff(y) <= self.hard_r;
                if add {
                    self.near_soft[w] += 1;
                    self.near_hard[w] += u32::from(hard);
                } else {
                    self.near_soft[w] -= 1;
                    self.near_hard[w] -= u32::from(hard);
                }
            }
        }
    }

    fn penalty_of(&self, c: &CellCounts, b: usize) -> Option<u32> {
        let passable = c.free > 0 && c.occupied == 0 && c.uncertain == 0;
        let (x, y) = (b % self.bx, b / self.bx);
        let border = |r: usize| x < r || x + r >= self.bx || y < r || y + r >= self.by;
        passable.then(|| {
            if self.near_hard[b] > 0 || border(self.hard_r) {
                HARD_PENALTY
            } else if self.near_soft[b] > 0 || border(self.soft_r) {
                SOFT_PENALTY
            } else {
                0
            }
        })
    }

    /// Block containing a world point (`None` off the grid).
    pub fn block_of(&self, p: [f64; 2]) -> Option<(usize, usize)> {
        let fx = ((p[0] - self.origin[0]) / self.side).floor();
        let fy = ((p[1] - self.origin[1]) / self.side).floor();
        #[allow(clippy::cast_precision_loss)]
        let inside = fx >= 0.0 && fy >= 0.0 && fx < self.bx as f64 && fy < self.by as f64;
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        inside.then_some((fx as usize, fy as usize))
    }

    /// The block nearest a world point, clamped onto the grid.
    pub fn clamped_block_of(&self, p: [f64; 2]) -> (usize, usize) {
        #[allow(clippy::cast_precision_loss)]
        let clamp =
            |v: f64, o: f64, n: usize| ((v - o) / self.side).floor().clamp(0.0, n as f64 - 1.0);
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // clamped ≥ 0
        (
            clamp(p[0], self.origin[0], self.bx) as usize,
            clamp(p[1], self.origin[1], self.by) as usize,
        )
    }

    /// Centre of a block in metres.
    pub fn center(&self, b: (usize, usize)) -> [f64; 2] {
        #[allow(clippy::cast_precision_loss)]
        [
            self.origin[0] + (b.0 as f64 + 0.5) * self.side,
            self.origin[1] + (b.1 as f64 + 0.5) * self.side,
        ]
    }

    /// Centre of the block with flat index `b`.
    pub fn center_of(&self, b: usize) -> [f64; 2] {
        self.center((b % self.bx, b / self.bx))
    }

    /// Whether a block can be driven through without coming closer to a wall than the
    /// robot radius.
    pub fn is_traversable(&self, b: (usize, usize)) -> bool {
        b.0 < self.bx
            && b.1 < self.by
            && self.penalty[b.1 * self.bx + b.0].is_some_and(|p| p < HARD_PENALTY)
    }

    /// The traversable block nearest to `p` within `reach` blocks of `p`'s block (flat index),
    /// ties to the first in row order: where a goal that hugs a wall is reached.
    pub fn reachable_block_near(&self, p: [f64; 2], reach: usize) -> Option<usize> {
        let (gx, gy) = self.block_of(p)?;
        let mut best: Option<(f64, usize)> = None;
        for y in gy.saturating_sub(reach)..=(gy + reach).min(self.by - 1) {
            for x in gx.saturating_sub(reach)..=(gx + reach).min(self.bx - 1) {
                if self.is_traversable((x, y)) {
                    let c = self.center((x, y));
                    let d = (c[0] - p[0]).hypot(c[1] - p[1]);
                    if best.is_none_or(|(bd, _)| d < bd) {
                        best = Some((d, y * self.bx + x));
                    }
                }
            }
        }
        best.map(|(_, b)| b)
    }

    /// The way out for a robot of `radius` metres at `p` standing off the traversable blocks
    /// (pushed into a gap no wider than itself, say, where no move leads out): the straight
    /// path `[p, centre]` to the nearest traversable block within twice its goal reach. `None`
    /// when its own block is traversable, or none is near.
    pub fn escape_path(&self, p: [f64; 2], radius: f64) -> Option<Vec<[f64; 2]>> {
        let b = self.block_of(p)?;
        if self.is_traversable(b) {
            return None;
        }
        let target = self.reachable_block_near(p, 2 * self.reach_for(radius))?;
        Some(vec![p, self.center_of(target)])
    }

    /// Blocks around a goal that still count as reaching it, for a robot of `radius` metres.
    pub fn reach_for(&self, radius: f64) -> usize {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let r = ((radius + MARGIN) / self.side).ceil() as usize + 1;
        r
    }

    /// Neighbours of block `u` reachable in one move and the move's cost (straight 10,
    /// diagonal 14, plus the entered block's penalty); no corner cutting between two
    /// impassable blocks.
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

    /// Block side in metres.
    pub fn side(&self) -> f64 {
        self.side
    }

    /// Blocks along x and y.
    pub fn dims(&self) -> (usize, usize) {
        (self.bx, self.by)
    }

    /// The penalty of every block (`None`: impassable), row-major: for tests and display.
    pub fn penalties(&self) -> &[Option<u32>] {
        &self.penalty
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

/// Planning grids that follow a simulator's episodes, one per belief map (one for a team map,
/// one per robot when each keeps its own, see `BeliefView::map_index`): each rebuilt at the first call
/// of an episode (or after a step it did not see), otherwise updated from its map's changed
/// cells of the step. Over the belief's [`BlockLevel::Plan`] by default, or another block level
/// ([`BlockLevel::Route`]).
#[derive(Debug, Clone)]
pub struct SyncedGrid {
    level: BlockLevel,
    /// Per map: the grid and the state it reflects.
    grids: Vec<(Option<PlanningGrid>, StepId)>,
    /// Full rebuilds so far, over all maps (the rest were incremental updates).
    pub rebuilds: u64,
}

impl Default for SyncedGrid {
    fn default() -> Self {
        Self::over(BlockLevel::Plan)
    }
}

impl SyncedGrid {
    /// A grid over the belief's block counts of `level`.
    pub fn over(level: BlockLevel) -> Self {
        Self { level, grids: Vec::new(), rebuilds: 0 }
    }

    /// The planning grid of the belief `robot` decides on (`BeliefView::belief_of`), for robots of
    /// the view's radius.
    pub fn get(&mut self, view: &BeliefView<'_>, robot: usize) -> &PlanningGrid {
        let now = view.id();
        let k = view.map_index(robot);
        if self.grids.len() != view.map_count() {
            self.grids = vec![(None, StepId::default()); view.map_count()];
        }
        let belief = view.belief_of(robot);
        let blocks = belief.blocks(self.level);
        let (slot, at) = &mut self.grids[k];
        let same_episode = at.episode == now.episode;
        let grid = match slot.take() {
            Some(g) if same_episode && at.step == now.step => g,
            Some(mut g) if same_episode && at.step + 1 == now.step => {
                g.update(blocks, belief.changed());
                g
            }
            _ => {
                self.rebuilds += 1;
                let spec = *belief.spec();
                PlanningGrid::new(blocks, &spec, view.robot_radius(), MARGIN)
            }
        };
        *at = now;
        slot.insert(grid)
    }
}

/// Pure pursuit: normalized `(v, ω)` in [-1, 1] steering from `pose` towards `target`.
pub fn steer(pose: [f64; 3], target: [f64; 2]) -> [f64; 2] {
    let error = wrap_angle((target[1] - pose[1]).atan2(target[0] - pose[0]) - pose[2]);
    let w = (2.0 * error).clamp(-1.0, 1.0);
    let v = if error.abs() < std::f64::consts::FRAC_PI_3 { error.cos().powi(2) } else { 0.0 };
    [v, w]
}

/// Turn in place towards `target` (normalized `(0, ω)`): how a robot that stands at its goal
/// faces the frontier without driving into what lies beyond it.
pub fn face(pose: [f64; 3], target: [f64; 2]) -> [f64; 2] {
    [0.0, steer(pose, target)[1]]
}

/// Pure pursuit along `path` (start first): steer at the first point [`LOOKAHEAD`] away.
pub fn follow(pose: [f64; 3], path: &[[f64; 2]]) -> [f64; 2] {
    let Some(&last) = path.last() else { return [0.0, 0.0] };
    let target = path
        .iter()
        .find(|p| (p[0] - pose[0]).hypot(p[1] - pose[1]) >= LOOKAHEAD)
        .copied()
        .unwrap_or(last);
    steer(pose, target)
}

/// An angle wrapped to (-π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let r = a.rem_euclid(t);
    if r > std::f64::consts::PI {
        r - t
    } else {
        r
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

impl Planner {
    /// Both grids of `robot`'s map brought up to date with `view`.
    pub fn sync(&mut self, view: &BeliefView<'_>, robot: usize) {
        self.fine.get(view, robot);
        self.coarse.get(view, robot);
    }

    /// The fine path (block centres, start first) from `from` to the traversable block nearest
    /// `goal` (goals hug walls that inflation blocks), or as near to it as the search gets.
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

    /// [`Planner::path`] keeping clear of `robots` (see [`Traffic::discs`]).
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
        let g = fine
            .reachable_block_near(goal, fine.reach_for(radius))
            .unwrap_or_else(|| flat(fine, fine.clamped_block_of(goal)));
        let window = window_pad.map(|p| fine.window(from, goal, p));
        fine.astar(&mut self.fine_search, sy * fine.dims().0 + sx, g, window, true)
            .map(|r| r.points)
            .unwrap_or_default()
    }
}

impl PlanningGrid {
    /// Inclusive block bounds `[x0, y0, x1, y1]` of the box around two points, padded by `pad`
    /// metres, clamped to the grid.
    pub fn window(&self, a: [f64; 2], b: [f64; 2], pad: f64) -> [usize; 4] {
        let (ax, ay) = self.clamped_block_of(a);
        let (gx, gy) = self.clamped_block_of(b);
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let pad = (pad.max(0.0) / self.side).ceil() as usize;
        [
            ax.min(gx).saturating_sub(pad),
            ay.min(gy).saturating_sub(pad),
            (ax.max(gx) + pad).min(self.bx - 1),
            (ay.max(gy) + pad).min(self.by - 1),
        ]
    }
}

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
/// robot it gave way to is still within [`YIELD_DISTANCE`].
pub const YIELD_HOLD: u32 = 10;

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
///   drives to the nearest block clear of those paths (Dijkstra over its discs), or, if none
///   is reachable, to the reachable block farthest from them; once clear it waits
///   [`YIELD_HOLD`] steps. One robot always has the right of way, so a head-on meeting in a
///   corridor resolves: the lower-priority robot backs off to a side branch, a wider place or
///   the far end of the other's path, and the other passes.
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
        let path = &self.paths[robot];
        let mut length = 0.0;
        for k in 1..path.len() {
            length += (path[k][0] - path[k - 1][0]).hypot(path[k][1] - path[k - 1][1]);
            if length > YIELD_HORIZON * radius {
                return &path[..=k];
            }
        }
        path
    }

    /// The robots `robot` must give way to now: higher priority, near, and their path ahead
    /// passes it.
    fn conflicts(&self, view: &BeliefView<'_>, robot: usize) -> Vec<usize> {
        let r = view.robot_radius();
        let p = view.poses()[robot];
        (0..robot.min(self.paths.len()))
            .filter(|&j| {
                let q = view.poses()[j];
                (q[0] - p[0]).hypot(q[1] - p[1]) < YIELD_DISTANCE * r
                    && near_path(self.ahead(j, r), [p[0], p[1]]) < KEEP_APART * r
            })
            .collect()
    }

    /// If `robot` has to give way this step, the path it follows instead (start first; one
    /// block or empty: stand still), planned on `grid` (its fine planning grid). `None`: it
    /// may follow its own path.
    pub fn give_way(
        &mut self,
        view: &BeliefView<'_>,
        robot: usize,
        grid: &PlanningGrid,
    ) -> Option<Vec<[f64; 2]>> {
        self.begin(view);
        let conflicts = self.conflicts(view, robot);
        let r = view.robot_radius();
        let step = view.step();
        if conflicts.is_empty() {
            let p = view.poses()[robot];
            let near = (0..robot).any(|j| {
                let q = view.poses()[j];
                (q[0] - p[0]).hypot(q[1] - p[1]) < YIELD_DISTANCE * r
            });
            if step < self.hold_until[robot] && near {
                self.yield_steps += 1;
                return Some(Vec::new());
            }
            return None;
        }
        self.yield_steps += 1;
        self.hold_until[robot] = step + YIELD_HOLD;
        let pose = view.poses()[robot];
        let start = grid.block_of([pose[0], pose[1]])?;
        let mut lanes: Vec<[f64; 2]> = Vec::new();
        for &j in &conflicts {
            let q = view.poses()[j];
            lanes.push([q[0], q[1]]);
            lanes.extend_from_slice(self.ahead(j, r));
        }
        self.search.keep_clear_of(&Self::discs(view, robot));
        // Ties to the block settled first; the farthest block from the lanes as the fallback.
        let farthest = std::cell::Cell::new((f64::NEG_INFINITY, start.1 * grid.dims().0 + start.0));
        let clear = |b: usize| {
            let d = near_path(&lanes, grid.center_of(b));
            if d > farthest.get().0 {
                farthest.set((d, b));
            }
            d >= KEEP_APART * r
        };
        let costs = grid.costs_until(start, clear, std::mem::take(&mut self.search));
        let target = costs.goal.unwrap_or(farthest.get().1);
        let path = costs.path_to(target).unwrap_or_default();
        self.search = costs.into_scratch();
        Some(path)
    }

    /// `command` for `robot`, with the forward speed dropped when a robot stands in its lane
    /// less than [`KEEP_APART`] radii ahead.
    pub fn guard(view: &BeliefView<'_>, robot: usize, command: [f64; 2]) -> [f64; 2] {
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

/// Distance from `p` to the nearest point of `path` (infinite for an empty path).
fn near_path(path: &[[f64; 2]], p: [f64; 2]) -> f64 {
    path.iter().map(|q| (q[0] - p[0]).hypot(q[1] - p[1])).fold(f64::INFINITY, f64::min)
}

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
        let grid = self.planner.fine.get(view, robot);
        if let Some(path) = self.traffic.give_way(view, robot, grid) {
            let command = if path.len() > 1 { follow(pose, &path) } else { [0.0, 0.0] };
            self.traffic.record(robot, &path);
            self.last_paths[robot] = path;
            return Traffic::guard(view, robot, command);
        }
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
        let path = if path.len() > 1 || matches!(goal, Goal::None) {
            path
        } else {
            // Wedged where no move leads out: first back out to a traversable block.
            let grid = self.planner.fine.get(view, robot);
            grid.escape_path(from, view.robot_radius()).unwrap_or(path)
        };
        let command = if path.len() > 1 { follow(pose, &path) } else { arrive };
        self.traffic.record(robot, &path);
        self.last_paths[robot] = path;
        Traffic::guard(view, robot, command)
    }
}

fn flat(grid: &PlanningGrid, b: (usize, usize)) -> usize {
    b.1 * grid.dims().0 + b.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_stays_in_half_open_interval() {
        for k in -20..=20 {
            let a = wrap_angle(f64::from(k) * 0.7);
            assert!(a > -std::f64::consts::PI && a <= std::f64::consts::PI, "{a}");
        }
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn steer_turns_towards_the_target_side() {
        let [v, w] = steer([0.0, 0.0, 0.0], [0.0, 1.0]);
        assert!(w > 0.0 && v == 0.0, "target to the left: turn left in place, got {v} {w}");
        let [v, w] = steer([0.0, 0.0, 0.0], [1.0, -0.05]);
        assert!(w < 0.0 && v > 0.9, "slightly right: drive and turn right, got {v} {w}");
    }
}
