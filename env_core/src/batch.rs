//! Many simulators stepped in parallel, each writing its slice of flat, preallocated buffers.
//!
//! Every simulator owns its state and its random streams, so a batch gives the same results
//! bit for bit whatever the number of threads: threads only decide who computes which slice.

use rayon::prelude::*;

use crate::config::Config;
use crate::error::{CoreError, Result};
use crate::sim::{Action, Navigator, Observation, ObservationShape, Sim, StepInfo};

/// Per-environment metrics written by [`SimBatch::step`], one row of [`INFO_FIELDS`] each.
pub const INFO_FIELDS: [&str; 10] = [
    "explored_fraction",
    "entropy",
    "information_gain",
    "collisions",
    "total_collisions",
    "path_length",
    "frontier_cells",
    "frontier_clusters",
    "changed_cells",
    "step",
];

/// The output buffers of a batch step: `n` rows each, row-major, shapes of [`ObservationShape`].
#[derive(Debug)]
pub struct BatchBuffers<'a> {
    /// `n × C × S × S`.
    pub map: &'a mut [u8],
    /// `n × C × G × G`.
    pub global_map: &'a mut [u8],
    /// `n × K × F`.
    pub frontiers: &'a mut [f32],
    /// `n × 8`.
    pub state: &'a mut [f32],
    /// `n`.
    pub reward: &'a mut [f64],
    /// `n`.
    pub terminated: &'a mut [bool],
    /// `n`.
    pub truncated: &'a mut [bool],
    /// `n × INFO_FIELDS.len()`.
    pub info: &'a mut [f64],
}

/// What to do with each environment this call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// Step with this action (one robot per environment).
    Step(Action),
    /// Start a new episode with this seed (reward 0, not ended).
    Reset(u64),
    /// Leave it alone; its rows are not written.
    Skip,
}

/// One environment's share of a batch call.
struct Row<'a> {
    sim: &'a mut Sim,
    obs: &'a mut Observation,
    command: Command,
    map: &'a mut [u8],
    global_map: &'a mut [u8],
    frontiers: &'a mut [f32],
    state: &'a mut [f32],
    info: &'a mut [f64],
    reward: &'a mut f64,
    terminated: &'a mut bool,
    truncated: &'a mut bool,
}

impl Row<'_> {
    fn run(self) -> Result<()> {
        match self.command {
            Command::Skip => return Ok(()),
            Command::Reset(seed) => {
                self.sim.reset(seed)?;
                *self.reward = 0.0;
                *self.terminated = false;
                *self.truncated = false;
            }
            Command::Step(a) => {
                let r = self.sim.step(&[a])?;
                *self.reward = r.reward;
                *self.terminated = r.terminated;
                *self.truncated = r.truncated;
            }
        }
        self.sim.observe(0, self.obs)?;
        self.map.copy_from_slice(&self.obs.map);
        self.global_map.copy_from_slice(&self.obs.global_map);
        self.frontiers.copy_from_slice(&self.obs.frontiers);
        self.state.copy_from_slice(&self.obs.state);
        info_row(self.sim.info(), self.info);
        Ok(())
    }
}

/// A batch of single-robot simulators sharing one shape.
#[derive(Debug)]
pub struct SimBatch {
    sims: Vec<Sim>,
    scratch: Vec<Observation>,
    pool: rayon::ThreadPool,
    shape: ObservationShape,
}

#[allow(clippy::cast_precision_loss)]
fn info_row(i: &StepInfo, row: &mut [f64]) {
    let v = [
        i.explored_fraction,
        i.entropy_bits,
        i.information_gain,
        f64::from(i.collisions),
        i.total_collisions as f64,
        i.path_length.iter().sum(),
        i.frontier_cells as f64,
        i.frontier_clusters as f64,
        i.changed_cells as f64,
        f64::from(i.step),
    ];
    row.copy_from_slice(&v);
}

impl SimBatch {
    /// `n` simulators of `config`, stepped on `threads` threads (0: one per core).
    pub fn new(config: &Config, n: usize, threads: usize) -> Result<Self> {
        if n == 0 {
            return Err(CoreError::config("num_envs", "must be at least 1"));
        }
        if config.robot.count != 1 {
            return Err(CoreError::config(
                "robot.count",
                format!(
                    "vector environments drive one robot per world, got {}",
                    config.robot.count
                ),
            ));
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| CoreError::config("threads", e.to_string()))?;
        let sims = (0..n).map(|_| Sim::new(config.clone())).collect::<Result<Vec<_>>>()?;
        let shape = sims[0].observation_shape();
        Ok(Self { scratch: vec![Observation::default(); n], sims, pool, shape })
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.sims.len()
    }
    /// Never true: a batch has at least one environment.
    pub fn is_empty(&self) -> bool {
        false
    }
    /// Threads the batch steps on.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }
    /// The simulators.
    pub fn sims(&self) -> &[Sim] {
        &self.sims
    }
    /// Give every simulator a navigator for the goal-directed action modes.
    pub fn set_navigators(&mut self, mut make: impl FnMut() -> Box<dyn Navigator>) {
        for sim in &mut self.sims {
            sim.set_navigator(make());
        }
    }
    /// Observation shapes (the same for every environment).
    pub fn shape(&self) -> ObservationShape {
        self.shape
    }

    /// Carry out one command per environment, in parallel, writing each one's rows.
    ///
    /// All commands are validated first: an invalid action or a step of an environment that
    /// needs a reset fails the whole call before any environment moves.
    pub fn step(&mut self, commands: &[Command], out: &mut BatchBuffers<'_>) -> Result<()> {
        let n = self.sims.len();
        if commands.len() != n {
            return Err(CoreError::Action(format!(
                "expected {n} commands, got {}",
                commands.len()
            )));
        }
        for (i, (c, sim)) in commands.iter().zip(&self.sims).enumerate() {
            if let Command::Step(a) = c {
                sim.check_action(*a).map_err(|e| match e {
                    CoreError::Action(m) => CoreError::Action(format!("environment {i}: {m}")),
                    other => other,
                })?;
                sim.check_robot(0)?;
                if sim.is_done() {
                    return Err(CoreError::State(format!(
                        "environment {i} finished its episode and was not reset"
                    )));
                }
            }
        }
        let s = self.shape;
        let sizes = [
            s.map.iter().product::<usize>(),
            s.global_map.iter().product::<usize>(),
            s.frontiers.iter().product::<usize>(),
            s.state,
            INFO_FIELDS.len(),
        ];
        let expect = |name: &str, len: usize, per: usize| {
            if len == n * per {
                Ok(())
            } else {
                Err(CoreError::State(format!(
                    "buffer `{name}` has {len} elements, expected {}",
                    n * per
                )))
            }
        };
        expect("map", out.map.len(), sizes[0])?;
        expect("global_map", out.global_map.len(), sizes[1])?;
        expect("frontiers", out.frontiers.len(), sizes[2])?;
        expect("state", out.state.len(), sizes[3])?;
        expect("info", out.info.len(), sizes[4])?;
        expect("reward", out.reward.len(), 1)?;
        expect("terminated", out.terminated.len(), 1)?;
        expect("truncated", out.truncated.len(), 1)?;

        let rows: Vec<Row<'_>> = self
            .sims
            .iter_mut()
            .zip(self.scratch.iter_mut())
            .zip(commands)
            .zip(out.map.chunks_mut(sizes[0]))
            .zip(out.global_map.chunks_mut(sizes[1]))
            .zip(out.frontiers.chunks_mut(sizes[2]))
            .zip(out.state.chunks_mut(sizes[3]))
            .zip(out.info.chunks_mut(sizes[4]))
            .zip(out.reward.iter_mut())
            .zip(out.terminated.iter_mut())
            .zip(out.truncated.iter_mut())
            .map(
                |(
                    (
                        (
                            (
                                ((((((sim, obs), &command), map), global_map), frontiers), state),
                                info,
                            ),
                            reward,
                        ),
                        terminated,
                    ),
                    truncated,
                )| Row {
                    sim,
                    obs,
                    command,
                    map,
                    global_map,
                    frontiers,
                    state,
                    info,
                    reward,
                    terminated,
                    truncated,
                },
            )
            .collect();
        let threads = self.pool.current_num_threads();
        let results: Vec<Result<()>> = if threads == 1 || n == 1 {
            // On the calling thread: no hand-over, and the worlds stay in this core's caches.
            rows.into_iter().map(Row::run).collect()
        } else {
            // One contiguous chunk of worlds per thread: few, large tasks, little stealing.
            let chunk = n.div_ceil(threads);
            self.pool.install(|| rows.into_par_iter().with_min_len(chunk).map(Row::run).collect())
        };
        results.into_iter().collect()
    }
}
