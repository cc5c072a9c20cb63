//! Canonical frontier clusters: 8-connected components of frontier cells and their features.
//!
//! Order and features depend only on the set of frontier cells and the belief map, never on
//! the order a detector produced the cells in: cells are sorted, clusters are numbered by their
//! smallest cell index, and ties are broken by index.

use crate::geometry::GridSpec;
use crate::map::{BeliefMap, BlockCounts, CellState, ChangedCell};

use super::FrontierSet;

/// One frontier: an 8-connected component of frontier cells.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontierCluster {
    /// Its cells, ascending by flat index.
    pub cells: Vec<u32>,
    /// Length in metres, estimated as cells × resolution.
    pub length: f64,
    /// Mean of the cell centres, metres.
    pub centroid: [f64; 2],
    /// Representative goal: the free cell next to the cluster nearest its centroid.
    pub goal_cell: u32,
    /// Centre of `goal_cell`, metres.
    pub goal: [f64; 2],
    /// Gain estimate A(f) in m²: unknown area of the gain blocks whose centre lies within the
    /// gain radius of the goal, the disc's unknown area to a block (the
    /// `safe_region` model: free space beyond the safe region, [`super::BeyondSafeGain`]).
    pub gain: f64,
}

/// The clusters of the current frontier set, maintained incrementally.
///
/// Each step only the clusters the step touched are rebuilt: those holding a removed cell,
/// next to an added cell, or next to a cell whose state changed (their goal may move). Their
/// cells and the added cells seed a BFS over the frontier set, which re-forms the components
/// (splits and merges included). Every cluster's gain is refreshed (a bounded number of block
/// reads each), and the list is kept ordered by smallest cell, so the result equals a rebuild
/// from scratch ([`FrontierClusters::rebuild`]), which tests check.
#[derive(Debug, Clone)]
pub struct FrontierClusters {
    clusters: Vec<FrontierCluster>,
    /// Per cell: the smallest cell of its listed cluster, or `NONE`.
    label: Vec<u32>,
    /// Per-cell stamp of the pass that visited it (no per-step clearing of a map-sized array).
    visited: Vec<u32>,
    epoch: u32,
    seeds: Vec<u32>,
    queue: Vec<u32>,
    dirty: Vec<u32>,
}

const NONE: u32 = u32::MAX;

impl FrontierClusters {
    /// No clusters, over a grid of `cells` cells.
    pub fn new(cells: usize) -> Self {
        Self {
            clusters: Vec::new(),
            label: vec![NONE; cells],
            visited: vec![0; cells],
            epoch: 0,
            seeds: Vec::new(),
            queue: Vec::new(),
            dirty: Vec::new(),
        }
    }

    /// The clusters, ordered by their smallest cell index.
    pub fn as_slice(&self) -> &[FrontierCluster] {
        &self.clusters
    }

    /// Replace every cluster's gain estimate (another model of A(f) than the unknown area
    /// within the gain radius: [`super::BeyondSafeGain`]).
    pub fn set_gains(&mut self, mut gain: impl FnMut(&FrontierCluster) -> f64) {
        for c in &mut self.clusters {
            c.gain = gain(c);
        }
    }

    /// Forget everything (new episode).
    pub fn clear(&mut self) {
        for c in &self.clusters {
            for &cell in &c.cells {
                self.label[cell as usize] = NONE;
            }
        }
        self.clusters.clear();
        self.visited.fill(0);
        self.epoch = 0;
    }

    fn next_epoch(&mut self) -> u32 {
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.visited.fill(0);
            self.epoch = 1;
        }
        self.epoch
    }

    /// Bring the clusters up to date with this step's changes: `set` with its added and
    /// removed cells, and the `changed` cells of the belief map. `gain`: the block counts and
    /// radius of the unknown-area estimate of A(f), refreshed for every cluster; `None` leaves
    /// gains to [`Self::set_gains`]. Cost: O(cells of the touched clusters · log) plus the
    /// bounded gain refresh per cluster; never O(map).
    pub fn update(
        &mut self,
        set: &FrontierSet,
        map: &BeliefMap,
        changed: &[ChangedCell],
        gain: Option<(&BlockCounts, f64)>,
        min_cells: usize,
    ) {
        let spec = *map.spec();
        let model = map.model();
        self.dirty.clear();
        self.seeds.clear();
        for &r in set.removed() {
            if self.label[r as usize] != NONE {
                self.dirty.push(self.label[r as usize]);
            }
        }
        let near = |cell: usize, dirty: &mut Vec<u32>| {
            let (ix, iy) = spec.cell(cell);
            for (nx, ny) in spec.neighbors8(ix, iy).chain(std::iter::once((ix, iy))) {
                let l = self.label[spec.index(nx, ny)];
                if l != NONE {
                    dirty.push(l);
                }
            }
        };
        for &a in set.added() {
            near(a as usize, &mut self.dirty);
            self.seeds.push(a);
        }
        for c in changed {
            if model.state(c.before) != map.state(c.index as usize) {
                near(c.index as usize, &mut self.dirty);
            }
        }
        self.dirty.sort_unstable();
        self.dirty.dedup();
        // Take the touched clusters out; their remaining cells seed the re-forming BFS.
        let dirty = std::mem::take(&mut self.dirty);
        let mut kept = Vec::with_capacity(self.clusters.len());
        for c in self.clusters.drain(..) {
            if dirty.binary_search(&c.cells[0]).is_ok() {
                for &cell in &c.cells {
                    self.label[cell as usize] = NONE;
                    if set.contains(cell as usize) {
                        self.seeds.push(cell);
                    }
                }
            } else {
                kept.push(c);
            }
        }
        self.dirty = dirty;
        self.clusters = kept;
        let epoch = self.next_epoch();
        let mut seeds = std::mem::take(&mut self.seeds);
        seeds.sort_unstable();
        for &seed in &seeds {
            if !set.contains(seed as usize) || self.visited[seed as usize] == epoch {
                continue;
            }
            if let Some(cells) = self.component(set, &spec, seed, epoch, min_cells) {
                for &cell in &cells {
                    self.label[cell as usize] = cells[0];
                }
                self.clusters.push(describe(cells, map, &spec, gain));
            }
        }
        self.seeds = seeds;
        if let Some((blocks, radius)) = gain {
            for c in &mut self.clusters {
                c.gain = unknown_area_within(blocks, &spec, c.goal, radius);
            }
        }
        self.clusters.sort_unstable_by_key(|c| c.cells[0]);
    }

    /// The 8-connected component of frontier cells containing `seed`, sorted, if it has at
    /// least `min_cells` cells; marks its cells visited in `epoch`.
    fn component(
        &mut self,
        set: &FrontierSet,
        spec: &GridSpec,
        seed: u32,
        epoch: u32,
        min_cells: usize,
    ) -> Option<Vec<u32>> {
        self.visited[seed as usize] = epoch;
        self.queue.clear();
        self.queue.push(seed);
        let mut head = 0;
        while head < self.queue.len() {
            let c = self.queue[head] as usize;
            head += 1;
            let (ix, iy) = spec.cell(c);
            for (nx, ny) in spec.neighbors8(ix, iy) {
                let n = spec.index(nx, ny);
                if set.contains(n) && self.visited[n] != epoch {
                    self.visited[n] = epoch;
                    #[allow(clippy::cast_possible_truncation)] // n < MAX_CELLS
                    self.queue.push(n as u32);
                }
            }
        }
        if self.queue.len() < min_cells {
            return None;
        }
        let mut cells = self.queue.clone();
        cells.sort_unstable();
        Some(cells)
    }

    /// Rebuild everything from `set` (O(F log F) in the frontier cells F): the reference the
    /// incremental [`FrontierClusters::update`] is tested against.
    pub fn rebuild(
        &mut self,
        set: &FrontierSet,
        map: &BeliefMap,
        gain_blocks: &BlockCounts,
        gain_radius: f64,
        min_cells: usize,
    ) {
        let spec = *map.spec();
        for c in std::mem::take(&mut self.clusters) {
            for &cell in &c.cells {
                self.label[cell as usize] = NONE;
            }
        }
        let epoch = self.next_epoch();
        let mut sorted = set.cells().to_vec();
        sorted.sort_unstable();
        for seed in sorted {
            if self.visited[seed as usize] == epoch {
                continue;
            }
            if let Some(cells) = self.component(set, &spec, seed, epoch, min_cells) {
                for &cell in &cells {
                    self.label[cell as usize] = cells[0];
                }
                self.clusters.push(describe(cells, map, &spec, Some((gain_blocks, gain_radius))));
            }
        }
    }
}

/// A cluster of `cells` with its features; its gain is the unknown area within the radius of
/// `gain`'s block counts, or 0 for the caller to set.
fn describe(
    cells: Vec<u32>,
    map: &BeliefMap,
    spec: &GridSpec,
    gain: Option<(&BlockCounts, f64)>,
) -> FrontierCluster {
    let mut sum = [0.0, 0.0];
    for &c in &cells {
        let (ix, iy) = spec.cell(c as usize);
        let p = spec.cell_center(ix, iy);
        sum[0] += p[0];
        sum[1] += p[1];
    }
    #[allow(clippy::cast_precision_loss)]
    let n = cells.len() as f64;
    let centroid = [sum[0] / n, sum[1] / n];
    // Nearest free neighbour of the cluster to its centroid; ties go to the smaller index.
    let mut best: Option<(f64, usize)> = None;
    for &c in &cells {
        let (ix, iy) = spec.cell(c as usize);
        for (nx, ny) in spec.neighbors8(ix, iy) {
            if map.state_at(nx, ny) != CellState::Free {
                continue;
            }
            let p = spec.cell_center(nx, ny);
            let d = (p[0] - centroid[0]).powi(2) + (p[1] - centroid[1]).powi(2);
            let i = spec.index(nx, ny);
            // Exact ties (symmetric neighbours) go to the smaller index.
            if best.is_none_or(|(bd, bi)| d.total_cmp(&bd).then(i.cmp(&bi)).is_lt()) {
                best = Some((d, i));
            }
        }
    }
    // Every frontier cell has a free neighbour by definition; fall back to the first cell.
    let goal_index = best.map_or(cells[0] as usize, |(_, i)| i);
    let (gx, gy) = spec.cell(goal_index);
    let goal = spec.cell_center(gx, gy);
    #[allow(clippy::cast_possible_truncation)] // index < MAX_CELLS
    let goal_cell = goal_index as u32;
    FrontierCluster {
        length: n * spec.resolution(),
        centroid,
        goal_cell,
        goal,
        gain: gain.map_or(0.0, |(blocks, radius)| unknown_area_within(blocks, spec, goal, radius)),
        cells,
    }
}

/// Unknown area (m²) of the blocks whose centre lies within `radius` of `center`.
///
/// The estimator of A(f): it reads `(2r / block)²` block counts, however large the map is.
pub fn unknown_area_within(
    blocks: &BlockCounts,
    spec: &GridSpec,
    center: [f64; 2],
    radius: f64,
) -> f64 {
    #[allow(clippy::cast_precision_loss)]
    let side = blocks.block_cells() as f64 * spec.resolution();
    let o = spec.origin();
    let bx = (center[0] - o[0]) / side;
    let by = (center[1] - o[1]) / side;
    let rb = radius / side;
    #[allow(clippy::cast_possible_truncation)] // bounded by the map size in blocks
    let (x0, x1, y0, y1) = (
        (bx - rb).floor() as i64,
        (bx + rb).ceil() as i64,
        (by - rb).floor() as i64,
        (by + rb).ceil() as i64,
    );
    let mut unknown = 0u64;
    for y in y0..=y1 {
        for x in x0..=x1 {
            #[allow(clippy::cast_precision_loss)]
            let (cx, cy) = (x as f64 + 0.5 - bx, y as f64 + 0.5 - by);
            if cx * cx + cy * cy > rb * rb {
                continue;
            }
            if let Some(c) = blocks.get(x, y) {
                unknown += u64::from(c.unknown);
            }
        }
    }
    #[allow(clippy::cast_precision_loss)]
    let area = unknown as f64 * spec.cell_area();
    area
}
