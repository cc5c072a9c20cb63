//! A(f) of the safe-region model: the free space beyond the safe region a frontier opens onto.
//!
//! Visser & Slamet (§1.2.1, after Visser et al.'s safe regions) estimate the area behind a
//! frontier "directly from the current map by measuring the amount of free space beyond the
//! safe region". Here that is: the cells *beyond* the safe region are those free on the belief
//! map and still unknown on the safe grid; A(f) is the area of those cells 4-connected (through
//! such cells) to the frontier's own cells, counting only cells whose centre lies within
//! `frontier.gain_radius` of the centre of the frontier's goal cell (`dx² + dy² ≤ (r/res)²` in
//! cells, [`disc_cells_squared`]). A room seen through its door is free space
//! beyond the door's frontier; unknown space behind a wall is not, so a frontier at a wall gains
//! nothing from it.
//!
//! **Cost bound.** A flood visits only cells of its disc, at most π r²/res² of them (r = the
//! gain radius), and a frontier's flood is re-run only when the frontier changed (its cells or
//! goal) or a cell entered or left the space beyond the safe region in a block overlapping its
//! disc this step; otherwise last step's value is exact and reused. So a step floods the frontiers near the
//! robots' scans, never the map.

use crate::geometry::GridSpec;
use crate::map::{BeliefMap, CellState};

use super::{FrontierCluster, FrontierClusters};

/// Keeps A(f) of the safe-region model for the clusters of the safe grid (module docs).
#[derive(Debug, Clone)]
pub struct BeyondSafeGain {
    /// Per cell: whether it lies beyond the safe region ([`is_beyond`]), kept from the changed
    /// cells of both maps.
    beyond: Vec<bool>,
    /// Half-widths of the gain disc per row offset, cells (`spans[|dy|]`), for `span_radius`.
    spans: Vec<usize>,
    span_radius: f64,
    /// Per-cell stamp of the flood that visited it.
    visited: Vec<u32>,
    epoch: u32,
    queue: Vec<u32>,
    /// Blocks of `block_cells` cells: the step a cell in it last entered or left the space
    /// beyond the safe region.
    dirty: Vec<u32>,
    blocks_x: usize,
    block_cells: usize,
    step: u32,
    /// Last step's gains by cluster identity, sorted by key.
    cache: Vec<CachedGain>,
    next: Vec<CachedGain>,
    floods: usize,
}

impl BeyondSafeGain {
    /// For a grid of `spec`, with change tracking in blocks of `block_cells` cells.
    pub fn new(spec: &GridSpec, block_cells: usize) -> Self {
        let block_cells = block_cells.max(1);
        let blocks_x = spec.width().div_ceil(block_cells);
        let blocks_y = spec.height().div_ceil(block_cells);
        Self {
            beyond: vec![false; spec.len()],
            spans: Vec::new(),
            span_radius: f64::NAN,
            visited: vec![0; spec.len()],
            epoch: 0,
            queue: Vec::new(),
            dirty: vec![0; blocks_x * blocks_y],
            blocks_x,
            block_cells,
            step: 0,
            cache: Vec::new(),
            next: Vec::new(),
            floods: 0,
        }
    }

    /// Forget the episode.
    pub fn reset(&mut self) {
        self.beyond.fill(false);
        self.visited.fill(0);
        self.epoch = 0;
        self.dirty.fill(0);
        self.step = 0;
        self.cache.clear();
        self.floods = 0;
    }

    /// Floods run by the last [`Self::refresh`] (the others reused last step's value).
    pub fn floods(&self) -> usize {
        self.floods
    }

    /// Set every cluster's gain to its free area beyond the safe region, after this step's
    /// changes of `full` (the belief map) and `safe` (the safe grid).
    pub fn refresh(
        &mut self,
        clusters: &mut FrontierClusters,
        full: &BeliefMap,
        safe: &BeliefMap,
        radius: f64,
    ) {
        self.step = self.step.wrapping_add(1).max(1);
        // A cell's place beyond the safe region changes only with its state on either map, and
        // every state change is in that map's changed list.
        for map in [full, safe] {
            let model = map.model();
            for c in map.changed() {
                let i = c.index as usize;
                if model.state(c.before) == map.state(i) {
                    continue;
                }
                let now = is_beyond(full, safe, i);
                // A(f) depends on which cells of its disc lie beyond, nothing else of the maps.
                if self.beyond[i] != now {
                    self.beyond[i] = now;
                    let (ix, iy) = map.spec().cell(i);
                    let b = (iy / self.block_cells) * self.blocks_x + ix / self.block_cells;
                    self.dirty[b] = self.step;
                }
            }
        }
        self.set_spans(full.spec(), radius);
        self.floods = 0;
        self.next.clear();
        let spec = *full.spec();
        clusters.set_gains(|c| {
            let id = CachedGain::of(c);
            let cached = self
                .cache
                .binary_search_by_key(&id.key, |e| e.key)
                .ok()
                .filter(|&k| self.cache[k].same_cluster(&id));
            let gain = match cached {
                Some(k) if !self.disc_changed(&spec, c.goal_cell) => self.cache[k].gain,
                _ => {
                    self.floods += 1;
                    self.flood(c, &spec)
                }
            };
            self.next.push(CachedGain { gain, ..id });
            gain
        });
        self.next.sort_unstable_by_key(|e| e.key);
        std::mem::swap(&mut self.cache, &mut self.next);
    }

    /// Whether a block overlapping the bounding box of the gain disc of `goal_cell` changed
    /// this step.
    fn disc_changed(&self, spec: &GridSpec, goal_cell: u32) -> bool {
        let (gx, gy) = spec.cell(goal_cell as usize);
        // The widest span is the disc's half-width, the number of spans its half-height + 1.
        let (rx, ry) = (self.spans[0], self.spans.len() - 1);
        let k = self.block_cells;
        let (bx0, bx1) = (gx.saturating_sub(rx) / k, (gx + rx).min(spec.width() - 1) / k);
        let (by0, by1) = (gy.saturating_sub(ry) / k, (gy + ry).min(spec.height() - 1) / k);
        (by0..=by1).any(|by| (bx0..=bx1).any(|bx| self.dirty[by * self.blocks_x + bx] == self.step))
    }

    /// `spans[k]`: the largest `dx` with `dx² + k² ≤ (radius / res)²` (module docs: a cell
    /// counts when its centre lies within the radius of the goal cell's centre).
    fn set_spans(&mut self, spec: &GridSpec, radius: f64) {
        if self.span_radius.to_bits() == radius.to_bits() {
            return;
        }
        // Cached gains were flooded within the old disc.
        self.cache.clear();
        self.span_radius = radius;
        self.spans.clear();
        let r2 = disc_cells_squared(spec, radius);
        #[allow(clippy::cast_precision_loss)] // integers far below 2⁵³
        let fits = |dx: u64, k: u64| (dx * dx + k * k) as f64 <= r2;
        // Spans shrink as |dy| grows: one pass from the widest, O(radius + grid) in all. Rows
        // beyond the grid are never asked for, and a span wider than the grid admits as much
        // as the grid's width.
        let (w, h) = (spec.width() as u64, spec.height() as u64);
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // ≥ 0, capped below
        let mut dx = (r2.sqrt().floor() as u64).min(w);
        while dx < w && fits(dx + 1, 0) {
            dx += 1;
        }
        while dx > 0 && !fits(dx, 0) {
            dx -= 1;
        }
        for k in 0..h {
            if !fits(0, k) {
                break;
            }
            while !fits(dx, k) {
                dx -= 1;
            }
            self.spans.push(usize::try_from(dx).unwrap_or(usize::MAX));
        }
    }

    fn flood(&mut self, cluster: &FrontierCluster, spec: &GridSpec) -> f64 {
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.visited.fill(0);
            self.epoch = 1;
        }
        let epoch = self.epoch;
        let (w, h) = (spec.width(), spec.height());
        let (gx, gy) = spec.cell(cluster.goal_cell as usize);
        let spans = &self.spans;
        let inside = |x: usize, y: usize| {
            spans.get(y.abs_diff(gy)).is_some_and(|&half| x.abs_diff(gx) <= half)
        };
        self.queue.clear();
        for &c in &cluster.cells {
            let (x, y) = spec.cell(c as usize);
            if self.beyond[c as usize] && inside(x, y) && self.visited[c as usize] != epoch {
                self.visited[c as usize] = epoch;
                self.queue.push(c);
            }
        }
        let mut head = 0;
        while head < self.queue.len() {
            let i = self.queue[head] as usize;
            head += 1;
            let (x, y) = (i % w, i / w);
            let mut visit = |n: usize, nx: usize, ny: usize| {
                if self.beyond[n] && self.visited[n] != epoch && inside(nx, ny) {
                    self.visited[n] = epoch;
                    #[allow(clippy::cast_possible_truncation)] // n < MAX_CELLS
                    self.queue.push(n as u32);
                }
            };
            if x > 0 {
                visit(i - 1, x - 1, y);
            }
            if x + 1 < w {
                visit(i + 1, x + 1, y);
            }
            if y > 0 {
                visit(i - w, x, y - 1);
            }
            if y + 1 < h {
                visit(i + w, x, y + 1);
            }
        }
        #[allow(clippy::cast_precision_loss)] // ≤ 2²⁶ cells
        let area = self.queue.len() as f64 * spec.cell_area();
        area
    }
}

/// `(radius / res)²`: a cell `(dx, dy)` cells from the goal cell lies in the gain disc when
/// `dx² + dy²` is at most this.
pub fn disc_cells_squared(spec: &GridSpec, radius: f64) -> f64 {
    let r = radius / spec.resolution();
    r * r
}

/// Whether cell `i` lies beyond the safe region: free on the belief map, unknown on the safe
/// grid.
#[inline]
pub fn is_beyond(full: &BeliefMap, safe: &BeliefMap, i: usize) -> bool {
    full.state(i) == CellState::Free && safe.state(i) == CellState::Unknown
}

/// A cluster's gain of the last step with what identifies the cluster: an FNV-1a hash of its
/// goal and cells, checked against the goal, first cell and size (a hash collision alone never
/// reuses another cluster's gain).
#[derive(Debug, Clone, Copy)]
struct CachedGain {
    key: u64,
    goal_cell: u32,
    first_cell: u32,
    cells: usize,
    gain: f64,
}

impl CachedGain {
    fn of(c: &FrontierCluster) -> Self {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for v in std::iter::once(c.goal_cell).chain(c.cells.iter().copied()) {
            h ^= u64::from(v);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        Self {
            key: h,
            goal_cell: c.goal_cell,
            first_cell: c.cells.first().copied().unwrap_or(u32::MAX),
            cells: c.cells.len(),
            gain: 0.0,
        }
    }

    fn same_cluster(&self, other: &Self) -> bool {
        (self.key, self.goal_cell, self.first_cell, self.cells)
            == (other.key, other.goal_cell, other.first_cell, other.cells)
    }
}
