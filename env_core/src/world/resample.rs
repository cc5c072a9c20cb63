//! Conservative resampling of a ground truth to another cell size (map files at any
//! resolution on the scenario's grid).

use super::GroundTruth;
use crate::error::{CoreError, Result};
use crate::geometry::{GridSpec, MAX_CELLS};

/// Overlaps thinner than this fraction of a source cell (rounding of coinciding cell edges)
/// do not count.
const EDGE_TOLERANCE: f64 = 1e-6;

/// For each new cell along one axis: the source cells `lo..hi` it overlaps, and whether it
/// reaches past the source grid's edge.
fn spans(new_cells: usize, per_new: f64, source_cells: usize) -> Vec<(usize, usize, bool)> {
    (0..new_cells)
        .map(|j| {
            #[allow(clippy::cast_precision_loss)] // j < MAX_CELLS, exact in f64
            let j = j as f64;
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // ≥ 0, saturating
            let lo = (j * per_new + EDGE_TOLERANCE).floor() as usize;
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // ≥ 0, saturating
            let hi = ((j + 1.0) * per_new - EDGE_TOLERANCE).ceil() as usize;
            let hi = hi.max(lo + 1);
            let outside = hi > source_cells;
            let lo = lo.min(source_cells - 1);
            (lo, hi.min(source_cells).max(lo + 1), outside)
        })
        .collect()
}

impl GroundTruth {
    /// The same world on cells of `resolution` metres, resampled conservatively.
    ///
    /// **Rule.** A new cell is free exactly when the whole square it covers lies in free cells
    /// of this grid; a new cell that overlaps a wall cell, or reaches past the edge of this
    /// grid, is a wall. (Overlaps thinner than 10⁻⁶ of a source cell, the rounding of
    /// coinciding cell edges, do not count.) The new grid has the same origin and covers this
    /// one: `⌈width · r / resolution⌉ × ⌈height · r / resolution⌉` cells for this grid's
    /// cell size `r`.
    ///
    /// Consequences:
    /// - a wall is never lost: every wall cell of this grid lies within wall cells of the new
    ///   one; walls grow by less than one new cell on each side;
    /// - a free axis-aligned passage at least 2 new cells wide (`2 · resolution` metres) keeps
    ///   an open, 4-connected line of new cells along it: some whole row (or column) of new
    ///   cells fits across any free interval that long. A passage narrower than that may
    ///   close (between 1 and 2 cells it stays open only where the cell edges happen to fit);
    /// - upsampling by a whole factor `k` copies each cell into `k × k` new cells (exactly
    ///   [`GroundTruth::upsample`]); downsampling by a whole factor makes a new cell a wall
    ///   when any of its `k × k` cells is one; the same resolution returns the world as is.
    ///
    /// `O(cells of both grids)`. Errors name `world.resolution` for a non-positive resolution
    /// or a new grid past [`MAX_CELLS`].
    pub fn resample(&self, resolution: f64) -> Result<GroundTruth> {
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(CoreError::config(
                "world.resolution",
                format!("must be a positive number of metres, got {resolution}"),
            ));
        }
        let source = self.spec.resolution();
        // Source cells per new cell.
        let per_new = resolution / source;
        if (per_new - 1.0).abs() < 1e-12 {
            let spec = GridSpec::new(
                self.spec.width(),
                self.spec.height(),
                resolution,
                self.spec.origin(),
            )?;
            return GroundTruth::new(spec, self.occupied.clone());
        }
        let (w, h) = (self.spec.width(), self.spec.height());
        let cells_along = |n: usize| {
            #[allow(clippy::cast_precision_loss)] // n ≤ MAX_CELLS, exact in f64
            let n = n as f64;
            let c = (n / per_new - EDGE_TOLERANCE).ceil().max(1.0);
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // ≥ 1, saturating
            let c = c as usize;
            c
        };
        let (nw, nh) = (cells_along(w), cells_along(h));
        if nw.checked_mul(nh).is_none_or(|n| n > MAX_CELLS) {
            return Err(CoreError::config(
                "world.resolution",
                format!(
                    "the map's {w}×{h} cells of {source} m make {nw}×{nh} cells of \
                     {resolution} m, over the limit of {MAX_CELLS} cells: use a coarser \
                     world.resolution or a smaller map"
                ),
            ));
        }
        let xs = spans(nw, per_new, w);
        let ys = spans(nh, per_new, h);
        // Columns first: for every source row, whether each new column's span holds a wall.
        let mut columns = Vec::with_capacity(h * nw);
        for row in self.occupied.chunks_exact(w) {
            columns.extend(xs.iter().map(|&(lo, hi, out)| out || row[lo..hi].contains(&true)));
        }
        let mut occupied = Vec::with_capacity(nw * nh);
        for &(lo, hi, out) in &ys {
            occupied.extend((0..nw).map(|j| out || (lo..hi).any(|iy| columns[iy * nw + j])));
        }
        let spec = GridSpec::new(nw, nh, resolution, self.spec.origin())?;
        GroundTruth::new(spec, occupied)
    }
}

#[cfg(test)]
// Grid sides are small in tests (exact in f64); resolutions are copied, not computed.
#[allow(clippy::cast_precision_loss, clippy::float_cmp)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn grid(w: usize, h: usize, res: f64, bits: &[bool]) -> GroundTruth {
        GroundTruth::new(GridSpec::new(w, h, res, [0.25, -1.0]).unwrap(), bits.to_vec()).unwrap()
    }

    /// The world-metre square of cell `(ix, iy)`.
    fn square(spec: &GridSpec, ix: usize, iy: usize) -> [f64; 4] {
        let r = spec.resolution();
        let [ox, oy] = spec.origin();
        let (x, y) = (ix as f64, iy as f64);
        [ox + x * r, oy + y * r, ox + (x + 1.0) * r, oy + (y + 1.0) * r]
    }

    /// Whether two squares overlap by more than `tol` metres in both axes.
    fn overlap(a: [f64; 4], b: [f64; 4], tol: f64) -> bool {
        a[0].max(b[0]) + tol < a[2].min(b[2]) && a[1].max(b[1]) + tol < a[3].min(b[3])
    }

    #[test]
    fn whole_factors_copy_or_merge_cells() {
        let bits: Vec<bool> = (0..7 * 5).map(|i| i % 11 == 3 || i % 7 == 0).collect();
        let gt = grid(7, 5, 0.1, &bits);
        assert_eq!(gt.resample(0.05).unwrap(), gt.upsample(2).unwrap(), "upsampling is a copy");
        assert_eq!(gt.resample(0.1).unwrap(), gt, "same resolution, same world");
        let down = gt.resample(0.2).unwrap();
        assert_eq!((down.spec().width(), down.spec().height()), (4, 3), "⌈7/2⌉ × ⌈5/2⌉");
        for iy in 0..3 {
            for ix in 0..4 {
                let block = (2 * ix..2 * ix + 2)
                    .flat_map(|x| (2 * iy..2 * iy + 2).map(move |y| (x, y)))
                    .any(|(x, y)| gt.is_occupied(x, y)); // off the grid counts as a wall
                assert_eq!(down.is_occupied(ix, iy), block, "cell ({ix}, {iy})");
            }
        }
        assert_eq!(down.spec().origin(), gt.spec().origin());
    }

    #[test]
    fn bad_resolutions_are_errors() {
        let gt = grid(2, 2, 0.1, &[false; 4]);
        for r in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            assert!(matches!(gt.resample(r), Err(CoreError::Config { .. })), "{r}");
        }
        let e = gt.resample(1e-6).unwrap_err().to_string();
        assert!(e.contains("over the limit") && e.contains("world.resolution"), "{e}");
    }

    #[test]
    fn a_doorway_two_cells_wide_stays_open() {
        // Two rooms of 0.037 m pixels split by a wall 3 pixels thick, with a door of `door`
        // pixels; resampled to 0.05 m cells.
        let (w, h) = (61, 41);
        for door in 1..12usize {
            for offset in 0..5usize {
                let mut gt =
                    GroundTruth::filled(GridSpec::new(w, h, 0.037, [0.0, 0.0]).unwrap(), false);
                for iy in 0..h {
                    for ix in 0..w {
                        let border = ix == 0 || iy == 0 || ix == w - 1 || iy == h - 1;
                        let wall = (29..32).contains(&ix)
                            && !(10 + offset..10 + offset + door).contains(&iy);
                        gt.set_occupied(ix, iy, border || wall);
                    }
                }
                let out = gt.resample(0.05).unwrap();
                let left = (3, 20);
                let right = (out.spec().width() - 4, 20);
                let open = out.reachable_from(&[left])[out.spec().index(right.0, right.1)];
                let width_m = door as f64 * 0.037;
                if width_m >= 2.0 * 0.05 {
                    assert!(open, "a {width_m:.3} m door (≥ 2 cells) must stay open");
                }
                if width_m < 0.05 {
                    assert!(!open, "a {width_m:.3} m door is narrower than a cell");
                }
            }
        }
    }

    proptest! {
        /// Every source wall lies in new walls, every new free cell lies in source free
        /// cells, checked against the squares in metres.
        #[test]
        fn walls_are_never_lost(
            w in 1usize..23, h in 1usize..19, bits in proptest::collection::vec(any::<bool>(), 23 * 19),
            src in prop::sample::select(vec![0.037, 0.032, 0.0368, 0.0247, 0.05, 0.1, 0.13]),
            dst in prop::sample::select(vec![0.05, 0.04, 0.1, 0.025]),
        ) {
            let gt = grid(w, h, src, &bits[..w * h]);
            let out = gt.resample(dst).unwrap();
            let (s, o) = (gt.spec(), out.spec());
            prop_assert_eq!(o.resolution(), dst);
            prop_assert!(o.width() as f64 * dst >= w as f64 * src - 1e-9);
            prop_assert!((o.width() as f64 - 1.0) * dst < w as f64 * src);
            // Walls where a source wall overlaps by more than `big`, free where none overlaps
            // by more than `small` (the rule's tolerance lies between the two).
            let (big, small) = (1e-5 * src, 1e-7 * src);
            let right = s.origin()[0] + w as f64 * src;
            let top = s.origin()[1] + h as f64 * src;
            for iy in 0..o.height() {
                for ix in 0..o.width() {
                    let cell = square(&o, ix, iy);
                    let wall_by = |tol: f64| (0..h).any(|sy| (0..w).any(|sx| {
                        gt.is_occupied(sx, sy) && overlap(cell, square(&s, sx, sy), tol)
                    }));
                    if wall_by(big) || cell[2] > right + big || cell[3] > top + big {
                        prop_assert!(out.is_occupied(ix, iy), "cell ({}, {}) must be a wall", ix, iy);
                    }
                    if !wall_by(small) && cell[2] <= right + small && cell[3] <= top + small {
                        prop_assert!(!out.is_occupied(ix, iy), "cell ({}, {}) is wholly free", ix, iy);
                    }
                }
            }
        }
    }
}
