//! Grid geometry: the one conversion between world metres and grid cells.
//!
//! World frame: metres, x right, y up, angles in radians counter-clockwise. Cells are `(ix, iy)`
//! with `iy` up, stored row-major (`index = iy * width + ix`). Cell `(ix, iy)` covers
//! `[origin.x + ix·res, origin.x + (ix+1)·res) × [origin.y + iy·res, …)`.

use crate::error::{CoreError, Result};

/// Size, resolution and placement of a grid. Copy-cheap; shared by every map of a world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridSpec {
    width: usize,
    height: usize,
    resolution: f64,
    origin: [f64; 2],
}

/// Largest grid accepted, in cells (the L case, 4096², fits; this bounds memory per world).
pub const MAX_CELLS: usize = 1 << 26;

/// Largest |coordinate| of a map origin, in metres.
pub const MAX_ORIGIN: f64 = 1e9;

impl GridSpec {
    /// A grid of `width × height` cells of `resolution` metres, whose cell (0, 0) has its lower
    /// left corner at `origin`.
    pub fn new(width: usize, height: usize, resolution: f64, origin: [f64; 2]) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(CoreError::config("world", format!("grid is empty ({width}×{height})")));
        }
        if width.checked_mul(height).is_none_or(|n| n > MAX_CELLS) {
            return Err(CoreError::config(
                "world",
                format!("grid of {width}×{height} cells exceeds the limit of {MAX_CELLS} cells"),
            ));
        }
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(CoreError::config("world.resolution", "must be a positive number"));
        }
        // Poses are f64 world coordinates: beyond 1e9 m their spacing (~1e-7 m) would
        // approach a cell's size at high resolutions, and nothing on Earth needs it (UTM
        // northings stay below 1e7 m).
        if !origin.iter().all(|v| v.is_finite() && v.abs() <= MAX_ORIGIN) {
            return Err(CoreError::config(
                "world.origin",
                format!(
                    "must be finite with |x|, |y| at most {MAX_ORIGIN:e} m, got [{}, {}]",
                    crate::schema::shown(origin[0]),
                    crate::schema::shown(origin[1])
                ),
            ));
        }
        Ok(Self { width, height, resolution, origin })
    }

    /// Cells along x.
    pub fn width(&self) -> usize {
        self.width
    }
    /// Cells along y.
    pub fn height(&self) -> usize {
        self.height
    }
    /// Number of cells.
    pub fn len(&self) -> usize {
        self.width * self.height
    }
    /// Never true: a grid has at least one cell.
    pub fn is_empty(&self) -> bool {
        false
    }
    /// Cell side in metres.
    pub fn resolution(&self) -> f64 {
        self.resolution
    }
    /// World position of the lower-left corner of cell (0, 0).
    pub fn origin(&self) -> [f64; 2] {
        self.origin
    }
    /// Area of one cell in m².
    pub fn cell_area(&self) -> f64 {
        self.resolution * self.resolution
    }
    /// Extent in metres, `[width, height]`.
    pub fn extent(&self) -> [f64; 2] {
        #[allow(clippy::cast_precision_loss)] // grids are far below 2^52 cells
        [self.width as f64 * self.resolution, self.height as f64 * self.resolution]
    }

    /// Flat index of an in-range cell.
    #[inline]
    pub fn index(&self, ix: usize, iy: usize) -> usize {
        debug_assert!(ix < self.width && iy < self.height);
        iy * self.width + ix
    }

    /// Cell of a flat index.
    #[inline]
    pub fn cell(&self, index: usize) -> (usize, usize) {
        (index % self.width, index / self.width)
    }

    /// The cell containing a world point, or `None` off the map (and for non-finite input).
    #[inline]
    pub fn world_to_cell(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let fx = ((x - self.origin[0]) / self.resolution).floor();
        let fy = ((y - self.origin[1]) / self.resolution).floor();
        // Also rejects NaN: every comparison with NaN is false.
        #[allow(clippy::cast_precision_loss)]
        let inside = fx >= 0.0 && fy >= 0.0 && fx < self.width as f64 && fy < self.height as f64;
        if !inside {
            return None;
        }
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // checked above
        Some((fx as usize, fy as usize))
    }

    /// The cell containing a world point, as signed coordinates that may be off the map.
    #[inline]
    pub fn world_to_cell_signed(&self, x: f64, y: f64) -> (i64, i64) {
        #[allow(clippy::cast_possible_truncation)] // saturating float→int, callers bound-check
        (
            ((x - self.origin[0]) / self.resolution).floor() as i64,
            ((y - self.origin[1]) / self.resolution).floor() as i64,
        )
    }

    /// Signed cell coordinates back to an in-range cell.
    #[inline]
    pub fn checked_cell(&self, ix: i64, iy: i64) -> Option<(usize, usize)> {
        let ix = usize::try_from(ix).ok()?;
        let iy = usize::try_from(iy).ok()?;
        (ix < self.width && iy < self.height).then_some((ix, iy))
    }

    /// World position of a cell's centre.
    #[inline]
    pub fn cell_center(&self, ix: usize, iy: usize) -> [f64; 2] {
        #[allow(clippy::cast_precision_loss)]
        [
            self.origin[0] + (ix as f64 + 0.5) * self.resolution,
            self.origin[1] + (iy as f64 + 0.5) * self.resolution,
        ]
    }

    /// The up to four edge-neighbours of a cell that lie on the grid.
    #[inline]
    pub fn neighbors4(&self, ix: usize, iy: usize) -> impl Iterator<Item = (usize, usize)> {
        self.neighbors(&NEIGHBORS4, ix, iy)
    }

    /// The up to eight neighbours of a cell that lie on the grid (no wrapping across rows).
    #[inline]
    pub fn neighbors8(&self, ix: usize, iy: usize) -> impl Iterator<Item = (usize, usize)> {
        self.neighbors(&NEIGHBORS8, ix, iy)
    }

    /// The cells at `offsets` from `(ix, iy)` that lie on the grid, in the offsets' order.
    #[inline]
    fn neighbors(
        &self,
        offsets: &'static [(isize, isize)],
        ix: usize,
        iy: usize,
    ) -> impl Iterator<Item = (usize, usize)> {
        let (w, h) = (self.width, self.height);
        offsets.iter().filter_map(move |&(dx, dy)| {
            let nx = ix.checked_add_signed(dx)?;
            let ny = iy.checked_add_signed(dy)?;
            (nx < w && ny < h).then_some((nx, ny))
        })
    }
}

/// Offsets of the 8-neighbourhood, in a fixed order.
pub const NEIGHBORS8: [(isize, isize); 8] =
    [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)];

/// Offsets of the 4-neighbourhood, in a fixed order.
pub const NEIGHBORS4: [(isize, isize); 4] = [(0, -1), (-1, 0), (1, 0), (0, 1)];

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn spec() -> GridSpec {
        GridSpec::new(40, 30, 0.05, [-1.0, 2.0]).unwrap()
    }

    #[test]
    fn off_map_points_are_none() {
        let g = spec();
        assert_eq!(g.world_to_cell(-1.0001, 2.5), None);
        assert_eq!(g.world_to_cell(-1.0 + 40.0 * 0.05, 2.5), None, "right edge is exclusive");
        assert_eq!(g.world_to_cell(0.0, f64::NAN), None);
        assert_eq!(g.world_to_cell(-1.0, 2.0), Some((0, 0)));
    }

    #[test]
    fn corner_cells_have_three_neighbours_and_never_wrap() {
        let g = spec();
        let n: Vec<_> = g.neighbors8(39, 0).collect();
        assert_eq!(n, vec![(38, 0), (38, 1), (39, 1)]);
        let n: Vec<_> = g.neighbors8(0, 5).collect();
        assert_eq!(n.len(), 5);
        assert!(n.iter().all(|&(x, _)| x <= 1), "a left-edge cell must not see row ends: {n:?}");
    }

    #[test]
    fn rejects_empty_and_huge_grids() {
        assert!(GridSpec::new(0, 10, 0.05, [0.0, 0.0]).is_err());
        assert!(GridSpec::new(1 << 14, 1 << 14, 0.05, [0.0, 0.0]).is_err());
        assert!(GridSpec::new(10, 10, 0.0, [0.0, 0.0]).is_err());
    }

    proptest! {
        #[test]
        fn cell_center_round_trips(ix in 0usize..40, iy in 0usize..30) {
            let g = spec();
            let [x, y] = g.cell_center(ix, iy);
            prop_assert_eq!(g.world_to_cell(x, y), Some((ix, iy)));
            prop_assert_eq!(g.cell(g.index(ix, iy)), (ix, iy));
        }

        #[test]
        fn world_to_cell_contains_the_point(x in -2.0f64..2.0, y in 1.0f64..4.0) {
            let g = spec();
            if let Some((ix, iy)) = g.world_to_cell(x, y) {
                let [cx, cy] = g.cell_center(ix, iy);
                prop_assert!((x - cx).abs() <= 0.025 + 1e-9 && (y - cy).abs() <= 0.025 + 1e-9);
            } else {
                let [w, h] = g.extent();
                prop_assert!(x < -1.0 || y < 2.0 || x >= -1.0 + w - 1e-12 || y >= 2.0 + h - 1e-12);
            }
        }
    }
}
