//! Observations: ego-centric crop, whole-map view, frontier table and robot state.
//!
//! Both map views read per-block counts that the belief map keeps up to date, so building an
//! observation costs `C·S²` block reads, whatever the map size.

use crate::error::{CoreError, Result};
use crate::map::BlockCounts;

use super::step::{Sim, CROP_BLOCKS, GLOBAL_BLOCKS};

/// Channels of the map views: `free, occupied, unknown, frontier, robots`.
pub const MAP_CHANNELS: usize = 5;
/// Columns of the frontier table.
pub const FRONTIER_FEATURES: usize = 8;
/// Entries of the robot state vector.
pub const STATE_FEATURES: usize = 8;
/// Frontier features are clipped to ± this.
pub const FEATURE_LIMIT: f32 = 100.0;

/// Array shapes of an observation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ObservationShape {
    /// `(C, S, S)` of the crop.
    pub map: [usize; 3],
    /// `(C, G, G)` of the whole-map view.
    pub global_map: [usize; 3],
    /// `(K, F)` of the frontier table.
    pub frontiers: [usize; 2],
    /// `(8,)` of the state.
    pub state: usize,
}

/// One robot's observation, as flat row-major buffers of [`ObservationShape`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Observation {
    /// `(C, S, S)` uint8: axis 1 is y (south → north), axis 2 is x (west → east).
    pub map: Vec<u8>,
    /// `(C, G, G)` uint8, same orientation, the whole map from its origin.
    pub global_map: Vec<u8>,
    /// `(K, F)` float32, nearest cluster first; see [`Sim::observe`].
    pub frontiers: Vec<f32>,
    /// `(8,)` float32; see [`Sim::observe`].
    pub state: Vec<f32>,
}

/// Mutable views of one robot's observation arrays, each of its [`ObservationShape`] size.
#[derive(Debug)]
pub struct ObservationMut<'a> {
    /// `(C, S, S)`, as [`Observation::map`].
    pub map: &'a mut [u8],
    /// `(C, G, G)`, as [`Observation::global_map`].
    pub global_map: &'a mut [u8],
    /// `(K, F)`, as [`Observation::frontiers`].
    pub frontiers: &'a mut [f32],
    /// `(8,)`, as [`Observation::state`].
    pub state: &'a mut [f32],
}

/// Paint one pixel (`at` in a `plane`-sized channel layout) from a block's counts.
#[inline]
fn paint_pixel(c: &[u32; 5], line: f32, plane: usize, at: usize, out: &mut [u8]) {
    #[allow(clippy::cast_precision_loss)]
    let [unknown, free, occupied, uncertain, frontier] = c.map(|v| v as f32);
    let area = 255.0 / (unknown + free + occupied + uncertain);
    // Areas as fractions of the block; thin structures (walls, frontiers) as the fraction of a
    // line across the block, so a one-cell wall shows at full strength. Float-to-int casts
    // saturate, so values above 255 become 255.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    {
        out[at] = (free * area + 0.5) as u8;
        out[plane + at] = (occupied * line + 0.5) as u8;
        out[2 * plane + at] = (unknown * area + 0.5) as u8;
        out[3 * plane + at] = (frontier * line + 0.5) as u8;
        out[4 * plane + at] = 0;
    }
}

fn line_scale(blocks: &BlockCounts) -> f32 {
    #[allow(clippy::cast_precision_loss)] // block sides are small integers
    let line = 255.0 / blocks.block_cells() as f32;
    line
}

/// Fill `out[c·side² + row·side + col]` from blocks `(x0 + col, y0 + row)`; off the map reads
/// as wall. Works row by row on contiguous runs of blocks.
fn paint(blocks: &BlockCounts, x0: i64, y0: i64, side: usize, out: &mut [u8]) {
    let plane = side * side;
    let line = line_scale(blocks);
    let counts = blocks.as_slice();
    let (bx, by) = (blocks.blocks_x(), blocks.blocks_y());
    for row in 0..side {
        #[allow(clippy::cast_possible_wrap)] // side ≤ 1024
        let y = y0 + row as i64;
        // Columns whose blocks lie on the map.
        #[allow(clippy::cast_possible_wrap)]
        let (lo, hi) = ((-x0).clamp(0, side as i64), (bx as i64 - x0).clamp(0, side as i64));
        #[allow(clippy::cast_sign_loss, clippy::cast_possible_truncation)]
        let (lo, hi) = (lo as usize, hi as usize);
        let on_map_row = usize::try_from(y).ok().filter(|&y| y < by);
        for col in 0..side {
            let at = row * side + col;
            match on_map_row {
                Some(y) if (lo..hi).contains(&col) => {
                    #[allow(
                        clippy::cast_sign_loss,
                        clippy::cast_possible_truncation,
                        clippy::cast_possible_wrap
                    )]
                    let x = (x0 + col as i64) as usize;
                    paint_pixel(&counts[y * bx + x], line, plane, at, out);
                }
                _ => {
                    for c in 0..5 {
                        out[c * plane + at] = 0;
                    }
                    out[plane + at] = 255;
                }
            }
        }
    }
}

/// Repaint the pixels of `dirty` blocks in a cached whole-map image of `side × side` pixels.
pub(crate) fn repaint(blocks: &BlockCounts, dirty: &[u32], side: usize, image: &mut [u8]) {
    let plane = side * side;
    let line = line_scale(blocks);
    let bx = blocks.blocks_x();
    for &b in dirty {
        let (x, y) = (b as usize % bx, b as usize / bx);
        if x < side && y < side {
            paint_pixel(&blocks.as_slice()[b as usize], line, plane, y * side + x, image);
        }
    }
}

impl Sim {
    /// Shapes of the observation arrays.
    pub fn observation_shape(&self) -> ObservationShape {
        let o = &self.config.observation;
        ObservationShape {
            map: [MAP_CHANNELS, o.crop_size, o.crop_size],
            global_map: [MAP_CHANNELS, o.global_size, o.global_size],
            frontiers: [o.max_frontiers, FRONTIER_FEATURES],
            state: STATE_FEATURES,
        }
    }

    fn block_of(&self, blocks: &BlockCounts, p: [f64; 3]) -> (i64, i64) {
        let spec = self.maps[0].belief.spec();
        #[allow(clippy::cast_possible_wrap)]
        let k = blocks.block_cells() as i64;
        let (ix, iy) = spec.world_to_cell_signed(p[0], p[1]);
        (ix.div_euclid(k), iy.div_euclid(k))
    }

    /// The observation of robot `robot`, built from its belief map ([`Sim::belief_of`]) only,
    /// never from ground truth.
    ///
    /// - `map`: the `S × S` blocks centred on the robot's block. Channels: free fraction,
    ///   occupied (line strength), unknown fraction, frontier (line strength), robots (255 on
    ///   each robot's block). Off the map reads as occupied.
    /// - `global_map`: the whole map in `G × G` blocks, same channels.
    /// - `frontiers`: one row per cluster, nearest goal first, up to K rows, zero-padded:
    ///   `[valid, goal_dx, goal_dy, goal_distance, length, gain, centroid_dx, centroid_dy]`, with
    ///   offsets in the robot's frame, lengths divided by the lidar range R and the gain divided
    ///   by πR², clipped to ±100.
    /// - `state`: `[cos θ, sin θ, v, ω, x, y, collided, t]`: the last command as fractions of
    ///   the limits, the position scaled to [-1, 1] over the map, 1.0 if touching something,
    ///   and the elapsed fraction of `episode.max_steps`.
    pub fn observe(&self, robot: usize, out: &mut Observation) -> Result<()> {
        let shape = self.observation_shape();
        out.map.resize(shape.map.iter().product(), 0);
        out.global_map.resize(shape.global_map.iter().product(), 0);
        out.frontiers.resize(shape.frontiers.iter().product(), 0.0);
        out.state.resize(shape.state, 0.0);
        self.observe_into(
            robot,
            &mut ObservationMut {
                map: &mut out.map,
                global_map: &mut out.global_map,
                frontiers: &mut out.frontiers,
                state: &mut out.state,
            },
        )
    }

    /// [`Sim::observe`] into caller-owned slices of exactly the [`ObservationShape`] sizes
    /// (a batch writes its worlds' rows of numpy buffers this way, without copies). Every
    /// element is written.
    pub fn observe_into(&self, robot: usize, out: &mut ObservationMut<'_>) -> Result<()> {
        self.check_robot(robot)?;
        let shape = self.observation_shape();
        let sizes = [
            ("map", out.map.len(), shape.map.iter().product::<usize>()),
            ("global_map", out.global_map.len(), shape.global_map.iter().product()),
            ("frontiers", out.frontiers.len(), shape.frontiers.iter().product()),
            ("state", out.state.len(), shape.state),
        ];
        for (name, len, expected) in sizes {
            if len != expected {
                return Err(CoreError::State(format!(
                    "observation buffer `{name}` has {len} elements, expected {expected}"
                )));
            }
        }
        let pose = self.poses[robot];
        let o = &self.config.observation;

        let own = &self.maps[self.map_index(robot)];
        let crop = own.belief.blocks(CROP_BLOCKS);
        let (cx, cy) = self.block_of(crop, pose);
        #[allow(clippy::cast_possible_wrap)]
        let half = (o.crop_size / 2) as i64;
        paint(crop, cx - half, cy - half, o.crop_size, out.map);

        let global = own.belief.blocks(GLOBAL_BLOCKS);
        out.global_map.copy_from_slice(&own.global_image);

        #[allow(clippy::cast_possible_wrap)]
        let (s, g) = (o.crop_size as i64, o.global_size as i64);
        for p in &self.poses {
            let (bx, by) = self.block_of(crop, *p);
            let (col, row) = (bx - (cx - half), by - (cy - half));
            if (0..s).contains(&col) && (0..s).contains(&row) {
                #[allow(clippy::cast_sign_loss, clippy::cast_possible_truncation)]
                let at = 4 * o.crop_size * o.crop_size + row as usize * o.crop_size + col as usize;
                out.map[at] = 255;
            }
            let (bx, by) = self.block_of(global, *p);
            if (0..g).contains(&bx) && (0..g).contains(&by) {
                #[allow(clippy::cast_sign_loss, clippy::cast_possible_truncation)]
                let at =
                    4 * o.global_size * o.global_size + by as usize * o.global_size + bx as usize;
                out.global_map[at] = 255;
            }
        }

        let range = self.config.lidar.max_range;
        let (sin, cos) = pose[2].sin_cos();
        let to_robot = |p: [f64; 2]| {
            let (dx, dy) = (p[0] - pose[0], p[1] - pose[1]);
            [(cos * dx + sin * dy) / range, (-sin * dx + cos * dy) / range]
        };
        out.frontiers.fill(0.0);
        let area = std::f64::consts::PI * range * range;
        for (row, i) in self.frontier_rows(robot).into_iter().enumerate() {
            let c = &own.clusters.as_slice()[i];
            let d = (c.goal[0] - pose[0]).hypot(c.goal[1] - pose[1]);
            let g = to_robot(c.goal);
            let m = to_robot(c.centroid);
            let features =
                [1.0, g[0], g[1], d / range, c.length / range, c.gain / area, m[0], m[1]];
            for (k, v) in features.into_iter().enumerate() {
                #[allow(clippy::cast_possible_truncation)]
                let v = (v as f32).clamp(-FEATURE_LIMIT, FEATURE_LIMIT);
                out.frontiers[row * FRONTIER_FEATURES + k] = v;
            }
        }

        let spec = own.belief.spec();
        let [w, h] = spec.extent();
        let [ox, oy] = spec.origin();
        let cmd = self.last_command[robot];
        let t = f64::from(self.steps) / f64::from(self.config.episode.max_steps);
        let state = [
            cos,
            sin,
            cmd[0],
            cmd[1],
            ((pose[0] - ox) / w * 2.0 - 1.0).clamp(-1.0, 1.0),
            ((pose[1] - oy) / h * 2.0 - 1.0).clamp(-1.0, 1.0),
            f64::from(u8::from(self.collided[robot])),
            t.min(1.0),
        ];
        for (slot, v) in out.state.iter_mut().zip(state) {
            #[allow(clippy::cast_possible_truncation)]
            let v = v as f32;
            *slot = v;
        }
        Ok(())
    }
}
