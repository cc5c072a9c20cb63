//! A hotel floor after Visser & Slamet's arena: a lobby in the south, a wide central corridor
//! running north from it, corridors east and west, and rooms along them, each with one door.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::error::{CoreError, Result};
use crate::geometry::GridSpec;
use crate::schema::{closed, config_table, of, range};

use super::regions::{Carver, Region};
use super::{Generator, GroundTruth};

config_table! {
    /// `[world.hotel]`: dimensions in metres.
    #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields, default)]
    pub struct HotelParams(p) {
        /// Depth of the lobby along the south wall.
        lobby_depth: f64 = 4.0, range(1.0..=50.0).metres();
        /// Width of the central corridor.
        central_width: f64 = 3.0, range(0.5..=20.0).metres();
        /// Width of the east and west corridors.
        corridor_width: f64 = 2.0, range(0.5..=20.0).metres();
        /// Depth of the rooms on each side of an east/west corridor.
        room_depth: f64 = 3.6, range(1.0..=50.0).metres();
        /// Narrowest room along its corridor.
        room_width_min: f64 = 3.0, range(1.0..=50.0).metres();
        /// Widest room along its corridor.
        room_width_max: f64 = 4.5,
            range(closed(of("room_width_min", p.room_width_min), 50.0)).metres();
        /// Width of each door.
        door_width: f64 = 1.0,
            range(closed(
                0.3,
                of(
                    "min(room_width_min, 4 × corridor_width)",
                    p.room_width_min.min(p.corridor_width * 4.0),
                ),
            ))
            .metres();
        /// Thickness of every wall.
        wall_thickness: f64 = 0.15, range(0.01..=2.0).metres();
    }
}

impl Generator for HotelParams {
    fn generate(&self, spec: GridSpec, seed: u64) -> Result<(GroundTruth, Option<Vec<u8>>)> {
        hotel(spec, self, seed).map(|(truth, regions)| (truth, Some(regions)))
    }

    /// Checks every field; errors name `{prefix}.field` and the allowed range.
    fn validate(&self, prefix: &str) -> Result<()> {
        self.check_fields(prefix)
    }
}

/// A seeded hotel floor filling `spec`, and the region of every cell.
///
/// From the south: the lobby, then as many wings as fit, each an east/west corridor with a row
/// of rooms on both sides; the central corridor runs from the lobby to the north wall through
/// every wing. Room widths and door positions come from `seed`; every room has a door to its
/// corridor, so all free space is connected.
pub fn hotel(spec: GridSpec, params: &HotelParams, seed: u64) -> Result<(GroundTruth, Vec<u8>)> {
    params.validate("world.hotel")?;
    let [w, h] = spec.extent();
    let p = params;
    let t = p.wall_thickness.max(spec.resolution());
    let band = p.room_depth + t + p.corridor_width + t + p.room_depth + t;
    let side = (w - p.central_width) / 2.0 - 2.0 * t;
    if h < t + p.lobby_depth + t + band + t || side < p.room_width_min {
        return Err(CoreError::config(
            "world",
            format!(
                "a hotel needs at least {:.1} × {:.1} m for one wing with these parameters, got {w} × {h} m",
                2.0 * (p.room_width_min + 2.0 * t) + p.central_width,
                2.0 * t + p.lobby_depth + band + t
            ),
        ));
    }
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let mut c = Carver::new(spec);
    // Lobby and central corridor.
    c.carve(t, t, w - t, t + p.lobby_depth, Region::Lobby);
    let (cx0, cx1) = (w / 2.0 - p.central_width / 2.0, w / 2.0 + p.central_width / 2.0);
    c.carve(cx0, t + p.lobby_depth, cx1, h - t, Region::Corridor);
    // Wings.
    let mut y = t + p.lobby_depth + t;
    while y + band + t <= h + 1e-9 {
        let below = (y, y + p.room_depth);
        let corridor = (below.1 + t, below.1 + t + p.corridor_width);
        let above = (corridor.1 + t, corridor.1 + t + p.room_depth);
        c.carve(t, corridor.0, w - t, corridor.1, Region::Corridor);
        for (x_lo, x_hi) in [(t, cx0 - t), (cx1 + t, w - t)] {
            for (r0, r1, door_y0, door_y1) in [
                (below.0, below.1, below.1 - 1e-9, corridor.0),
                (above.0, above.1, corridor.1, above.0),
            ] {
                let mut x = x_lo;
                while x_hi - x >= p.room_width_min - 1e-9 {
                    let left = x_hi - x;
                    let mut width = rng.random_range(p.room_width_min..=p.room_width_max).min(left);
                    // Do not leave a sliver narrower than a room at the end of the row.
                    if left - width - t < p.room_width_min {
                        width = left;
                    }
                    c.carve(x, r0, x + width, r1, Region::Room);
                    let slack = (width - p.door_width).max(0.0);
                    let d0 = x + rng.random::<f64>() * slack;
                    let (dy0, dy1) =
                        if door_y0 < door_y1 { (door_y0, door_y1) } else { (door_y1, door_y0) };
                    c.carve(
                        d0,
                        dy0.min(r1),
                        d0 + p.door_width.min(width),
                        dy1.max(r0),
                        Region::Corridor,
                    );
                    x += width + t;
                }
            }
        }
        y = above.1 + t;
    }
    let (mut truth, mut regions) = c.into_parts();
    truth.keep_largest_free_region();
    for (r, &occ) in regions.iter_mut().zip(truth.occupied()) {
        if occ {
            *r = Region::Wall as u8;
        }
    }
    Ok((truth, regions))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> GridSpec {
        GridSpec::new(600, 480, 0.05, [0.0, 0.0]).unwrap()
    }

    #[test]
    fn every_free_cell_is_reachable_and_labelled() {
        for seed in 0..8 {
            let (truth, regions) = hotel(spec(), &HotelParams::default(), seed).unwrap();
            let free: Vec<usize> =
                (0..truth.spec().len()).filter(|&i| !truth.occupied()[i]).collect();
            let start = truth.spec().cell(free[0]);
            let reach = truth.reachable_from(&[start]);
            assert!(free.iter().all(|&i| reach[i]), "seed {seed}: a free cell is cut off");
            assert!(
                free.iter().all(|&i| regions[i] != Region::Wall as u8),
                "seed {seed}: unlabelled free cell"
            );
            let rooms = free.iter().filter(|&&i| regions[i] == Region::Room as u8).count();
            let corridors = free.iter().filter(|&&i| regions[i] == Region::Corridor as u8).count();
            assert!(rooms > corridors, "seed {seed}: rooms {rooms} vs corridors {corridors}");
        }
    }

    #[test]
    fn seeds_change_rooms_not_the_frame() {
        let (a, _) = hotel(spec(), &HotelParams::default(), 1).unwrap();
        let (b, _) = hotel(spec(), &HotelParams::default(), 1).unwrap();
        let (c, _) = hotel(spec(), &HotelParams::default(), 2).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn too_small_a_floor_is_an_error() {
        let small = GridSpec::new(100, 100, 0.05, [0.0, 0.0]).unwrap();
        let err = hotel(small, &HotelParams::default(), 0).unwrap_err();
        assert!(err.to_string().contains("hotel needs"), "{err}");
    }
}
