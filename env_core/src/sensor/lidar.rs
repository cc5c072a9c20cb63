//! Beams, noise, and each beam's walk over the ground truth replayed into the belief map.

use rand::RngExt;

use crate::config::LidarConfig;
use crate::map::{BeliefMap, Observers};
use crate::world::GroundTruth;

use super::traversal::{ray_disc, traverse, TraversalEnd};

/// A 2D range sensor at the robot's centre.
#[derive(Debug, Clone)]
pub struct Lidar {
    max_range: f64,
    noise_std: f64,
    /// Beam angles relative to the heading, counter-clockwise from the right edge of the view.
    offsets: Vec<f64>,
    /// `(cos, sin)` of each offset: beams are rotated by the heading, not re-evaluated.
    directions: Vec<[f64; 2]>,
    /// Cells of the current beam with their entry distance (reused buffer).
    ray: Vec<(u32, f32)>,
    /// The second normal deviate of the last Box–Muller draw.
    spare_normal: Option<f64>,
}

/// One scan: the pose it was taken from and one range per beam.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scan {
    /// `[x, y, theta]` of the sensor.
    pub pose: [f64; 3],
    /// Measured range per beam in metres (`max_range` for beams with no return).
    pub ranges: Vec<f32>,
    /// Whether each beam returned (hit a wall or a robot within range).
    pub returned: Vec<bool>,
}

/// What a scan is replayed into, cell by cell.
pub trait ScanTarget {
    /// One reading of cell `index`: `occupied` for a beam's wall end-point, else a miss.
    fn observe(&mut self, index: usize, occupied: bool);

    /// One beam: `ray` holds the cells it crossed with their entry distances (increasing),
    /// the first `misses` of them are misses, and with `hit` the next one holds the wall
    /// end-point, `measured` metres from the sensor.
    #[inline]
    fn observe_beam(&mut self, ray: &[(u32, f32)], misses: usize, hit: bool, measured: f32) {
        let _ = measured;
        for &(index, _) in &ray[..misses] {
            self.observe(index as usize, false);
        }
        if hit {
            self.observe(ray[misses].0 as usize, true);
        }
    }
}

/// The cells of a beam within `range` of the sensor: of the `misses` cells, those the beam
/// leaves within `range` (a cell's exit is the next cell's entry; the last missed cell of a beam
/// that ends within `range` leaves it there too), and the hit if its end-point is within
/// `range`. Visser & Slamet's safe region is the grid these cells build (`frontier.safe_range`).
#[inline]
fn within_range(
    ray: &[(u32, f32)],
    misses: usize,
    hit: bool,
    measured: f32,
    range: f32,
) -> (usize, bool) {
    if measured <= range {
        return (misses, hit);
    }
    (misses.min(cells_left_within(ray, range)), false)
}

/// How many leading cells of `ray` the beam leaves within `distance` of the sensor: a cell's
/// exit is the next cell's entry (the entries increase, so a binary search finds the cut).
#[inline]
fn cells_left_within(ray: &[(u32, f32)], distance: f32) -> usize {
    ray.get(1..).map_or(0, |rest| rest.partition_point(|c| c.1 <= distance))
}

/// A scan into a belief (or a [`TeamScan`]) and, cut at `range`, into the safe-region grid.
#[derive(Debug)]
pub struct SafeScan<'a, T: ScanTarget> {
    /// Where the whole scan goes.
    pub full: T,
    /// The safe-region grid.
    pub safe: &'a mut BeliefMap,
    /// The safety distance `r_safe`, metres.
    pub range: f32,
}

impl<T: ScanTarget> ScanTarget for SafeScan<'_, T> {
    /// A reading without its beam carries no distance: it goes into the belief map only (the
    /// lidar always replays whole beams, through `observe_beam`).
    #[inline]
    fn observe(&mut self, index: usize, occupied: bool) {
        self.full.observe(index, occupied);
    }

    #[inline]
    fn observe_beam(&mut self, ray: &[(u32, f32)], misses: usize, hit: bool, measured: f32) {
        self.full.observe_beam(ray, misses, hit, measured);
        let (misses, hit) = within_range(ray, misses, hit, measured, self.range);
        self.safe.observe_beam(ray, misses, hit, measured);
    }
}

impl ScanTarget for BeliefMap {
    #[inline]
    fn observe(&mut self, index: usize, occupied: bool) {
        BeliefMap::observe(self, index, occupied);
    }
}

impl<T: ScanTarget + ?Sized> ScanTarget for &mut T {
    #[inline]
    fn observe(&mut self, index: usize, occupied: bool) {
        (**self).observe(index, occupied);
    }

    #[inline]
    fn observe_beam(&mut self, ray: &[(u32, f32)], misses: usize, hit: bool, measured: f32) {
        (**self).observe_beam(ray, misses, hit, measured);
    }
}

/// The scan of robot `robot` of a team: into the shared belief, every touched cell also marked
/// in `observers` (the overlap between robots).
#[derive(Debug)]
pub struct TeamScan<'a> {
    /// The team's belief map.
    pub belief: &'a mut BeliefMap,
    /// Who observed which cell.
    pub observers: &'a mut Observers,
    /// The scanning robot.
    pub robot: u16,
}

impl ScanTarget for TeamScan<'_> {
    #[inline]
    fn observe(&mut self, index: usize, occupied: bool) {
        self.belief.observe(index, occupied);
        self.observers.mark(index, self.robot);
    }
}

impl Lidar {
    /// Beams spread evenly over the field of view; a full circle does not repeat its first beam.
    pub fn new(c: &LidarConfig) -> Self {
        let fov = c.fov_deg.to_radians();
        let full = (c.fov_deg - 360.0).abs() < 1e-9;
        #[allow(clippy::cast_precision_loss)] // beams ≤ 8192
        let n = c.beams as f64;
        let offsets: Vec<f64> = (0..c.beams)
            .map(|i| {
                #[allow(clippy::cast_precision_loss)]
                let i = i as f64;
                if full {
                    -std::f64::consts::PI + fov * i / n
                } else if c.beams == 1 {
                    0.0
                } else {
                    -fov / 2.0 + fov * i / (n - 1.0)
                }
            })
            .collect();
        let directions = offsets.iter().map(|o: &f64| [o.cos(), o.sin()]).collect();
        Self {
            max_range: c.max_range,
            noise_std: c.noise_std,
            offsets,
            directions,
            ray: Vec::new(),
            spare_normal: None,
        }
    }

    /// Number of beams.
    pub fn beams(&self) -> usize {
        self.offsets.len()
    }
    /// Maximum range in metres.
    pub fn max_range(&self) -> f64 {
        self.max_range
    }
    /// Beam angles relative to the heading.
    pub fn offsets(&self) -> &[f64] {
        &self.offsets
    }

    /// Take a scan from `pose` and fold it into `belief` (a [`BeliefMap`], or a [`TeamScan`]
    /// that also records who observed each cell).
    ///
    /// Each beam walks the ground truth once (exact grid traversal) and stops at the first
    /// occupied cell; other robots (`discs`: centre and radius) are exact ray/disc tests that cut
    /// the beam short. With noise the measured range is `true + N(0, σ²)`, clamped to
    /// `[0, max_range]`; the belief then marks the cells fully before the measured range as
    /// misses and the cell holding the end-point as a hit (walls only: robots move, they are not
    /// mapped). A beam with no return marks every cell it crossed within range as a miss.
    pub fn scan(
        &mut self,
        truth: &GroundTruth,
        belief: &mut impl ScanTarget,
        pose: [f64; 3],
        discs: &[([f64; 2], f64)],
        rng: &mut impl rand::Rng,
        out: &mut Scan,
    ) {
        self.scan_mapped(truth, belief, pose, None, discs, rng, out);
    }

    /// [`Lidar::scan`] measured from the true `pose` and, with `mapped_from`, folded into
    /// `belief` as seen from that (estimated) pose: each beam's range comes from the walk of
    /// the ground truth from `pose` (the same draws of range noise as without `mapped_from`),
    /// and a second walk from `mapped_from`, along the beam's direction in that pose, marks
    /// the cells it leaves before the measured range as misses and the cell holding the
    /// end-point as a hit when the true beam ended on a wall (no return: every cell within
    /// range a miss; an end-point off the map: no hit). Two walks per beam instead of one,
    /// still beams × cells per beam. `out.pose` is the pose the belief was built from
    /// (`mapped_from`, else `pose`): what the frontier detectors read with the belief.
    /// Without `mapped_from`, one fused walk per beam, as [`Lidar::scan`].
    #[allow(clippy::too_many_arguments)]
    pub fn scan_mapped(
        &mut self,
        truth: &GroundTruth,
        belief: &mut impl ScanTarget,
        pose: [f64; 3],
        mapped_from: Option<[f64; 3]>,
        discs: &[([f64; 2], f64)],
        rng: &mut impl rand::Rng,
        out: &mut Scan,
    ) {
        out.pose = mapped_from.unwrap_or(pose);
        out.ranges.clear();
        out.returned.clear();
        let spec = truth.spec();
        let occupied = truth.occupied();
        let origin = [pose[0], pose[1]];
        let (sin, cos) = pose[2].sin_cos();
        // A scan starts a fresh pair of normal deviates: scans replay alike whatever came before.
        self.spare_normal = None;
        for b in 0..self.directions.len() {
            let [c, s] = self.directions[b];
            let dir = [cos * c - sin * s, sin * c + cos * s];
            let t_robot = discs
                .iter()
                .filter_map(|&(c, r)| ray_disc(origin, dir, c, r))
                .fold(f64::INFINITY, f64::min);
            let length = self.max_range.min(t_robot);
            if let Some(estimate) = mapped_from {
                // Walk 1: the ground truth from the true pose, for the range only.
                let end = traverse(&spec, origin, dir, length, |i, _| !occupied[i]);
                let (range, wall_cell) = Self::range_of(end, length);
                let returned = wall_cell || range < self.max_range;
                let measured = self.measure(range, returned, rng);
                // Walk 2: the belief, from the estimated pose.
                self.replay(&spec, belief, estimate, [c, s], returned, wall_cell, measured, length);
                #[allow(clippy::cast_possible_truncation)] // metres, f32 is plenty
                out.ranges.push(measured as f32);
                out.returned.push(returned);
                continue;
            }
            // Walk 1: the ground truth alone (the floor), recording cells and entry distances.
            self.ray.clear();
            let ray = &mut self.ray;
            let end = traverse(&spec, origin, dir, length, |i, t| {
                #[allow(clippy::cast_possible_truncation)] // index < 2²⁶; metres fit f32
                ray.push((i as u32, t as f32));
                !occupied[i]
            });
            // (true range, whether it ends on a wall cell, whether the beam returned)
            let (range, wall_cell) = Self::range_of(end, length);
            let returned = wall_cell || range < self.max_range;
            let measured = self.measure(range, returned, rng);
            // Walk 2: the belief. Cells that end before the measured end-point are misses; the
            // cell holding the end-point is a hit when the beam ended on a wall. No return: all
            // cells are misses.
            let cells = self.ray.len();
            #[allow(clippy::cast_possible_truncation)] // metres, f32 is plenty
            let measured = measured as f32;
            let misses = if returned { cells_left_within(&self.ray, measured) } else { cells };
            belief.observe_beam(
                &self.ray,
                misses,
                returned && wall_cell && misses < cells,
                measured,
            );
            out.ranges.push(measured);
            out.returned.push(returned);
        }
    }

    /// The true range of a walk of the ground truth that ended at `end` (of a beam `length`
    /// long), and whether it ended on a wall cell.
    #[inline]
    fn range_of(end: TraversalEnd, length: f64) -> (f64, bool) {
        match end {
            TraversalEnd::Stopped(t) => (t, true),
            TraversalEnd::OffMap(t) => (t.min(length), false),
            TraversalEnd::Length => (length, false),
        }
    }

    /// The measured range of a beam of true range `range`: with noise and a return,
    /// `range + N(0, σ²)` clamped to `[0, max_range]`.
    #[inline]
    fn measure(&mut self, range: f64, returned: bool, rng: &mut impl rand::Rng) -> f64 {
        if returned && self.noise_std > 0.0 {
            (range + self.noise_std * self.standard_normal(rng)).clamp(0.0, self.max_range)
        } else {
            range
        }
    }

    /// The belief walk of one beam from the estimated pose `estimate`, along the beam's
    /// direction `offset` (`(cos, sin)` relative to the heading): up to the measured range
    /// when the beam returned, else its whole `length`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn replay(
        &mut self,
        spec: &crate::geometry::GridSpec,
        belief: &mut impl ScanTarget,
        estimate: [f64; 3],
        offset: [f64; 2],
        returned: bool,
        wall_cell: bool,
        measured: f64,
        length: f64,
    ) {
        let (sin, cos) = estimate[2].sin_cos();
        let [c, s] = offset;
        let dir = [cos * c - sin * s, sin * c + cos * s];
        self.ray.clear();
        let ray = &mut self.ray;
        let reach = if returned { measured } else { length };
        let end = traverse(spec, [estimate[0], estimate[1]], dir, reach, |i, t| {
            #[allow(clippy::cast_possible_truncation)] // index < 2²⁶; metres fit f32
            ray.push((i as u32, t as f32));
            true
        });
        let cells = self.ray.len();
        #[allow(clippy::cast_possible_truncation)] // metres, f32 is plenty
        let measured = measured as f32;
        // An end-point beyond the map's edge is no wall cell of this map.
        let end_on_map = !matches!(end, TraversalEnd::OffMap(t) if t <= reach);
        let misses = if returned { cells_left_within(&self.ray, measured) } else { cells };
        belief.observe_beam(
            &self.ray,
            misses,
            returned && wall_cell && end_on_map && misses < cells,
            measured,
        );
    }
}

impl Lidar {
    /// One standard normal deviate (Box–Muller, both deviates of a pair used) from a seeded
    /// stream: reproducible everywhere.
    fn standard_normal(&mut self, rng: &mut impl rand::Rng) -> f64 {
        if let Some(z) = self.spare_normal.take() {
            return z;
        }
        let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
        let u2: f64 = rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare_normal = Some(r * s);
        r * c
    }
}
