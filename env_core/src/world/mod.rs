//! Ground truth: the boolean occupancy grid of a world, from generators, map files or map
//! folders, and `[world]`, the choice between them ([`WorldConfig`], [`WorldSource`]:
//! `source.rs`); map files are resampled to the scenario's cells (`resample.rs`), map folders
//! split and drawn from (`dataset.rs`).

mod clearance;
mod dataset;
mod floorplan;
mod generate;
mod hotel;
mod mapfile;
mod regions;
mod resample;
mod source;
mod warehouse;

pub use clearance::CellSet;
pub use dataset::{
    fnv1a, load_resampled, map_names, pick, split_names, split_of, MapCache, MapSplit, MANIFEST,
    MAP_CACHE_MAPS, MAP_EXTENSIONS,
};
pub use floorplan::{floorplan, FloorplanParams};
pub use generate::{cave, open_field, rooms, CaveParams, OpenFieldParams, RoomsParams};
pub use hotel::{hotel, HotelParams};
pub(crate) use mapfile::read_bounded;
pub use mapfile::{load_map_file, save_pgm, save_ros_map, MAX_MAP_FILE_BYTES};
pub use regions::Region;
pub(crate) use source::WorldTable;
pub use source::{Generator, GeneratorKind, WorldConfig, WorldSource, DEFAULT_TEST_FRACTION};
pub use warehouse::{warehouse, WarehouseParams};

use crate::error::{CoreError, Result};
use crate::geometry::{GridSpec, MAX_CELLS};

/// The true occupancy of every cell of a world (`true` = wall), row-major with `iy` up.
///
/// Robots collide with it (as [`CellRect`]s), the lidar reads it; reward, observations and the
/// navigator never see it.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundTruth {
    spec: GridSpec,
    occupied: Vec<bool>,
}

/// A rectangle of cells, half-open: columns `x0..x1`, rows `y0..y1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct CellRect {
    /// First column.
    pub x0: usize,
    /// First row.
    pub y0: usize,
    /// One past the last column.
    pub x1: usize,
    /// One past the last row.
    pub y1: usize,
}

impl CellRect {
    /// Whether the cell lies inside.
    pub fn contains(&self, ix: usize, iy: usize) -> bool {
        (self.x0..self.x1).contains(&ix) && (self.y0..self.y1).contains(&iy)
    }

    /// The rectangle in world metres on `spec`, as `(centre, half_extents)` (the shape of a
    /// cuboid collider).
    pub fn world_box(&self, spec: &GridSpec) -> ([f64; 2], [f64; 2]) {
        let res = spec.resolution();
        let [ox, oy] = spec.origin();
        #[allow(clippy::cast_precision_loss)] // cell counts are far below 2^52
        let (x0, y0, x1, y1) = (self.x0 as f64, self.y0 as f64, self.x1 as f64, self.y1 as f64);
        (
            [ox + 0.5 * (x0 + x1) * res, oy + 0.5 * (y0 + y1) * res],
            [0.5 * (x1 - x0) * res, 0.5 * (y1 - y0) * res],
        )
    }
}

impl GroundTruth {
    /// A ground truth from one flag per cell of `spec` (row-major, `iy` up, `true` = wall).
    pub fn new(spec: GridSpec, occupied: Vec<bool>) -> Result<Self> {
        if occupied.len() != spec.len() {
            return Err(CoreError::config(
                "world",
                format!(
                    "occupancy has {} cells but the {}×{} grid has {}",
                    occupied.len(),
                    spec.width(),
                    spec.height(),
                    spec.len()
                ),
            ));
        }
        Ok(Self { spec, occupied })
    }

    /// A ground truth whose cells are all `occupied` (or all free).
    pub fn filled(spec: GridSpec, occupied: bool) -> Self {
        Self { spec, occupied: vec![occupied; spec.len()] }
    }

    /// The grid the cells live on.
    pub fn spec(&self) -> GridSpec {
        self.spec
    }

    /// One flag per cell, row-major with `iy` up, `true` = wall.
    pub fn occupied(&self) -> &[bool] {
        &self.occupied
    }

    /// Whether a cell is a wall; cells off the grid count as walls.
    #[inline]
    pub fn is_occupied(&self, ix: usize, iy: usize) -> bool {
        if ix >= self.spec.width() || iy >= self.spec.height() {
            return true;
        }
        self.occupied[self.spec.index(ix, iy)]
    }

    /// Sets one cell (a wall when `occupied`); ignores cells off the grid.
    pub fn set_occupied(&mut self, ix: usize, iy: usize, occupied: bool) {
        if ix < self.spec.width() && iy < self.spec.height() {
            let i = self.spec.index(ix, iy);
            self.occupied[i] = occupied;
        }
    }

    /// Whether the world point lies in a free cell (off the map and non-finite = not free).
    pub fn is_free_world(&self, x: f64, y: f64) -> bool {
        self.spec.world_to_cell(x, y).is_some_and(|(ix, iy)| !self.is_occupied(ix, iy))
    }

    /// Whether a disc of `radius` metres at `(x, y)` fits: the cell containing the centre and
    /// every cell whose centre lies within `radius` are on the map and free. `O(radius²)` cells,
    /// bounded by the map size; false for non-finite input or a negative radius.
    pub fn is_clear(&self, x: f64, y: f64, radius: f64) -> bool {
        if !(radius.is_finite() && radius >= 0.0 && self.is_free_world(x, y)) {
            return false;
        }
        let res = self.spec.resolution();
        let [ox, oy] = self.spec.origin();
        // Cells i with centre o + (i + ½)·res in [c − r, c + r]. Clamping to one ring of cells
        // around the map is exact: the centre is on the map, so if an off-map cell of a row (or
        // column) is inside the disc, so is the off-map cell next to the map in that row.
        let span = |c: f64, o: f64, n: usize| {
            let n = i64::try_from(n).unwrap_or(i64::MAX);
            #[allow(clippy::cast_possible_truncation)] // saturating, then clamped
            let lo = (((c - radius - o) / res) - 0.5).ceil() as i64;
            #[allow(clippy::cast_possible_truncation)] // saturating, then clamped
            let hi = (((c + radius - o) / res) - 0.5).floor() as i64;
            (lo.max(-1), hi.min(n))
        };
        let (x_lo, x_hi) = span(x, ox, self.spec.width());
        let (y_lo, y_hi) = span(y, oy, self.spec.height());
        let r2 = radius * radius;
        for j in y_lo..=y_hi {
            #[allow(clippy::cast_precision_loss)] // |j| ≤ grid size, far below 2^52
            let dy = oy + (j as f64 + 0.5) * res - y;
            if dy * dy > r2 {
                continue;
            }
            for i in x_lo..=x_hi {
                #[allow(clippy::cast_precision_loss)] // |i| ≤ grid size, far below 2^52
                let dx = ox + (i as f64 + 0.5) * res - x;
                if dx * dx + dy * dy > r2 {
                    continue;
                }
                match self.spec.checked_cell(i, j) {
                    Some((ix, iy)) if !self.is_occupied(ix, iy) => {}
                    _ => return false,
                }
            }
        }
        true
    }

    /// Number of free cells (`O(cells)`).
    pub fn free_cell_count(&self) -> usize {
        self.occupied.iter().filter(|&&o| !o).count()
    }

    /// The walls as few disjoint rectangles whose union is exactly the occupied cells: maximal
    /// horizontal runs per row, merged upwards while consecutive rows have a run with the same
    /// column range. Sorted by `(y0, x0)`.
    pub fn wall_rectangles(&self) -> Vec<CellRect> {
        let (w, h) = (self.spec.width(), self.spec.height());
        let mut done = Vec::new();
        let mut open: Vec<CellRect> = Vec::new();
        let mut next: Vec<CellRect> = Vec::new();
        for iy in 0..h {
            let row = &self.occupied[iy * w..(iy + 1) * w];
            let mut k = 0; // index into `open`, sorted by x0
            let mut ix = 0;
            while ix < w {
                if !row[ix] {
                    ix += 1;
                    continue;
                }
                let x0 = ix;
                while ix < w && row[ix] {
                    ix += 1;
                }
                let x1 = ix;
                while k < open.len() && open[k].x0 < x0 {
                    done.push(open[k]);
                    k += 1;
                }
                if k < open.len() && open[k].x0 == x0 && open[k].x1 == x1 {
                    next.push(CellRect { y1: iy + 1, ..open[k] });
                    k += 1;
                } else {
                    next.push(CellRect { x0, y0: iy, x1, y1: iy + 1 });
                }
            }
            done.extend_from_slice(&open[k..]);
            std::mem::swap(&mut open, &mut next);
            next.clear();
        }
        done.extend_from_slice(&open);
        done.sort_unstable_by_key(|r| (r.y0, r.x0));
        done
    }

    /// The free cells 4-connected to any of `seeds` (the explorable mask), one flag per cell.
    /// Seeds off the grid or on walls are ignored.
    pub fn reachable_from(&self, seeds: &[(usize, usize)]) -> Vec<bool> {
        let mut seen = vec![false; self.occupied.len()];
        let mut stack = Vec::new();
        for &(ix, iy) in seeds {
            if !self.is_occupied(ix, iy) {
                let i = self.spec.index(ix, iy);
                if !seen[i] {
                    seen[i] = true;
                    stack.push(i);
                }
            }
        }
        self.flood(&mut seen, &mut stack, |_| {});
        seen
    }

    /// Turns every free cell not 4-connected to one of `seeds` into a wall (removes pockets).
    /// With no valid seed every cell becomes a wall.
    pub fn fill_unreachable(&mut self, seeds: &[(usize, usize)]) {
        let reach = self.reachable_from(seeds);
        for (o, r) in self.occupied.iter_mut().zip(reach) {
            *o = *o || !r;
        }
    }

    /// A cell of the largest 4-connected free region (ties: the region with the lowest cell
    /// index), and that region's size; `None` when no cell is free.
    pub fn largest_free_region(&self) -> Option<((usize, usize), usize)> {
        let mut seen = vec![false; self.occupied.len()];
        let mut stack = Vec::new();
        let mut best: Option<(usize, usize)> = None;
        for start in 0..self.occupied.len() {
            if self.occupied[start] || seen[start] {
                continue;
            }
            seen[start] = true;
            stack.push(start);
            let mut size = 0;
            self.flood(&mut seen, &mut stack, |_| size += 1);
            if best.is_none_or(|(_, s)| size > s) {
                best = Some((start, size));
            }
        }
        best.map(|(i, size)| (self.spec.cell(i), size))
    }

    /// Keeps only the largest 4-connected free region; returns its size (0: nothing free).
    pub fn keep_largest_free_region(&mut self) -> usize {
        match self.largest_free_region() {
            Some((seed, size)) => {
                self.fill_unreachable(&[seed]);
                size
            }
            None => 0,
        }
    }

    /// Keeps only the free space a disc of `radius` metres can sweep while its centre moves
    /// through the largest 4-connected region of cells where it fits (as [`Self::is_clear`]:
    /// every cell whose centre lies within `radius` of the centre cell's is on the map and
    /// free); every other free cell becomes a wall. Closes gaps narrower than the disc and the
    /// pockets behind them, and fills wedges where they narrow below it. Returns the free cells
    /// kept (0: the disc fits nowhere, and nothing is changed). O(cells) whatever the radius:
    /// two exact distance transforms and a flood.
    pub fn keep_sweepable(&mut self, radius: f64) -> usize {
        // Centres where the disc fits: farther than `radius` from every wall cell's centre and
        // from the edge (one distance transform, O(cells) whatever the radius).
        let clear = self.clear_cells(radius);
        let centres =
            GroundTruth { spec: self.spec, occupied: clear.iter().map(|&c| !c).collect() };
        let Some((seed, _)) = centres.largest_free_region() else {
            return 0;
        };
        let reached = centres.reachable_from(&[seed]);
        // The disc's sweep: every cell within `radius` of a reached centre (a second
        // transform, from the reached centres).
        let r = radius / self.spec.resolution();
        let near = self.set_distance_sq(&reached);
        let mut kept = 0;
        for (o, d) in self.occupied.iter_mut().zip(near) {
            *o = *o || f64::from(d) > r * r;
            kept += usize::from(!*o);
        }
        kept
    }

    /// Iterative 4-connected flood fill over free cells from the (already marked) `stack`.
    fn flood(&self, seen: &mut [bool], stack: &mut Vec<usize>, mut visit: impl FnMut(usize)) {
        let (w, n) = (self.spec.width(), self.occupied.len());
        while let Some(i) = stack.pop() {
            visit(i);
            let ix = i % w;
            let mut push = |j: usize| {
                if !self.occupied[j] && !seen[j] {
                    seen[j] = true;
                    stack.push(j);
                }
            };
            if ix > 0 {
                push(i - 1);
            }
            if ix + 1 < w {
                push(i + 1);
            }
            if i >= w {
                push(i - w);
            }
            if i + w < n {
                push(i + w);
            }
        }
    }

    /// The same world at `factor` times the resolution: each cell becomes `factor × factor`
    /// cells of `resolution / factor`, same origin. Fails for `factor == 0` or past
    /// [`MAX_CELLS`].
    pub fn upsample(&self, factor: usize) -> Result<GroundTruth> {
        if factor == 0 {
            return Err(CoreError::config("world.upsample", "factor must be at least 1, got 0"));
        }
        let (w, h) = (self.spec.width(), self.spec.height());
        let too_big = || {
            CoreError::config(
                "world.upsample",
                format!(
                    "{w}×{h} cells upsampled by {factor} exceed the limit of {MAX_CELLS} cells"
                ),
            )
        };
        let nw = w.checked_mul(factor).ok_or_else(too_big)?;
        let nh = h.checked_mul(factor).ok_or_else(too_big)?;
        if nw.checked_mul(nh).is_none_or(|n| n > MAX_CELLS) {
            return Err(too_big());
        }
        #[allow(clippy::cast_precision_loss)] // factor ≤ MAX_CELLS, exact in f64
        let res = self.spec.resolution() / factor as f64;
        let spec = GridSpec::new(nw, nh, res, self.spec.origin())?;
        let mut occupied = Vec::with_capacity(spec.len());
        for iy in 0..nh {
            let row = &self.occupied[(iy / factor) * w..(iy / factor + 1) * w];
            for &o in row {
                occupied.extend(std::iter::repeat_n(o, factor));
            }
        }
        Ok(GroundTruth { spec, occupied })
    }
}

#[cfg(test)]
impl GroundTruth {
    /// A ground truth from text rows, top row first (`#` = wall, anything else free): for the
    /// tests of every module.
    pub(crate) fn from_rows(rows: &[&str], res: f64) -> GroundTruth {
        let h = rows.len();
        let w = rows[0].len();
        let spec = GridSpec::new(w, h, res, [0.0, 0.0]).unwrap();
        let mut occupied = vec![false; w * h];
        for (r, line) in rows.iter().enumerate() {
            for (ix, c) in line.bytes().enumerate() {
                occupied[(h - 1 - r) * w + ix] = c == b'#';
            }
        }
        GroundTruth::new(spec, occupied).unwrap()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn new_checks_length() {
        let spec = GridSpec::new(3, 2, 1.0, [0.0, 0.0]).unwrap();
        assert!(GroundTruth::new(spec, vec![false; 5]).is_err());
        assert!(GroundTruth::new(spec, vec![false; 6]).is_ok());
    }

    #[test]
    fn queries_respect_iy_up_and_off_map() {
        let gt = GroundTruth::from_rows(&["#..", "..."], 1.0);
        assert!(gt.is_occupied(0, 1), "top-left wall is row iy = 1");
        assert!(!gt.is_occupied(0, 0));
        assert!(gt.is_occupied(3, 0), "off the grid counts as a wall");
        assert!(gt.is_free_world(0.5, 0.5));
        assert!(!gt.is_free_world(0.5, 1.5));
        assert!(!gt.is_free_world(-0.1, 0.5));
        assert!(!gt.is_free_world(f64::NAN, 0.5));
        assert_eq!(gt.free_cell_count(), 5);
    }

    #[test]
    fn is_clear_checks_walls_and_edges() {
        let gt = GroundTruth::from_rows(&["#.....", "......", "......", "......", "......"], 1.0);
        assert!(gt.is_clear(3.0, 2.0, 1.0));
        assert!(gt.is_clear(3.5, 2.5, 1.4));
        assert!(gt.is_clear(3.5, 2.5, 2.5));
        assert!(!gt.is_clear(3.5, 2.5, 3.0), "centre of cell (6, 2) is off the map");
        assert!(!gt.is_clear(1.5, 3.5, 1.5), "disc covers the wall centre at (0.5, 4.5)");
        assert!(gt.is_clear(1.5, 3.5, 1.2));
        assert!(gt.is_clear(0.5, 0.5, 0.0));
        assert!(!gt.is_clear(0.5, 4.5, 0.0), "centre cell is a wall");
        assert!(gt.is_clear(0.5, 0.5, 0.9));
        assert!(!gt.is_clear(0.5, 0.5, 1.0), "centre of cell (-1, 0) is within 1.0");
        assert!(!gt.is_clear(3.0, 2.0, f64::NAN));
        assert!(!gt.is_clear(3.0, 2.0, -1.0));
        assert!(!gt.is_clear(3.0, 2.0, 1e300), "huge radius is bounded and false");
    }

    #[test]
    fn rectangles_merge_rows() {
        let gt = GroundTruth::from_rows(&["######", "#....#", "#....#", "######"], 1.0);
        let rects = gt.wall_rectangles();
        assert_eq!(
            rects,
            vec![
                CellRect { x0: 0, y0: 0, x1: 6, y1: 1 },
                CellRect { x0: 0, y0: 1, x1: 1, y1: 3 },
                CellRect { x0: 5, y0: 1, x1: 6, y1: 3 },
                CellRect { x0: 0, y0: 3, x1: 6, y1: 4 },
            ]
        );
        let (c, half) = rects[1].world_box(&gt.spec());
        assert_eq!((c, half), ([0.5, 2.0], [0.5, 1.0]));
    }

    #[test]
    fn flood_fill_is_four_connected() {
        let gt = GroundTruth::from_rows(&["..#..", "..#..", "##.##", "..#.."], 1.0);
        let reach = gt.reachable_from(&[(0, 3)]);
        let count = reach.iter().filter(|&&r| r).count();
        assert_eq!(count, 4, "diagonal contacts do not connect");
        assert!(reach[gt.spec().index(1, 2)]);
        assert!(!reach[gt.spec().index(2, 1)]);
        assert!(gt.reachable_from(&[(2, 3), (99, 99)]).iter().all(|&r| !r));
        let mut filled = gt.clone();
        filled.fill_unreachable(&[(0, 3), (3, 0)]);
        assert_eq!(filled.free_cell_count(), 6);
        let ((ix, iy), size) = gt.largest_free_region().unwrap();
        assert_eq!(size, 4);
        assert_eq!((ix, iy), (0, 2), "tie broken by lowest cell index");
        let mut kept = gt.clone();
        assert_eq!(kept.keep_largest_free_region(), 4);
        assert_eq!(kept.free_cell_count(), 4);
        assert_eq!(GroundTruth::filled(gt.spec(), true).largest_free_region(), None);
    }

    #[test]
    fn keep_sweepable_closes_slits_and_the_pockets_behind_them() {
        // A 14 × 12-cell hall (iy 1–12); above a wall (iy 13) with a 2-cell slit at x 5–6
        // into a pocket (iy 14–16); a disc of radius 2 cells fits the hall, not the slit.
        let mut rows = vec!["################"; 1];
        rows.extend(["#....#########.#", "#..............#", "#..............#"]);
        rows.push("#####..#########");
        rows.extend(vec!["#..............#"; 12]);
        rows.push("################");
        let gt = GroundTruth::from_rows(&rows, 1.0);
        let mut swept = gt.clone();
        let kept = swept.keep_sweepable(2.0);
        assert_eq!(kept, swept.free_cell_count());
        let pocket = (1..15).flat_map(|x| (14..17).map(move |y| (x, y)));
        assert!(
            pocket.filter(|&(x, y)| !gt.is_occupied(x, y)).all(|(x, y)| swept.is_occupied(x, y)),
            "the pocket is walled"
        );
        // Kept exactly where some disc that fits covers the cell (the pocket has no room for one).
        for iy in 0..gt.spec().height() {
            for ix in 0..gt.spec().width() {
                let [x, y] = gt.spec().cell_center(ix, iy);
                let covered = (0..gt.spec().height()).any(|cy| {
                    (0..gt.spec().width()).any(|cx| {
                        let [px, py] = gt.spec().cell_center(cx, cy);
                        (px - x).hypot(py - y) <= 2.0 && gt.is_clear(px, py, 2.0)
                    })
                });
                assert_eq!(!swept.is_occupied(ix, iy), covered, "cell ({ix}, {iy})");
            }
        }
        // The hall's corners are out of the disc's reach too (a wedge narrower than it).
        assert!(swept.is_occupied(1, 1));
        // A disc that fits nowhere changes nothing.
        let mut none = gt.clone();
        assert_eq!(none.keep_sweepable(10.0), 0);
        assert_eq!(none, gt);
    }

    #[test]
    fn flood_fill_handles_a_large_open_grid() {
        let spec = GridSpec::new(1000, 1000, 0.05, [0.0, 0.0]).unwrap();
        let gt = GroundTruth::filled(spec, false);
        assert!(gt.reachable_from(&[(500, 500)]).iter().all(|&r| r));
    }

    #[test]
    fn upsample_replicates_cells() {
        let gt = GroundTruth::from_rows(&["#.", ".."], 0.2);
        let up = gt.upsample(3).unwrap();
        assert_eq!((up.spec().width(), up.spec().height()), (6, 6));
        assert!((up.spec().resolution() - 0.2 / 3.0).abs() < 1e-15);
        for iy in 0..6 {
            for ix in 0..6 {
                assert_eq!(up.is_occupied(ix, iy), gt.is_occupied(ix / 3, iy / 3));
            }
        }
        assert_eq!(up.free_cell_count(), 27);
        assert_eq!(gt.upsample(1).unwrap(), gt);
        assert!(gt.upsample(0).is_err());
        assert!(gt.upsample(1 << 13).is_err(), "past MAX_CELLS");
        assert!(gt.upsample(usize::MAX).is_err(), "overflow is an error, not a panic");
    }

    proptest! {
        #[test]
        fn rectangles_cover_exactly_the_walls(
            w in 1usize..24, h in 1usize..24, bits in proptest::collection::vec(any::<bool>(), 576)
        ) {
            let spec = GridSpec::new(w, h, 1.0, [0.0, 0.0]).unwrap();
            let gt = GroundTruth::new(spec, bits[..w * h].to_vec()).unwrap();
            let rects = gt.wall_rectangles();
            let mut count = vec![0u32; w * h];
            for r in &rects {
                prop_assert!(r.x0 < r.x1 && r.x1 <= w && r.y0 < r.y1 && r.y1 <= h);
                for iy in r.y0..r.y1 {
                    for ix in r.x0..r.x1 {
                        count[spec.index(ix, iy)] += 1;
                    }
                }
            }
            for (i, &c) in count.iter().enumerate() {
                prop_assert_eq!(c, u32::from(gt.occupied()[i]), "cell {:?}", spec.cell(i));
            }
            prop_assert_eq!(rects.clone(), gt.wall_rectangles(), "deterministic");
        }
    }
}
