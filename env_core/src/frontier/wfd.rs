//! WFD, the Wavefront Frontier Detector (Keidar & Kaminka 2014, §3.3, Algorithms 3.1 and 3.2).
//!
//! An outer breadth-first search from each robot's cell over known open space; every frontier
//! cell it meets starts an inner breadth-first search over frontier cells that extracts the whole
//! frontier. The four marks of the paper (Map-Open, Map-Close, Frontier-Open, Frontier-Close)
//! are per-cell epoch stamps: a new step bumps the epoch, so nothing map-sized is cleared.
//!
//! Deviations from the paper, and why:
//! - **Connectivity.** The outer search expands a popped cell to its free 8-neighbours (the
//!   paper's line 15 reads "v has at least one open-space neighbour", its text "points that
//!   represent open space"). 8-connectivity: free space the lidar saw through a diagonal step
//!   (two occupied cells meeting at a corner) is only 8-connected; a 4-connected search would
//!   stop there and miss the frontiers beyond. Every free cell 8-connected to a seed is closed,
//!   and each closed cell tests its 8 neighbours, so every frontier cell next to that free space
//!   (a frontier cell has a free edge-neighbour, see [`super`]) is found. Unknown
//!   edge-neighbours of a free cell are frontier cells by definition and go straight to
//!   extraction (the paper enqueues them and extracts on dequeue: same set).
//! - **Seeds.** The robot's cell is a seed whatever its state (it may be uncertain after a noisy
//!   return, or even unknown): the search starts there and expands to its free neighbours.
//! - **Free pockets (exactness fix).** The published WFD finds only frontiers next to free space
//!   connected through free cells to a robot; the definition also counts frontier cells next to
//!   free pockets the robot is no longer connected to (a free cell on the way turned uncertain
//!   or occupied under noisy returns, or the robot reversed over a cell it never saw). By default
//!   the search is also seeded from the cells of this step's changed list, from last step's
//!   starts, and from every earlier start that opened a pocket; a start is kept for the next step
//!   only if it closed a free cell no earlier start of the step reached. Every free component is
//!   then reached (a component without changed cells either is unchanged, so last step's start
//!   reaches it again, or was split off by a cell that turned non-free, which is a changed seed
//!   next to it). Cost stays O(known free area + changed cells + pockets). [`WfdDetector::paper`]
//!   is the published algorithm (robot seeds only), kept for measurement.

use std::collections::VecDeque;

use crate::config::DetectorKind;
use crate::geometry::GridSpec;
use crate::map::{BeliefMap, CellState};

use super::{is_frontier_cell, DetectorInput, FrontierDetector, FrontierSet};

/// An inclusive rectangle of cells the searches stay in (the whole map for WFD).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Area {
    pub x0: usize,
    pub y0: usize,
    pub x1: usize,
    pub y1: usize,
}

impl Area {
    /// Every cell of the grid.
    pub fn full(spec: &GridSpec) -> Self {
        Self { x0: 0, y0: 0, x1: spec.width() - 1, y1: spec.height() - 1 }
    }
    /// Whether `(ix, iy)` lies inside.
    #[inline]
    pub fn contains(&self, ix: usize, iy: usize) -> bool {
        (self.x0..=self.x1).contains(&ix) && (self.y0..=self.y1).contains(&iy)
    }
    /// Number of cells inside.
    pub fn cells(&self) -> usize {
        (self.x1 - self.x0 + 1) * (self.y1 - self.y0 + 1)
    }
}

/// The searches of Algorithms 3.1 / 3.2 (and 6.1, restricted to an area), with epoch stamps.
///
/// `map_mark[i]` is `2e` (Map-Open) or `2e + 1` (Map-Close) for epoch `e`; `frontier_mark[i]`
/// is `3e` (Frontier-Open), `3e + 1` (Frontier-Close) or `3e + 2` (Frontier-Close, and found
/// as a frontier cell this step). Anything below the epoch's base is unmarked.
#[derive(Debug, Clone, Default)]
pub(super) struct Wavefront {
    map_mark: Vec<u32>,
    frontier_mark: Vec<u32>,
    epoch: u32,
    queue_m: VecDeque<u32>,
    queue_f: VecDeque<u32>,
    extracted: Vec<u32>,
    /// Frontier cells found since [`Wavefront::begin`], each once.
    pub found: Vec<u32>,
}

/// Epochs restart before `3e + 2` could overflow a `u32`.
const MAX_EPOCH: u32 = 1 << 30;

impl Wavefront {
    /// Start a new step on a grid of `cells` cells: all marks of earlier steps become stale.
    pub fn begin(&mut self, cells: usize) {
        if self.map_mark.len() != cells || self.epoch + 1 >= MAX_EPOCH {
            self.map_mark.clear();
            self.map_mark.resize(cells, 0);
            self.frontier_mark.clear();
            self.frontier_mark.resize(cells, 0);
            self.epoch = 0;
        }
        self.epoch += 1;
        self.found.clear();
    }

    #[inline]
    fn map_open(&self) -> u32 {
        2 * self.epoch
    }
    #[inline]
    fn map_close(&self) -> u32 {
        2 * self.epoch + 1
    }
    #[inline]
    fn f_open(&self) -> u32 {
        3 * self.epoch
    }
    #[inline]
    fn f_close(&self) -> u32 {
        3 * self.epoch + 1
    }
    #[inline]
    fn f_found(&self) -> u32 {
        3 * self.epoch + 2
    }

    /// Whether cell `i` was extracted as a frontier cell this step.
    #[inline]
    pub fn is_found(&self, i: usize) -> bool {
        self.frontier_mark[i] == self.f_found()
    }

    /// Algorithm 3.1 (6.1 when `area` is not the whole map) from one seed cell, which is
    /// expanded whatever its state. Returns the number of free cells it closed (0 if the seed
    /// was already marked this step).
    pub fn search(&mut self, map: &BeliefMap, area: Area, seed: usize) -> usize {
        if self.map_mark[seed] >= self.map_open() {
            return 0;
        }
        let spec = map.spec();
        let mut closed_free = 0;
        self.queue_m.clear();
        #[allow(clippy::cast_possible_truncation)] // cells < MAX_CELLS = 2²⁶
        self.queue_m.push_back(seed as u32);
        self.map_mark[seed] = self.map_open();
        while let Some(p) = self.queue_m.pop_front() {
            // The popped cell is the one expanded (never the seed again).
            let p = p as usize;
            if self.map_mark[p] == self.map_close() {
                continue;
            }
            let (px, py) = spec.cell(p);
            let p_state = map.state(p);
            // Only a seed can be unknown here (the queue otherwise holds free cells).
            if p_state == CellState::Unknown
                && self.frontier_mark[p] < self.f_open()
                && is_frontier_cell(map, px, py)
            {
                self.extract(map, area, p);
            }
            let p_free = p_state == CellState::Free;
            for (vx, vy) in spec.neighbors8(px, py) {
                if !area.contains(vx, vy) {
                    continue;
                }
                let v = spec.index(vx, vy);
                if self.map_mark[v] >= self.map_open() {
                    continue;
                }
                match map.state(v) {
                    CellState::Free => {
                        self.map_mark[v] = self.map_open();
                        #[allow(clippy::cast_possible_truncation)]
                        self.queue_m.push_back(v as u32);
                    }
                    // An unknown edge-neighbour of a free cell is a frontier cell by definition.
                    CellState::Unknown
                        if self.frontier_mark[v] < self.f_open()
                            && ((p_free && (vx == px || vy == py))
                                || is_frontier_cell(map, vx, vy)) =>
                    {
                        self.extract(map, area, v);
                    }
                    _ => {}
                }
            }
            self.map_mark[p] = self.map_close();
            closed_free += usize::from(p_free);
        }
        closed_free
    }

    /// Algorithm 3.2: the frontier (8-connected frontier cells inside `area`) through `p`.
    fn extract(&mut self, map: &BeliefMap, area: Area, p: usize) {
        let spec = map.spec();
        self.queue_f.clear();
        self.extracted.clear();
        #[allow(clippy::cast_possible_truncation)]
        self.queue_f.push_back(p as u32);
        self.frontier_mark[p] = self.f_open();
        while let Some(q) = self.queue_f.pop_front() {
            let q = q as usize;
            if self.map_mark[q] == self.map_close() || self.frontier_mark[q] >= self.f_close() {
                continue;
            }
            let (qx, qy) = spec.cell(q);
            if is_frontier_cell(map, qx, qy) {
                #[allow(clippy::cast_possible_truncation)]
                self.extracted.push(q as u32);
                for (wx, wy) in spec.neighbors8(qx, qy) {
                    if !area.contains(wx, wy) {
                        continue;
                    }
                    let w = spec.index(wx, wy);
                    if self.frontier_mark[w] < self.f_open() && self.map_mark[w] != self.map_close()
                    {
                        self.frontier_mark[w] = self.f_open();
                        #[allow(clippy::cast_possible_truncation)]
                        self.queue_f.push_back(w as u32);
                    }
                }
                self.frontier_mark[q] = self.f_found();
            } else {
                self.frontier_mark[q] = self.f_close();
            }
        }
        let close = self.map_close();
        for &e in &self.extracted {
            self.map_mark[e as usize] = close;
        }
        self.found.extend_from_slice(&self.extracted);
    }
}

/// The robot cells of this step's scans (robots off the map have none).
pub(super) fn robot_cells<'a>(input: &'a DetectorInput<'_>) -> impl Iterator<Item = usize> + 'a {
    let spec = *input.map.spec();
    input
        .scans
        .iter()
        .filter_map(move |s| spec.world_to_cell(s.pose[0], s.pose[1]))
        .map(move |(ix, iy)| spec.index(ix, iy))
}

/// Algorithms 3.1/3.2 over the whole known free space, every step. O(known area).
#[derive(Debug, Clone)]
pub struct WfdDetector {
    wave: Wavefront,
    /// Seed from changed cells and kept starts too (exact); `false` is the published WFD.
    pockets: bool,
    /// Starts of the last step that closed free cells: next step's extra seeds.
    starts: Vec<u32>,
    next_starts: Vec<u32>,
    stale: Vec<u32>,
}

impl Default for WfdDetector {
    fn default() -> Self {
        Self::new()
    }
}

impl WfdDetector {
    /// The exact detector: the published search plus the free-pocket seeds (module docs).
    pub fn new() -> Self {
        Self {
            wave: Wavefront::default(),
            pockets: true,
            starts: Vec::new(),
            next_starts: Vec::new(),
            stale: Vec::new(),
        }
    }

    /// The published algorithm: seeds are the robots' cells only. Misses the frontiers of free
    /// pockets not connected to a robot through free cells; for measurement, not for the step.
    pub fn paper() -> Self {
        Self { pockets: false, ..Self::new() }
    }
}

impl FrontierDetector for WfdDetector {
    fn kind(&self) -> DetectorKind {
        DetectorKind::Wfd
    }

    fn reset(&mut self) {
        self.starts.clear();
        self.next_starts.clear();
    }

    fn update(&mut self, input: &DetectorInput<'_>, frontier: &mut FrontierSet) {
        let map = input.map;
        let spec = map.spec();
        let area = Area::full(spec);
        self.wave.begin(spec.len());
        self.next_starts.clear();
        for r in robot_cells(input) {
            if self.wave.search(map, area, r) > 0 {
                #[allow(clippy::cast_possible_truncation)]
                self.next_starts.push(r as u32);
            }
        }
        if self.pockets {
            let earlier = std::mem::take(&mut self.starts);
            let changed = input.changed.iter().map(|c| c.index);
            for s in earlier.iter().copied().chain(changed) {
                if self.wave.search(map, area, s as usize) > 0 {
                    self.next_starts.push(s);
                }
            }
            self.starts = earlier;
            std::mem::swap(&mut self.starts, &mut self.next_starts);
        }
        // Output: the set becomes exactly what the search found.
        self.stale.clear();
        self.stale.extend(frontier.cells().iter().filter(|&&c| !self.wave.is_found(c as usize)));
        for &c in &self.stale {
            frontier.remove(c as usize);
        }
        for &c in &self.wave.found {
            frontier.insert(c as usize);
        }
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::config::MapConfig;
    use crate::map::{BlockLayout, SensorModel};
    use crate::sensor::Scan;

    /// A belief map from rows of text, top row first: `.` free, `#` occupied, `?` unknown,
    /// `~` uncertain (observed, neither free nor occupied).
    pub fn map_from(rows: &[&str]) -> BeliefMap {
        let h = rows.len();
        let w = rows[0].len();
        let spec = GridSpec::new(w, h, 0.1, [0.0, 0.0]).unwrap();
        let mut m =
            BeliefMap::new(spec, SensorModel::new(&MapConfig::default()), BlockLayout::uniform(1));
        m.begin_step();
        for (r, row) in rows.iter().enumerate() {
            for (ix, ch) in row.chars().enumerate() {
                let i = spec.index(ix, h - 1 - r);
                match ch {
                    '.' => m.observe(i, false),
                    '#' => m.observe(i, true),
                    '~' => {
                        m.observe(i, false);
                        m.observe(i, true);
                    }
                    _ => {}
                }
            }
        }
        m
    }

    /// A scan taken at the centre of cell `(ix, iy)`.
    pub fn scan_at(map: &BeliefMap, ix: usize, iy: usize) -> Scan {
        let [x, y] = map.spec().cell_center(ix, iy);
        Scan { pose: [x, y, 0.0], ranges: vec![], returned: vec![] }
    }

    /// The definition, cell by cell.
    pub fn naive(map: &BeliefMap) -> Vec<u32> {
        let spec = map.spec();
        (0..spec.len())
            .filter(|&i| {
                let (ix, iy) = spec.cell(i);
                is_frontier_cell(map, ix, iy)
            })
            .map(|i| u32::try_from(i).unwrap())
            .collect()
    }

    pub fn run(
        det: &mut dyn FrontierDetector,
        map: &BeliefMap,
        scans: &[Scan],
        set: &mut FrontierSet,
    ) {
        set.begin_step();
        let input =
            DetectorInput { map, scans, beam_offsets: &[], max_range: 1.0, changed: map.changed() };
        det.update(&input, set);
    }

    #[test]
    fn finds_a_frontier_at_the_end_of_a_long_corridor() {
        // The search must expand each popped cell: a search that kept expanding the seed would
        // stop one cell from the robot.
        let m = map_from(&["##########", "........?#", "##########"]);
        let mut set = FrontierSet::new(m.spec().len());
        run(&mut WfdDetector::paper(), &m, &[scan_at(&m, 0, 1)], &mut set);
        assert_eq!(set.sorted(), naive(&m));
        assert_eq!(set.sorted(), vec![u32::try_from(m.spec().index(8, 1)).unwrap()]);
    }

    #[test]
    fn neighbours_do_not_wrap_across_rows() {
        // (width-1, 1) is unknown; (0, 2), the next flat index, is free. Flat-index neighbours
        // would call (width-1, 1) a frontier cell.
        let m = map_from(&["..???", "..???", "#####"]);
        let mut set = FrontierSet::new(m.spec().len());
        run(&mut WfdDetector::new(), &m, &[scan_at(&m, 0, 2)], &mut set);
        assert_eq!(set.sorted(), naive(&m));
        assert!(!set.contains(m.spec().index(4, 1)));
    }

    #[test]
    fn starts_from_a_robot_cell_that_is_not_free() {
        let m = map_from(&["?????", "?.~.?", "?????"]);
        let mut set = FrontierSet::new(m.spec().len());
        run(&mut WfdDetector::paper(), &m, &[scan_at(&m, 2, 1)], &mut set);
        assert_eq!(set.sorted(), naive(&m));
    }

    #[test]
    fn paper_wfd_misses_frontiers_of_free_pockets() {
        // The right room is free space the robot (left) is not connected to through free
        // cells: the published search never reaches it, the definition counts its frontier.
        let m = map_from(&["#######", "#..#..?", "#..#..?", "#######"]);
        let mut paper = FrontierSet::new(m.spec().len());
        run(&mut WfdDetector::paper(), &m, &[scan_at(&m, 1, 1)], &mut paper);
        assert!(paper.is_empty());
        let mut exact = FrontierSet::new(m.spec().len());
        let mut det = WfdDetector::new();
        run(&mut det, &m, &[scan_at(&m, 1, 1)], &mut exact);
        assert_eq!(exact.sorted(), naive(&m));
        assert_eq!(exact.len(), 2);
        // Next step nothing changed: the pocket is found again from the kept start.
        let mut m2 = m.clone();
        m2.begin_step();
        run(&mut det, &m2, &[scan_at(&m2, 1, 1)], &mut exact);
        assert_eq!(exact.sorted(), naive(&m2));
    }

    #[test]
    fn a_pocket_split_off_by_a_cell_turning_uncertain_is_kept() {
        // Step 1: one free region. Step 2: the middle cell of the passage is hit (now uncertain,
        // and the only change); the right part is a pocket nothing else seeds.
        let m = map_from(&["#########", "#.......?", "#########"]);
        let mut set = FrontierSet::new(m.spec().len());
        let mut det = WfdDetector::new();
        run(&mut det, &m, &[scan_at(&m, 1, 1)], &mut set);
        let mut m2 = m.clone();
        m2.begin_step();
        m2.observe(m.spec().index(4, 1), true);
        m2.observe(m.spec().index(4, 1), true);
        assert_ne!(m2.state_at(4, 1), CellState::Free);
        run(&mut det, &m2, &[scan_at(&m2, 1, 1)], &mut set);
        assert_eq!(set.sorted(), naive(&m2));
        assert_eq!(set.len(), 1);
        m2.begin_step();
        run(&mut det, &m2, &[scan_at(&m2, 1, 1)], &mut set);
        assert_eq!(set.sorted(), naive(&m2), "the split-off pocket is kept next step");
    }

    #[test]
    fn a_region_the_robot_left_is_kept() {
        // The robot jumps to a disconnected region: its old region has no changed cell, but
        // last step's start still reaches it.
        let m = map_from(&["?????????", "?...?...?", "?????????"]);
        let mut set = FrontierSet::new(m.spec().len());
        let mut det = WfdDetector::new();
        run(&mut det, &m, &[scan_at(&m, 2, 1)], &mut set);
        let mut m2 = m.clone();
        m2.begin_step();
        run(&mut det, &m2, &[scan_at(&m2, 6, 1)], &mut set);
        assert_eq!(set.sorted(), naive(&m2));
    }
}
