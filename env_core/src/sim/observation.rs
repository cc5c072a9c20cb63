//! Observations: ego-centric crop, whole-map view, frontier table and robot state.
//!
//! Both map views read per-block counts that the belief map keeps up to date, so building an
//! observation costs `C·S²` block reads, whatever the map size.

use crate::config::PREVIOUS_GOAL_TOLERANCE;
use crate::error::{CoreError, Result};
use crate::map::{BlockCounts, BlockLevel};

use super::paint::{paint, MAP_CHANNELS};
use super::state::Sim;

/// Columns of the frontier table (one more with each of `observation.previous_goal` and
/// `observation.teammate_goals`).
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

/// Columns of the frontier table under `o`: the features, then `previous` and the teammates'
/// goals when on.
fn frontier_columns(o: &crate::config::ObservationConfig) -> usize {
    FRONTIER_FEATURES + usize::from(o.previous_goal) + usize::from(o.teammate_goals)
}

impl Sim {
    /// Shapes of the observation arrays.
    pub fn observation_shape(&self) -> ObservationShape {
        let o = &self.config.observation;
        ObservationShape {
            map: [MAP_CHANNELS, o.crop_size, o.crop_size],
            global_map: [MAP_CHANNELS, o.global_size, o.global_size],
            frontiers: [o.max_frontiers, frontier_columns(o)],
            state: STATE_FEATURES,
        }
    }

    fn block_of(&self, blocks: &BlockCounts, p: [f64; 3]) -> (i64, i64) {
        let spec = self.maps.maps[0].belief.spec();
        #[allow(clippy::cast_possible_wrap)]
        let k = blocks.block_cells() as i64;
        let (ix, iy) = spec.world_to_cell_signed(p[0], p[1]);
        (ix.div_euclid(k), iy.div_euclid(k))
    }

    /// The observation of robot `robot`, built from its belief map ([`Sim::belief_of`]) only,
    /// never from ground truth, and placed at the robot's estimated pose
    /// ([`Sim::estimated_poses`]; the true pose without `[pose_noise]`).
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
        // The robot knows where it is only through its estimate (the true pose without pose
        // noise): the crop, the markers, the frontier table and the state are placed there.
        let pose = self.estimated_poses()[robot];
        let o = &self.config.observation;

        let own = &self.maps.maps[self.map_index(robot)];
        let crop = own.belief.blocks(BlockLevel::Crop);
        let (cx, cy) = self.block_of(crop, pose);
        #[allow(clippy::cast_possible_wrap)]
        let half = (o.crop_size / 2) as i64;
        paint(crop, cx - half, cy - half, o.crop_size, out.map);

        let global = own.belief.blocks(BlockLevel::Global);
        out.global_map.copy_from_slice(&own.global_image);

        #[allow(clippy::cast_possible_wrap)]
        let (s, g) = (o.crop_size as i64, o.global_size as i64);
        for p in self.estimated_poses() {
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
        let columns = frontier_columns(o);
        let rows = self.frontier_rows(robot);
        if o.previous_goal {
            // The row whose goal is nearest the last step's, if within the tolerance.
            let last = self.goals().get(robot).copied().flatten();
            let marked = last.and_then(|g| {
                rows.iter()
                    .enumerate()
                    .map(|(row, &i)| {
                        let c = &own.table().as_slice()[i];
                        (row, (c.goal[0] - g[0]).hypot(c.goal[1] - g[1]))
                    })
                    .filter(|&(_, d)| d <= PREVIOUS_GOAL_TOLERANCE)
                    .min_by(|a, b| a.1.total_cmp(&b.1))
            });
            if let Some((row, _)) = marked {
                out.frontiers[row * columns + FRONTIER_FEATURES] = 1.0;
            }
        }
        if o.teammate_goals {
            let column = FRONTIER_FEATURES + usize::from(o.previous_goal);
            let others: Vec<[f64; 2]> = self
                .goals()
                .iter()
                .enumerate()
                .filter(|&(r, _)| r != robot)
                .filter_map(|(_, g)| *g)
                .collect();
            for (row, &i) in rows.iter().enumerate() {
                let goal = own.table().as_slice()[i].goal;
                let nearest = others
                    .iter()
                    .map(|g| (goal[0] - g[0]).hypot(goal[1] - g[1]))
                    .fold(f64::INFINITY, f64::min);
                #[allow(clippy::cast_possible_truncation)]
                let near = (1.0 - nearest / range).max(0.0) as f32;
                out.frontiers[row * columns + column] = near;
            }
        }
        for (row, i) in rows.into_iter().enumerate() {
            let c = &own.table().as_slice()[i];
            let d = (c.goal[0] - pose[0]).hypot(c.goal[1] - pose[1]);
            let g = to_robot(c.goal);
            let m = to_robot(c.centroid);
            let features =
                [1.0, g[0], g[1], d / range, c.length / range, c.gain / area, m[0], m[1]];
            for (k, v) in features.into_iter().enumerate() {
                #[allow(clippy::cast_possible_truncation)]
                let v = (v as f32).clamp(-FEATURE_LIMIT, FEATURE_LIMIT);
                out.frontiers[row * columns + k] = v;
            }
        }

        let spec = own.belief.spec();
        let [w, h] = spec.extent();
        let [ox, oy] = spec.origin();
        let cmd = self.fleet.last_command[robot];
        let t = f64::from(self.steps) / f64::from(self.config.episode.max_steps);
        let state = [
            cos,
            sin,
            cmd[0],
            cmd[1],
            ((pose[0] - ox) / w * 2.0 - 1.0).clamp(-1.0, 1.0),
            ((pose[1] - oy) / h * 2.0 - 1.0).clamp(-1.0, 1.0),
            f64::from(u8::from(self.fleet.collided[robot])),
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
