//! Floor plans with the shapes real building maps have and axis-aligned generators lack: rooms
//! rotated by any angle, walls several cells thick at any angle (rasterised, so a slanted wall
//! is a staircase of cells), staircase walls, one-cell slits, and dead-end corridors.
//!
//! These are the shapes that break frontier exploration on maps drawn by SLAM or from floor
//! plans (frontier cells touching the seen space only at a corner, goals in dead ends, beams
//! through slits), so the tests and the benchmark use them beside the scenario worlds.

use std::f64::consts::{FRAC_PI_2, PI};

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use super::{Generator, GroundTruth};
use crate::error::{CoreError, Result};
use crate::geometry::GridSpec;
use crate::schema::{above, closed, config_table, of, range};

/// Outer wall thickness, metres.
const BORDER_M: f64 = 0.2;
/// Placement attempts per feature before it is left out.
const TRIES: usize = 200;

config_table! {
    /// `[world.floorplan]`: how many features of each kind, and their sizes. The defaults: five
    /// rooms of 2.5–5 m, four thick walls, two staircases and two dead ends, walls 0.1–0.3 m
    /// thick, 1 m doors, 1.2 m of clearance.
    #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields, default)]
    pub struct FloorplanParams(p) {
        /// Rotated rooms, each with one door and perhaps a slit.
        rooms: u32 = 5, range(0..=1000);
        /// Free-standing thick walls at random angles.
        walls: u32 = 4, range(0..=1000);
        /// Staircase walls (alternating horizontal and vertical steps).
        staircases: u32 = 2, range(0..=1000);
        /// Dead-end corridors (two parallel walls closed at one end).
        dead_ends: u32 = 2, range(0..=1000);
        /// Smallest room side, metres.
        room_min: f64 = 2.5, range(1.0..=100.0).metres();
        /// Largest room side, metres.
        room_max: f64 = 5.0, range(closed(of("room_min", p.room_min), 100.0)).metres();
        /// Door width, metres (robots pass through it).
        door_width: f64 = 1.0, range(above(0.0, 10.0)).metres();
        /// Thinnest wall, metres.
        wall_min: f64 = 0.1, range(above(0.0, 2.0)).metres();
        /// Thickest wall, metres.
        wall_max: f64 = 0.3, range(closed(of("wall_min", p.wall_min), 2.0)).metres();
        /// Free space kept between features, metres (robots pass between them).
        clearance: f64 = 1.2, range(0.0..=10.0).metres();
        /// Probability that a room wall also has a one-cell slit (beams pass, robots do not).
        slit_probability: f64 = 0.5, range(0.0..=1.0);
    }
}

impl Generator for FloorplanParams {
    fn validate(&self, prefix: &str) -> Result<()> {
        self.check_fields(prefix)
    }

    fn generate(&self, spec: GridSpec, seed: u64) -> Result<(GroundTruth, Option<Vec<u8>>)> {
        floorplan(spec, self, seed).map(|truth| (truth, None))
    }
}

/// A segment `a`–`b` in metres drawn `thickness` metres wide: every cell whose centre lies
/// within half the thickness of it (at least half a cell, so a thin wall stays closed).
fn thick_segment(gt: &mut GroundTruth, a: [f64; 2], b: [f64; 2], thickness: f64) {
    let spec = gt.spec();
    let res = spec.resolution();
    let r = (0.5 * thickness).max(0.5 * res * std::f64::consts::SQRT_2);
    let (x0, x1) = (a[0].min(b[0]) - r, a[0].max(b[0]) + r);
    let (y0, y1) = (a[1].min(b[1]) - r, a[1].max(b[1]) + r);
    let (Some(lo), Some(hi)) = (clamped_cell(&spec, x0, y0), clamped_cell(&spec, x1, y1)) else {
        return;
    };
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    for iy in lo.1..=hi.1 {
        for ix in lo.0..=hi.0 {
            let [px, py] = spec.cell_center(ix, iy);
            let t = if len2 > 0.0 {
                (((px - a[0]) * dx + (py - a[1]) * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (qx, qy) = (a[0] + t * dx - px, a[1] + t * dy - py);
            if qx * qx + qy * qy <= r * r {
                gt.set_occupied(ix, iy, true);
            }
        }
    }
}

/// The cell containing `(x, y)`, clamped onto the grid.
fn clamped_cell(spec: &GridSpec, x: f64, y: f64) -> Option<(usize, usize)> {
    let [ox, oy] = spec.origin();
    let res = spec.resolution();
    #[allow(clippy::cast_precision_loss)] // grid sides are far below 2^52
    let (w, h) = (spec.width() as f64, spec.height() as f64);
    if w < 1.0 || h < 1.0 {
        return None;
    }
    let cx = ((x - ox) / res).floor().clamp(0.0, w - 1.0);
    let cy = ((y - oy) / res).floor().clamp(0.0, h - 1.0);
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // clamped onto the grid
    Some((cx as usize, cy as usize))
}

/// Frees every cell whose centre lies within `r` metres of `c`.
fn clear_disc(gt: &mut GroundTruth, c: [f64; 2], r: f64) {
    let spec = gt.spec();
    let (Some(lo), Some(hi)) =
        (clamped_cell(&spec, c[0] - r, c[1] - r), clamped_cell(&spec, c[0] + r, c[1] + r))
    else {
        return;
    };
    for iy in lo.1..=hi.1 {
        for ix in lo.0..=hi.0 {
            let [px, py] = spec.cell_center(ix, iy);
            if (px - c[0]).hypot(py - c[1]) <= r {
                gt.set_occupied(ix, iy, false);
            }
        }
    }
}

/// `p` rotated by `theta` about `c`.
fn rotate(c: [f64; 2], p: [f64; 2], theta: f64) -> [f64; 2] {
    let (s, co) = theta.sin_cos();
    let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
    [c[0] + co * dx - s * dy, c[1] + s * dx + co * dy]
}

/// A point `t` of the way from `a` to `b`.
fn lerp(a: [f64; 2], b: [f64; 2], t: f64) -> [f64; 2] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

/// A feature's bounding disc, for placement without overlap.
#[derive(Debug, Clone, Copy)]
struct Disc {
    centre: [f64; 2],
    radius: f64,
}

/// A floor plan of `spec` from `seed`: an outer wall, then rooms, thick walls, staircases and
/// dead ends placed at random where their bounding discs keep `clearance` from each other and
/// from the outer wall (features that find no place in [`TRIES`] draws are left out); only the
/// largest 4-connected free region is kept.
///
/// Rooms are rectangles rotated by an angle in [0°, 90°) with walls `wall_min`–`wall_max`
/// thick, one door of `door_width` in the middle of a random side and, with
/// `slit_probability`, a one-cell slit in another side. Because every feature keeps
/// `clearance` from the others and each room has a door, all free space a robot of diameter
/// below the clearance and the door width fits through is connected.
pub fn floorplan(spec: GridSpec, params: &FloorplanParams, seed: u64) -> Result<GroundTruth> {
    params.validate("world.floorplan")?;
    let res = spec.resolution();
    let [ox, oy] = spec.origin();
    let [ew, eh] = spec.extent();
    if ew < 4.0 * BORDER_M + params.clearance || eh < 4.0 * BORDER_M + params.clearance {
        return Err(CoreError::config(
            "world",
            format!("a floor plan needs more than {ew}×{eh} m: make the world larger"),
        ));
    }
    let mut gt = GroundTruth::filled(spec, false);
    let (w, h) = (spec.width(), spec.height());
    let b = ((BORDER_M / res).round().max(1.0)).min(f64::from(u32::MAX));
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // clamped above
    let b = b as usize;
    for iy in 0..h {
        for ix in 0..w {
            if ix < b || iy < b || ix + b >= w || iy + b >= h {
                gt.set_occupied(ix, iy, true);
            }
        }
    }
    let mut rng = Pcg64Mcg::seed_from_u64(seed ^ 0x00f1_002b_1a11);
    let mut placed: Vec<Disc> = Vec::new();
    let margin = BORDER_M + params.clearance;
    let place = |rng: &mut Pcg64Mcg, radius: f64, placed: &mut Vec<Disc>| {
        let (x_lo, x_hi) = (ox + margin + radius, ox + ew - margin - radius);
        let (y_lo, y_hi) = (oy + margin + radius, oy + eh - margin - radius);
        if x_lo > x_hi || y_lo > y_hi {
            return None;
        }
        for _ in 0..TRIES {
            let c = [rng.random_range(x_lo..=x_hi), rng.random_range(y_lo..=y_hi)];
            let free = placed.iter().all(|d| {
                (d.centre[0] - c[0]).hypot(d.centre[1] - c[1])
                    >= d.radius + radius + params.clearance
            });
            if free {
                placed.push(Disc { centre: c, radius });
                return Some(c);
            }
        }
        None
    };
    let thickness = |rng: &mut Pcg64Mcg| rng.random_range(params.wall_min..=params.wall_max);
    for _ in 0..params.rooms {
        let sx = rng.random_range(params.room_min..=params.room_max);
        let sy = rng.random_range(params.room_min..=params.room_max);
        let theta = rng.random_range(0.0..FRAC_PI_2);
        let t = thickness(&mut rng);
        let door_side = rng.random_range(0..4usize);
        let slit_side = (door_side + rng.random_range(1..4usize)) % 4;
        let slit = rng.random_bool(params.slit_probability);
        let radius = 0.5 * sx.hypot(sy) + t;
        let Some(c) = place(&mut rng, radius, &mut placed) else { continue };
        let corner = |u: f64, v: f64| rotate(c, [c[0] + u * 0.5 * sx, c[1] + v * 0.5 * sy], theta);
        let corners = [corner(-1.0, -1.0), corner(1.0, -1.0), corner(1.0, 1.0), corner(-1.0, 1.0)];
        for side in 0..4 {
            let (a, e) = (corners[side], corners[(side + 1) % 4]);
            let len = (e[0] - a[0]).hypot(e[1] - a[1]);
            if side == door_side {
                // The door's half-width, the wall's half-thickness and a cell of slack.
                let half = (0.5 * params.door_width / len).min(0.45);
                thick_segment(&mut gt, a, lerp(a, e, 0.5 - half), t);
                thick_segment(&mut gt, lerp(a, e, 0.5 + half), e, t);
                clear_disc(&mut gt, lerp(a, e, 0.5), 0.5 * params.door_width);
            } else if slit && side == slit_side {
                // A gap of one cell: half a cell each side of the wall's middle.
                let half = (0.5 * res / len).min(0.45);
                let at = rng.random_range(0.3..0.7);
                thick_segment(&mut gt, a, lerp(a, e, at - half - 0.5 * t / len), t);
                thick_segment(&mut gt, lerp(a, e, at + half + 0.5 * t / len), e, t);
            } else {
                thick_segment(&mut gt, a, e, t);
            }
        }
    }
    for _ in 0..params.walls {
        let len = rng.random_range(1.5..=4.0);
        let theta = rng.random_range(0.0..PI);
        let t = rng.random_range(params.wall_max..=2.0 * params.wall_max);
        let Some(c) = place(&mut rng, 0.5 * len + t, &mut placed) else { continue };
        let a = rotate(c, [c[0] - 0.5 * len, c[1]], theta);
        let e = rotate(c, [c[0] + 0.5 * len, c[1]], theta);
        thick_segment(&mut gt, a, e, t);
    }
    for _ in 0..params.staircases {
        let steps = rng.random_range(3..=7u32);
        let step = rng.random_range(2.0..=6.0) * res;
        let t = thickness(&mut rng);
        let span = f64::from(steps) * step;
        let Some(c) = place(&mut rng, span * std::f64::consts::SQRT_2 * 0.5 + t, &mut placed)
        else {
            continue;
        };
        let (sx, sy) = if rng.random_bool(0.5) { (1.0, 1.0) } else { (1.0, -1.0) };
        let mut p = [c[0] - 0.5 * span * sx, c[1] - 0.5 * span * sy];
        for _ in 0..steps {
            let q = [p[0] + step * sx, p[1]];
            let r = [q[0], q[1] + step * sy];
            thick_segment(&mut gt, p, q, t);
            thick_segment(&mut gt, q, r, t);
            p = r;
        }
    }
    for _ in 0..params.dead_ends {
        let len: f64 = rng.random_range(2.0..=4.0);
        let width = params.door_width.max(1.0);
        let theta = rng.random_range(0.0..2.0 * PI);
        let t = thickness(&mut rng);
        let Some(c) = place(&mut rng, 0.5 * len.hypot(width) + t, &mut placed) else {
            continue;
        };
        let p = |u: f64, v: f64| rotate(c, [c[0] + u * 0.5 * len, c[1] + v * 0.5 * width], theta);
        thick_segment(&mut gt, p(-1.0, -1.0), p(1.0, -1.0), t);
        thick_segment(&mut gt, p(-1.0, 1.0), p(1.0, 1.0), t);
        thick_segment(&mut gt, p(1.0, -1.0), p(1.0, 1.0), t);
    }
    if gt.keep_largest_free_region() == 0 {
        return Err(CoreError::config("world.floorplan", "the features left no free cell"));
    }
    Ok(gt)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> GridSpec {
        GridSpec::new(400, 300, 0.05, [0.0, 0.0]).unwrap()
    }

    #[test]
    fn the_same_seed_draws_the_same_plan() {
        let p = FloorplanParams::default();
        assert_eq!(floorplan(spec(), &p, 3).unwrap(), floorplan(spec(), &p, 3).unwrap());
        assert_ne!(floorplan(spec(), &p, 3).unwrap(), floorplan(spec(), &p, 4).unwrap());
    }

    #[test]
    fn plans_have_cells_touching_the_free_space_only_at_a_corner() {
        // The shape this generator exists for: a wall cell whose only free 8-neighbours are
        // diagonal.
        let gt = floorplan(spec(), &FloorplanParams::default(), 1).unwrap();
        let s = gt.spec();
        let corner_only = (0..s.len()).filter(|&i| {
            let (ix, iy) = s.cell(i);
            gt.is_occupied(ix, iy)
                && s.neighbors4(ix, iy).all(|(x, y)| gt.is_occupied(x, y))
                && s.neighbors8(ix, iy).any(|(x, y)| !gt.is_occupied(x, y))
        });
        assert!(corner_only.count() > 20, "no wall cell meets the free space at a corner only");
    }

    #[test]
    fn the_free_space_is_one_region_with_most_of_the_floor() {
        let gt = floorplan(spec(), &FloorplanParams::default(), 5).unwrap();
        let s = gt.spec();
        let free = (0..s.len()).filter(|&i| !gt.is_occupied(s.cell(i).0, s.cell(i).1)).count();
        let (_, largest) = gt.largest_free_region().unwrap();
        assert_eq!(free, largest, "free space split into regions");
        assert!(free * 2 > s.len(), "only {free} of {} cells free", s.len());
    }

    #[test]
    fn bad_parameters_name_the_field() {
        let p = FloorplanParams { wall_max: 0.05, ..FloorplanParams::default() };
        let e = floorplan(spec(), &p, 0).unwrap_err().to_string();
        assert!(e.contains("world.floorplan.wall_max"), "{e}");
    }
}
