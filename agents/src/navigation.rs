//! Planning on a coarse grid of blocks and following the path.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use env_core::map::{BlockCounts, CellState};
use env_core::GridSpec;

/// Traversability of the belief map's blocks, inflated by the robot radius.
///
/// A block is traversable when it holds at least one free cell, no occupied or uncertain cell,
/// and no block within the robot radius (rounded up to whole blocks) holds an occupied cell.
/// Unknown cells inside an otherwise free block are allowed: the planner is optimistic there,
/// as frontier goals sit right next to unknown space.
#[derive(Debug, Clone)]
pub struct PlanningGrid {
    bx: usize,
    by: usize,
    side: f64,
    origin: [f64; 2],
    traversable: Vec<bool>,
}

impl PlanningGrid {
    /// Build from `blocks` (counts over `spec`) for a robot of `radius` metres.
    ///
    /// O(blocks × inflation): the wall mask is dilated by the robot radius (rounded up to whole
    /// blocks) with two separable passes.
    pub fn new(blocks: &BlockCounts, spec: &GridSpec, radius: f64) -> Self {
        let (bx, by) = (blocks.blocks_x(), blocks.blocks_y());
        #[allow(clippy::cast_precision_loss)]
        let side = blocks.block_cells() as f64 * spec.resolution();
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let inflate = ((radius / side).ceil() as usize).max(1);
        let counts = blocks.as_slice();
        let blocked: Vec<bool> = counts.iter().map(|c| c[CellState::Occupied as usize] > 0).collect();
        // Dilate along x, then along y; off the grid counts as wall.
        let mut rows = vec![false; bx * by];
        for y in 0..by {
            for x in 0..bx {
                let lo = x.saturating_sub(inflate);
                let hi = x + inflate;
                rows[y * bx + x] = x < inflate || hi >= bx || (lo..=hi).any(|k| blocked[y * bx + k]);
            }
        }
        let mut traversable = vec![false; bx * by];
        for y in 0..by {
            for x in 0..bx {
                let lo = y.saturating_sub(inflate);
                let hi = y + inflate;
                let near_wall = y < inflate || hi >= by || (lo..=hi).any(|k| rows[k * bx + x]);
                let c = &counts[y * bx + x];
                traversable[y * bx + x] = !near_wall
                    && c[CellState::Free as usize] > 0
                    && c[CellState::Uncertain as usize] == 0;
            }
        }
        Self { bx, by, side, origin: spec.origin(), traversable }
    }

    /// Block containing a world point (`None` off the grid).
    pub fn block_of(&self, p: [f64; 2]) -> Option<(usize, usize)> {
        let fx = ((p[0] - self.origin[0]) / self.side).floor();
        let fy = ((p[1] - self.origin[1]) / self.side).floor();
        #[allow(clippy::cast_precision_loss)]
        let inside = fx >= 0.0 && fy >= 0.0 && fx < self.bx as f64 && fy < self.by as f64;
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        inside.then(|| (fx as usize, fy as usize))
    }

    /// Centre of a block in metres.
    pub fn center(&self, b: (usize, usize)) -> [f64; 2] {
        #[allow(clippy::cast_precision_loss)]
        [self.origin[0] + (b.0 as f64 + 0.5) * self.side, self.origin[1] + (b.1 as f64 + 0.5) * self.side]
    }

    /// Whether a block can be driven through.
    pub fn is_traversable(&self, b: (usize, usize)) -> bool {
        b.0 < self.bx && b.1 < self.by && self.traversable[b.1 * self.bx + b.0]
    }

    /// Shortest 8-connected path (block centres, start first) from `start` to the nearest block
    /// with `is_goal`, through traversable blocks; the start block itself is always allowed.
    /// Ties between equally near goals go to the one settled first (deterministic).
    pub fn shortest_path_to(
        &self,
        start: (usize, usize),
        is_goal: impl Fn(usize) -> bool,
    ) -> Option<Vec<[f64; 2]>> {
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
            if is_goal(u) {
                goal = Some(u);
                break;
            }
            let (ux, uy) = (u % self.bx, u / self.bx);
            for (dx, dy) in env_core::geometry::NEIGHBORS8 {
                let (Some(vx), Some(vy)) = (ux.checked_add_signed(dx), uy.checked_add_signed(dy)) else {
                    continue;
                };
                if vx >= self.bx || vy >= self.by || !self.traversable[vy * self.bx + vx] {
                    continue;
                }
                // No corner cutting between two blocked blocks.
                if dx != 0 && dy != 0 {
                    let a = self.traversable[uy * self.bx + vx];
                    let b = self.traversable[vy * self.bx + ux];
                    if !(a || b) {
                        continue;
                    }
                }
                let v = vy * self.bx + vx;
                let nd = d + if dx != 0 && dy != 0 { 14 } else { 10 };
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
        let mut at = goal?;
        let mut path = vec![self.center((at % self.bx, at / self.bx))];
        while at != s {
            at = prev[at] as usize;
            path.push(self.center((at % self.bx, at / self.bx)));
        }
        path.reverse();
        Some(path)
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
    if r > std::f64::consts::PI { r - t } else { r }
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
