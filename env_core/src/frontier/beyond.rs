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
//! **Cost bound.** A flood stays within its disc, at most π r²/res² cells (r = the gain
//! radius), and fills it a run of cells at a time (a scanline fill over bitsets, 64 cells a
//! word): its cost is the runs it fills times the words they span, at most the disc's rows ×
//! its words per row × the runs per row. A frontier's flood is re-run only when the frontier
//! changed (its cells or goal) or a cell entered or left the space beyond the safe region in a
//! block overlapping its disc this step; otherwise last step's value is exact and reused. So a
//! step floods the frontiers near the robots' scans, never the map.

use crate::geometry::GridSpec;
use crate::map::{BeliefMap, CellState};

use super::{FrontierCluster, FrontierClusters};

/// Keeps A(f) of the safe-region model for the clusters of the safe grid (module docs).
#[derive(Debug, Clone)]
pub struct BeyondSafeGain {
    /// Per cell: whether it lies beyond the safe region ([`is_beyond`]), kept from the changed
    /// cells of both maps.
    beyond: CellBits,
    /// Half-widths of the gain disc per row offset, cells (`spans[|dy|]`), for `span_radius`.
    spans: Vec<usize>,
    span_radius: f64,
    /// The cells of the current flood (cleared after each, from `filled`).
    visited: CellBits,
    /// Seed cells `(x, y)` of the flood and the runs `(y, x0, x1)` it filled.
    stack: Vec<(u32, u32)>,
    filled: Vec<(u32, u32, u32)>,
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
            beyond: CellBits::new(spec.width(), spec.height()),
            spans: Vec::new(),
            span_radius: f64::NAN,
            visited: CellBits::new(spec.width(), spec.height()),
            stack: Vec::new(),
            filled: Vec::new(),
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
        self.beyond.clear();
        self.visited.clear();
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
                let (ix, iy) = map.spec().cell(i);
                if self.beyond.get(ix, iy) != now {
                    self.beyond.set(ix, iy, now);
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
        let disc = Disc {
            spans: &self.spans,
            goal: spec.cell(cluster.goal_cell as usize),
            width: spec.width(),
        };
        self.stack.clear();
        self.stack.extend(cluster.cells.iter().map(|&c| {
            let (x, y) = spec.cell(c as usize);
            cell_u32(x, y)
        }));
        let cells =
            span_fill(&self.beyond, &mut self.visited, &disc, &mut self.stack, &mut self.filled);
        for &(y, x0, x1) in &self.filled {
            self.visited.fill(y as usize, x0 as usize, x1 as usize, false);
        }
        #[allow(clippy::cast_precision_loss)] // ≤ 2²⁶ cells
        let area = cells as f64 * spec.cell_area();
        area
    }
}

/// The gain disc about a goal cell: row `y` admits the cells `x` of [`Disc::row`].
struct Disc<'a> {
    /// Half-widths per row offset ([`BeyondSafeGain::set_spans`]).
    spans: &'a [usize],
    goal: (usize, usize),
    width: usize,
}

impl Disc<'_> {
    /// The first and last cell of row `y` within the disc and the grid, if any.
    fn row(&self, y: usize) -> Option<(usize, usize)> {
        let (gx, gy) = self.goal;
        let half = *self.spans.get(y.abs_diff(gy))?;
        Some((gx.saturating_sub(half), (gx + half).min(self.width - 1)))
    }
}

/// A cell's coordinates as stored on the flood's stack.
#[allow(clippy::cast_possible_truncation)] // grid sides ≤ MAX_CELLS < 2³²
fn cell_u32(x: usize, y: usize) -> (u32, u32) {
    (x as u32, y as u32)
}

/// One bit per cell, each row padded to whole 64-bit words, so a flood reads and marks runs of
/// cells a word at a time.
#[derive(Debug, Clone)]
struct CellBits {
    words: Vec<u64>,
    /// Words per row.
    stride: usize,
}

impl CellBits {
    fn new(width: usize, height: usize) -> Self {
        let stride = width.div_ceil(64).max(1);
        Self { words: vec![0; stride * height], stride }
    }

    fn get(&self, x: usize, y: usize) -> bool {
        self.words[y * self.stride + x / 64] >> (x % 64) & 1 == 1
    }

    fn set(&mut self, x: usize, y: usize, value: bool) {
        let (w, bit) = (y * self.stride + x / 64, 1u64 << (x % 64));
        if value {
            self.words[w] |= bit;
        } else {
            self.words[w] &= !bit;
        }
    }

    /// Word `k` of row `y`.
    fn word(&self, y: usize, k: usize) -> u64 {
        self.words[y * self.stride + k]
    }

    /// Set cells `x0..=x1` of row `y` to `value`.
    fn fill(&mut self, y: usize, x0: usize, x1: usize, value: bool) {
        for k in x0 / 64..=x1 / 64 {
            let mask = span_mask(k, x0, x1);
            let w = &mut self.words[y * self.stride + k];
            if value {
                *w |= mask;
            } else {
                *w &= !mask;
            }
        }
    }

    fn clear(&mut self) {
        self.words.fill(0);
    }
}

/// The bits of word `k` that hold cells `x0..=x1`.
fn span_mask(k: usize, x0: usize, x1: usize) -> u64 {
    let lo = x0.saturating_sub(64 * k).min(64);
    let hi = (x1 + 1).saturating_sub(64 * k).min(64);
    let below = |n: usize| if n >= 64 { u64::MAX } else { (1u64 << n) - 1 };
    below(hi) & !below(lo)
}

/// Scanline flood: the cells of `open` (not yet in `visited`) 4-connected to the seeds on
/// `stack` through such cells, all within `disc` (seeds outside it are dropped). Each seed is widened to the whole run of open
/// cells of its row (a word at a time), the run marked in `visited` and kept in `filled`
/// (`(y, x0, x1)`), and one seed pushed per open run of the rows above and below it over the
/// run's columns. Returns the number of cells filled.
fn span_fill(
    open: &CellBits,
    visited: &mut CellBits,
    disc: &Disc<'_>,
    stack: &mut Vec<(u32, u32)>,
    filled: &mut Vec<(u32, u32, u32)>,
) -> usize {
    let free = |v: &CellBits, y: usize, k: usize| open.word(y, k) & !v.word(y, k);
    filled.clear();
    let mut cells = 0;
    let height = open.words.len() / open.stride;
    while let Some((x, y)) = stack.pop() {
        let (x, y) = (x as usize, y as usize);
        let Some((lo, hi)) = disc.row(y) else { continue };
        if !(lo..=hi).contains(&x) || !open.get(x, y) || visited.get(x, y) {
            continue;
        }
        // The run through x: the nearest closed cell on either side, clamped to the disc.
        let (mut k, b) = (x / 64, x % 64);
        let mut closed = !free(visited, y, k) & span_mask(0, 0, b);
        let x0 = loop {
            if closed != 0 {
                break (k * 64 + 64 - closed.leading_zeros() as usize).max(lo);
            }
            if k * 64 <= lo {
                break lo;
            }
            k -= 1;
            closed = !free(visited, y, k);
        };
        k = x / 64;
        closed = !free(visited, y, k) & !span_mask(0, 0, b);
        let x1 = loop {
            if closed != 0 {
                break (k * 64 + closed.trailing_zeros() as usize - 1).min(hi);
            }
            if (k + 1) * 64 > hi {
                break hi;
            }
            k += 1;
            closed = !free(visited, y, k);
        };
        visited.fill(y, x0, x1, true);
        let ((x0_32, y32), (x1_32, _)) = (cell_u32(x0, y), cell_u32(x1, y));
        filled.push((y32, x0_32, x1_32));
        cells += x1 - x0 + 1;
        for ny in [y.wrapping_sub(1), y + 1] {
            if ny >= height {
                continue;
            }
            let Some((nlo, nhi)) = disc.row(ny) else { continue };
            let (a, b) = (x0.max(nlo), x1.min(nhi));
            if a > b {
                continue;
            }
            // One seed per run of open cells in a..=b: its first cell.
            let mut carry = 0;
            for k in a / 64..=b / 64 {
                let m = free(visited, ny, k) & span_mask(k, a, b);
                let mut starts = m & !(m << 1 | carry);
                carry = m >> 63;
                while starts != 0 {
                    let bit = starts.trailing_zeros() as usize;
                    stack.push(cell_u32(k * 64 + bit, ny));
                    starts &= starts - 1;
                }
            }
        }
    }
    cells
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The flood cell by cell: a breadth-first search over 4-neighbours.
    fn cell_flood(open: &[bool], width: usize, disc: &Disc<'_>, seeds: &[(u32, u32)]) -> usize {
        let height = open.len() / width;
        let inside =
            |x: usize, y: usize| disc.row(y).is_some_and(|(lo, hi)| (lo..=hi).contains(&x));
        let mut seen = vec![false; open.len()];
        let mut queue: Vec<(usize, usize)> = Vec::new();
        for &(x, y) in seeds {
            let (x, y) = (x as usize, y as usize);
            if open[y * width + x] && inside(x, y) && !seen[y * width + x] {
                seen[y * width + x] = true;
                queue.push((x, y));
            }
        }
        let mut head = 0;
        while head < queue.len() {
            let (x, y) = queue[head];
            head += 1;
            let near = [(x.wrapping_sub(1), y), (x + 1, y), (x, y.wrapping_sub(1)), (x, y + 1)];
            for (nx, ny) in near.into_iter().filter(|&(nx, ny)| nx < width && ny < height) {
                let i = ny * width + nx;
                if open[i] && inside(nx, ny) && !seen[i] {
                    seen[i] = true;
                    queue.push((nx, ny));
                }
            }
        }
        queue.len()
    }

    proptest! {
        /// Widths around the word size (a run ending on, or crossing, a word boundary) and
        /// discs cut by the grid's edges.
        #[test]
        fn the_scanline_flood_fills_what_a_cell_by_cell_flood_does(
            width in prop::sample::select(vec![1usize, 5, 63, 64, 65, 127, 128, 130, 200]),
            height in 1usize..40,
            density in 0.3f64..0.95,
            bits in proptest::collection::vec(0.0f64..1.0, 200 * 40),
            goal in (0.0f64..1.0, 0.0f64..1.0),
            half in proptest::collection::vec(0usize..150, 1..40),
            seeds in proptest::collection::vec((0.0f64..1.0, 0.0f64..1.0), 1..6),
        ) {
            let open: Vec<bool> = bits[..width * height].iter().map(|&b| b < density).collect();
            let mut grid = CellBits::new(width, height);
            for (i, &o) in open.iter().enumerate() {
                grid.set(i % width, i / width, o);
            }
            // Any non-increasing half-widths make a disc-like (convex in x per row) region.
            let mut spans = half;
            spans.sort_unstable_by(|a, b| b.cmp(a));
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss, clippy::cast_precision_loss)]
            let at = |f: f64, n: usize| ((f * n as f64) as usize).min(n - 1);
            let disc = Disc { spans: &spans, goal: (at(goal.0, width), at(goal.1, height)), width };
            let seeds: Vec<(u32, u32)> =
                seeds.iter().map(|&(x, y)| cell_u32(at(x, width), at(y, height))).collect();
            let want = cell_flood(&open, width, &disc, &seeds);
            let mut visited = CellBits::new(width, height);
            let (mut stack, mut filled) = (seeds.clone(), Vec::new());
            let got = span_fill(&grid, &mut visited, &disc, &mut stack, &mut filled);
            prop_assert_eq!(got, want);
            let marked: usize = visited.words.iter().map(|w| w.count_ones() as usize).sum();
            prop_assert_eq!(marked, want, "visited marks exactly the filled cells");
            for &(y, x0, x1) in &filled {
                visited.fill(y as usize, x0 as usize, x1 as usize, false);
            }
            prop_assert!(visited.words.iter().all(|&w| w == 0), "clearing the runs clears the flood");
        }
    }

    #[test]
    fn span_masks_cover_exactly_the_cells_of_each_word() {
        assert_eq!(span_mask(0, 0, 63), u64::MAX);
        assert_eq!(span_mask(0, 3, 5), 0b111_000);
        assert_eq!(span_mask(1, 60, 70), 0b111_1111);
        assert_eq!(span_mask(0, 60, 70), 0xF << 60);
        assert_eq!(span_mask(2, 60, 70), 0);
    }
}
