//! Per-block counts of cell states, kept up to date from the changed cells.
//!
//! Observations (the ego-centric crop, the whole-map view) and the gain estimate A(f) read
//! counts per block of `k × k` cells instead of the cells themselves, so their cost depends on
//! the number of blocks they look at, never on the map size.

use crate::config::Config;
use crate::geometry::GridSpec;

use super::model::CellState;

/// The block sizes a belief map keeps counts for, each read by one consumer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BlockLevel {
    /// One pixel of the ego-centric crop (`observation.crop_resolution`).
    Crop,
    /// One pixel of the whole-map view (`observation.global_size` pixels across the map).
    Global,
    /// The unit of the gain estimate A(f): about 8 blocks across the gain radius.
    Gain,
    /// The navigation planning grid: blocks of about half a robot radius.
    Plan,
    /// The coarse route grid: blocks of at least a robot diameter (Keidar & Kaminka's
    /// robot-sized planning cells), for long-range route costs.
    Route,
}

impl BlockLevel {
    /// Every level, in storage order.
    pub const ALL: [BlockLevel; 5] =
        [Self::Crop, Self::Global, Self::Gain, Self::Plan, Self::Route];

    pub(crate) fn slot(self) -> usize {
        self as usize
    }
}

/// Side in cells of the blocks of each [`BlockLevel`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BlockLayout {
    /// [`BlockLevel::Crop`].
    pub crop: usize,
    /// [`BlockLevel::Global`].
    pub global: usize,
    /// [`BlockLevel::Gain`].
    pub gain: usize,
    /// [`BlockLevel::Plan`].
    pub plan: usize,
    /// [`BlockLevel::Route`].
    pub route: usize,
}

impl BlockLayout {
    /// Blocks of `k` cells at every level (tests and small tools).
    pub fn uniform(k: usize) -> Self {
        Self { crop: k, global: k, gain: k, plan: k, route: k }
    }

    /// The block sizes a scenario's consumers need on a grid of `spec`.
    pub fn for_scenario(config: &Config, spec: &GridSpec) -> Self {
        let res = spec.resolution();
        let global = spec.width().max(spec.height()).div_ceil(config.observation.global_size);
        // Gain blocks: about 8 blocks across the gain radius bounds A(f) to ~200 block reads.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let gain = ((config.gain_radius() / 8.0 / res).round() as usize).max(1);
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let plan = ((config.robot.radius / 2.0 / res).floor() as usize).max(1);
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let route = ((2.0 * config.robot.radius / res - 1e-9).ceil() as usize).max(plan);
        Self { crop: config.crop_block_cells(), global: global.max(1), gain, plan, route }
    }

    /// The block side of `level`.
    pub fn cells(&self, level: BlockLevel) -> usize {
        match level {
            BlockLevel::Crop => self.crop,
            BlockLevel::Global => self.global,
            BlockLevel::Gain => self.gain,
            BlockLevel::Plan => self.plan,
            BlockLevel::Route => self.route,
        }
    }
}

/// What one block holds: cells of each [`CellState`], and frontier cells.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CellCounts {
    /// Unknown cells.
    pub unknown: u32,
    /// Free cells.
    pub free: u32,
    /// Occupied cells.
    pub occupied: u32,
    /// Uncertain cells (observed, between the thresholds).
    pub uncertain: u32,
    /// Frontier cells (also counted as unknown).
    pub frontier: u32,
}

impl CellCounts {
    /// Cells in state `s`.
    #[inline]
    pub fn of(&self, s: CellState) -> u32 {
        match s {
            CellState::Unknown => self.unknown,
            CellState::Free => self.free,
            CellState::Occupied => self.occupied,
            CellState::Uncertain => self.uncertain,
        }
    }

    #[inline]
    fn of_mut(&mut self, s: CellState) -> &mut u32 {
        match s {
            CellState::Unknown => &mut self.unknown,
            CellState::Free => &mut self.free,
            CellState::Occupied => &mut self.occupied,
            CellState::Uncertain => &mut self.uncertain,
        }
    }

    /// Cells in the block (edge blocks are smaller).
    pub fn cells(&self) -> u32 {
        self.unknown + self.free + self.occupied + self.uncertain
    }
}

/// Counts of each [`CellState`] (and of frontier cells) per block of `k × k` cells.
#[derive(Debug, Clone)]
pub struct BlockCounts {
    k: usize,
    blocks_x: usize,
    blocks_y: usize,
    /// Per block, row-major.
    counts: Vec<CellCounts>,
    /// Whether each block changed since the last [`BlockCounts::take_dirty`].
    dirty_flag: Vec<bool>,
    /// The blocks that changed, in order of first change.
    dirty: Vec<u32>,
}

impl BlockCounts {
    /// Blocks of `k` cells covering `spec`; every cell starts unknown.
    pub fn new(spec: &GridSpec, k: usize) -> Self {
        let k = k.max(1);
        let blocks_x = spec.width().div_ceil(k);
        let blocks_y = spec.height().div_ceil(k);
        let mut counts = vec![CellCounts::default(); blocks_x * blocks_y];
        for by in 0..blocks_y {
            for bx in 0..blocks_x {
                let w = (spec.width() - bx * k).min(k);
                let h = (spec.height() - by * k).min(k);
                // Blocks hold at most 2²⁶ cells (the grid limit), far below u32::MAX.
                counts[by * blocks_x + bx].unknown = u32::try_from(w * h).unwrap_or(u32::MAX);
            }
        }
        let n = blocks_x * blocks_y;
        // Every block starts dirty: whoever caches an image of the counts paints it all once.
        #[allow(clippy::cast_possible_truncation)] // blocks ≤ MAX_CELLS = 2²⁶
        let dirty = (0..n as u32).collect();
        Self { k, blocks_x, blocks_y, counts, dirty_flag: vec![true; n], dirty }
    }

    #[inline]
    fn touch(&mut self, b: usize) {
        if !self.dirty_flag[b] {
            self.dirty_flag[b] = true;
            #[allow(clippy::cast_possible_truncation)]
            self.dirty.push(b as u32);
        }
    }

    /// The blocks whose counts changed since the last call (all blocks after construction);
    /// the list is handed over and emptied.
    pub fn take_dirty(&mut self, into: &mut Vec<u32>) {
        into.clear();
        std::mem::swap(into, &mut self.dirty);
        for &b in into.iter() {
            self.dirty_flag[b as usize] = false;
        }
    }

    /// Side of a block in cells.
    pub fn block_cells(&self) -> usize {
        self.k
    }
    /// Blocks along x.
    pub fn blocks_x(&self) -> usize {
        self.blocks_x
    }
    /// Blocks along y.
    pub fn blocks_y(&self) -> usize {
        self.blocks_y
    }

    /// Record that cell `(ix, iy)` went from state `from` to state `to`.
    #[inline]
    pub fn transition(&mut self, ix: usize, iy: usize, from: CellState, to: CellState) {
        if from != to {
            let i = (iy / self.k) * self.blocks_x + ix / self.k;
            let b = &mut self.counts[i];
            *b.of_mut(from) -= 1;
            *b.of_mut(to) += 1;
            self.touch(i);
        }
    }

    /// Record that cell `(ix, iy)` became (or stopped being) a frontier cell.
    #[inline]
    pub fn set_frontier(&mut self, ix: usize, iy: usize, frontier: bool) {
        let i = (iy / self.k) * self.blocks_x + ix / self.k;
        let b = &mut self.counts[i];
        if frontier {
            b.frontier += 1;
        } else {
            b.frontier -= 1;
        }
        self.touch(i);
    }

    /// Counts of block `(bx, by)`, or `None` off the grid.
    #[inline]
    pub fn get(&self, bx: i64, by: i64) -> Option<&CellCounts> {
        let bx = usize::try_from(bx).ok()?;
        let by = usize::try_from(by).ok()?;
        (bx < self.blocks_x && by < self.blocks_y).then(|| &self.counts[by * self.blocks_x + bx])
    }

    /// All blocks, row-major.
    pub fn as_slice(&self) -> &[CellCounts] {
        &self.counts
    }
}
