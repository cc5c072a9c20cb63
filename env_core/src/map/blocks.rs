//! Per-block counts of cell states, kept up to date from the changed cells.
//!
//! Observations (the ego-centric crop, the whole-map view) and the gain estimate A(f) read
//! counts per block of `k × k` cells instead of the cells themselves, so their cost depends on
//! the number of blocks they look at, never on the map size.

use crate::geometry::GridSpec;

use super::model::CellState;

/// Counts of each [`CellState`] (and of frontier cells) per block of `k × k` cells.
#[derive(Debug, Clone)]
pub struct BlockCounts {
    k: usize,
    blocks_x: usize,
    blocks_y: usize,
    /// `[unknown, free, occupied, uncertain, frontier]` per block, row-major.
    counts: Vec<[u32; 5]>,
    /// Whether each block changed since the last [`BlockCounts::take_dirty`].
    dirty_flag: Vec<bool>,
    /// The blocks that changed, in order of first change.
    dirty: Vec<u32>,
}

/// Index of the frontier count in a block's count array.
pub const FRONTIER_SLOT: usize = 4;

impl BlockCounts {
    /// Blocks of `k` cells covering `spec`; every cell starts unknown.
    pub fn new(spec: &GridSpec, k: usize) -> Self {
        let k = k.max(1);
        let blocks_x = spec.width().div_ceil(k);
        let blocks_y = spec.height().div_ceil(k);
        let mut counts = vec![[0u32; 5]; blocks_x * blocks_y];
        for by in 0..blocks_y {
            for bx in 0..blocks_x {
                let w = (spec.width() - bx * k).min(k);
                let h = (spec.height() - by * k).min(k);
                // Blocks hold at most 2²⁶ cells (the grid limit), far below u32::MAX.
                counts[by * blocks_x + bx][CellState::Unknown as usize] =
                    u32::try_from(w * h).unwrap_or(u32::MAX);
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
            b[from as usize] -= 1;
            b[to as usize] += 1;
            self.touch(i);
        }
    }

    /// Record that cell `(ix, iy)` became (or stopped being) a frontier cell.
    #[inline]
    pub fn set_frontier(&mut self, ix: usize, iy: usize, frontier: bool) {
        let i = (iy / self.k) * self.blocks_x + ix / self.k;
        let b = &mut self.counts[i];
        if frontier {
            b[FRONTIER_SLOT] += 1;
        } else {
            b[FRONTIER_SLOT] -= 1;
        }
        self.touch(i);
    }

    /// Counts of block `(bx, by)`, or `None` off the grid.
    #[inline]
    pub fn get(&self, bx: i64, by: i64) -> Option<&[u32; 5]> {
        let bx = usize::try_from(bx).ok()?;
        let by = usize::try_from(by).ok()?;
        (bx < self.blocks_x && by < self.blocks_y).then(|| &self.counts[by * self.blocks_x + bx])
    }

    /// Number of cells of block `(bx, by)` (edge blocks are smaller).
    pub fn cells_in(&self, bx: usize, by: usize) -> u32 {
        let c = &self.counts[by * self.blocks_x + bx];
        c[0] + c[1] + c[2] + c[3]
    }

    /// All blocks, row-major.
    pub fn as_slice(&self) -> &[[u32; 5]] {
        &self.counts
    }
}
