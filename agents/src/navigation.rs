//! Planning on a coarse grid of blocks and following the path.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use env_core::map::{BlockCounts, CellState};
use env_core::GridSpec;

/// Costs of driving through the belief map's blocks.
///
/// A block is *passable* when it holds at least one free cell and no occupied or uncertain cell.
/// Passable blocks closer to a wall than the robot radius cost [`HARD_PENALTY`] extra, those
/// closer than radius + margin [`SOFT_PENALTY`]: paths keep their distance where they can, and a
/// robot that ended up near a wall can still plan its way out. Unknown cells inside an
/// otherwise free block are allowed: frontier goals sit right next to unknown space.
#[derive(Debug, Clone)]
pub struct PlanningGrid {
    bx: usize,
    by: usize,
    side: f64,
    origin: [f64; 2],
    /// Extra cost per block entered, or `None` if impassable.
    penalty: Vec<Option<u32>>,
}

/// Extra cost of a block within the robot radius of a wall (a straight step costs 10).
pub const HARD_PENALTY: u32 = 200;
/// Extra cost of a block within radius + margin of a wall.
pub const SOFT_PENALTY: u32 = 20;

/// Dilate `mask` by `r` blocks (square), with two separable passes; off the grid is set.
fn dilate(mask: &[bool], bx: usize, by: usize, r: usize) -> Vec<bool> {
    let mut rows = vec![false; bx * by];
    for y in 0..by {
        for x in 0..bx {
            let (lo, hi) = (x.saturating_sub(r), x + r);
            rows[y * bx + x] = x < r || hi >= bx || (lo..=hi).any(|k| mask[y * bx + k]);
        }
    }
    let mut out = vec![false; bx * by];
    for y in 0..by {
        for x in 0..bx {
            let (lo, hi) = (y.saturating_sub(r), y + r);
            out[y * bx + x] = y < r || hi >= by || (lo..=hi).any(|k| rows[k * bx + x]);
        }
    }
    out
}

impl PlanningGrid {
    /// Build from `blocks` (counts over `spec`) for a robot of `radius` metres keeping `margin`
    /// metres more where it can. O(blocks × inflation).
    pub fn new(blocks: &BlockCounts, spec: &GridSpec, radius: f64, margin: f64) -> Self {
        let (bx, by) = (blocks.blocks_x(), blocks.blocks_y());
        #[allow(clippy::cast_precision_loss)]
        let side = blocks.block_cells() as f64 * spec.resolution();
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let blocks_for = |d: f64| ((d / side).ceil() as usize).max(1);
        let counts = blocks.as_slice();
        let wall: Vec<bool> = counts.iter().map(|c| c[CellState::Occupied as usize] > 0).collect();
        let hard = dilate(&wall, bx, by, blocks_for(radius));
        let soft = dilate(&wall, bx, by, blocks_for(radius + margin));
        let penalty = (0..bx * by)
            .map(|i| {
                let c = &counts[i];
                let passable = c[CellState::Free as usize] > 0
                    && c[CellState::Occupied as usize] == 0
                    && c[CellState::Uncertain as usize] == 0;
                passable.then(|| {
                    if hard[i] {
                        HARD_PENALTY
                    } else if soft[i] {
                        SOFT_PENALTY
                    } else {
                        0
                    }
                })
            })
            .collect();
        Self { bx, by, side, origin: spec.origin(), penalty }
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

    /// Centre of a block in metres.
    pub fn center(&self, b: (usize, usize)) -> [f64; 2] {
        #[allow(clippy::cast_precision_loss)]
        [
            self.origin[0] + (b.0 as f64 + 0.5) * self.side,
            self.origin[1] + (b.1 as f64 + 0.5) * self.side,
        ]
    }

    /// Whether a block can be driven through without coming closer to a wall than the
    /// robot radius.
    pub fn is_traversable(&self, b: (usize, usize)) -> bool {
        b.0 < self.bx
            && b.1 < self.by
            && self.penalty[b.1 * self.bx + b.0].is_some_and(|p| p < HARD_PENALTY)
    }

    /// Cheapest 8-connected path (block centres, start first) from `start` to the nearest block
    /// with `is_goal`, through passable blocks; the start block itself is always allowed.
    /// Ties between equally near goals go to the one settled first (deterministic).
    pub fn shortest_path_to(
        &self,
        start: (usize, usize),
        is_goal: impl Fn(usize) -> bool,
    ) -> Option<Vec<[f64; 2]>> {
        let costs = self.search(start, Some(&is_goal));
        costs.path_to(costs.goal?)
    }

    /// Costs from `start` to every block (one full Dijkstra): what a planner that compares
    /// many goals for one robot needs (the assignment of `crate::assignment`).
    pub fn costs_from(&self, start: (usize, usize)) -> CostMap<'_> {
        self.search(start, None)
    }

    fn search(
        &self,
        start: (usize, usize),
        is_goal: Option<&dyn Fn(usize) -> bool>,
    ) -> CostMap<'_> {
        let n = self.bx * self.by;
        let s = start.1 * self.bx + start.0;
        // Costs in integer units (straight 10, diagonal 14) keep the order exact.
        let mut dist = vec![u32::MAX; n];
        let mut prev = vec![u32::MAX; n];
        let mut heap = BinaryHeap::new();
        dist[s] = 0;
        heap.push(Reverse((0u32, s)));
        let mut goal = None;
        while let Some(Reverse((d, u))) = heap.pop() {
            if d > dist[u] {
                continue;
            }
            if is_goal.is_some_and(|g| g(u)) {
                goal = Some(u);
                break;
            }
            let (ux, uy) = (u % self.bx, u / self.bx);
            for (dx, dy) in env_core::geometry::NEIGHBORS8 {
                let (Some(vx), Some(vy)) = (ux.checked_add_signed(dx), uy.checked_add_signed(dy))
                else {
                    continue;
                };
                if vx >= self.bx || vy >= self.by {
                    continue;
                }
                let Some(extra) = self.penalty[vy * self.bx + vx] else { continue };
                // No corner cutting between two impassable blocks.
                if dx != 0 && dy != 0 {
                    let a = self.penalty[uy * self.bx + vx].is_some();
                    let b = self.penalty[vy * self.bx + ux].is_some();
                    if !(a || b) {
                        continue;
                    }
                }
                let v = vy * self.bx + vx;
                let nd = d + extra + if dx != 0 && dy != 0 { 14 } else { 10 };
                if nd < dist[v] {
                    dist[v] = nd;
                    #[allow(clippy::cast_possible_truncation)] // blocks < MAX_CELLS
                    {
                        prev[v] = u as u32;
                    }
                    heap.push(Reverse((nd, v)));
                }
            }
        }
        CostMap { grid: self, start: s, dist, prev, goal }
    }

    /// Block side in metres.
    pub fn side(&self) -> f64 {
        self.side
    }

    /// Blocks along x and y.
    pub fn dims(&self) -> (usize, usize) {
        (self.bx, self.by)
    }
}

/// The result of a Dijkstra search from one block.
#[derive(Debug, Clone)]
pub struct CostMap<'a> {
    grid: &'a PlanningGrid,
    start: usize,
    dist: Vec<u32>,
    prev: Vec<u32>,
    /// The goal block the search stopped at, if it had a goal.
    pub goal: Option<usize>,
}

impl CostMap<'_> {
    /// Planned cost to block `b` (flat index) in metres, penalties included; `None` if
    /// unreachable (or not settled by a search that stopped at a goal).
    pub fn cost_to(&self, b: usize) -> Option<f64> {
        let d = *self.dist.get(b)?;
        (d != u32::MAX).then(|| f64::from(d) / 10.0 * self.grid.side)
    }

    /// Block centres from the start to `b`, start first.
    pub fn path_to(&self, b: usize) -> Option<Vec<[f64; 2]>> {
        self.cost_to(b)?;
        let bx = self.grid.bx;
        let mut at = b;
        let mut path = vec![self.grid.center((at % bx, at / bx))];
        while at != self.start {
            at = self.prev[at] as usize;
            path.push(self.grid.center((at % bx, at / bx)));
        }
        path.reverse();
        Some(path)
    }
}

/// Pure pursuit: normalized `(v, ω)` in [-1, 1] steering from `pose` towards `target`.
pub fn steer(pose: [f64; 3], target: [f64; 2]) -> [f64; 2] {
    let error = wrap_angle((target[1] - pose[1]).atan2(target[0] - pose[0]) - pose[2]);
    let w = (2.0 * error).clamp(-1.0, 1.0);
    let v = if error.abs() < std::f64::consts::FRAC_PI_3 { error.cos().powi(2) } else { 0.0 };
    [v, w]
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
