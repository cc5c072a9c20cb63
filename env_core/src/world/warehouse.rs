//! A warehouse floor: a loading dock along the south wall where the robots start, parallel rows
//! of shelving racks running north from it with aisles between them, cross aisles cutting
//! through every row, a back aisle along the north ends, and an office block of rooms with
//! doors in the north-west corner.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::error::{CoreError, Result};
use crate::geometry::GridSpec;
use crate::schema::{closed, config_table, of, range};

use super::regions::{Carver, Region};
use super::{Generator, GroundTruth};

/// Shortest piece of rack built, in metres: shorter leftovers (where a cross aisle meets the
/// north end of a shortened row) stay floor, and gaps leave at least this much on either side,
/// so racks stay long thin obstacles rather than stubs.
const MIN_RACK_PIECE_M: f64 = 2.0;

config_table! {
    /// `[world.warehouse]`: dimensions in metres, counts, and the chance of a gap. The defaults,
    /// for a 60 × 40 m floor: 10–13 rack rows 1.2 m deep (aisles of 3.1–4.3 m), one or two 3 m
    /// cross aisles, a 6 m dock, and a 14 × 8 m office of 3–4.5 m rooms with 1.2 m doors (wide
    /// enough for robots of warehouse size).
    #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
    #[serde(deny_unknown_fields, default)]
    pub struct WarehouseParams(p) {
        /// Depth of the loading dock along the south wall (open floor, the robots' start).
        dock_depth: f64 = 6.0, range(1.0..=100.0).metres();
        /// Fewest rack rows; the seed draws the count from `racks_min..=racks_max`.
        racks_min: u32 = 10, range(1..=500);
        /// Most rack rows; the floor must fit them with aisles of `aisle_width_min`.
        racks_max: u32 = 13, range(closed(of("racks_min", p.racks_min), 500));
        /// Thickness of a rack row (east–west).
        rack_depth: f64 = 1.2, range(0.1..=20.0).metres();
        /// Narrowest aisle between rack rows; the aisles share the width the racks leave equally.
        aisle_width_min: f64 = 2.5, range(0.5..=50.0).metres();
        /// Fewest cross aisles (east–west, through every rack row).
        cross_aisles_min: u32 = 1, range(0..=10);
        /// Most cross aisles.
        cross_aisles_max: u32 = 2, range(closed(of("cross_aisles_min", p.cross_aisles_min), 10));
        /// Width of each cross aisle, and of the back aisle along the racks' north ends.
        cross_aisle_width: f64 = 3.0, range(0.5..=20.0).metres();
        /// Each rack row ends up to this much short of the back aisle (seeded per row).
        length_variation: f64 = 4.0, range(0.0..=100.0).metres();
        /// Chance that a piece of rack between cross aisles has a gap to pass through (pieces long
        /// enough for the gap and 2 m of rack on either side).
        gap_probability: f64 = 0.3, range(0.0..=1.0);
        /// Width of such a gap.
        gap_width: f64 = 1.5, range(0.3..=20.0).metres();
        /// Width (east–west) of the office block in the north-west corner.
        office_width: f64 = 14.0,
            range(closed(of("room_width_min", p.room_width_min), 500.0)).metres();
        /// Depth (north–south) of the office block.
        office_depth: f64 = 8.0,
            range(closed(
                of("office_corridor_width + 1", p.office_corridor_width + 1.0),
                100.0,
            ))
            .metres();
        /// Width of the office's corridor, along the south of the block, between its entrance and
        /// the rooms' doors.
        office_corridor_width: f64 = 2.0, range(0.5..=20.0).metres();
        /// Narrowest office room.
        room_width_min: f64 = 3.0, range(1.0..=50.0).metres();
        /// Widest office room.
        room_width_max: f64 = 4.5,
            range(closed(of("room_width_min", p.room_width_min), 50.0)).metres();
        /// Width of the office entrance and of each room's door.
        door_width: f64 = 1.2,
            range(closed(
                0.3,
                of(
                    "min(room_width_min, 4 × office_corridor_width)",
                    p.room_width_min.min(p.office_corridor_width * 4.0),
                ),
            ))
            .metres();
        /// Thickness of every wall, the outer walls included.
        wall_thickness: f64 = 0.2, range(0.01..=2.0).metres();
    }
    // The order the checks ran in before the table was declared: the office's rooms before the
    // office block, whose bounds depend on them.
    check [
        dock_depth, racks_min, racks_max, rack_depth, aisle_width_min, cross_aisles_min,
        cross_aisles_max, cross_aisle_width, length_variation, gap_probability, gap_width,
        room_width_min, room_width_max, office_width, office_corridor_width, office_depth,
        door_width, wall_thickness,
    ]
}

impl Generator for WarehouseParams {
    fn generate(&self, spec: GridSpec, seed: u64) -> Result<(GroundTruth, Option<Vec<u8>>)> {
        warehouse(spec, self, seed).map(|(truth, regions)| (truth, Some(regions)))
    }

    /// Checks every field; errors name `{prefix}.field` and the allowed range. Whether the
    /// floor is large enough for them is checked when the world is generated.
    fn validate(&self, prefix: &str) -> Result<()> {
        self.check_fields(prefix)
    }
}

/// A rack row as planned: its east–west extent and the pieces built along it (metres).
#[cfg_attr(not(test), allow(dead_code))] // read by the tests, which check the grid against it
#[derive(Debug, Clone)]
struct RackRow {
    x0: f64,
    x1: f64,
    /// `(y0, y1)` of each piece, south to north.
    pieces: Vec<(f64, f64)>,
    /// Gaps cut into pieces of this row.
    gaps: u32,
}

/// What [`warehouse`] built, for its tests.
#[cfg_attr(not(test), allow(dead_code))] // read by the tests, which check the grid against it
#[derive(Debug, Clone)]
struct Plan {
    rows: Vec<RackRow>,
    /// `(y0, y1)` of each cross aisle.
    cross: Vec<(f64, f64)>,
    rooms: u32,
}

/// A seeded warehouse floor filling `spec`, and the region of every cell.
///
/// The loading dock (labelled lobby) runs along the south wall; rack rows stand north–south
/// from the dock's edge with aisles between them and along the outer walls (the seed draws the
/// row count, which rows end short, which pieces of rack have a gap, and where the cross aisles
/// run); a back aisle runs along their north ends, also below the office block in the
/// north-west corner. The office has an entrance from the floor to its corridor and a door
/// from the corridor into every room. Aisles, cross aisles, the back aisle, the office corridor
/// and the doorways are labelled corridor, the office rooms room. Every passage is at least two
/// cells wide (an error otherwise), so all free space is one 4-connected region.
pub fn warehouse(
    spec: GridSpec,
    params: &WarehouseParams,
    seed: u64,
) -> Result<(GroundTruth, Vec<u8>)> {
    layout(spec, params, seed).map(|(c, _)| c.into_parts())
}

fn layout(spec: GridSpec, params: &WarehouseParams, seed: u64) -> Result<(Carver, Plan)> {
    params.validate("world.warehouse")?;
    let p = params;
    let [w, h] = spec.extent();
    let res = spec.resolution();
    let t = p.wall_thickness.max(res);
    let narrowest = p
        .dock_depth
        .min(p.aisle_width_min)
        .min(p.cross_aisle_width)
        .min(p.gap_width)
        .min(p.office_corridor_width)
        .min(p.door_width);
    // Two cells or more keep every passage open whatever the rounding of its edges to cells.
    if narrowest < 2.0 * res || p.rack_depth < res {
        return Err(CoreError::config(
            "world.resolution",
            format!(
                "a warehouse needs cells of at most {} m (half its narrowest passage, {narrowest} \
                 m) and at most its rack depth ({} m), got {res} m",
                (narrowest / 2.0).min(p.rack_depth),
                p.rack_depth
            ),
        ));
    }
    let (k_max, n_max) = (f64::from(p.cross_aisles_max), f64::from(p.racks_max));
    let back = p.cross_aisle_width;
    // Clear of the office: room for every cross aisle between pieces of at least
    // MIN_RACK_PIECE_M. Below it: rows at least one piece long at their shortest.
    let min_h = (t
        + p.dock_depth
        + (k_max + 1.0) * MIN_RACK_PIECE_M
        + k_max * p.cross_aisle_width
        + p.length_variation
        + back
        + t)
        .max(
            t + p.dock_depth
                + MIN_RACK_PIECE_M
                + p.length_variation
                + back
                + t
                + p.office_depth
                + t,
        );
    let min_w = (2.0 * t + n_max * p.rack_depth + (n_max + 1.0) * p.aisle_width_min)
        .max(2.0 * t + p.office_width + t + p.aisle_width_min);
    let room_depth = p.office_depth - p.office_corridor_width - t;
    if w < min_w - 1e-9 || h < min_h - 1e-9 || room_depth < 1.0 {
        return Err(CoreError::config(
            "world",
            format!(
                "a warehouse needs at least {min_w:.1} × {min_h:.1} m with these parameters \
                 (up to {} rack rows, {} cross aisles) and office rooms at least 1 m deep (office \
                 depth − corridor − wall = {room_depth:.2} m), got {w} × {h} m",
                p.racks_max, p.cross_aisles_max
            ),
        ));
    }
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let mut c = Carver::new(spec);
    let dock_top = t + p.dock_depth;
    c.carve(t, t, w - t, dock_top, Region::Lobby);
    c.carve(t, dock_top, w - t, h - t, Region::Corridor);

    // Office block: walls on its south and east sides, the corridor along the south, the rooms
    // along the north wall, a door from the corridor into each room.
    let (ox1, oy0) = (t + p.office_width, h - t - p.office_depth);
    c.carve(t, oy0 - t, ox1 + t, h - t, Region::Wall);
    let corridor_top = oy0 + p.office_corridor_width;
    c.carve(t, oy0, ox1, corridor_top, Region::Corridor);
    let entrance = t + rng.random::<f64>() * (p.office_width - p.door_width);
    c.carve(entrance, oy0 - t, entrance + p.door_width, oy0, Region::Corridor);
    let (room_y0, room_y1) = (corridor_top + t, h - t);
    let mut rooms = 0;
    let mut x = t;
    while ox1 - x >= p.room_width_min - 1e-9 {
        let left = ox1 - x;
        let mut width = rng.random_range(p.room_width_min..=p.room_width_max).min(left);
        // Do not leave a sliver narrower than a room at the end of the row.
        if left - width - t < p.room_width_min {
            width = left;
        }
        c.carve(x, room_y0, x + width, room_y1, Region::Room);
        let d0 = x + rng.random::<f64>() * (width - p.door_width).max(0.0);
        c.carve(d0, corridor_top, d0 + p.door_width.min(width), room_y0, Region::Corridor);
        rooms += 1;
        x += width + t;
    }

    // Rack rows, aisles shared equally between them and along the outer walls.
    let n = rng.random_range(p.racks_min..=p.racks_max);
    let nf = f64::from(n);
    let aisle = (w - 2.0 * t - nf * p.rack_depth) / (nf + 1.0);
    // Cross aisles spread evenly over the span every row outside the office's shadow covers,
    // each moved by a seeded amount that keeps MIN_RACK_PIECE_M of rack between neighbours.
    let k = rng.random_range(p.cross_aisles_min..=p.cross_aisles_max);
    let span_top = h - t - back - p.length_variation;
    let spacing = (span_top - dock_top) / (f64::from(k) + 1.0);
    let jitter = ((spacing - p.cross_aisle_width - MIN_RACK_PIECE_M) / 2.0).max(0.0);
    let cross: Vec<(f64, f64)> = (1..=k)
        .map(|j| {
            let mid =
                dock_top + spacing * f64::from(j) + (rng.random::<f64>() * 2.0 - 1.0) * jitter;
            (mid - p.cross_aisle_width / 2.0, mid + p.cross_aisle_width / 2.0)
        })
        .collect();
    let mut rows = Vec::new();
    for i in 0..n {
        let x0 = t + aisle + f64::from(i) * (aisle + p.rack_depth);
        let x1 = x0 + p.rack_depth;
        // A row whose west aisle would run into the office block ends below it, leaving the
        // back aisle there too.
        let ceiling = if x0 < ox1 + t + aisle { oy0 - t } else { h - t };
        let top = ceiling - back - rng.random::<f64>() * p.length_variation;
        let mut row = RackRow { x0, x1, pieces: Vec::new(), gaps: 0 };
        // Pieces run from the dock (or a cross aisle) to the next cross aisle (or the top).
        let ends = cross.iter().copied().filter(|&(c0, _)| c0 < top).chain([(top, top)]);
        let mut y = dock_top;
        for (c0, c1) in ends {
            let (s0, s1) = (y, c0.min(top));
            if s1 - s0 >= MIN_RACK_PIECE_M {
                let room = s1 - s0 - p.gap_width - 2.0 * MIN_RACK_PIECE_M;
                if rng.random::<f64>() < p.gap_probability && room >= 0.0 {
                    let g0 = s0 + MIN_RACK_PIECE_M + rng.random::<f64>() * room;
                    row.pieces.push((s0, g0));
                    row.pieces.push((g0 + p.gap_width, s1));
                    row.gaps += 1;
                } else {
                    row.pieces.push((s0, s1));
                }
            }
            y = c1;
            if y >= top {
                break;
            }
        }
        for &(y0, y1) in &row.pieces {
            c.carve(x0, y0, x1, y1, Region::Wall);
        }
        rows.push(row);
    }
    Ok((c, Plan { rows, cross, rooms }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Config, Spawn};
    use crate::world::WorldSource;
    use proptest::prelude::*;

    /// The shipped scenario's grid and spawn cells.
    fn shipped() -> (GridSpec, WarehouseParams, Vec<(usize, usize)>) {
        let c = Config::builtin("warehouse", None).unwrap();
        let w = &c.world;
        let cells = |m: f64| {
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // validated sizes
            let n = (m / w.resolution).round() as usize;
            n
        };
        let spec =
            GridSpec::new(cells(w.width), cells(w.height), w.resolution, [0.0, 0.0]).unwrap();
        let spawns = c
            .robot
            .spawn
            .iter()
            .map(|s| match s {
                Spawn::Pose(p) => spec.world_to_cell(p[0], p[1]).unwrap(),
                Spawn::Keyword(k) => panic!("the warehouse spawns at fixed poses, got {k}"),
            })
            .collect();
        let WorldSource::Warehouse(params) = &w.source else {
            panic!("the warehouse scenario uses the warehouse generator, got {:?}", w.generator());
        };
        (spec, params.clone(), spawns)
    }

    #[allow(clippy::cast_precision_loss)] // cell counts of a test grid, far below 2^52
    fn metres(cells: usize, res: f64) -> f64 {
        cells as f64 * res
    }

    /// Occupied 4-connected components that do not touch the map's edge (free-standing
    /// obstacles: in a warehouse, pieces of rack), as `(x0, y0, x1, y1)` cell boxes.
    fn islands(truth: &GroundTruth) -> Vec<(usize, usize, usize, usize)> {
        let spec = truth.spec();
        let (w, h) = (spec.width(), spec.height());
        let mut seen = vec![false; spec.len()];
        let mut out = Vec::new();
        for start in 0..spec.len() {
            if !truth.occupied()[start] || seen[start] {
                continue;
            }
            seen[start] = true;
            let mut stack = vec![start];
            let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
            while let Some(i) = stack.pop() {
                let (ix, iy) = spec.cell(i);
                (x0, y0, x1, y1) = (x0.min(ix), y0.min(iy), x1.max(ix + 1), y1.max(iy + 1));
                for (jx, jy) in
                    [(ix.wrapping_sub(1), iy), (ix + 1, iy), (ix, iy.wrapping_sub(1)), (ix, iy + 1)]
                {
                    if jx < w && jy < h {
                        let j = spec.index(jx, jy);
                        if truth.occupied()[j] && !seen[j] {
                            seen[j] = true;
                            stack.push(j);
                        }
                    }
                }
            }
            if x0 > 0 && y0 > 0 && x1 < w && y1 < h {
                out.push((x0, y0, x1, y1));
            }
        }
        out
    }

    #[test]
    fn every_free_cell_is_reachable_from_the_spawn() {
        let (spec, params, spawns) = shipped();
        for seed in 0..64 {
            let (truth, _) = warehouse(spec, &params, seed).unwrap();
            let reach = truth.reachable_from(&spawns);
            let free = truth.free_cell_count();
            let reached = reach.iter().filter(|&&r| r).count();
            assert_eq!(reached, free, "seed {seed}: {} free cells cut off", free - reached);
        }
    }

    #[test]
    fn labels_cover_the_free_space_and_the_robots_start_on_the_dock() {
        let (spec, params, spawns) = shipped();
        for seed in 0..8 {
            let (truth, regions) = warehouse(spec, &params, seed).unwrap();
            let mut counts = [0usize; 4];
            for (i, (&occ, &r)) in truth.occupied().iter().zip(&regions).enumerate() {
                assert_eq!(occ, r == Region::Wall as u8, "seed {seed}: cell {:?}", spec.cell(i));
                counts[usize::from(r)] += 1;
            }
            let [_, lobby, corridor, room] = counts;
            assert!(corridor > lobby && lobby > room && room > 0, "seed {seed}: {counts:?}");
            for &(ix, iy) in &spawns {
                assert_eq!(regions[spec.index(ix, iy)], Region::Lobby as u8, "seed {seed}");
            }
            // Rooms are entered through doors (corridor), never straight from the floor.
            for i in 0..spec.len() {
                if regions[i] != Region::Room as u8 {
                    continue;
                }
                let (ix, iy) = spec.cell(i);
                for (jx, jy) in spec.neighbors8(ix, iy) {
                    assert_ne!(regions[spec.index(jx, jy)], Region::Lobby as u8, "seed {seed}");
                }
            }
        }
    }

    #[test]
    fn racks_stand_as_planned_and_the_seed_varies_them() {
        let (spec, params, _) = shipped();
        let res = spec.resolution();
        let (mut row_counts, mut cross_counts, mut gaps, mut lengths) =
            (Vec::new(), Vec::new(), 0, Vec::new());
        for seed in 0..24 {
            let (c, plan) = layout(spec, &params, seed).unwrap();
            let (truth, _) = c.into_parts();
            let n = u32::try_from(plan.rows.len()).unwrap();
            assert!((params.racks_min..=params.racks_max).contains(&n), "seed {seed}: {n} rows");
            let pieces: usize = plan.rows.iter().map(|r| r.pieces.len()).sum();
            // Each piece is its own free-standing obstacle, as thick as a rack, and long.
            let found = islands(&truth);
            assert_eq!(found.len(), pieces, "seed {seed}");
            for &(x0, y0, x1, y1) in &found {
                let thick = metres(x1 - x0, res);
                assert!((thick - params.rack_depth).abs() <= res + 1e-9, "seed {seed}: {thick} m");
                assert!(metres(y1 - y0, res) >= MIN_RACK_PIECE_M - res, "seed {seed}: a stub");
            }
            for row in &plan.rows {
                for &(y0, y1) in &row.pieces {
                    let (mx, my) = (row.x0.midpoint(row.x1), y0.midpoint(y1));
                    assert!(
                        !truth.is_free_world(mx, my),
                        "seed {seed}: rack missing at {mx}, {my}"
                    );
                }
                // Rows clear of the office end at their own seeded length.
                let end = row.pieces.last().map_or(0.0, |p| p.1);
                if end
                    > truth.spec().extent()[1]
                        - params.cross_aisle_width
                        - params.length_variation
                        - 1.0
                {
                    lengths.push(end);
                }
            }
            row_counts.push(n);
            cross_counts.push(plan.cross.len());
            gaps += plan.rows.iter().map(|r| r.gaps).sum::<u32>();
            assert!(plan.rooms >= 3, "seed {seed}: {} office rooms", plan.rooms);
        }
        row_counts.sort_unstable();
        row_counts.dedup();
        cross_counts.sort_unstable();
        cross_counts.dedup();
        assert!(row_counts.len() > 1, "row counts {row_counts:?}");
        assert_eq!(cross_counts, [1, 2]);
        assert!(gaps > 0);
        let (lo, hi) = lengths.iter().fold((f64::MAX, 0.0_f64), |(l, h), &v| (l.min(v), h.max(v)));
        assert!(hi - lo > params.length_variation / 2.0, "rows end between {lo} and {hi} m");
    }

    #[test]
    fn seeds_change_the_racks_not_the_frame() {
        let (spec, params, _) = shipped();
        let (a, la) = warehouse(spec, &params, 3).unwrap();
        let (b, lb) = warehouse(spec, &params, 3).unwrap();
        let (c, _) = warehouse(spec, &params, 4).unwrap();
        assert_eq!(a, b);
        assert_eq!(la, lb);
        assert_ne!(a, c);
        for ix in 0..spec.width() {
            assert!(a.is_occupied(ix, 0) && c.is_occupied(ix, spec.height() - 1));
        }
    }

    #[test]
    fn bad_parameters_and_small_floors_are_errors_naming_the_field() {
        let (spec, params, _) = shipped();
        let bad = WarehouseParams { racks_max: params.racks_min - 1, ..params.clone() };
        let err = warehouse(spec, &bad, 0).unwrap_err().to_string();
        assert!(err.contains("world.warehouse.racks_max"), "{err}");
        let bad = WarehouseParams { gap_probability: 1.5, ..params.clone() };
        let err = warehouse(spec, &bad, 0).unwrap_err().to_string();
        assert!(err.contains("world.warehouse.gap_probability") && err.contains("[0, 1]"), "{err}");
        let bad = WarehouseParams { racks_min: 40, racks_max: 40, ..params.clone() };
        let err = warehouse(spec, &bad, 0).unwrap_err().to_string();
        assert!(err.contains("warehouse needs at least"), "{err}");
        let small = GridSpec::new(300, 200, 0.1, [0.0, 0.0]).unwrap();
        let err = warehouse(small, &params, 0).unwrap_err().to_string();
        assert!(err.contains("warehouse needs at least"), "{err}");
        let coarse = GridSpec::new(60, 40, 1.0, [0.0, 0.0]).unwrap();
        let err = warehouse(coarse, &params, 0).unwrap_err().to_string();
        assert!(err.contains("world.resolution"), "{err}");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        #[test]
        fn any_accepted_layout_is_connected(
            seed in any::<u64>(),
            res in prop_oneof![Just(0.05), Just(0.1), Just(0.2)],
            dock_depth in 1.0..8.0,
            racks_min in 1u32..5, extra_racks in 0u32..4,
            rack_depth in 0.5..2.0,
            aisle_width_min in 1.0..4.0,
            cross_aisles_min in 0u32..2, extra_cross in 0u32..2,
            cross_aisle_width in 1.0..4.0,
            length_variation in 0.0..5.0,
            gap_probability in 0.0..=1.0,
            gap_width in 0.5..3.0,
            wall_thickness in 0.05..0.4,
        ) {
            let params = WarehouseParams {
                dock_depth, racks_min, racks_max: racks_min + extra_racks, rack_depth,
                aisle_width_min, cross_aisles_min, cross_aisles_max: cross_aisles_min + extra_cross,
                cross_aisle_width, length_variation, gap_probability, gap_width, wall_thickness,
                ..WarehouseParams::default()
            };
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // small sizes
            let (w, h) = ((60.0 / res) as usize, (40.0 / res) as usize);
            let spec = GridSpec::new(w, h, res, [0.0, 0.0]).unwrap();
            let (c, plan) = layout(spec, &params, seed).unwrap();
            let (truth, regions) = c.into_parts();
            prop_assert!(!plan.rows.is_empty());
            let dock = spec.world_to_cell(30.0, wall_thickness.max(res) + dock_depth / 2.0).unwrap();
            prop_assert_eq!(regions[spec.index(dock.0, dock.1)], Region::Lobby as u8);
            let reached = truth.reachable_from(&[dock]).iter().filter(|&&r| r).count();
            prop_assert_eq!(reached, truth.free_cell_count());
        }
    }
}
