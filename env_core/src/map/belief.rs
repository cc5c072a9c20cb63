//! The belief grid and the bookkeeping every later stage reads: changed cells, entropy, counts.

use crate::geometry::GridSpec;

use super::blocks::{BlockCounts, BlockLayout, BlockLevel};
use super::model::{CellState, SensorModel, UNKNOWN};

/// Stamp bit: a hit was applied to the cell this step.
const HIT: u32 = 1;
/// Stamp bit: the cell is in this step's changed list.
const RECORDED: u32 = 2;

/// A cell whose log-odds changed this step, with its value before the step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChangedCell {
    /// Flat cell index.
    pub index: u32,
    /// Log-odds before this step's first update of the cell.
    pub before: i16,
}

/// The occupancy belief of a team (or a robot): quantized log-odds per cell.
///
/// Each step opens with [`BeliefMap::begin_step`]. Within a step a cell is updated at most once
/// by misses and at most once by a hit (a hit after a miss still applies, so a wall seen grazing
/// by one beam and head-on by another ends up occupied); every cell whose value changed is
/// recorded once in [`BeliefMap::changed`]. Entropy, state counts and block counts follow every update, so no
/// later stage has to look at a cell the step did not touch.
#[derive(Debug, Clone)]
pub struct BeliefMap {
    spec: GridSpec,
    model: SensorModel,
    logodds: Vec<i16>,
    /// `(epoch << 2) | HIT | RECORDED` of the last update of each cell.
    stamp: Vec<u32>,
    epoch: u32,
    changed: Vec<ChangedCell>,
    entropy: u64,
    state_counts: [u64; CellState::COUNT],
    /// One per [`BlockLevel`], in [`BlockLevel::ALL`] order.
    blocks: Vec<BlockCounts>,
    /// Lower clamp of the log-odds (cached from the model for the fast path).
    l_min: i16,
}

impl BeliefMap {
    /// An all-unknown map, keeping block counts at the sizes of `layout`.
    pub fn new(spec: GridSpec, model: SensorModel, layout: BlockLayout) -> Self {
        let n = spec.len();
        let blocks =
            BlockLevel::ALL.iter().map(|&l| BlockCounts::new(&spec, layout.cells(l))).collect();
        let model_l_min = model.bounds().0;
        let mut map = Self {
            spec,
            model,
            logodds: vec![UNKNOWN; n],
            stamp: vec![0; n],
            epoch: 1,
            changed: Vec::new(),
            entropy: 0,
            state_counts: [0; CellState::COUNT],
            blocks,
            l_min: model_l_min,
        };
        map.reset();
        map
    }

    /// Forget everything: all cells unknown.
    pub fn reset(&mut self) {
        self.logodds.fill(UNKNOWN);
        self.stamp.fill(0);
        self.epoch = 1;
        self.changed.clear();
        let n = self.spec.len() as u64;
        self.entropy = n * self.model.unknown_entropy();
        self.state_counts = [n, 0, 0, 0];
        for b in &mut self.blocks {
            *b = BlockCounts::new(&self.spec, b.block_cells());
        }
    }

    /// Start a new step: the changed-cell list empties.
    pub fn begin_step(&mut self) {
        self.changed.clear();
        self.epoch += 1;
        if self.epoch >= (1 << 30) {
            // Stamps hold 30-bit epochs; after 2³⁰ steps start over (never in practice).
            self.stamp.fill(0);
            self.epoch = 1;
        }
    }

    /// Apply one sensor reading to cell `index`: `occupied` for a beam end-point, else a miss.
    // Measured: without forcing, the call stays out of line in the lidar's loop.
    #[allow(clippy::inline_always)]
    #[inline(always)]
    pub fn observe(&mut self, index: usize, occupied: bool) {
        // Fast path, inlined into the lidar's walk: a miss on a cell already at the lower
        // clamp changes nothing, whatever else the step did to it (the common case once an
        // area is mapped).
        if !occupied && self.logodds[index] == self.l_min {
            return;
        }
        self.observe_update(index, occupied);
    }

    #[inline(never)]
    fn observe_update(&mut self, index: usize, occupied: bool) {
        let tag = self.stamp[index];
        let fresh = tag >> 2 != self.epoch;
        if !fresh && (!occupied || tag & HIT != 0) {
            return;
        }
        let before = self.logodds[index];
        let after = self.model.update(before, occupied);
        let mut new_tag = (self.epoch << 2) | if occupied { HIT } else { 0 };
        if after != before {
            if fresh || tag & RECORDED == 0 {
                // The first change of the step: `before` is the value the step started with.
                #[allow(clippy::cast_possible_truncation)] // index < MAX_CELLS = 2²⁶
                self.changed.push(ChangedCell { index: index as u32, before });
            }
            new_tag |= RECORDED;
            self.apply(index, before, after);
        } else if !fresh {
            new_tag |= tag & RECORDED;
        }
        self.stamp[index] = new_tag;
    }

    #[inline]
    fn apply(&mut self, index: usize, before: i16, after: i16) {
        self.logodds[index] = after;
        self.entropy = self.entropy - self.model.entropy(before) + self.model.entropy(after);
        let (from, to) = (self.model.state(before), self.model.state(after));
        if from != to {
            self.state_counts[from as usize] -= 1;
            self.state_counts[to as usize] += 1;
            let (ix, iy) = self.spec.cell(index);
            for b in &mut self.blocks {
                b.transition(ix, iy, from, to);
            }
        }
    }

    /// Set cell `index` to `value`, a log-odds of another map of the same model (a map merge),
    /// with the bookkeeping of an observation: the changed-cell list (once per step, with the
    /// value before the step), entropy, state and block counts. Returns whether the cell
    /// changed.
    pub fn adopt(&mut self, index: usize, value: i16) -> bool {
        let before = self.logodds[index];
        if value == before {
            return false;
        }
        let tag = self.stamp[index];
        let fresh = tag >> 2 != self.epoch;
        if fresh || tag & RECORDED == 0 {
            #[allow(clippy::cast_possible_truncation)] // index < MAX_CELLS = 2²⁶
            self.changed.push(ChangedCell { index: index as u32, before });
        }
        self.stamp[index] = (self.epoch << 2) | RECORDED | if fresh { 0 } else { tag & HIT };
        self.apply(index, before, value);
        true
    }

    /// Record a change of a cell's frontier membership in the block counts.
    pub fn record_frontier(&mut self, index: usize, frontier: bool) {
        let (ix, iy) = self.spec.cell(index);
        for b in &mut self.blocks {
            b.set_frontier(ix, iy, frontier);
        }
    }

    /// Cells whose log-odds this step changed, each once, in order of their first change, with
    /// their value before the step. Cells a beam crossed without changing them (free cells
    /// already at the clamp, say) are not listed: nothing downstream needs them.
    pub fn changed(&self) -> &[ChangedCell] {
        &self.changed
    }

    /// The grid.
    pub fn spec(&self) -> &GridSpec {
        &self.spec
    }
    /// The sensor model.
    pub fn model(&self) -> &SensorModel {
        &self.model
    }
    /// Log-odds of every cell, row-major, [`UNKNOWN`] for never-observed cells.
    pub fn logodds(&self) -> &[i16] {
        &self.logodds
    }
    /// State of cell `index`.
    #[inline]
    pub fn state(&self, index: usize) -> CellState {
        self.model.state(self.logodds[index])
    }
    /// State of cell `(ix, iy)`.
    #[inline]
    pub fn state_at(&self, ix: usize, iy: usize) -> CellState {
        self.state(self.spec.index(ix, iy))
    }
    /// Whether cell `(ix, iy)` is free.
    #[inline]
    pub fn is_free(&self, ix: usize, iy: usize) -> bool {
        self.state_at(ix, iy) == CellState::Free
    }

    /// Total entropy in fixed point (2⁻³² bit), maintained incrementally.
    pub fn entropy_fixed(&self) -> u64 {
        self.entropy
    }
    /// Total entropy in bits.
    pub fn entropy_bits(&self) -> f64 {
        fixed_to_bits(self.entropy)
    }
    /// Entropy recomputed from every cell (O(map): for tests and checks, never in the step).
    pub fn recompute_entropy_fixed(&self) -> u64 {
        self.logodds.iter().map(|&l| self.model.entropy(l)).sum()
    }
    /// Number of cells in each state, `[unknown, free, occupied, uncertain]`.
    pub fn state_counts(&self) -> [u64; CellState::COUNT] {
        self.state_counts
    }
    /// Hand over the blocks of `level` that changed since the last call (see
    /// [`BlockCounts::take_dirty`]).
    pub fn take_dirty_blocks(&mut self, level: BlockLevel, into: &mut Vec<u32>) {
        self.blocks[level.slot()].take_dirty(into);
    }

    /// Block counts of `level`.
    pub fn blocks(&self, level: BlockLevel) -> &BlockCounts {
        &self.blocks[level.slot()]
    }
}

/// Fixed-point entropy (2⁻³² bit) to bits.
pub fn fixed_to_bits(fixed: u64) -> f64 {
    #[allow(clippy::cast_precision_loss)] // a sum of ≤ 2²⁶ one-bit cells: exact to 2⁻²⁶ bit
    let bits = fixed as f64 / super::model::ENTROPY_ONE_BIT as f64;
    bits
}

/// `before − after` of two fixed-point entropies, in bits (negative when entropy rose).
pub fn entropy_difference_bits(before: u64, after: u64) -> f64 {
    if before >= after {
        fixed_to_bits(before - after)
    } else {
        -fixed_to_bits(after - before)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::MapConfig;
    use proptest::prelude::*;

    fn map() -> BeliefMap {
        let spec = GridSpec::new(16, 12, 0.1, [0.0, 0.0]).unwrap();
        let layout = BlockLayout { crop: 4, global: 5, gain: 3, plan: 4, route: 5 };
        BeliefMap::new(spec, SensorModel::new(&MapConfig::default()), layout)
    }

    #[test]
    fn a_cell_is_recorded_once_per_step_and_hits_override_misses() {
        let mut m = map();
        m.begin_step();
        m.observe(5, false);
        m.observe(5, false);
        m.observe(5, true);
        m.observe(5, true);
        assert_eq!(m.changed().len(), 1);
        assert_eq!(m.changed()[0], ChangedCell { index: 5, before: UNKNOWN });
        let expected = m.model().update(m.model().update(UNKNOWN, false), true);
        assert_eq!(m.logodds()[5], expected, "one miss then one hit");
        m.begin_step();
        assert!(m.changed().is_empty());
        // Clamped free cells do not change, so they are not listed.
        let mut l = UNKNOWN;
        for _ in 0..100 {
            m.begin_step();
            m.observe(7, false);
            l = m.model().update(l, false);
        }
        assert_eq!(m.logodds()[7], l);
        m.begin_step();
        m.observe(7, false);
        assert!(m.changed().is_empty(), "a clamped cell is unchanged by another miss");
        m.observe(7, true);
        assert_eq!(m.changed(), &[ChangedCell { index: 7, before: l }], "a hit after a no-op miss");
    }

    proptest! {
        #[test]
        fn incremental_entropy_and_counts_match_recomputation(
            steps in proptest::collection::vec(
                proptest::collection::vec((0usize..192, any::<bool>()), 0..60), 1..12)
        ) {
            let mut m = map();
            for step in steps {
                m.begin_step();
                for (i, hit) in step {
                    m.observe(i, hit);
                }
                prop_assert_eq!(m.entropy_fixed(), m.recompute_entropy_fixed());
                let mut counts = [0u64; 4];
                for i in 0..m.spec().len() {
                    counts[m.state(i) as usize] += 1;
                }
                prop_assert_eq!(m.state_counts(), counts);
                for level in BlockLevel::ALL {
                    let mut total = [0u64; 4];
                    for c in m.blocks(level).as_slice() {
                        for s in CellState::ALL {
                            total[s as usize] += u64::from(c.of(s));
                        }
                    }
                    prop_assert_eq!(total, counts);
                }
            }
        }
    }
}
