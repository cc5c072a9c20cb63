//! Beams, noise and the fused sense-and-map pass.

use rand::RngExt;

use crate::config::LidarConfig;
use crate::map::BeliefMap;
use crate::world::GroundTruth;

use super::traversal::{ray_disc, traverse, TraversalEnd};

/// A 2D range sensor at the robot's centre.
#[derive(Debug, Clone)]
pub struct Lidar {
    max_range: f64,
    noise_std: f64,
    /// Beam angles relative to the heading, counter-clockwise from the right edge of the view.
    offsets: Vec<f64>,
    /// Cells of the current beam with their entry distance (reused buffer).
    ray: Vec<(u32, f64)>,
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

impl Lidar {
    /// Beams spread evenly over the field of view; a full circle does not repeat its first beam.
    pub fn new(c: &LidarConfig) -> Self {
        let fov = c.fov_deg.to_radians();
        let full = (c.fov_deg - 360.0).abs() < 1e-9;
        #[allow(clippy::cast_precision_loss)] // beams ≤ 8192
        let n = c.beams as f64;
        let offsets = (0..c.beams)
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
        Self { max_range: c.max_range, noise_std: c.noise_std, offsets, ray: Vec::new() }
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

    /// Take a scan from `pose` and fold it into `belief` in the same pass.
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
        belief: &mut BeliefMap,
        pose: [f64; 3],
        discs: &[([f64; 2], f64)],
        rng: &mut impl rand::Rng,
        out: &mut Scan,
    ) {
        out.pose = pose;
        out.ranges.clear();
        out.returned.clear();
        let spec = truth.spec();
        let occupied = truth.occupied();
        let origin = [pose[0], pose[1]];
        for &offset in &self.offsets {
            let angle = pose[2] + offset;
            let dir = [angle.cos(), angle.sin()];
            let t_robot = discs
                .iter()
                .filter_map(|&(c, r)| ray_disc(origin, dir, c, r))
                .fold(f64::INFINITY, f64::min);
            let length = self.max_range.min(t_robot);
            self.ray.clear();
            let ray = &mut self.ray;
            let end = traverse(&spec, origin, dir, length, |i, t| {
                #[allow(clippy::cast_possible_truncation)] // index < MAX_CELLS = 2²⁶
                ray.push((i as u32, t));
                !occupied[i]
            });
            // (true range, the wall cell hit if any, whether the beam returned)
            let (range, wall_hit) = match end {
                TraversalEnd::Stopped(t) => (t, true),
                TraversalEnd::OffMap(t) => (t.min(length), t <= length),
                TraversalEnd::Length => (length, t_robot <= self.max_range),
            };
            let returned = wall_hit || range < self.max_range;
            let measured = if returned && self.noise_std > 0.0 {
                (range + self.noise_std * standard_normal(rng)).clamp(0.0, self.max_range)
            } else {
                range
            };
            let wall_cell = matches!(end, TraversalEnd::Stopped(_));
            let cells = self.ray.len();
            for k in 0..cells {
                let (index, _) = self.ray[k];
                let exit = self.ray.get(k + 1).map_or(f64::INFINITY, |c| c.1);
                let is_last = k + 1 == cells;
                if !returned {
                    // No return: everything crossed within range is open space.
                    belief.observe(index as usize, false);
                } else if exit <= measured && !is_last {
                    belief.observe(index as usize, false);
                } else {
                    // The measured end-point lies in this cell.
                    if wall_cell {
                        belief.observe(index as usize, true);
                    }
                    break;
                }
            }
            #[allow(clippy::cast_possible_truncation)] // metres, f32 is plenty
            out.ranges.push(measured as f32);
            out.returned.push(returned);
        }
    }
}

/// One standard normal draw (Box–Muller), from a seeded stream: reproducible everywhere.
fn standard_normal(rng: &mut impl rand::Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
