//! Planning grids: per block of the belief's planning block counts, whether a robot may drive
//! through and at what extra cost (near walls). [`PlanningGrid`] is built once per episode,
//! then updated from each step's changed cells: O(changed cells), plus the inflation window of
//! a block whose wall status flipped. [`SyncedGrid`] follows one simulator's episode,
//! rebuilding only on a new episode or a skipped step.

use env_core::map::{BeliefMap, BlockCounts, BlockLevel, CellCounts, CellState, ChangedCell};
use env_core::sensor::traverse;
use env_core::sim::{BeliefView, StepId};
use env_core::GridSpec;

/// Extra cost of a block within the robot radius of a wall (a straight step costs 10).
pub const HARD_PENALTY: u32 = 200;
/// Extra cost of a block within radius + margin of a wall.
pub const SOFT_PENALTY: u32 = 20;
/// Clearance kept from walls beyond the robot radius where possible, metres.
pub const MARGIN: f64 = 0.1;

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
    pub(super) bx: usize,
    pub(super) by: usize,
    pub(super) side: f64,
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
    pub(super) penalty: Vec<Option<u32>>,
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

    /// Where a robot of `radius` metres looks at a goal no robot reaches (deep in a wedge or
    /// behind a slit): the traversable block nearest `goal`, within `max_distance` metres of
    /// it, from whose centre a straight line to `goal` crosses no cell `belief` holds occupied
    /// or uncertain (the goal's own cell aside; unknown cells on the way are what the robot
    /// goes to look at): a pose that sees the goal. The goal itself when a
    /// traversable block lies within reach of it ([`PlanningGrid::reachable_block_near`]);
    /// `None` when no block within `max_distance` sees it.
    /// `O(blocks within max_distance × cells per line)` when the goal is out of reach.
    pub fn view_block(
        &self,
        belief: &BeliefMap,
        goal: [f64; 2],
        radius: f64,
        max_distance: f64,
    ) -> Option<usize> {
        if let Some(b) = self.reachable_block_near(goal, self.reach_for(radius)) {
            return Some(b);
        }
        self.sight_block(belief, goal, max_distance, &|_| true)
    }

    /// The traversable block nearest `goal` within `max_distance` metres, of those for which
    /// `accept` holds (the blocks a robot reaches, say), that sees it as
    /// [`PlanningGrid::view_block`] defines; ties to the lower index.
    pub fn sight_block(
        &self,
        belief: &BeliefMap,
        goal: [f64; 2],
        max_distance: f64,
        accept: &dyn Fn(usize) -> bool,
    ) -> Option<usize> {
        let (gx, gy) = self.block_of(goal)?;
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let r = (max_distance.max(0.0) / self.side).ceil() as usize;
        let mut candidates: Vec<(f64, usize)> = Vec::new();
        for y in gy.saturating_sub(r)..=(gy + r).min(self.by - 1) {
            for x in gx.saturating_sub(r)..=(gx + r).min(self.bx - 1) {
                let b = y * self.bx + x;
                if self.is_traversable((x, y)) && accept(b) {
                    let c = self.center((x, y));
                    let d = (c[0] - goal[0]).hypot(c[1] - goal[1]);
                    if d <= max_distance {
                        candidates.push((d, b));
                    }
                }
            }
        }
        candidates.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let spec = belief.spec();
        let target = spec.world_to_cell(goal[0], goal[1]).map(|(x, y)| spec.index(x, y))?;
        candidates.into_iter().map(|(_, b)| b).find(|&b| {
            let from = self.center_of(b);
            let (dx, dy) = (goal[0] - from[0], goal[1] - from[1]);
            let length = dx.hypot(dy);
            if length == 0.0 {
                return true;
            }
            let mut clear = true;
            traverse(spec, from, [dx / length, dy / length], length, |i, _| {
                if i == target {
                    return false;
                }
                clear = !matches!(belief.state(i), CellState::Occupied | CellState::Uncertain);
                clear
            });
            clear
        })
    }

    /// Blocks around a goal that still count as reaching it, for a robot of `radius` metres.
    pub fn reach_for(&self, radius: f64) -> usize {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let r = ((radius + MARGIN) / self.side).ceil() as usize + 1;
        r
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

/// The flat index of block `b`.
pub(super) fn flat(grid: &PlanningGrid, b: (usize, usize)) -> usize {
    b.1 * grid.dims().0 + b.0
}
