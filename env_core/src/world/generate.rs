//! Seeded procedural worlds: offices of rooms and corridors, caves, open fields with obstacles.
//!
//! Every generator is a pure function of `(spec, params, seed)`: the same inputs give a
//! bit-identical grid on every run and platform (a named PCG stream, integer cell arithmetic).
//! Sizes are metres, converted to cells through the resolution (rounded, at least one cell).
//! Every world has a solid border and a free space that is one 4-connected region.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use super::{Generator, GroundTruth};
use crate::error::{CoreError, Result};
use crate::geometry::{GridSpec, MAX_CELLS};
use crate::schema::{above, closed, config_table, of, open, range};

/// Largest size accepted for any length parameter, in metres.
const MAX_METRES: f64 = 1000.0;

/// Border thickness of caves and open fields, in metres (at least one cell).
const BORDER_M: f64 = 0.2;

/// Metres to a whole number of cells (rounded, at least one).
fn cells(metres: f64, res: f64) -> usize {
    let c = (metres / res).round();
    #[allow(clippy::cast_precision_loss)] // MAX_CELLS is a power of two, exact in f64
    let max = MAX_CELLS as f64;
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // clamped to [1, MAX_CELLS]
    let n = c.clamp(1.0, max) as usize;
    n
}

/// Extent of a grid in metres, for error messages.
fn extent(spec: &GridSpec) -> String {
    let [w, h] = spec.extent();
    format!("{w}×{h} m")
}

fn too_small(field: &str, spec: &GridSpec, why: &str) -> CoreError {
    CoreError::config(field, format!("the {} map is too small: {why}", extent(spec)))
}

// ---------------------------------------------------------------------------------------------
// Rooms

config_table! {
    /// Parameters of [`rooms`]: an office of rectangular rooms, some separated by corridors.
    /// The defaults make a 20 × 20 m office of rooms of 3–6 m, 1.6 m corridors, 1 m doors and
    /// 0.15 m walls.
    #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields, default)]
    pub struct RoomsParams(p) {
        /// Smallest room side in metres; no split makes a room narrower than this.
        room_min: f64 = 3.0, range(above(0.0, MAX_METRES)).metres();
        /// Rooms with a side longer than this (metres) are split, while both halves can keep
        /// `room_min`; a room may stay larger when it cannot be split.
        room_max: f64 = 6.0,
            range(closed(of("room_min", p.room_min), MAX_METRES))
                .metres()
                .note(format!("(from room_min = {})", p.room_min));
        /// Width of corridor strips in metres; 0 disables corridors.
        corridor_width: f64 = 1.6, range(0.0..=MAX_METRES).metres();
        /// Width of each door in metres (at most `room_min`).
        door_width: f64 = 1.0,
            range(above(0.0, of("room_min", p.room_min)))
                .metres()
                .note(format!("(at most room_min = {})", p.room_min));
        /// Thickness of every wall, the outer border included, in metres.
        wall_thickness: f64 = 0.15, range(above(0.0, 10.0)).metres();
    }
}

impl Generator for RoomsParams {
    fn generate(&self, spec: GridSpec, seed: u64) -> Result<(GroundTruth, Option<Vec<u8>>)> {
        rooms(spec, self, seed).map(|truth| (truth, None))
    }

    /// Checks every field; errors name `{prefix}.field`, the allowed range and the value.
    fn validate(&self, prefix: &str) -> Result<()> {
        self.check_fields(prefix)
    }
}

/// A free rectangle of cells, half-open.
#[derive(Debug, Clone, Copy)]
struct Region {
    x0: usize,
    y0: usize,
    x1: usize,
    y1: usize,
}

/// A straight wall of `thickness` cells across an axis, from `start` (in that axis) over the
/// `along` range of the other axis.
#[derive(Debug, Clone, Copy)]
struct Wall {
    /// Wall runs along y (splits x) when true.
    vertical: bool,
    start: usize,
    along0: usize,
    along1: usize,
}

/// An office: the floor inside a `wall_thickness` border is split recursively (BSP) along its
/// longer side while a side exceeds `room_max`; splits leave rooms of at least `room_min`, and
/// long splits may leave a corridor strip between two walls. After all walls stand, every
/// splitting wall gets one door where both of its sides are free, so all free cells are
/// mutually reachable.
pub fn rooms(spec: GridSpec, params: &RoomsParams, seed: u64) -> Result<GroundTruth> {
    let mut gt = rooms_layout(spec, params, seed)?;
    // The construction connects everything; this is a no-op kept as a guarantee.
    gt.keep_largest_free_region();
    Ok(gt)
}

fn rooms_layout(spec: GridSpec, params: &RoomsParams, seed: u64) -> Result<GroundTruth> {
    params.validate("world.rooms")?;
    let res = spec.resolution();
    let (w, h) = (spec.width(), spec.height());
    let t = cells(params.wall_thickness, res);
    let room_min = cells(params.room_min, res);
    let room_max = cells(params.room_max, res).max(room_min);
    let corridor = if params.corridor_width > 0.0 { cells(params.corridor_width, res) } else { 0 };
    let door = cells(params.door_width, res).min(room_min);
    let need = 2 * t + room_min;
    if w < need || h < need {
        return Err(too_small(
            "world.rooms.room_min",
            &spec,
            &format!(
                "one room of room_min = {} m inside {} m walls needs {need}×{need} cells, the \
                 grid has {w}×{h}",
                params.room_min, params.wall_thickness
            ),
        ));
    }

    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let mut gt = GroundTruth::filled(spec, true);
    for iy in t..h - t {
        for ix in t..w - t {
            gt.set_occupied(ix, iy, false);
        }
    }
    let mut walls: Vec<Wall> = Vec::new();
    let mut stack = vec![Region { x0: t, y0: t, x1: w - t, y1: h - t }];
    while let Some(r) = stack.pop() {
        let (rw, rh) = (r.x1 - r.x0, r.y1 - r.y0);
        let can_x = rw > room_max && rw >= 2 * room_min + t;
        let can_y = rh > room_max && rh >= 2 * room_min + t;
        let vertical = match (can_x, can_y) {
            (false, false) => continue,
            (true, false) => true,
            (false, true) => false,
            (true, true) if rw == rh => rng.random_bool(0.5),
            (true, true) => rw > rh,
        };
        // In split-axis coordinates: [a0, a1) is split, [b0, b1) is the wall's length.
        let (a0, a1, b0, b1) =
            if vertical { (r.x0, r.x1, r.y0, r.y1) } else { (r.y0, r.y1, r.x0, r.x1) };
        let len = a1 - a0;
        let with_corridor = corridor > 0
            && len >= 2 * room_min + 2 * t + corridor
            && b1 - b0 >= 2 * room_max
            && rng.random_bool(0.5);
        let gap = if with_corridor { 2 * t + corridor } else { t };
        let p = rng.random_range(a0 + room_min..=a1 - room_min - gap);
        let mut starts = vec![p];
        if with_corridor {
            starts.push(p + t + corridor);
        }
        for &start in &starts {
            let wall = Wall { vertical, start, along0: b0, along1: b1 };
            for a in start..start + t {
                for b in b0..b1 {
                    let (ix, iy) = if vertical { (a, b) } else { (b, a) };
                    gt.set_occupied(ix, iy, true);
                }
            }
            walls.push(wall);
        }
        let (lo, hi) = ((a0, p), (p + gap, a1));
        for (s0, s1) in [lo, hi] {
            stack.push(if vertical {
                Region { x0: s0, x1: s1, ..r }
            } else {
                Region { y0: s0, y1: s1, ..r }
            });
        }
    }

    // Doors, decided on the finished walls so a later perpendicular wall cannot block one.
    let walled = gt.clone();
    let free = |vertical: bool, a: usize, b: usize| {
        let (ix, iy) = if vertical { (a, b) } else { (b, a) };
        !walled.is_occupied(ix, iy)
    };
    for wall in &walls {
        let Wall { vertical, start, along0, along1 } = *wall;
        // ok[i]: the wall's cell row at along0 + i has free cells on both sides.
        let ok: Vec<bool> = (along0..along1)
            .map(|b| free(vertical, start - 1, b) && free(vertical, start + t, b))
            .collect();
        let n = ok.len();
        let d = door.min(n);
        let mut count = ok[..d].iter().filter(|&&o| o).count();
        let mut best = (count, 0);
        let mut valid = Vec::new();
        for i in 0..=n - d {
            if i > 0 {
                count = count + usize::from(ok[i + d - 1]) - usize::from(ok[i - 1]);
            }
            if count == d {
                valid.push(i);
            }
            if count > best.0 {
                best = (count, i);
            }
        }
        let at = if valid.is_empty() { best.1 } else { valid[rng.random_range(0..valid.len())] };
        for a in start..start + t {
            for b in along0 + at..along0 + at + d {
                let (ix, iy) = if vertical { (a, b) } else { (b, a) };
                gt.set_occupied(ix, iy, false);
            }
        }
    }
    Ok(gt)
}

// ---------------------------------------------------------------------------------------------
// Cave

config_table! {
    /// Parameters of [`cave`]: a cellular-automaton cave. The defaults: 45 % rock, 4 smoothing
    /// passes, 0.5 m features.
    #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields, default)]
    pub struct CaveParams(p) {
        /// Probability that an automaton cell starts as rock, in (0, 1).
        fill: f64 = 0.45, range(open(0.0, 1.0));
        /// Iterations of the 4-5 rule (rock stays rock with ≥ 4 rock neighbours, open becomes
        /// rock with ≥ 5).
        smoothing: u32 = 4, range(0..=50).unit("iterations").says(" iterations");
        /// Side of one automaton cell in metres: the automaton runs on a grid of this size and is
        /// upsampled, so a cave looks the same at any resolution.
        feature_size: f64 = 0.5, range(above(0.0, 100.0)).metres();
    }
}

impl Generator for CaveParams {
    fn generate(&self, spec: GridSpec, seed: u64) -> Result<(GroundTruth, Option<Vec<u8>>)> {
        cave(spec, self, seed).map(|truth| (truth, None))
    }

    /// Checks every field; errors name `{prefix}.field`, the allowed range and the value.
    fn validate(&self, prefix: &str) -> Result<()> {
        self.check_fields(prefix)
    }
}

/// Attempts at a cave whose largest region covers at least a quarter of the map.
const CAVE_ATTEMPTS: usize = 8;

/// A cave: a coarse grid of `feature_size` cells starts as rock with probability `fill` (its
/// border always rock), is smoothed `smoothing` times by the 4-5 rule, upsampled to the grid
/// (cropped at the top and right) inside a one-cell border, and only its largest 4-connected
/// free region is kept. Up to 8 draws are made until that region covers a quarter of the map
/// (else the largest one found is used).
pub fn cave(spec: GridSpec, params: &CaveParams, seed: u64) -> Result<GroundTruth> {
    params.validate("world.cave")?;
    let (w, h) = (spec.width(), spec.height());
    let f = cells(params.feature_size, spec.resolution());
    let (cw, ch) = (w.div_ceil(f), h.div_ceil(f));
    if cw < 3 || ch < 3 {
        return Err(too_small(
            "world.cave.feature_size",
            &spec,
            &format!("a cave needs at least 3×3 features of {} m", params.feature_size),
        ));
    }
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let mut best: Option<(usize, GroundTruth)> = None;
    for _ in 0..CAVE_ATTEMPTS {
        let rock = |cx: usize, cy: usize| cx == 0 || cy == 0 || cx + 1 == cw || cy + 1 == ch;
        let mut coarse: Vec<bool> = (0..cw * ch)
            .map(|i| {
                let border = rock(i % cw, i / cw);
                // Draw for every cell so the stream does not depend on the border's shape.
                let r = rng.random_bool(params.fill);
                border || r
            })
            .collect();
        let mut next = coarse.clone();
        for _ in 0..params.smoothing {
            for cy in 0..ch {
                for cx in 0..cw {
                    let i = cy * cw + cx;
                    if rock(cx, cy) {
                        next[i] = true;
                        continue;
                    }
                    // Interior cells have all eight neighbours on the grid.
                    let n = [
                        i - cw - 1,
                        i - cw,
                        i - cw + 1,
                        i - 1,
                        i + 1,
                        i + cw - 1,
                        i + cw,
                        i + cw + 1,
                    ]
                    .iter()
                    .filter(|&&j| coarse[j])
                    .count();
                    next[i] = if coarse[i] { n >= 4 } else { n >= 5 };
                }
            }
            std::mem::swap(&mut coarse, &mut next);
        }
        let mut occupied = Vec::with_capacity(w * h);
        for iy in 0..h {
            for ix in 0..w {
                let border = ix == 0 || iy == 0 || ix + 1 == w || iy + 1 == h;
                occupied.push(border || coarse[(iy / f) * cw + ix / f]);
            }
        }
        let mut gt = GroundTruth::new(spec, occupied)?;
        let size = gt.keep_largest_free_region();
        let good = size * 4 >= w * h;
        if best.as_ref().is_none_or(|(s, _)| size > *s) {
            best = Some((size, gt));
        }
        if good {
            break;
        }
    }
    match best {
        Some((size, gt)) if size > 0 => Ok(gt),
        _ => Err(CoreError::config(
            "world.cave.fill",
            format!(
                "no free space was generated with fill = {} and feature_size = {} m; lower \
                 the fill, or the feature size if the map is only a few features wide",
                params.fill, params.feature_size
            ),
        )),
    }
}

// ---------------------------------------------------------------------------------------------
// Open field

config_table! {
    /// Parameters of [`open_field`]: an empty walled field with random boxes and discs. The
    /// defaults: 20 obstacles of 0.3–1.5 m, no passage closed.
    #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields, default)]
    pub struct OpenFieldParams(p) {
        /// Number of obstacles.
        obstacles: u32 = 20, range(0..=10_000);
        /// Smallest obstacle size (box side or disc diameter) in metres.
        min_size: f64 = 0.3, range(above(0.0, MAX_METRES)).metres();
        /// Largest obstacle size in metres.
        max_size: f64 = 1.5,
            range(closed(of("min_size", p.min_size), MAX_METRES))
                .metres()
                .note(format!("(from min_size = {})", p.min_size));
        /// Narrowest passage kept open, metres: free space a disc of this diameter cannot sweep
        /// from the main region becomes wall, so no gap between obstacles (or an obstacle and the
        /// border) is narrower than this, and no pocket is reachable only through one. 0: only
        /// pockets cut off entirely are filled.
        min_gap: f64 = 0.0, range(0.0..=MAX_METRES).metres();
    }
}

impl Generator for OpenFieldParams {
    fn generate(&self, spec: GridSpec, seed: u64) -> Result<(GroundTruth, Option<Vec<u8>>)> {
        open_field(spec, self, seed).map(|truth| (truth, None))
    }

    /// Checks every field; errors name `{prefix}.field`, the allowed range and the value.
    fn validate(&self, prefix: &str) -> Result<()> {
        self.check_fields(prefix)
    }
}

/// Cells whose centres lie in `[lo, hi]` metres along one axis, clamped to `0..n`.
fn centre_range(lo: f64, hi: f64, origin: f64, res: f64, n: usize) -> std::ops::Range<usize> {
    #[allow(clippy::cast_precision_loss)] // n ≤ MAX_CELLS, exact in f64
    let nf = n as f64;
    let a = ((lo - origin) / res - 0.5).ceil().clamp(0.0, nf);
    let b = ((hi - origin) / res - 0.5).floor().clamp(-1.0, nf - 1.0) + 1.0;
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // clamped to [0, n]
    let (a, b) = (a as usize, b as usize);
    a..b.max(a)
}

/// An open field: a border, `obstacles` boxes and discs (half each, sizes uniform in
/// `[min_size, max_size]`, centres uniform inside the border), then only the largest
/// 4-connected free region is kept (pockets enclosed by obstacles become walls), and with
/// `min_gap` only the space a disc of that diameter sweeps from there
/// ([`GroundTruth::keep_sweepable`]).
pub fn open_field(spec: GridSpec, params: &OpenFieldParams, seed: u64) -> Result<GroundTruth> {
    params.validate("world.open_field")?;
    let (w, h) = (spec.width(), spec.height());
    let res = spec.resolution();
    let b = cells(BORDER_M, res);
    if w < 2 * b + 1 || h < 2 * b + 1 {
        return Err(too_small(
            "world",
            &spec,
            &format!("a {BORDER_M} m border leaves no free cell in {w}×{h} cells"),
        ));
    }
    let mut gt = GroundTruth::filled(spec, false);
    for iy in 0..h {
        for ix in 0..w {
            if ix < b || iy < b || ix >= w - b || iy >= h - b {
                gt.set_occupied(ix, iy, true);
            }
        }
    }
    let [ox, oy] = spec.origin();
    #[allow(clippy::cast_precision_loss)] // cell counts are far below 2^52
    let (x_lo, x_hi, y_lo, y_hi) = (
        ox + b as f64 * res,
        ox + (w - b) as f64 * res,
        oy + b as f64 * res,
        oy + (h - b) as f64 * res,
    );
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    for _ in 0..params.obstacles {
        let disc = rng.random_bool(0.5);
        let cx = rng.random_range(x_lo..=x_hi);
        let cy = rng.random_range(y_lo..=y_hi);
        let sx = rng.random_range(params.min_size..=params.max_size);
        let sy = if disc { sx } else { rng.random_range(params.min_size..=params.max_size) };
        let (hx, hy) = (0.5 * sx, 0.5 * sy);
        for iy in centre_range(cy - hy, cy + hy, oy, res, h) {
            for ix in centre_range(cx - hx, cx + hx, ox, res, w) {
                let [px, py] = spec.cell_center(ix, iy);
                let (dx, dy) = (px - cx, py - cy);
                if !disc || dx * dx + dy * dy <= hx * hx {
                    gt.set_occupied(ix, iy, true);
                }
            }
        }
        // An obstacle smaller than a cell still occupies the cell under its centre.
        if let Some((ix, iy)) = spec.world_to_cell(cx, cy) {
            gt.set_occupied(ix, iy, true);
        }
    }
    if gt.keep_largest_free_region() == 0 {
        return Err(CoreError::config(
            "world.open_field.obstacles",
            format!(
                "{} obstacles of up to {} m cover the whole {} map; use fewer or smaller ones",
                params.obstacles,
                params.max_size,
                extent(&spec)
            ),
        ));
    }
    if params.min_gap > 0.0 && gt.keep_sweepable(0.5 * params.min_gap) == 0 {
        return Err(CoreError::config(
            "world.open_field.min_gap",
            format!(
                "a disc of {} m fits nowhere in the {} field between its obstacles; use a smaller min_gap",
                params.min_gap,
                extent(&spec)
            ),
        ));
    }
    Ok(gt)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(w: usize, h: usize, res: f64) -> GridSpec {
        GridSpec::new(w, h, res, [-5.0, 3.0]).unwrap()
    }

    fn assert_connected(gt: &GroundTruth, what: &str) {
        let ((ix, iy), size) = gt.largest_free_region().expect("some free cell");
        assert_eq!(size, gt.free_cell_count(), "{what}: free space is not one region");
        let reach = gt.reachable_from(&[(ix, iy)]);
        assert!(reach.iter().zip(gt.occupied()).all(|(&r, &o)| r != o), "{what}");
    }

    fn assert_border(gt: &GroundTruth, what: &str) {
        let s = gt.spec();
        for ix in 0..s.width() {
            assert!(gt.is_occupied(ix, 0) && gt.is_occupied(ix, s.height() - 1), "{what}");
        }
        for iy in 0..s.height() {
            assert!(gt.is_occupied(0, iy) && gt.is_occupied(s.width() - 1, iy), "{what}");
        }
    }

    fn config_field(e: &CoreError) -> &str {
        match e {
            CoreError::Config { field, .. } => field,
            other => panic!("expected a config error, got {other}"),
        }
    }

    #[test]
    fn rooms_are_connected_over_many_seeds() {
        // 20 × 20 m at 0.1 m: walls 2 cells (rounded from 1.5), doors 10, rooms 30–60.
        let s = spec(200, 200, 0.1);
        let p = RoomsParams::default();
        let mut walls = 0;
        for seed in 0..50 {
            let gt = rooms_layout(s, &p, seed).unwrap();
            assert_connected(&gt, &format!("rooms seed {seed}"));
            assert_border(&gt, "rooms");
            walls += gt.wall_rectangles().len();
            assert_eq!(gt, rooms(s, &p, seed).unwrap(), "the final fill is a no-op");
        }
        assert!(walls > 50 * 8, "expected interior walls, got {walls} rectangles in 50 maps");
    }

    #[test]
    fn rooms_connected_with_odd_params_and_resolutions() {
        let cases = [
            (spec(90, 60, 0.2), RoomsParams { wall_thickness: 0.5, ..RoomsParams::default() }),
            (spec(300, 120, 0.05), RoomsParams { corridor_width: 0.0, ..RoomsParams::default() }),
            (
                spec(160, 160, 0.05),
                RoomsParams {
                    room_min: 1.0,
                    room_max: 1.5,
                    door_width: 1.0,
                    corridor_width: 0.5,
                    wall_thickness: 0.3,
                },
            ),
        ];
        for (s, p) in cases {
            for seed in 0..10 {
                let gt = rooms_layout(s, &p, seed).unwrap();
                assert_connected(&gt, &format!("{p:?} seed {seed}"));
            }
        }
    }

    #[test]
    fn generators_are_deterministic_and_seeds_differ() {
        let s = spec(160, 120, 0.1);
        let r = RoomsParams::default();
        let c = CaveParams::default();
        let o = OpenFieldParams::default();
        assert_eq!(rooms(s, &r, 7).unwrap(), rooms(s, &r, 7).unwrap());
        assert_ne!(rooms(s, &r, 7).unwrap(), rooms(s, &r, 8).unwrap());
        assert_eq!(cave(s, &c, 7).unwrap(), cave(s, &c, 7).unwrap());
        assert_ne!(cave(s, &c, 7).unwrap(), cave(s, &c, 8).unwrap());
        assert_eq!(open_field(s, &o, 7).unwrap(), open_field(s, &o, 7).unwrap());
        assert_ne!(open_field(s, &o, 7).unwrap(), open_field(s, &o, 8).unwrap());
    }

    #[test]
    fn pinned_output_does_not_drift() {
        // Bit-identical across runs, platforms and dependency updates: pin a digest of each
        // generator's output (a change here changes every seeded world; bump it deliberately).
        let s = spec(80, 60, 0.1);
        let digest = |gt: &GroundTruth| {
            gt.occupied().iter().enumerate().fold(0u64, |acc, (i, &o)| {
                acc.wrapping_mul(1_000_003)
                    .wrapping_add(u64::from(o) * (u64::try_from(i).unwrap() + 1))
            })
        };
        assert_eq!(
            digest(&rooms(s, &RoomsParams::default(), 1).unwrap()),
            3_827_604_530_788_082_814
        );
        assert_eq!(digest(&cave(s, &CaveParams::default(), 1).unwrap()), 8_782_921_384_462_197_030);
        assert_eq!(
            digest(&open_field(s, &OpenFieldParams::default(), 1).unwrap()),
            4_670_393_728_652_049_464
        );
    }

    #[test]
    fn caves_are_connected_bordered_and_resolution_independent() {
        for seed in 0..10 {
            let gt = cave(spec(100, 80, 0.1), &CaveParams::default(), seed).unwrap();
            assert_connected(&gt, "cave");
            assert_border(&gt, "cave");
            assert!(gt.free_cell_count() * 4 >= 100 * 80 / 2, "cave {seed} is mostly rock");
        }
        // Same metres and feature size at twice the resolution: the same cave, upsampled.
        let p = CaveParams::default();
        let coarse = cave(spec(100, 80, 0.1), &p, 3).unwrap();
        let fine = cave(spec(200, 160, 0.05), &p, 3).unwrap();
        let up = coarse.upsample(2).unwrap();
        assert_eq!(up, fine);
    }

    #[test]
    fn open_fields_have_obstacles_and_no_pockets() {
        for seed in 0..10 {
            let gt = open_field(spec(120, 100, 0.1), &OpenFieldParams::default(), seed).unwrap();
            assert_connected(&gt, "open field");
            assert_border(&gt, "open field");
            let border_cells = 120 * 100 - 116 * 96;
            assert!(120 * 100 - gt.free_cell_count() > border_cells + 50, "no obstacles");
        }
        let tiny = OpenFieldParams { obstacles: 50, min_size: 0.01, max_size: 0.02, min_gap: 0.0 };
        let gt = open_field(spec(120, 100, 0.1), &tiny, 1).unwrap();
        assert!(120 * 100 - 116 * 96 + 40 <= 120 * 100 - gt.free_cell_count());
    }

    #[test]
    fn open_fields_with_a_min_gap_have_no_passage_narrower() {
        // The shipped scenario's field (40 obstacles of 0.4–2.5 m; robot radius 0.3 m), smaller.
        let p = OpenFieldParams { obstacles: 12, min_size: 0.4, max_size: 2.5, min_gap: 0.8 };
        let open = OpenFieldParams { min_gap: 0.0, ..p.clone() };
        for seed in 0..6 {
            let s = spec(150, 120, 0.1);
            let gt = open_field(s, &p, seed).unwrap();
            let before = open_field(s, &open, seed).unwrap();
            assert_connected(&gt, "open field");
            assert_border(&gt, "open field");
            // Walls only added, and every free cell lies under a 0.8 m disc that fits.
            for iy in 0..120 {
                for ix in 0..150 {
                    assert!(
                        gt.is_occupied(ix, iy) || !before.is_occupied(ix, iy),
                        "seed {seed}: wall removed"
                    );
                    if gt.is_occupied(ix, iy) {
                        continue;
                    }
                    let [x, y] = s.cell_center(ix, iy);
                    let fits = (iy.saturating_sub(4)..=iy + 4).any(|cy| {
                        (ix.saturating_sub(4)..=ix + 4).any(|cx| {
                            let [px, py] = s.cell_center(cx, cy);
                            (px - x).hypot(py - y) <= 0.4 + 1e-9 && gt.is_clear(px, py, 0.4)
                        })
                    });
                    assert!(
                        fits,
                        "seed {seed}: cell ({ix}, {iy}) is free but no 0.8 m disc reaches it"
                    );
                }
            }
        }
        let e = open_field(spec(150, 120, 0.1), &OpenFieldParams { min_gap: 30.0, ..p.clone() }, 0)
            .unwrap_err();
        assert_eq!(config_field(&e), "world.open_field.min_gap");
        let e = OpenFieldParams { min_gap: -0.1, ..p }.validate("o").unwrap_err();
        assert_eq!(config_field(&e), "o.min_gap");
    }

    #[test]
    fn validation_names_fields_and_ranges() {
        let e = RoomsParams { door_width: 4.0, ..RoomsParams::default() }
            .validate("world.rooms")
            .unwrap_err();
        assert_eq!(config_field(&e), "world.rooms.door_width");
        assert!(e.to_string().contains("(0, 3] metres, got 4"), "{e}");
        let e = RoomsParams { room_max: 2.0, ..RoomsParams::default() }.validate("x").unwrap_err();
        assert_eq!(config_field(&e), "x.room_max");
        let e = RoomsParams { wall_thickness: f64::NAN, ..RoomsParams::default() }
            .validate("x")
            .unwrap_err();
        assert_eq!(config_field(&e), "x.wall_thickness");
        let e = CaveParams { fill: 1.0, ..CaveParams::default() }.validate("c").unwrap_err();
        assert!(e.to_string().contains("(0, 1), got 1"), "{e}");
        let e = CaveParams { feature_size: -1.0, ..CaveParams::default() }.validate("c");
        assert_eq!(config_field(&e.unwrap_err()), "c.feature_size");
        let e = OpenFieldParams { min_size: 2.0, max_size: 1.0, ..OpenFieldParams::default() }
            .validate("o")
            .unwrap_err();
        assert_eq!(config_field(&e), "o.max_size");
        assert!(RoomsParams::default().validate("r").is_ok());
        assert!(CaveParams::default().validate("c").is_ok());
        assert!(OpenFieldParams::default().validate("o").is_ok());
    }

    #[test]
    fn small_maps_and_impossible_params_are_errors() {
        let s = spec(20, 20, 0.1); // 2 × 2 m
        let e = rooms(s, &RoomsParams::default(), 0).unwrap_err();
        assert_eq!(config_field(&e), "world.rooms.room_min");
        assert!(e.to_string().contains("too small"), "{e}");
        let e = cave(s, &CaveParams { feature_size: 1.0, ..CaveParams::default() }, 0);
        assert_eq!(config_field(&e.unwrap_err()), "world.cave.feature_size");
        assert!(open_field(spec(3, 3, 0.1), &OpenFieldParams::default(), 0).is_err());
        let full = OpenFieldParams { obstacles: 200, min_size: 5.0, max_size: 5.0, min_gap: 0.0 };
        let e = open_field(s, &full, 0).unwrap_err();
        assert_eq!(config_field(&e), "world.open_field.obstacles");
        // Nearly solid rock: either some cave or a clear error, never a panic or a hang.
        match cave(s, &CaveParams { fill: 0.999, smoothing: 3, feature_size: 0.1 }, 0) {
            Ok(gt) => assert!(gt.free_cell_count() > 0),
            Err(e) => assert_eq!(config_field(&e), "world.cave.fill"),
        }
        let one = spec(1, 1, 0.1);
        assert!(rooms(one, &RoomsParams::default(), 0).is_err());
        assert!(cave(one, &CaveParams::default(), 0).is_err());
        assert!(open_field(one, &OpenFieldParams::default(), 0).is_err());
    }

    #[test]
    fn params_parse_from_toml_with_defaults_and_reject_unknown_keys() {
        let p: RoomsParams = toml::from_str("door_width = 0.8").unwrap();
        assert_eq!(p, RoomsParams { door_width: 0.8, ..RoomsParams::default() });
        assert!(toml::from_str::<CaveParams>("fil = 0.4").is_err());
        let o: OpenFieldParams = toml::from_str("obstacles = 3").unwrap();
        assert_eq!(o.obstacles, 3);
    }
}
