//! The explorable area: the free cells a robot's lidar can observe from the poses it can reach.
//!
//! A robot of radius `r` can put its centre on the cells whose centre is more than `r` from
//! every wall cell's centre (its configuration space, as the spawn region reads it); it can
//! reach those 4-connected to a spawn cell. From there its lidar sees along straight lines
//! until a wall, within its range. Robots turn in place, so the field of view does not limit
//! what a pose can see over time. The explorable area is every free cell so seen: a pocket
//! behind a slit narrower than the robot counts only where a beam through the slit reaches it,
//! and a wedge's tip only where a line of sight from the reachable poses enters it.
//!
//! Lines of sight are cast from the cell centres of the reachable set's boundary only: a line
//! from an inner pose leaves the reachable set through its boundary, and what lies beyond is
//! seen from there too. Rays stop on a wall, on re-entering the reachable set (seen from the
//! re-entry cell), and at the range less one cell diagonal (a pose anywhere in a cell reaches
//! it). A line from an inner pose leaves through a boundary cell whose centre can be off the
//! line by half a cell, and the fans have finitely many directions: through slits they see a
//! few percent fewer cells beyond the reachable set than lines from every pose would (6 % on
//! random maps dense with slits, in the oracle test). `O(cells)` for the reachable set, plus
//! `O(boundary × rays × depth)` for the rays: 96 per boundary cell, more only where a ray goes
//! far; depth is how far a ray travels outside the reachable set (a few cells, except through
//! openings).

use crate::geometry::GridSpec;
use crate::sensor::{traverse, TraversalEnd};
use crate::world::GroundTruth;

/// What the explorable mask depends on, to reuse it across resets on the same map.
#[derive(Debug, Clone, PartialEq)]
struct Key {
    spec: GridSpec,
    walls: u64,
    reachable: u64,
    radius: u64,
    range: u64,
}

/// The explorable mask of the last reset and what it was computed from.
#[derive(Debug, Default)]
pub(crate) struct ExplorableCache {
    key: Option<Key>,
    mask: Vec<bool>,
}

/// Whether a 4-neighbour of cell `i` is off the grid or not in `set`.
fn near_edge(set: &[bool], w: usize, i: usize) -> bool {
    let (ix, n) = (i % w, set.len());
    ix == 0
        || ix + 1 == w
        || i < w
        || i + w >= n
        || !set[i - 1]
        || !set[i + 1]
        || !set[i - w]
        || !set[i + w]
}

/// FNV-1a over a mask, a word of 8 flags at a time.
fn fingerprint(flags: &[bool]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325_u64;
    for chunk in flags.chunks(64) {
        let word = chunk.iter().enumerate().fold(0u64, |w, (k, &f)| w | (u64::from(f) << k));
        h ^= word;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The explorable mask (see the module docs) of `truth`: the cells `reach` (from
/// [`GroundTruth::clear_reachable_from`]) and the free cells the lines of sight from its boundary cells reach
/// within `range` metres.
///
/// Each boundary cell casts [`BASE_RAYS`] rays, then one between every two neighbouring rays
/// whose gap at the end of the longer one exceeds a cell, and so on: the fan is dense only
/// where a ray travels far (through an opening), `O(BASE_RAYS)` where walls are near.
pub(crate) fn explorable_cells(truth: &GroundTruth, reach: &[bool], range: f64) -> Vec<bool> {
    let spec = truth.spec();
    let res = spec.resolution();
    let occupied = truth.occupied();
    let (w, n) = (spec.width(), spec.len());
    let length = (range - std::f64::consts::SQRT_2 * res).max(0.0);
    // Below this angle two rays are within a cell of each other over the whole range.
    let finest = res / length.max(res);
    let mut seen = reach.to_vec();
    let mut fans: Vec<(f64, f64, f64, f64)> = Vec::new();
    for i in 0..n {
        if !reach[i] || !near_edge(reach, w, i) {
            continue;
        }
        let (cx, cy) = spec.cell(i);
        let origin = spec.cell_center(cx, cy);
        // Walk one ray until a wall, the reachable set again, or the range: how far it went.
        let cast = |theta: f64, seen: &mut [bool]| -> f64 {
            let (s, c) = theta.sin_cos();
            let end = traverse(&spec, origin, [c, s], length, |j, _| {
                if j == i {
                    return true;
                }
                if occupied[j] || reach[j] {
                    return false;
                }
                seen[j] = true;
                true
            });
            match end {
                TraversalEnd::Stopped(t) | TraversalEnd::OffMap(t) => t,
                TraversalEnd::Length => length,
            }
        };
        #[allow(clippy::cast_precision_loss)]
        let step = std::f64::consts::TAU / BASE_RAYS as f64;
        let first = cast(0.0, &mut seen);
        let mut last = first;
        for k in 1..=BASE_RAYS {
            #[allow(clippy::cast_precision_loss)]
            let theta = step * k as f64;
            let l = if k == BASE_RAYS { first } else { cast(theta, &mut seen) };
            fans.push((theta - step, last, theta, l));
            last = l;
        }
        while let Some((a, la, b, lb)) = fans.pop() {
            if la.max(lb) * (b - a) <= res || b - a <= finest {
                continue;
            }
            let m = 0.5 * (a + b);
            let lm = cast(m, &mut seen);
            fans.push((a, la, m, lm));
            fans.push((m, lm, b, lb));
        }
    }
    seen
}

/// Rays every boundary cell casts before refining its fan: neighbouring rays about half a cell
/// apart seven cells out, where the walls around a robot of a few cells' radius stand.
const BASE_RAYS: usize = 96;

impl ExplorableCache {
    /// The mask of the last [`ExplorableCache::get`] (empty before the first).
    pub fn mask(&self) -> &[bool] {
        &self.mask
    }

    /// The explorable mask for robots of `radius` metres spawned on `seeds` with a lidar of
    /// `range` metres; computed again only when the map, the reachable set or the parameters
    /// differ from the last call's.
    pub fn get(
        &mut self,
        truth: &GroundTruth,
        seeds: &[usize],
        radius: f64,
        range: f64,
    ) -> &[bool] {
        let spec = truth.spec();
        let cells: Vec<(usize, usize)> = seeds.iter().map(|&i| spec.cell(i)).collect();
        let reach = truth.clear_reachable_from(radius, &cells);
        let key = Key {
            spec,
            walls: fingerprint(truth.occupied()),
            reachable: fingerprint(&reach),
            radius: radius.to_bits(),
            range: range.to_bits(),
        };
        if self.key.as_ref() != Some(&key) {
            self.mask = explorable_cells(truth, &reach, range);
            self.key = Some(key);
        }
        &self.mask
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The oracle, by geometry: a free cell is seen when a straight segment from the centre
    /// of some reachable cell to one of nine points spread over the cell, within the range
    /// less a cell diagonal, enters it before any wall cell.
    fn seen_from_every_pose(truth: &GroundTruth, reach: &[bool], range: f64) -> Vec<bool> {
        const SPREAD: [(f64, f64); 9] = [
            (0.0, 0.0),
            (-0.4, -0.4),
            (-0.4, 0.4),
            (0.4, -0.4),
            (0.4, 0.4),
            (0.0, 0.4),
            (0.0, -0.4),
            (0.4, 0.0),
            (-0.4, 0.0),
        ];
        let spec = truth.spec();
        let res = spec.resolution();
        let length = (range - std::f64::consts::SQRT_2 * res).max(0.0);
        let occupied = truth.occupied();
        let mut seen = reach.to_vec();
        for c in (0..spec.len()).filter(|&c| !reach[c] && !occupied[c]) {
            let (x, y) = spec.cell(c);
            let centre = spec.cell_center(x, y);
            'poses: for p in (0..spec.len()).filter(|&p| reach[p]) {
                let (px, py) = spec.cell(p);
                let origin = spec.cell_center(px, py);
                for (u, v) in SPREAD {
                    let q = [centre[0] + u * res, centre[1] + v * res];
                    let (dx, dy) = (q[0] - origin[0], q[1] - origin[1]);
                    let d = dx.hypot(dy);
                    if d > length {
                        continue;
                    }
                    let mut hit = false;
                    traverse(&spec, origin, [dx / d, dy / d], d, |j, _| {
                        hit = j == c;
                        !hit && !occupied[j]
                    });
                    if hit {
                        seen[c] = true;
                        break 'poses;
                    }
                }
            }
        }
        seen
    }

    /// The boundary's fans see what straight lines from every reachable pose see, up to the
    /// lines the fans' directions miss: over 60 random maps dense with walls and slits (18 %
    /// wall cells, radii of 0 to 2.5 cells, ranges of 3 to 14 cells), at most 1/12 of the
    /// cells the oracle sees beyond the reachable set are missed and 1/25 are extra (seen at
    /// the end of the range, where the oracle's points lie just beyond it), no map a third.
    #[test]
    fn boundary_fans_see_what_every_pose_sees() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let spec = GridSpec::new(24, 18, 0.1, [0.0, 0.0]).unwrap();
        let (mut missed_all, mut extra_all, mut beyond_all) = (0, 0, 0);
        for case in 0..60 {
            let mut occupied: Vec<bool> =
                (0..spec.len()).map(|_| rng.random::<f64>() < 0.18).collect();
            occupied[spec.index(12, 9)] = false;
            let radius_cells = rng.random_range(0.0..2.5);
            let range_cells = rng.random_range(3.0..14.0);
            let truth = GroundTruth::new(spec, occupied).unwrap();
            let reach = truth.clear_reachable_from(radius_cells * 0.1, &[(12, 9)]);
            let ours = explorable_cells(&truth, &reach, range_cells * 0.1);
            let oracle = seen_from_every_pose(&truth, &reach, range_cells * 0.1);
            let count = |f: &dyn Fn(usize) -> bool| (0..spec.len()).filter(|&i| f(i)).count();
            let extra = count(&|i| ours[i] && !oracle[i]);
            let missed = count(&|i| oracle[i] && !ours[i]);
            let beyond = count(&|i| oracle[i] && !reach[i]);
            assert!(
                ours.iter().zip(truth.occupied()).all(|(&s, &o)| !(s && o)),
                "case {case}: a wall cell counted as explorable"
            );
            assert!(
                missed.max(extra) * 3 <= beyond.max(30),
                "case {case}: missed {missed}, extra {extra} of the {beyond} cells seen beyond"
            );
            missed_all += missed;
            extra_all += extra;
            beyond_all += beyond;
        }
        // Measured: 177 missed, 55 extra of 2839 (6.2 %, 1.9 %).
        assert!(missed_all * 12 <= beyond_all, "missed {missed_all} of {beyond_all}");
        assert!(extra_all * 25 <= beyond_all, "extra {extra_all} of {beyond_all}");
    }

    fn index(gt: &GroundTruth, ix: usize, iy: usize) -> usize {
        gt.spec().index(ix, iy)
    }

    #[test]
    fn an_open_room_is_explorable_everywhere() {
        let rows =
            ["##########", "#........#", "#........#", "#........#", "#........#", "##########"];
        let gt = GroundTruth::from_rows(&rows, 0.1);
        let mut cache = ExplorableCache::default();
        let seeds = [index(&gt, 4, 2)];
        let mask = cache.get(&gt, &seeds, 0.12, 8.0).to_vec();
        let free: Vec<bool> = gt.occupied().iter().map(|&o| !o).collect();
        assert_eq!(mask, free, "every free cell of a convex room is seen");
    }

    #[test]
    fn a_pocket_behind_a_slit_counts_only_where_beams_pass() {
        // A room, a wall with a one-cell slit, and a pocket behind it, off the slit's line.
        let rows = [
            "###############",
            "#.............#",
            "#.............#",
            "#.............#",
            "#######.#######",
            "#.............#",
            "###############",
        ];
        let gt = GroundTruth::from_rows(&rows, 0.1);
        let reach = gt.clear_reachable_from(0.15, &[(7, 5)]);
        // The robot (0.15 m) does not pass the 0.1 m slit: nothing below the wall is reachable.
        let slit_row = 2; // from_rows puts the first row on top: row 4 of the text is iy 2
        assert!((0..15).all(|ix| !reach[index(&gt, ix, slit_row)]));
        let mask = explorable_cells(&gt, &reach, 8.0);
        // The corridor below the slit is one cell high: beams through the slit do not turn.
        let pocket = (1..14).filter(|&ix| mask[index(&gt, ix, 1)]).count();
        assert!(pocket < 13, "the pocket's far ends are out of sight ({pocket} of 13 seen)");
        assert!(mask[index(&gt, 7, 1)], "the cell under the slit is seen through it");
        assert!(mask[index(&gt, 7, slit_row)], "the slit itself is seen");
    }

    #[test]
    fn the_cache_is_reused_only_for_the_same_map_and_reach() {
        let rows = ["######", "#....#", "#....#", "######"];
        let gt = GroundTruth::from_rows(&rows, 0.1);
        let mut cache = ExplorableCache::default();
        let a = cache.get(&gt, &[index(&gt, 1, 1)], 0.05, 4.0).to_vec();
        let key = cache.key.clone();
        let b = cache.get(&gt, &[index(&gt, 2, 2)], 0.05, 4.0).to_vec();
        assert_eq!(a, b);
        assert_eq!(cache.key, key, "the same reachable set: the same key");
        cache.get(&gt, &[index(&gt, 2, 2)], 0.05, 3.0);
        assert_ne!(cache.key, key, "another range: another key");
    }
}
