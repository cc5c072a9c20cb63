//! What a visit would reveal, read from the ground truth: for privileged experts (teachers
//! that training may consult) and for analysis. Never part of an observation, of the info, or
//! of the [`BeliefView`](super::BeliefView) the agents plan on.

use std::f64::consts::TAU;

use crate::error::{CoreError, Result};
use crate::map::UNKNOWN;
use crate::sensor::traverse;

use super::Sim;

impl Sim {
    /// For each of `points` (metres), the area in m² of the cells unknown on `robot`'s map that
    /// a full turn of the lidar there would observe in the ground truth: the lidar's number of
    /// beams spread over 360° (the robot can turn), each up to its range and including the
    /// first wall cell it meets, as the lidar itself observes. A point off the map or inside a
    /// wall reveals 0. Costs beams × cells per beam per point, never the map.
    pub fn revealed_area(&self, robot: usize, points: &[[f64; 2]]) -> Result<Vec<f64>> {
        self.check_robot(robot)?;
        if let Some(p) = points.iter().find(|p| !(p[0].is_finite() && p[1].is_finite())) {
            return Err(CoreError::config("points", format!("must be finite metres, got {p:?}")));
        }
        let belief = self.belief_of(robot);
        let spec = *belief.spec();
        let known = belief.logodds();
        let walls = self.world.truth.occupied();
        let range = self.config.lidar.max_range;
        let beams = self.config.lidar.beams.max(1);
        // Cells already counted for this point: a bitset over the square the beams can reach,
        // so cells crossed by several beams count once.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        // range / res ≥ 0, bounded by validation
        let half = (range / spec.resolution()).ceil() as usize + 1;
        let side = 2 * half + 1;
        let mut seen = vec![0u64; (side * side).div_ceil(64)];
        let width = spec.width();
        let area = spec.cell_area();
        let mut out = Vec::with_capacity(points.len());
        for &p in points {
            let Some((cx, cy)) = spec.world_to_cell(p[0], p[1]) else {
                out.push(0.0);
                continue;
            };
            if walls[spec.index(cx, cy)] {
                out.push(0.0);
                continue;
            }
            seen.fill(0);
            let mut count = 0u64;
            for b in 0..beams {
                #[allow(clippy::cast_precision_loss)] // beams ≤ 8192
                let angle = TAU * b as f64 / beams as f64;
                traverse(&spec, p, [angle.cos(), angle.sin()], range, |index, _| {
                    let (ix, iy) = (index % width, index / width);
                    // Within `half` of the centre: a beam of length `range` reaches no further.
                    let (lx, ly) = (ix + half - cx, iy + half - cy);
                    let bit = ly * side + lx;
                    if seen[bit / 64] & (1 << (bit % 64)) == 0 {
                        seen[bit / 64] |= 1 << (bit % 64);
                        if known[index] == UNKNOWN {
                            count += 1;
                        }
                    }
                    !walls[index]
                });
            }
            #[allow(clippy::cast_precision_loss)] // a count of cells
            out.push(count as f64 * area);
        }
        Ok(out)
    }
}
