//! Fast Frontier Detector (Keidar & Kaminka 2014, §4, Algorithms 4.1–4.5).
//!
//! Per scan: the readings' end-points are sorted by polar angle around the robot (Alg. 4.2,
//! without `atan2`: by half-plane, then by cross product), joined by Bresenham lines into a
//! contour (Alg. 4.3), and the contour is scanned in order for runs of new frontier cells
//! (Alg. 4.4). Maintenance (Alg. 4.5) keeps a *grid of frontier indices* (one `u32` per cell,
//! `u32::MAX` = none, so index 0 is an ordinary frontier) and a *frontier database* (index →
//! ordered cells): an eliminated cell splits its frontier into the part before it and the part
//! after it, both kept in order; a new frontier touching old ones is merged with them.
//!
//! # Two modes
//!
//! - [`FfdMode::Paper`] (`ffd_paper`): the letter of the paper. It is **not exact** in this
//!   simulator: the published proofs assume every cell whose frontier status changes lies on the
//!   contour (new frontiers) or inside the readings' bounding box (eliminations). Regimes where
//!   that fails, each pinned by a regression test in `tests/detectors_ffd.rs`:
//!   1. *Interior gaps*: beams sparser than cells at long range leave unknown cells between
//!      free beam cells, well inside the contour; they are frontier cells by the definition and
//!      the contour never visits them (missed frontiers).
//!   2. *Max-range beams*: a beam with no return ends on a free cell; the frontier is the
//!      unknown ring just beyond the end-points, while the chords between consecutive end-points
//!      run inside the seen disc (missed frontiers).
//!   3. *Limited field of view*: the contour is an open arc of end-points; the frontiers along
//!      the two edges of the view wedge, near the robot, are neither on it nor (with the robot
//!      outside the readings' box) inside the active area (missed and stale frontiers).
//!   4. *Cells turning non-free next to a frontier*: a noisy short return puts a hit on a free
//!      cell; a frontier cell whose only free neighbour that was can lie one cell outside the
//!      readings' box, and is never re-tested (stale frontier).
//! - [`FfdMode::Exact`] (the `ffd` backend): the same algorithm plus one deviation that makes it
//!   exact. The active area is not the readings' bounding box but the cells whose *state*
//!   changed this step (from `DetectorInput::changed`) plus their one-cell ring, which is
//!   exactly the set of cells whose frontier status can have changed (a cell's status depends
//!   on its own state and its 4 edge-neighbours' only). Every cell of it is re-tested: an indexed cell
//!   that is no longer a frontier is eliminated (split), a frontier cell that is neither indexed
//!   nor found on the contour is *completed* (grouped into runs of 8-adjacent cells and stored
//!   like a contour frontier). Cost: 5 × the state-changed cells, proportional to the scan and
//!   smaller than the paper's box (which is O(range²) cells). The contour stage is kept, so its
//!   frontiers keep the paper's contour order; [`FfdDetector::stats`] counts how many new cells
//!   each source found.
//!
//! # Smaller deviations (both modes)
//!
//! - Readings are sorted in the robot's frame starting from straight behind the robot, so a
//!   limited field of view yields one arc (sorted from a fixed world axis, an arc crossing that
//!   axis would be cut in two and joined across the blind side). A 360° scan's contour is
//!   closed (last → first), and a frontier run crossing the closing point is one frontier.
//! - "Visited before" (Alg. 4.4 line 10) is "already has a frontier index, or already in a new
//!   run this step": in our map an unknown cell has never been scanned, so the paper's
//!   sensor-visit count adds nothing to the definition. Under the paper's expanded definition a
//!   visited cell is not a frontier cell, so a run never continues through one.
//! - The first contour point, when a frontier cell, is added to the frontier it opens (Alg. 4.4
//!   line 5 only creates it).
//! - "Overlaps" (Alg. 4.5 line 13) is 8-adjacency: new cells are never indexed, so they cannot
//!   share a cell with an old frontier. A new frontier touching several old ones merges them
//!   all into the largest (smaller ones are relabelled: O(smaller)).
//! - A split relabels the smaller half (the other keeps the index; positions are stored relative
//!   to a per-frontier base, so no cell of the kept half is touched). Empty halves are dropped.
//! - Several robots: each scan has its own contour; eliminations and storing follow all
//!   extractions of the step (exact mode) or each scan (paper mode, Alg. 4.1 once per scan).

use std::cmp::Ordering;

use crate::config::DetectorKind;
use crate::geometry::GridSpec;
use crate::map::BeliefMap;
use crate::sensor::Scan;

use super::{is_frontier_cell, DetectorInput, FrontierDetector, FrontierSet};

/// "No frontier" in the grid of frontier indices (index 0 is a frontier like any other).
const NONE: u32 = u32::MAX;
/// A stretch of contour cells that are not frontier cells.
const GAP: u32 = u32::MAX;
/// Stamp bit: the cell is in a new frontier run this update.
const FOUND: u32 = 1;
/// Stamp bit: the cell was re-tested by the active-area pass this update.
const TESTED: u32 = 2;

/// Which FFD variant runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FfdMode {
    /// Paper algorithm plus the changed-cell active area: exact after every step.
    Exact,
    /// The letter of the paper (bounding-box active area): fast, not exact here.
    Paper,
}

/// Counters of what the detector did since the last reset.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FfdStats {
    /// Contour cells scanned by the 1-D extraction.
    pub contour_cells: u64,
    /// New frontier cells found on the contour.
    pub from_contour: u64,
    /// New frontier cells found by the exact mode's active-area pass (missed by the contour).
    pub completed: u64,
    /// Frontier cells eliminated.
    pub eliminated: u64,
    /// Frontiers merged into another one.
    pub merges: u64,
}

#[derive(Debug, Clone, Default)]
struct Frontier {
    cells: Vec<u32>,
    /// `pos[c] - base` (wrapping) is the position of cell `c` in `cells`.
    base: u32,
}

#[derive(Debug, Clone, Copy)]
struct Reading {
    /// End-point relative to the robot, in the robot frame turned by π (sort key).
    v: [f64; 2],
    cell: (i64, i64),
}

/// Fast Frontier Detector: contour of the readings, 1-D extraction, frontier database.
#[derive(Debug, Clone)]
pub struct FfdDetector {
    mode: FfdMode,
    /// Grid of frontier indices.
    index: Vec<u32>,
    /// Position of each indexed cell in its frontier (relative to the frontier's base).
    pos: Vec<u32>,
    /// Frontier database: index → cells in order (empty = index free).
    db: Vec<Frontier>,
    free_ids: Vec<u32>,
    /// `(epoch << 2) | FOUND | TESTED`.
    stamp: Vec<u32>,
    epoch: u32,
    readings: Vec<Reading>,
    /// `(cos, sin)` of each beam offset, for the offsets in `trig_of` (computed once, not per
    /// beam per step).
    trig: Vec<[f64; 2]>,
    trig_of: Vec<f64>,
    /// The beams in the polar order of their directions, when no two share a direction (then
    /// every scan with positive ranges has its end-points in this order: the sort is done once).
    beam_order: Option<Vec<u32>>,
    contour: Vec<u32>,
    run_cells: Vec<u32>,
    runs: Vec<(usize, usize)>,
    completion: Vec<u32>,
    touched: Vec<u32>,
    stats: FfdStats,
}

/// Half-plane of a vector: 0 for the zero vector, 1 for angles in [0, π), 2 for [π, 2π).
fn half(v: [f64; 2]) -> u8 {
    if v[0] == 0.0 && v[1] == 0.0 {
        0
    } else if v[1] > 0.0 || (v[1] == 0.0 && v[0] > 0.0) {
        1
    } else {
        2
    }
}

/// Total order by polar angle in [0, 2π), without `atan2`: half-plane first, then the sign of
/// the cross product (a strict weak order within a half-plane, unlike over the full circle),
/// then length. The zero vector comes first.
pub fn polar_cmp(a: [f64; 2], b: [f64; 2]) -> Ordering {
    half(a).cmp(&half(b)).then_with(|| {
        let cross = a[0] * b[1] - a[1] * b[0];
        if cross > 0.0 {
            Ordering::Less
        } else if cross < 0.0 {
            Ordering::Greater
        } else {
            (a[0] * a[0] + a[1] * a[1]).total_cmp(&(b[0] * b[0] + b[1] * b[1]))
        }
    })
}

/// Bresenham's line from `from` to `to`, both included, in every octant: `visit` gets
/// max(|dx|, |dy|) + 1 cells, each an 8-neighbour of the previous.
pub fn bresenham(from: (i64, i64), to: (i64, i64), mut visit: impl FnMut(i64, i64)) {
    let (mut x, mut y) = from;
    let dx = (to.0 - x).abs();
    let dy = -(to.1 - y).abs();
    let sx = if to.0 >= x { 1 } else { -1 };
    let sy = if to.1 >= y { 1 } else { -1 };
    let mut err = dx + dy;
    loop {
        visit(x, y);
        if x == to.0 && y == to.1 {
            return;
        }
        let e2 = 2 * err;
        if e2 >= dy {
            err += dy;
            x += sx;
        }
        if e2 <= dx {
            err += dx;
            y += sy;
        }
    }
}

/// The beams in the polar order of their end-point directions in the sort frame (the robot frame
/// turned by π), or `None` when two directions are equal or too close for the order of the
/// scaled end-points to be the order of the directions.
fn beam_order(trig: &[[f64; 2]]) -> Option<Vec<u32>> {
    let dirs: Vec<[f64; 2]> = trig.iter().map(|&[c, s]| [-c, -s]).collect();
    let mut order: Vec<u32> = (0..u32::try_from(dirs.len()).ok()?).collect();
    order.sort_by(|&a, &b| polar_cmp(dirs[a as usize], dirs[b as usize]));
    let distinct = order.windows(2).all(|p| {
        let (a, b) = (dirs[p[0] as usize], dirs[p[1] as usize]);
        half(a) != half(b) || a[0] * b[1] - a[1] * b[0] > 1e-9
    });
    distinct.then_some(order)
}

/// `v.floor()` as an integer without a libm call (saturating, like `as`).
#[inline]
fn floor_i64(v: f64) -> i64 {
    #[allow(clippy::cast_possible_truncation, clippy::cast_precision_loss)] // saturating; exact
    let t = v as i64;
    #[allow(clippy::cast_precision_loss)]
    let back = t as f64;
    if back > v {
        t.saturating_sub(1)
    } else {
        t
    }
}

fn flat(spec: &GridSpec, (x, y): (i64, i64)) -> u32 {
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // clamped into the grid
    let i = (y as usize * spec.width() + x as usize) as u32;
    i
}

fn is_frontier(map: &BeliefMap, c: u32) -> bool {
    let (ix, iy) = map.spec().cell(c as usize);
    is_frontier_cell(map, ix, iy)
}

impl FfdDetector {
    /// A detector in the given mode (state is sized on the first update).
    pub fn new(mode: FfdMode) -> Self {
        Self {
            mode,
            index: Vec::new(),
            pos: Vec::new(),
            db: Vec::new(),
            free_ids: Vec::new(),
            stamp: Vec::new(),
            epoch: 0,
            readings: Vec::new(),
            trig: Vec::new(),
            trig_of: Vec::new(),
            beam_order: None,
            contour: Vec::new(),
            run_cells: Vec::new(),
            runs: Vec::new(),
            completion: Vec::new(),
            touched: Vec::new(),
            stats: FfdStats::default(),
        }
    }

    /// The mode.
    pub fn mode(&self) -> FfdMode {
        self.mode
    }

    /// What the detector did since the last reset.
    pub fn stats(&self) -> FfdStats {
        self.stats
    }

    /// Number of frontiers in the database.
    pub fn frontier_count(&self) -> usize {
        self.db.len() - self.free_ids.len()
    }

    /// The frontier index of a cell, if it is in a frontier.
    pub fn frontier_of(&self, cell: usize) -> Option<u32> {
        self.index.get(cell).copied().filter(|&f| f != NONE)
    }

    /// The cells of frontier `id`, in order (empty if `id` is not in use).
    pub fn frontier_cells(&self, id: u32) -> &[u32] {
        self.db.get(id as usize).map_or(&[], |f| &f.cells)
    }

    /// Check that the grid of frontier indices, the frontier database and `set` agree: every
    /// frontier is non-empty, each of its cells points back to it at its position, no cell is
    /// in two frontiers, free indices hold no cells, and the database's cells are `set`'s.
    /// O(map): for tests.
    pub fn check_invariants(&self, set: &FrontierSet) -> Result<(), String> {
        let mut free = vec![false; self.db.len()];
        for &g in &self.free_ids {
            let g = g as usize;
            if g >= self.db.len() || free[g] {
                return Err(format!("free index {g} out of range or listed twice"));
            }
            free[g] = true;
            if !self.db[g].cells.is_empty() {
                return Err(format!("free index {g} holds {} cells", self.db[g].cells.len()));
            }
        }
        let mut total = 0;
        for (g, f) in self.db.iter().enumerate() {
            if free[g] {
                continue;
            }
            if f.cells.is_empty() {
                return Err(format!("frontier {g} is empty but not free"));
            }
            for (j, &c) in f.cells.iter().enumerate() {
                let c = c as usize;
                if self.index.get(c).copied() != u32::try_from(g).ok() {
                    return Err(format!(
                        "cell {c} of frontier {g} has index {:?}",
                        self.index.get(c)
                    ));
                }
                if self.pos[c].wrapping_sub(f.base) as usize != j {
                    return Err(format!("cell {c} of frontier {g} at {j} has a wrong position"));
                }
                if !set.contains(c) {
                    return Err(format!("cell {c} of frontier {g} is not in the set"));
                }
            }
            total += f.cells.len();
        }
        let indexed = self.index.iter().filter(|&&f| f != NONE).count();
        if indexed != total || total != set.len() {
            return Err(format!(
                "{indexed} indexed cells, {total} database cells, {} set cells",
                set.len()
            ));
        }
        Ok(())
    }

    fn ensure_size(&mut self, cells: usize) {
        if self.index.len() != cells {
            self.index = vec![NONE; cells];
            self.pos = vec![0; cells];
            self.stamp = vec![0; cells];
            self.epoch = 0;
            self.db.clear();
            self.free_ids.clear();
        }
    }

    fn begin_update(&mut self) {
        self.epoch += 1;
        if self.epoch >= 1 << 30 {
            self.stamp.fill(0);
            self.epoch = 1;
        }
        self.run_cells.clear();
        self.runs.clear();
        self.completion.clear();
    }

    #[inline]
    fn has(&self, c: u32, flag: u32) -> bool {
        let s = self.stamp[c as usize];
        s >> 2 == self.epoch && s & flag != 0
    }

    #[inline]
    fn mark(&mut self, c: u32, flag: u32) {
        let s = &mut self.stamp[c as usize];
        if *s >> 2 != self.epoch {
            *s = self.epoch << 2;
        }
        *s |= flag;
    }

    /// Alg. 4.2: end-points sorted by polar angle, starting straight behind the robot.
    fn sort_readings(&mut self, spec: &GridSpec, scan: &Scan, offsets: &[f64]) {
        self.readings.clear();
        if self.trig_of.as_slice() != offsets {
            self.trig_of.clear();
            self.trig_of.extend_from_slice(offsets);
            self.trig.clear();
            self.trig.extend(offsets.iter().map(|o| {
                let (s, c) = o.sin_cos();
                [c, s]
            }));
            self.beam_order = beam_order(&self.trig);
        }
        let [px, py, heading] = scan.pose;
        let (s, c) = heading.sin_cos();
        let (w, h) = (
            i64::try_from(spec.width()).unwrap_or(i64::MAX),
            i64::try_from(spec.height()).unwrap_or(i64::MAX),
        );
        let [ox, oy] = spec.origin();
        let inv = 1.0 / spec.resolution();
        let reading = |r: f32, [oc, os]: [f64; 2]| {
            let r = f64::from(r);
            // The beam direction in the world: the heading turned by the offset.
            let (bc, bs) = (c * oc - s * os, s * oc + c * os);
            let (ex, ey) = (px + r * bc, py + r * bs);
            // The end-point's cell (a multiply and an inlined floor: the contour is only where
            // new frontiers are looked for first, the exact pass does not depend on it). Beams
            // that leave the map end on its edge: clamp rounding back onto it.
            let (cx, cy) = (floor_i64((ex - ox) * inv), floor_i64((ey - oy) * inv));
            let cell = (cx.clamp(0, w - 1), cy.clamp(0, h - 1));
            // In the robot frame turned by π.
            Reading { v: [-r * oc, -r * os], cell }
        };
        // A positive range keeps a beam's direction, so the end-points come in the beams' polar
        // order, sorted once per set of offsets.
        if let Some(order) = &self.beam_order {
            if scan.ranges.len() == order.len() && scan.ranges.iter().all(|&r| r > 0.0) {
                self.readings.extend(
                    order.iter().map(|&b| reading(scan.ranges[b as usize], self.trig[b as usize])),
                );
                return;
            }
        }
        self.readings.extend(scan.ranges.iter().zip(&self.trig).map(|(&r, &t)| reading(r, t)));
        // Stable: equal angles and lengths keep beam order.
        self.readings.sort_by(|a, b| polar_cmp(a.v, b.v));
    }

    /// Alg. 4.3: Bresenham lines between consecutive sorted end-points; `closed` also joins
    /// the last to the first. Each point appears once per line (the shared end-points once).
    /// Only frontier cells are kept; each stretch of other cells is one [`GAP`], which is all
    /// the 1-D extraction needs of them (a run ends there).
    fn build_contour(&mut self, map: &BeliefMap, closed: bool) {
        let spec = map.spec();
        self.contour.clear();
        let n = self.readings.len();
        let contour = &mut self.contour;
        let cells = std::cell::Cell::new(0u64);
        let mut push = |c: u32| {
            cells.set(cells.get() + 1);
            if is_frontier(map, c) {
                contour.push(c);
            } else if contour.last() != Some(&GAP) {
                contour.push(GAP);
            }
        };
        if n == 0 {
            return;
        }
        for k in 0..n {
            let a = self.readings[k].cell;
            let next = if k + 1 < n {
                Some(k + 1)
            } else if closed {
                Some(0)
            } else {
                None
            };
            let Some(j) = next else {
                push(flat(spec, a));
                break;
            };
            let b = self.readings[j].cell;
            if a == b {
                continue; // same cell: no line (a repeated point would cut a run)
            }
            bresenham(a, b, |x, y| {
                if (x, y) != b {
                    push(flat(spec, (x, y)));
                }
            });
        }
        if cells.get() == 0 {
            // Every end-point in one cell: the contour is that cell.
            push(flat(spec, self.readings[0].cell));
        }
        self.stats.contour_cells += cells.get();
    }

    /// Alg. 4.4: runs of new frontier cells along the contour, appended to `runs`.
    fn extract_1d(&mut self, closed: bool) {
        let first_run = self.runs.len();
        let mut open = false;
        let mut first_at_start = false;
        for k in 0..self.contour.len() {
            let c = self.contour[k];
            // Contour cells are frontier cells or a gap (see `build_contour`).
            if c == GAP || self.has(c, FOUND) || self.index[c as usize] != NONE {
                open = false;
                continue;
            }
            if !open {
                if k == 0 {
                    first_at_start = true; // Alg. 4.4 lines 3–6: the first point opens a run
                }
                self.runs.push((self.run_cells.len(), self.run_cells.len()));
                open = true;
            }
            self.run_cells.push(c);
            self.mark(c, FOUND);
            self.stats.from_contour += 1;
            if let Some(r) = self.runs.last_mut() {
                r.1 += 1;
            }
        }
        // A closed contour: a run through the closing point is one run (last part first).
        if closed && open && first_at_start && self.runs.len() >= first_run + 2 {
            let Some(last) = self.runs.pop() else { return };
            let shift = last.1 - last.0;
            let start = self.runs[first_run].0;
            self.run_cells[start..last.1].rotate_right(shift);
            self.runs[first_run].1 += shift;
            for r in &mut self.runs[first_run + 1..] {
                r.0 += shift;
                r.1 += shift;
            }
        }
    }

    fn alloc_id(&mut self) -> u32 {
        if let Some(g) = self.free_ids.pop() {
            g
        } else {
            self.db.push(Frontier::default());
            u32::try_from(self.db.len() - 1).unwrap_or(NONE - 1)
        }
    }

    fn free_id(&mut self, g: u32) {
        self.db[g as usize] = Frontier::default();
        self.free_ids.push(g);
    }

    fn append(&mut self, g: u32, c: u32, set: &mut FrontierSet) {
        let f = &mut self.db[g as usize];
        #[allow(clippy::cast_possible_truncation)] // frontier lengths < cells < 2²⁶
        let p = f.base.wrapping_add(f.cells.len() as u32);
        f.cells.push(c);
        self.index[c as usize] = g;
        self.pos[c as usize] = p;
        set.insert(c as usize);
    }

    /// Alg. 4.5 lines 3–9: remove `c` from its frontier, keeping both halves in order.
    fn eliminate(&mut self, c: u32, set: &mut FrontierSet) {
        let g = self.index[c as usize];
        let f = &mut self.db[g as usize];
        let k = self.pos[c as usize].wrapping_sub(f.base) as usize;
        debug_assert_eq!(f.cells.get(k), Some(&c));
        let tail = f.cells.split_off(k + 1);
        f.cells.pop();
        let old_base = f.base;
        let head_len = f.cells.len();
        self.index[c as usize] = NONE;
        set.remove(c as usize);
        self.stats.eliminated += 1;
        #[allow(clippy::cast_possible_truncation)]
        let tail_base = old_base.wrapping_add(k as u32 + 1);
        if tail.is_empty() {
            if head_len == 0 {
                self.free_id(g);
            }
        } else if head_len == 0 {
            let f = &mut self.db[g as usize];
            f.cells = tail;
            f.base = tail_base;
        } else if tail.len() <= head_len {
            let h = self.alloc_id();
            for &t in &tail {
                self.index[t as usize] = h;
            }
            self.db[h as usize] = Frontier { cells: tail, base: tail_base };
        } else {
            let h = self.alloc_id();
            let head = std::mem::take(&mut self.db[g as usize].cells);
            for &t in &head {
                self.index[t as usize] = h;
            }
            self.db[h as usize] = Frontier { cells: head, base: old_base };
            self.db[g as usize] = Frontier { cells: tail, base: tail_base };
        }
    }

    /// Alg. 4.5 lines 12–20: store the new runs, merged with the frontiers they touch.
    fn store_runs(&mut self, spec: &GridSpec, set: &mut FrontierSet) {
        for r in 0..self.runs.len() {
            let (a, b) = self.runs[r];
            self.touched.clear();
            for k in a..b {
                let (ix, iy) = spec.cell(self.run_cells[k] as usize);
                for (nx, ny) in spec.neighbors8(ix, iy) {
                    let g = self.index[spec.index(nx, ny)];
                    if g != NONE && !self.touched.contains(&g) {
                        self.touched.push(g);
                    }
                }
            }
            let target = self
                .touched
                .iter()
                .copied()
                .max_by(|&x, &y| {
                    let (lx, ly) =
                        (self.db[x as usize].cells.len(), self.db[y as usize].cells.len());
                    lx.cmp(&ly).then(y.cmp(&x))
                })
                .unwrap_or(NONE);
            let target = if target == NONE { self.alloc_id() } else { target };
            for k in a..b {
                self.append(target, self.run_cells[k], set);
            }
            for t in 0..self.touched.len() {
                let g = self.touched[t];
                if g != target {
                    let cells = std::mem::take(&mut self.db[g as usize].cells);
                    for &c in &cells {
                        self.append(target, c, set);
                    }
                    self.free_id(g);
                    self.stats.merges += 1;
                }
            }
        }
        self.runs.clear();
        self.run_cells.clear();
    }

    /// Paper active area: the bounding box of the scan's end-points.
    fn eliminate_in_box(&mut self, map: &BeliefMap, set: &mut FrontierSet) {
        let spec = *map.spec();
        let (mut x0, mut y0, mut x1, mut y1) = (i64::MAX, i64::MAX, i64::MIN, i64::MIN);
        for r in &self.readings {
            x0 = x0.min(r.cell.0);
            y0 = y0.min(r.cell.1);
            x1 = x1.max(r.cell.0);
            y1 = y1.max(r.cell.1);
        }
        for y in y0..=y1 {
            for x in x0..=x1 {
                let c = flat(&spec, (x, y));
                if self.index[c as usize] != NONE && !is_frontier(map, c) {
                    self.eliminate(c, set);
                }
            }
        }
    }

    /// Exact active area: cells whose state changed this step and their edge-neighbours.
    fn retest_changed(&mut self, input: &DetectorInput<'_>, set: &mut FrontierSet) {
        let map = input.map;
        let spec = *map.spec();
        let model = map.model();
        let logodds = map.logodds();
        for ch in input.changed {
            let i = ch.index as usize;
            if model.state(ch.before) == model.state(logodds[i]) {
                continue;
            }
            let (ix, iy) = spec.cell(i);
            for c in std::iter::once((ix, iy)).chain(spec.neighbors4(ix, iy)) {
                #[allow(clippy::cast_possible_truncation)] // cells < MAX_CELLS = 2²⁶
                let c = spec.index(c.0, c.1) as u32;
                if self.has(c, TESTED) {
                    continue;
                }
                self.mark(c, TESTED);
                let frontier = is_frontier(map, c);
                if self.index[c as usize] != NONE {
                    if !frontier {
                        self.eliminate(c, set);
                    }
                } else if frontier && !self.has(c, FOUND) {
                    self.completion.push(c);
                }
            }
        }
        // Completed cells, grouped into runs of consecutive 8-adjacent cells.
        let mut prev: Option<(usize, usize)> = None;
        for k in 0..self.completion.len() {
            let c = self.completion[k];
            let (x, y) = spec.cell(c as usize);
            let adjacent = prev.is_some_and(|(px, py)| px.abs_diff(x) <= 1 && py.abs_diff(y) <= 1);
            if !adjacent {
                self.runs.push((self.run_cells.len(), self.run_cells.len()));
            }
            self.run_cells.push(c);
            self.mark(c, FOUND);
            if let Some(r) = self.runs.last_mut() {
                r.1 += 1;
            }
            prev = Some((x, y));
        }
        self.stats.completed += self.completion.len() as u64;
    }
}

fn is_full_circle(offsets: &[f64]) -> bool {
    match offsets {
        [first, second, .., last] => {
            (last - first) + (second - first) >= std::f64::consts::TAU - 1e-9
        }
        _ => false,
    }
}

impl FrontierDetector for FfdDetector {
    fn kind(&self) -> DetectorKind {
        match self.mode {
            FfdMode::Exact => DetectorKind::Ffd,
            FfdMode::Paper => DetectorKind::FfdPaper,
        }
    }

    fn reset(&mut self) {
        self.index.fill(NONE);
        self.db.clear();
        self.free_ids.clear();
        self.stats = FfdStats::default();
    }

    fn update(&mut self, input: &DetectorInput<'_>, frontier: &mut FrontierSet) {
        let map = input.map;
        let spec = *map.spec();
        self.ensure_size(spec.len());
        self.begin_update();
        let closed = is_full_circle(input.beam_offsets);
        for scan in input.scans {
            self.sort_readings(&spec, scan, input.beam_offsets);
            if self.readings.is_empty() {
                continue;
            }
            self.build_contour(map, closed);
            self.extract_1d(closed);
            if self.mode == FfdMode::Paper {
                self.eliminate_in_box(map, frontier);
                self.store_runs(&spec, frontier);
            }
        }
        if self.mode == FfdMode::Exact {
            self.retest_changed(input, frontier);
            self.store_runs(&spec, frontier);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::MapConfig;
    use crate::map::{BlockLayout, SensorModel};
    use proptest::prelude::*;

    #[test]
    fn polar_order_covers_the_full_circle() {
        // 16 directions around the circle, shuffled: sorted back into angle order from 0.
        let dirs: Vec<[f64; 2]> = (0..16)
            .map(|k| {
                let a = std::f64::consts::TAU * f64::from(k) / 16.0;
                [a.cos() * (1.0 + f64::from(k % 3)), a.sin() * (1.0 + f64::from(k % 3))]
            })
            .collect();
        let mut v = dirs.clone();
        v.reverse();
        v.swap(3, 11);
        v.sort_by(|a, b| polar_cmp(*a, *b));
        assert_eq!(v, dirs);
        // The cross product alone is not an order: a < b < c < a for three directions 120° apart.
        let cross = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0] > 0.0;
        let (a, b, c) = ([1.0, 0.0], [-0.5, 0.866], [-0.5, -0.866]);
        assert!(cross(a, b) && cross(b, c) && cross(c, a), "the cycle the half-plane breaks");
        assert_eq!(polar_cmp(a, b), Ordering::Less);
        assert_eq!(polar_cmp(b, c), Ordering::Less);
        assert_eq!(polar_cmp(a, c), Ordering::Less);
        // Axis directions: 0 before π/2 before π before 3π/2; the zero vector first.
        let mut axes = vec![[0.0, -1.0], [-1.0, 0.0], [0.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
        axes.sort_by(|a, b| polar_cmp(*a, *b));
        assert_eq!(axes, vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]]);
    }

    #[test]
    fn floor_i64_is_floor() {
        for v in [-1e30_f64, -2.5, -2.0, -1e-300, -0.0, 0.0, 1e-300, 0.5, 2.0, 2.999_999, 1e30] {
            #[allow(clippy::cast_possible_truncation)]
            let want = v.floor() as i64;
            assert_eq!(floor_i64(v), want, "{v}");
        }
    }

    proptest! {
        #[test]
        fn floor_i64_matches_floor(v in -1e7f64..1e7) {
            #[allow(clippy::cast_possible_truncation)]
            let want = v.floor() as i64;
            prop_assert_eq!(floor_i64(v), want);
        }

        #[test]
        fn readings_in_the_cached_beam_order_are_sorted(
            beams in 2u32..400,
            fov_deg in 30.0f64..=360.0,
            heading in -4.0f64..4.0,
            ranges in proptest::collection::vec(0.0f32..9.0, 400),
        ) {
            let step = fov_deg.to_radians() / f64::from(beams);
            let offsets: Vec<f64> =
                (0..beams).map(|b| -0.5 * fov_deg.to_radians() + step * f64::from(b)).collect();
            let spec = GridSpec::new(200, 200, 0.05, [-5.0, -5.0]).unwrap();
            let scan = Scan {
                pose: [0.1, -0.2, heading],
                ranges: ranges[..beams as usize].to_vec(),
                returned: vec![true; beams as usize],
            };
            let mut det = FfdDetector::new(FfdMode::Exact);
            det.sort_readings(&spec, &scan, &offsets);
            let got: Vec<[f64; 2]> = det.readings.iter().map(|r| r.v).collect();
            let mut want = got.clone();
            want.sort_by(|a, b| polar_cmp(*a, *b));
            prop_assert_eq!(got, want);
            prop_assert_eq!(det.readings.len(), beams as usize);
        }

        #[test]
        fn polar_order_agrees_with_atan2(v in proptest::collection::vec((-5i32..5, -5i32..5), 1..40)) {
            let mut pts: Vec<[f64; 2]> =
                v.into_iter().map(|(x, y)| [f64::from(x), f64::from(y)]).collect();
            pts.sort_by(|a, b| polar_cmp(*a, *b));
            let key = |p: [f64; 2]| {
                let a = p[1].atan2(p[0]);
                let a = if a < 0.0 { a + std::f64::consts::TAU } else { a };
                if p == [0.0, 0.0] { -1.0 } else { a }
            };
            for w in pts.windows(2) {
                prop_assert!(key(w[0]) <= key(w[1]) + 1e-12, "{:?} before {:?}", w[0], w[1]);
            }
        }

        /// Against the exact line: right end-points, one cell per step of the major axis, every
        /// cell within half a cell of the true line, in all octants.
        #[test]
        fn bresenham_matches_the_exact_line(x0 in -20i64..20, y0 in -20i64..20, x1 in -20i64..20, y1 in -20i64..20) {
            let mut pts = Vec::new();
            bresenham((x0, y0), (x1, y1), |x, y| pts.push((x, y)));
            let (dx, dy) = (x1 - x0, y1 - y0);
            let n = dx.abs().max(dy.abs());
            prop_assert_eq!(i64::try_from(pts.len()).unwrap(), n + 1);
            prop_assert_eq!(pts[0], (x0, y0));
            prop_assert_eq!(*pts.last().unwrap(), (x1, y1));
            for (k, &(x, y)) in pts.iter().enumerate() {
                let k = i64::try_from(k).unwrap();
                // Reference: the major coordinate advances by one per cell; the minor one is
                // the true line's value there, to within half a cell.
                #[allow(clippy::cast_precision_loss)]
                if dx.abs() >= dy.abs() {
                    prop_assert_eq!(x, x0 + k * dx.signum());
                    let ideal = y0 as f64 + dy as f64 * (k as f64) / (n.max(1) as f64);
                    prop_assert!((y as f64 - ideal).abs() <= 0.5 + 1e-9, "({}, {}) vs {}", x, y, ideal);
                } else {
                    prop_assert_eq!(y, y0 + k * dy.signum());
                    let ideal = x0 as f64 + dx as f64 * (k as f64) / (n as f64);
                    prop_assert!((x as f64 - ideal).abs() <= 0.5 + 1e-9, "({}, {}) vs {}", x, y, ideal);
                }
            }
        }
    }

    fn tiny() -> (BeliefMap, FrontierSet, FfdDetector) {
        let spec = GridSpec::new(12, 4, 0.1, [0.0, 0.0]).unwrap();
        let map =
            BeliefMap::new(spec, SensorModel::new(&MapConfig::default()), BlockLayout::uniform(1));
        let mut d = FfdDetector::new(FfdMode::Exact);
        d.ensure_size(spec.len());
        (map, FrontierSet::new(spec.len()), d)
    }

    #[test]
    fn a_split_keeps_both_halves_in_order() {
        let (map, mut set, mut d) = tiny();
        let spec = *map.spec();
        d.begin_update();
        let cells: Vec<u32> = (0..10).map(|x| flat(&spec, (x, 1))).collect();
        d.run_cells.extend_from_slice(&cells);
        d.runs.push((0, cells.len()));
        d.store_runs(&spec, &mut set);
        assert_eq!(d.frontier_of(cells[0] as usize), Some(0), "the first frontier is index 0");
        d.check_invariants(&set).unwrap();
        // Long head, short tail: the tail moves to a new index.
        d.eliminate(cells[7], &mut set);
        d.check_invariants(&set).unwrap();
        assert_eq!(d.frontier_cells(0), &cells[..7]);
        assert_eq!(d.frontier_cells(1), &cells[8..]);
        // Short head, long tail: the head moves, the tail keeps index 0 (positions rebased).
        d.eliminate(cells[1], &mut set);
        d.check_invariants(&set).unwrap();
        assert_eq!(d.frontier_cells(0), &cells[2..7]);
        assert_eq!(d.frontier_cells(2), &cells[..1]);
        // Splitting the rebased frontier again uses the right positions.
        d.eliminate(cells[4], &mut set);
        d.check_invariants(&set).unwrap();
        assert_eq!(d.frontier_cells(0), &cells[2..4]);
        assert_eq!(d.frontier_cells(3), &cells[5..7]);
        // Eliminating a whole one-cell frontier frees its index; index 0 still means frontier 0.
        d.eliminate(cells[0], &mut set);
        d.check_invariants(&set).unwrap();
        assert_eq!(d.frontier_of(cells[0] as usize), None);
        assert_eq!(d.frontier_of(cells[2] as usize), Some(0));
        assert_eq!(d.frontier_count(), 3);
        let mut all: Vec<u32> = set.sorted();
        all.sort_unstable();
        let mut expected: Vec<u32> = [2, 3, 5, 6, 8, 9].iter().map(|&k| cells[k]).collect();
        expected.sort_unstable();
        assert_eq!(all, expected);
    }

    #[test]
    fn a_new_run_touching_two_frontiers_merges_them() {
        let (map, mut set, mut d) = tiny();
        let spec = *map.spec();
        d.begin_update();
        let a: Vec<u32> = (0..3).map(|x| flat(&spec, (x, 2))).collect();
        let b: Vec<u32> = (6..10).map(|x| flat(&spec, (x, 2))).collect();
        let bridge: Vec<u32> = (3..6).map(|x| flat(&spec, (x, 1))).collect();
        for run in [&a, &b] {
            let s = d.run_cells.len();
            d.run_cells.extend_from_slice(run);
            d.runs.push((s, d.run_cells.len()));
        }
        d.store_runs(&spec, &mut set);
        assert_eq!(d.frontier_count(), 2);
        d.run_cells.extend_from_slice(&bridge);
        d.runs.push((0, bridge.len()));
        d.store_runs(&spec, &mut set);
        d.check_invariants(&set).unwrap();
        assert_eq!(d.frontier_count(), 1);
        let mut expected = b.clone();
        expected.extend_from_slice(&bridge);
        expected.extend_from_slice(&a);
        assert_eq!(d.frontier_cells(1), &expected[..], "into the larger, then the smaller");
    }
}
