//! WFD-INC, the incremental Wavefront Frontier Detector (Keidar & Kaminka 2014, §6.2,
//! Algorithm 6.1) with the maintenance of previously detected frontiers (§4.1.4, Algorithm 4.5).
//!
//! Each step, WFD's search (Algorithms 3.1/3.2, see [`super::wfd`]) runs restricted to the
//! *active area*; then the maintenance drops the old frontier cells of the area that are no
//! longer frontier cells and stores the new ones. Cells outside the area keep last step's
//! status. Cost O(active area), never O(map).
//!
//! Deviations from the paper, and why (each breaks exactness in the published form; the
//! published form is kept as [`WfdIncDetector::paper`] for measurement and regression tests):
//! - **Active area.** The paper's area is the bounding rectangle of the farthest readings. That
//!   misses the robot's own cell under a limited field of view (the search then has no seed),
//!   and it misses the one-cell ring around the changed cells: a cell turning occupied or free
//!   changes the frontier status of its edge-neighbours, which may lie just outside the readings'
//!   box. Here the area is the bounding box of every cell in this step's changed list and of the
//!   robots' cells, grown by one cell and clipped to the map. Outside it no cell or neighbour
//!   changed, so no frontier status changed.
//! - **Seeds.** Besides the robots' cells, every changed cell that is free now. A cell becomes a
//!   frontier cell only when a neighbour becomes free (an unknown cell never was anything
//!   else), and that neighbour is a changed cell, so the restricted search finds every new
//!   frontier cell even when its free space connects to the robot only outside the area (or not
//!   at all: free pockets, see [`super::wfd`]).
//! - **Elimination.** Algorithm 4.5 drops every old frontier cell of the active area and relies
//!   on the search to re-detect the ones that still are frontier cells; a search restricted to
//!   the area cannot re-detect a cell whose free neighbour lies outside it. Here an old cell of
//!   the area that the search did not find is re-tested against the definition (O(1)) and kept
//!   if it still is a frontier cell.
//! - No map-orientation changes (one team map, no particles): lines 2–5 of Algorithm 6.1 never
//!   apply; [`FrontierDetector::reset`] starts a new episode from an empty set.

use crate::config::DetectorKind;
use crate::map::CellState;

use super::wfd::{robot_cells, Area, Wavefront};
use super::{is_frontier_cell, DetectorInput, FrontierDetector, FrontierSet};

/// Algorithm 6.1 + Algorithm 4.5 on the active area of each step (module docs).
#[derive(Debug, Clone)]
pub struct WfdIncDetector {
    wave: Wavefront,
    /// The exact variant (module docs); `false` is the published algorithm.
    exact: bool,
    /// Cells of the last active area, for tests and benchmarks.
    last_area_cells: usize,
}

impl Default for WfdIncDetector {
    fn default() -> Self {
        Self::new()
    }
}

impl WfdIncDetector {
    /// The exact detector.
    pub fn new() -> Self {
        Self { wave: Wavefront::default(), exact: true, last_area_cells: 0 }
    }

    /// The published algorithm: area = bounding box of the beams' end-points, seed = the robots'
    /// cells inside it, every old frontier cell of the area not re-detected is dropped. Not
    /// exact (module docs); for measurement, not for the step.
    pub fn paper() -> Self {
        Self { exact: false, ..Self::new() }
    }

    /// Number of cells of the last step's active area (0 if nothing changed).
    pub fn last_area_cells(&self) -> usize {
        self.last_area_cells
    }
}

/// Bounding box of `cells`, as signed cell coordinates `(x0, y0, x1, y1)`.
fn bbox(cells: impl Iterator<Item = (i64, i64)>) -> Option<(i64, i64, i64, i64)> {
    cells.fold(None, |b, (x, y)| {
        Some(match b {
            None => (x, y, x, y),
            Some((x0, y0, x1, y1)) => (x0.min(x), y0.min(y), x1.max(x), y1.max(y)),
        })
    })
}

/// A signed box grown by `ring` cells and clipped to the grid (`None` if off the grid).
fn clip(b: (i64, i64, i64, i64), ring: i64, width: usize, height: usize) -> Option<Area> {
    let w = i64::try_from(width).ok()?;
    let h = i64::try_from(height).ok()?;
    let (x0, y0) = ((b.0 - ring).max(0), (b.1 - ring).max(0));
    let (x1, y1) = ((b.2 + ring).min(w - 1), (b.3 + ring).min(h - 1));
    if x0 > x1 || y0 > y1 {
        return None;
    }
    let u = |v: i64| usize::try_from(v).ok();
    Some(Area { x0: u(x0)?, y0: u(y0)?, x1: u(x1)?, y1: u(y1)? })
}

/// The exact active area: changed cells and robot cells, grown by one cell.
pub(super) fn active_area(input: &DetectorInput<'_>) -> Option<Area> {
    let spec = input.map.spec();
    let signed = |i: usize| {
        let (x, y) = spec.cell(i);
        (i64::try_from(x).unwrap_or(i64::MAX), i64::try_from(y).unwrap_or(i64::MAX))
    };
    let changed = input.changed.iter().map(|c| signed(c.index as usize));
    let robots = robot_cells(input).map(signed);
    clip(bbox(changed.chain(robots))?, 1, spec.width(), spec.height())
}

/// The paper's active area: the bounding box of the beams' end-points.
fn paper_area(input: &DetectorInput<'_>) -> Option<Area> {
    let spec = input.map.spec();
    let ends = input.scans.iter().flat_map(|s| {
        s.ranges.iter().zip(input.beam_offsets).map(move |(&r, &o)| {
            let (sin, cos) = (s.pose[2] + o).sin_cos();
            let r = f64::from(r);
            spec.world_to_cell_signed(s.pose[0] + r * cos, s.pose[1] + r * sin)
        })
    });
    clip(bbox(ends)?, 0, spec.width(), spec.height())
}

impl FrontierDetector for WfdIncDetector {
    fn kind(&self) -> DetectorKind {
        DetectorKind::WfdInc
    }

    fn reset(&mut self) {
        self.last_area_cells = 0;
    }

    fn update(&mut self, input: &DetectorInput<'_>, frontier: &mut FrontierSet) {
        let map = input.map;
        let spec = map.spec();
        let area = if self.exact {
            if input.changed.is_empty() {
                // Nothing changed, no frontier status changed.
                self.last_area_cells = 0;
                return;
            }
            active_area(input)
        } else {
            paper_area(input)
        };
        let Some(area) = area else {
            self.last_area_cells = 0;
            return;
        };
        self.last_area_cells = area.cells();
        self.wave.begin(spec.len());
        // Algorithm 6.1: the search, restricted to the area.
        for r in robot_cells(input) {
            let (rx, ry) = spec.cell(r);
            if area.contains(rx, ry) {
                self.wave.search(map, area, r);
            }
        }
        if self.exact {
            for c in input.changed {
                let i = c.index as usize;
                if map.state(i) == CellState::Free {
                    self.wave.search(map, area, i);
                }
            }
        }
        // Algorithm 4.5, lines 2–11: eliminate old frontier cells of the area.
        for iy in area.y0..=area.y1 {
            for ix in area.x0..=area.x1 {
                let i = spec.index(ix, iy);
                if frontier.contains(i)
                    && !self.wave.is_found(i)
                    && !(self.exact && is_frontier_cell(map, ix, iy))
                {
                    frontier.remove(i);
                }
            }
        }
        // Lines 12–20: store the new ones (cells already present stay, with their position).
        for &c in &self.wave.found {
            frontier.insert(c as usize);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::wfd::tests::{map_from, naive, run, scan_at};
    use super::*;

    #[test]
    fn first_step_equals_the_definition() {
        let m = map_from(&["????????", "?......?", "?..##..?", "?......?", "????????"]);
        let mut set = FrontierSet::new(m.spec().len());
        run(&mut WfdIncDetector::new(), &m, &[scan_at(&m, 1, 1)], &mut set);
        assert_eq!(set.sorted(), naive(&m));
    }

    #[test]
    fn robot_cell_outside_the_changed_box_is_in_the_area() {
        // Step 2 changes only cells ahead of the robot (a 90° view): the robot's cell is still
        // a seed of the area.
        let m = map_from(&["??????????", "?...??????", "?...??????", "??????????"]);
        let mut set = FrontierSet::new(m.spec().len());
        let mut det = WfdIncDetector::new();
        let robot = [scan_at(&m, 1, 1)];
        run(&mut det, &m, &robot, &mut set);
        let mut m2 = m.clone();
        m2.begin_step();
        for ix in 5..8 {
            m2.observe(m.spec().index(ix, 1), false);
        }
        run(&mut det, &m2, &robot, &mut set);
        assert_eq!(set.sorted(), naive(&m2));
        let input = DetectorInput {
            map: &m2,
            scans: &robot,
            beam_offsets: &[],
            max_range: 1.0,
            changed: m2.changed(),
        };
        let a = active_area(&input).unwrap();
        assert!(a.contains(1, 1), "{a:?}");
    }

    #[test]
    fn a_cell_turning_occupied_ends_a_frontier_just_outside_the_changed_box() {
        // (5, 5) free is the only free edge-neighbour of the unknown (6, 5). Step 2 hits (5, 5);
        // the changed box with the robot is [2, 5]², so (6, 5) lies in the one-cell ring only.
        let mut rows = vec!["????????"; 8];
        rows[2] = "?????.??"; // iy = 5
        rows[5] = "??.?????"; // iy = 2, the robot
        let m = map_from(&rows);
        let mut set = FrontierSet::new(m.spec().len());
        let mut det = WfdIncDetector::new();
        let robot = [scan_at(&m, 2, 2)];
        run(&mut det, &m, &robot, &mut set);
        assert!(set.contains(m.spec().index(6, 5)));
        let mut m2 = m.clone();
        m2.begin_step();
        m2.observe(m.spec().index(5, 5), true);
        assert_ne!(m2.state_at(5, 5), CellState::Free);
        run(&mut det, &m2, &robot, &mut set);
        assert_eq!(set.sorted(), naive(&m2));
        assert!(!set.contains(m.spec().index(6, 5)));
    }

    #[test]
    fn old_frontier_cells_of_the_area_with_free_neighbours_outside_it_are_kept() {
        // Step 1: (2, 3) free, its 4 edge-neighbours frontier cells. Step 2: (0, 5) and (3, 5)
        // turn occupied (no robot): area x ∈ [0, 4], y ∈ [4, 5]. (2, 4) still is a frontier cell
        // through (2, 3), outside the area; the restricted search cannot re-detect them, so the
        // published elimination (drop every old cell of the area not re-detected) loses them.
        let m = map_from(&["??????", "??????", "??.???", "??????", "??????", "??????"]);
        let mut set = FrontierSet::new(m.spec().len());
        let mut det = WfdIncDetector::new();
        run(&mut det, &m, &[], &mut set);
        assert_eq!(set.sorted(), naive(&m));
        let mut m2 = m.clone();
        m2.begin_step();
        m2.observe(m.spec().index(0, 5), true);
        m2.observe(m.spec().index(3, 5), true);
        run(&mut det, &m2, &[], &mut set);
        assert!(det.wave.found.is_empty(), "nothing to re-detect inside the area");
        assert!(set.contains(m.spec().index(2, 4)));
        assert_eq!(set.sorted(), naive(&m2));
    }
}
