//! Where a robot fits and where it can go: the distance from every cell to the nearest wall,
//! and the largest region of cells a disc can move through (its configuration space's largest
//! connected component), which random spawns on map files are drawn from.

use super::GroundTruth;

/// A set of cells of a grid, a bit per cell, that can be drawn from uniformly: the `k`-th cell
/// of the set (in index order) in `O(log cells)`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct CellSet {
    /// Bit `i % 64` of word `i / 64` is set when cell `i` is in the set.
    words: Vec<u64>,
    /// Cells of the set in the words before each word.
    before: Vec<u32>,
    /// Cells in the set.
    len: usize,
}

impl CellSet {
    /// The set of the cells whose flag is `true`.
    pub fn from_flags(flags: &[bool]) -> Self {
        let mut words = vec![0u64; flags.len().div_ceil(64)];
        for (i, _) in flags.iter().enumerate().filter(|&(_, &f)| f) {
            words[i / 64] |= 1 << (i % 64);
        }
        let mut before = Vec::with_capacity(words.len());
        let mut len = 0usize;
        for w in &words {
            // Grids hold at most MAX_CELLS = 2²⁶ cells: counts fit u32.
            #[allow(clippy::cast_possible_truncation)]
            before.push(len as u32);
            len += w.count_ones() as usize;
        }
        Self { words, before, len }
    }

    /// Number of cells in the set.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the set has no cell.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Whether cell `i` is in the set (false past the grid).
    pub fn contains(&self, i: usize) -> bool {
        self.words.get(i / 64).is_some_and(|w| w >> (i % 64) & 1 == 1)
    }

    /// The index of the `k`-th cell of the set in index order (`k < len`).
    pub fn nth(&self, k: usize) -> Option<usize> {
        if k >= self.len {
            return None;
        }
        // The last word with fewer than k + 1 cells before it holds the k-th cell.
        let word = self.before.partition_point(|&b| b as usize <= k) - 1;
        let mut bits = self.words[word];
        for _ in 0..(k - self.before[word] as usize) {
            bits &= bits - 1; // drop the lowest set bit
        }
        Some(word * 64 + bits.trailing_zeros() as usize)
    }

    /// Heap bytes held.
    pub fn heap_bytes(&self) -> usize {
        self.words.len() * 8 + self.before.len() * 4
    }
}

impl GroundTruth {
    /// The squared distance, in cells², from every cell's centre to the centre of the nearest
    /// wall cell, cells off the grid counting as walls (so a free cell is at least 1 from the
    /// edge); 0 on walls. Exact, in `O(cells)` whatever the distances (Meijster, Roerdink &
    /// Hesselink's two passes: along columns, then the lower envelope of parabolas along rows).
    pub fn wall_distance_sq(&self) -> Vec<u32> {
        distance_sq(self.spec.width(), self.spec.height(), &self.occupied, true)
    }

    /// The squared distance, in cells², from every cell's centre to the centre of the nearest
    /// cell of `set` (same layout as the grid), in `O(cells)`; the grid's edge counts for
    /// nothing, so with `set` empty every distance is [`FAR`].
    pub fn set_distance_sq(&self, set: &[bool]) -> Vec<u32> {
        distance_sq(self.spec.width(), self.spec.height(), set, false)
    }

    /// Whether a disc of `radius` metres fits at each cell's centre: the centre lies farther than
    /// `radius` from every wall cell's centre (the configuration space, cell by cell).
    pub(crate) fn clear_cells(&self, radius: f64) -> Vec<bool> {
        let r = radius / self.spec.resolution();
        self.wall_distance_sq().into_iter().map(|d| f64::from(d) > r * r).collect()
    }

    /// The cells a disc of `radius` metres reaches from `seeds`: the seeds on free cells (a
    /// configured spawn may stand closer to a wall than the radius), and the cells where the
    /// disc fits ([`GroundTruth::largest_clear_region`]'s test) 4-connected to them.
    pub fn clear_reachable_from(&self, radius: f64, seeds: &[(usize, usize)]) -> Vec<bool> {
        let mut occupied: Vec<bool> = self.clear_cells(radius).into_iter().map(|c| !c).collect();
        for &(ix, iy) in seeds {
            if !self.is_occupied(ix, iy) {
                occupied[self.spec.index(ix, iy)] = false;
            }
        }
        GroundTruth { spec: self.spec, occupied }.reachable_from(seeds)
    }

    /// The cells where a disc of `radius` metres fits (as [`GroundTruth::is_clear`] at the
    /// cell's centre: every cell whose centre lies within `radius` is on the grid and free)
    /// that form the largest 4-connected region of such cells: the largest part of the map a
    /// robot of that radius can move in. Ties go to the region with the lowest cell index;
    /// empty when the disc fits nowhere. `O(cells)` (one distance transform, one labelling).
    pub fn largest_clear_region(&self, radius: f64) -> CellSet {
        if !(radius.is_finite() && radius >= 0.0) {
            return CellSet::from_flags(&[]);
        }
        let mut clear = self.clear_cells(radius);
        let centres =
            GroundTruth { spec: self.spec, occupied: clear.iter().map(|&c| !c).collect() };
        match centres.largest_free_region() {
            Some((seed, _)) => {
                clear = centres.reachable_from(&[seed]);
                CellSet::from_flags(&clear)
            }
            None => CellSet::from_flags(&[]),
        }
    }
}

/// No cell of the set within the grid, or one farther than 2¹⁶ cells: the distance
/// [`GroundTruth::set_distance_sq`] gives then (cells²).
pub const FAR: u32 = u32::MAX;

/// The squared distance transform of `occupied` on a `w × h` grid (see
/// [`GroundTruth::wall_distance_sq`]); `edge`: the rows and columns just off the grid count
/// as occupied.
fn distance_sq(w: usize, h: usize, occupied: &[bool], edge: bool) -> Vec<u32> {
    // Without the edge, "none in this column" is a distance beyond any real one; the
    // arithmetic below stays exact in i64 ((2³⁰ + 2²⁶)² + (2²⁶)² < 2⁶³).
    let start: u32 = if edge { 0 } else { 1 << 30 };

    // Pass 1: per column, the distance to the nearest set cell in the column (with `edge`,
    // the rows -1 and h off the grid are set). At most 2³⁰ + h: fits u32.
    // Row by row (cache order): from below, then from above.
    let mut g = vec![0u32; w * h];
    let mut below = vec![start; w];
    for y in 0..h {
        let (occ, row) = (&occupied[y * w..(y + 1) * w], &mut g[y * w..(y + 1) * w]);
        for ((d, &o), b) in row.iter_mut().zip(occ).zip(&mut below) {
            *b = if o { 0 } else { *b + 1 };
            *d = *b;
        }
    }
    let mut above = vec![start; w];
    for y in (0..h).rev() {
        let (occ, row) = (&occupied[y * w..(y + 1) * w], &mut g[y * w..(y + 1) * w]);
        for ((d, &o), a) in row.iter_mut().zip(occ).zip(&mut above) {
            *a = if o { 0 } else { *a + 1 };
            *d = (*d).min(*a);
        }
    }
    // Pass 2: per row, over the columns -1..=w (the two off the grid: g = 0 with `edge`).
    let n = w + 2;
    let column = |row: &[u32], u: usize| -> i64 {
        if u == 0 || u == n - 1 {
            i64::from(start)
        } else {
            i64::from(row[u - 1])
        }
    };
    // Grid sides are at most MAX_CELLS = 2²⁶: the arithmetic in i64 is exact.
    #[allow(clippy::cast_possible_wrap)]
    let f = |row: &[u32], x: usize, i: usize| -> i64 {
        let (d, gi) = (x.abs_diff(i) as i64, column(row, i));
        d * d + gi * gi
    };
    // The first column from which parabola u lies below parabola i (i < u), minus one.
    #[allow(clippy::cast_possible_wrap)]
    let sep = |row: &[u32], i: usize, u: usize| -> i64 {
        let (gi, gu) = (column(row, i), column(row, u));
        let (i, u) = (i as i64, u as i64);
        (u * u - i * i + gu * gu - gi * gi).div_euclid(2 * (u - i))
    };
    let mut out = vec![0u32; w * h];
    // The envelope: parabolas s[..=q] (q = -1: none), s[k] lowest from column t[k] on.
    let (mut s, mut t) = (vec![0usize; n], vec![0usize; n]);
    for y in 0..h {
        let row = &g[y * w..(y + 1) * w];
        let mut q: isize = 0;
        s[0] = 0;
        t[0] = 0;
        #[allow(clippy::cast_sign_loss)] // q ≥ 0 where it indexes
        for u in 1..n {
            while q >= 0 && f(row, t[q as usize], s[q as usize]) > f(row, t[q as usize], u) {
                q -= 1;
            }
            if q < 0 {
                q = 0;
                s[0] = u;
            } else {
                let at = 1 + sep(row, s[q as usize], u);
                #[allow(clippy::cast_possible_wrap, clippy::cast_possible_truncation)]
                if at < n as i64 {
                    q += 1;
                    s[q as usize] = u;
                    t[q as usize] = at as usize;
                }
            }
        }
        #[allow(clippy::cast_sign_loss)] // q ≥ 0 until after column 0
        for u in (0..n).rev() {
            if (1..n - 1).contains(&u) {
                // With the edge every cell is within half the grid's short side (+1) of a wall,
                // sides at most MAX_CELLS: far below 2³². Without it, beyond is FAR.
                let d = u32::try_from(f(row, u, s[q as usize])).unwrap_or(FAR);
                out[y * w + u - 1] = d;
            }
            if u == t[q as usize] {
                q -= 1;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::GridSpec;
    use proptest::prelude::*;

    /// The distances by brute force: every wall cell, and the ring of cells off the grid.
    #[allow(clippy::cast_possible_wrap, clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    fn brute(gt: &GroundTruth) -> Vec<u32> {
        let spec = gt.spec();
        let (w, h) = (spec.width() as i64, spec.height() as i64);
        let mut walls = Vec::new();
        for y in -1..=h {
            for x in -1..=w {
                let off = x < 0 || y < 0 || x >= w || y >= h;
                if off || gt.is_occupied(x as usize, y as usize) {
                    walls.push((x, y));
                }
            }
        }
        let mut out = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let d = walls.iter().map(|&(a, b)| (a - x).pow(2) + (b - y).pow(2)).min().unwrap();
                out.push(u32::try_from(d).unwrap());
            }
        }
        out
    }

    proptest! {
        #[test]
        fn the_distance_transform_is_exact(
            w in 1usize..20, h in 1usize..20, bits in proptest::collection::vec(0u8..10, 400)
        ) {
            let spec = GridSpec::new(w, h, 1.0, [0.0, 0.0]).unwrap();
            // Mostly free, so that distances grow past 1.
            let occupied = bits[..w * h].iter().map(|&b| b == 0).collect();
            let gt = GroundTruth::new(spec, occupied).unwrap();
            prop_assert_eq!(gt.wall_distance_sq(), brute(&gt));
        }

        #[test]
        fn the_set_distance_transform_is_exact_and_ignores_the_edge(
            w in 1usize..20, h in 1usize..20, bits in proptest::collection::vec(0u8..12, 400)
        ) {
            let spec = GridSpec::new(w, h, 1.0, [0.0, 0.0]).unwrap();
            let gt = GroundTruth::filled(spec, false);
            let set: Vec<bool> = bits[..w * h].iter().map(|&b| b == 0).collect();
            let cells: Vec<(i64, i64)> = (0..w * h)
                .filter(|&i| set[i])
                .map(|i| (i64::try_from(i % w).unwrap(), i64::try_from(i / w).unwrap()))
                .collect();
            let expected: Vec<u32> = (0..w * h)
                .map(|i| {
                    let (x, y) = (i64::try_from(i % w).unwrap(), i64::try_from(i / w).unwrap());
                    cells
                        .iter()
                        .map(|&(a, b)| u32::try_from((a - x).pow(2) + (b - y).pow(2)).unwrap())
                        .min()
                        .unwrap_or(FAR)
                })
                .collect();
            prop_assert_eq!(gt.set_distance_sq(&set), expected);
        }

        #[test]
        fn the_region_is_where_the_disc_fits_at_cell_centres(
            w in 1usize..16, h in 1usize..16, bits in proptest::collection::vec(0u8..12, 256),
            radius in 0.0f64..3.0
        ) {
            let spec = GridSpec::new(w, h, 0.5, [1.0, -2.0]).unwrap();
            let occupied = bits[..w * h].iter().map(|&b| b == 0).collect();
            let gt = GroundTruth::new(spec, occupied).unwrap();
            let region = gt.largest_clear_region(radius);
            for i in 0..spec.len() {
                let (ix, iy) = spec.cell(i);
                let [x, y] = spec.cell_center(ix, iy);
                if region.contains(i) {
                    // Away from the exact boundary (where float rounding decides), the same.
                    prop_assert!(gt.is_clear(x, y, radius * (1.0 - 1e-9)), "cell {:?}", (ix, iy));
                }
            }
            let k: Vec<usize> = (0..region.len()).map(|k| region.nth(k).unwrap()).collect();
            let want: Vec<usize> = (0..spec.len()).filter(|&i| region.contains(i)).collect();
            prop_assert_eq!(k, want);
            prop_assert_eq!(region.nth(region.len()), None);
        }
    }

    #[test]
    fn the_largest_region_wins_and_narrow_gaps_split_regions() {
        // Two rooms joined by a one-cell slit: a disc of radius 1 cell passes no slit.
        let gt = GroundTruth::from_rows(
            &[
                "##############",
                "#......#.....#",
                "#......#.....#",
                "#.............",
                "#......#.....#",
                "#......#.....#",
                "##############",
            ],
            1.0,
        );
        let region = gt.largest_clear_region(1.0);
        // Centres with every cell within 1 free: the west room's inner 4 × 3 cells and the
        // cell before the slit (its walls only diagonal, √2 away); the east room's 11 are apart.
        assert_eq!(region.len(), 13);
        assert!(region.contains(gt.spec().index(6, 3)) && !region.contains(gt.spec().index(7, 3)));
        assert!(region.contains(gt.spec().index(2, 2)));
        assert!(!region.contains(gt.spec().index(10, 3)), "the east room is apart");
        let small = gt.largest_clear_region(0.5);
        assert_eq!(small.len(), gt.free_cell_count(), "a point robot passes the slit");
        assert!(gt.largest_clear_region(10.0).is_empty());
        assert!(gt.largest_clear_region(f64::NAN).is_empty());
    }
}
