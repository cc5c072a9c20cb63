//! Many simulators stepped in parallel, each writing its slice of flat, preallocated buffers.
//!
//! Every simulator owns its state and its random streams, so a batch gives the same results
//! bit for bit whatever the number of threads: threads only decide who computes which slice.

use crate::config::Config;
use crate::error::{CoreError, Result};
use crate::sim::{
    Action, Dtype, InfoField, InfoRow, Navigator, ObservationMut, ObservationShape, Sim,
    StepReport, INFO,
};

/// The output buffers of a batch step, `n` rows each, row-major: the observation parts of
/// [`ObservationShape`], and one buffer per info field of [`INFO`] (`n × width`).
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
    /// The `float64` info fields of [`INFO`], in order, `n × width` each.
    pub info_floats: Vec<&'a mut [f64]>,
    /// The `int64` info fields of [`INFO`], in order, `n` each.
    pub info_ints: Vec<&'a mut [i64]>,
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
    command: Command,
    obs: ObservationMut<'a>,
    info: InfoRow<'a>,
    reward: &'a mut f64,
    terminated: &'a mut bool,
    truncated: &'a mut bool,
}

impl Row<'_> {
    fn run(mut self) -> Result<()> {
        let result = match self.command {
            Command::Skip => return Ok(()),
            Command::Reset(seed) => {
                self.sim.reset(seed)?;
                *self.reward = 0.0;
                *self.terminated = false;
                *self.truncated = false;
                None
            }
            Command::Step(a) => {
                let r = self.sim.step(&[a])?;
                *self.reward = r.reward;
                *self.terminated = r.terminated;
                *self.truncated = r.truncated;
                Some(r)
            }
        };
        self.sim.observe_into(0, &mut self.obs)?;
        let report = match &result {
            Some(r) => StepReport { info: &r.info, robot_rewards: Some(&r.robot_rewards) },
            None => StepReport { info: self.sim.info(), robot_rewards: None },
        };
        self.info.write(&report);
        Ok(())
    }
}

/// Steps `rows`, writing each result into the slot of the same position in `out`.
fn run_rows(rows: Vec<Row<'_>>, out: &mut [Option<Result<()>>]) {
    for (row, slot) in rows.into_iter().zip(out) {
        *slot = Some(row.run());
    }
}

/// A batch of single-robot simulators sharing one shape.
#[derive(Debug)]
pub struct SimBatch {
    sims: Vec<Sim>,
    /// Threads a step runs on: the caller's and `threads - 1` of the pool's.
    threads: usize,
    pool: rayon::ThreadPool,
    shape: ObservationShape,
}

/// Split `buf` into `n` rows of `width` elements (its length is checked by the caller).
fn rows<T>(buf: &mut [T], width: usize) -> impl Iterator<Item = &mut [T]> {
    // `max(1)`: `chunks_mut` rejects 0, and a 0-wide buffer has no elements to hand out.
    buf.chunks_mut(width.max(1))
}

fn expect_len(name: &str, len: usize, expected: usize) -> Result<()> {
    if len == expected {
        Ok(())
    } else {
        Err(CoreError::State(format!("buffer `{name}` has {len} elements, expected {expected}")))
    }
}

/// Most worker threads a batch accepts: more than any machine's cores, few enough that a typo
/// does not spawn thousands of OS threads.
pub const MAX_THREADS: usize = 256;

impl SimBatch {
    /// `n` simulators of `config`, stepped on `threads` threads (0: one per core; at most
    /// [`MAX_THREADS`]).
    pub fn new(config: &Config, n: usize, threads: usize) -> Result<Self> {
        if n == 0 {
            return Err(CoreError::config("num_envs", "must be at least 1"));
        }
        if threads > MAX_THREADS {
            return Err(CoreError::config(
                "threads",
                format!("must be in [0, {MAX_THREADS}] (0: one per core), got {threads}"),
            ));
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
        let threads = if threads == 0 {
            std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
        } else {
            threads
        };
        // The calling thread steps worlds too: the pool has one thread fewer (and is not used
        // with one thread; rayon reads 0 as "one per core", so it keeps a thread then).
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads((threads - 1).max(1))
            .build()
            .map_err(|e| CoreError::config("threads", e.to_string()))?;
        let sims = (0..n).map(|_| Sim::new(config.clone())).collect::<Result<Vec<_>>>()?;
        let shape = sims[0].observation_shape();
        Ok(Self { sims, threads, pool, shape })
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
        self.threads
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
        ];
        expect_len("map", out.map.len(), n * sizes[0])?;
        expect_len("global_map", out.global_map.len(), n * sizes[1])?;
        expect_len("frontiers", out.frontiers.len(), n * sizes[2])?;
        expect_len("state", out.state.len(), n * sizes[3])?;
        expect_len("reward", out.reward.len(), n)?;
        expect_len("terminated", out.terminated.len(), n)?;
        expect_len("truncated", out.truncated.len(), n)?;
        // Info fields: float64 ones are one value or one per robot (one robot per world).
        let robots = self.sims[0].config().robot.count;
        let (floats, ints): (Vec<&InfoField>, Vec<&InfoField>) =
            INFO.iter().partition(|f| f.dtype != Dtype::I64);
        if out.info_floats.len() != floats.len() || out.info_ints.len() != ints.len() {
            return Err(CoreError::State(format!(
                "expected {} float64 and {} int64 info buffers, got {} and {}",
                floats.len(),
                ints.len(),
                out.info_floats.len(),
                out.info_ints.len()
            )));
        }
        let float_widths: Vec<usize> =
            floats.iter().map(|f| if f.per_robot { robots } else { 1 }).collect();
        for ((f, buf), &w) in floats.iter().zip(&out.info_floats).zip(&float_widths) {
            expect_len(f.name, buf.len(), n * w)?;
        }
        for (f, buf) in ints.iter().zip(&out.info_ints) {
            expect_len(f.name, buf.len(), n)?;
        }

        // One row per world, each taking the next chunk of every buffer.
        let mut map = rows(out.map, sizes[0]);
        let mut global_map = rows(out.global_map, sizes[1]);
        let mut frontiers = rows(out.frontiers, sizes[2]);
        let mut state = rows(out.state, sizes[3]);
        let mut float_rows: Vec<_> =
            out.info_floats.iter_mut().zip(&float_widths).map(|(b, &w)| rows(b, w)).collect();
        let mut int_rows: Vec<_> = out.info_ints.iter_mut().map(|b| rows(b, 1)).collect();
        let mut flags =
            out.reward.iter_mut().zip(out.terminated.iter_mut()).zip(out.truncated.iter_mut());
        let mut next = || -> Option<_> {
            let ((reward, terminated), truncated) = flags.next()?;
            let obs = ObservationMut {
                map: map.next()?,
                global_map: global_map.next()?,
                frontiers: frontiers.next()?,
                state: state.next()?,
            };
            let info = InfoRow {
                floats: float_rows.iter_mut().map(Iterator::next).collect::<Option<_>>()?,
                ints: int_rows.iter_mut().map(Iterator::next).collect::<Option<_>>()?,
            };
            Some((obs, info, reward, terminated, truncated))
        };
        let mut work = Vec::with_capacity(n);
        for (sim, &command) in self.sims.iter_mut().zip(commands) {
            let (obs, info, reward, terminated, truncated) =
                next().ok_or_else(|| CoreError::State("batch buffers ran out of rows".into()))?;
            work.push(Row { sim, command, obs, info, reward, terminated, truncated });
        }
        let threads = self.threads.min(n);
        // Every world steps, whatever another's result; then the first error, if any.
        let mut results: Vec<Option<Result<()>>> = (0..n).map(|_| None).collect();
        if threads <= 1 {
            // On the calling thread: no hand-over, and the worlds stay in this core's caches.
            run_rows(work, &mut results);
        } else {
            // One contiguous chunk of worlds per thread, the first on the calling thread (which
            // would otherwise wait idle while the pool works): `threads` busy threads during
            // the step, not one more, and one fewer idling afterwards beside the caller's next
            // work (a learner's forward pass, say).
            let mut rows = work.into_iter();
            let mut slots = results.chunks_mut(n.div_ceil(threads));
            self.pool.in_place_scope(|scope| {
                let own = slots.next().map(|out| (rows.by_ref().take(out.len()).collect(), out));
                for out in slots {
                    let chunk: Vec<Row<'_>> = rows.by_ref().take(out.len()).collect();
                    scope.spawn(move |_| run_rows(chunk, out));
                }
                if let Some((chunk, out)) = own {
                    run_rows(chunk, out);
                }
            });
        }
        results.into_iter().flatten().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{Observation, StepResult};

    /// Owned buffers of a batch of `n` worlds, in the layout the bindings allocate.
    struct Owned {
        map: Vec<u8>,
        global_map: Vec<u8>,
        frontiers: Vec<f32>,
        state: Vec<f32>,
        reward: Vec<f64>,
        terminated: Vec<bool>,
        truncated: Vec<bool>,
        floats: Vec<Vec<f64>>,
        ints: Vec<Vec<i64>>,
    }

    impl Owned {
        fn new(batch: &SimBatch) -> Self {
            let (n, s) = (batch.len(), batch.shape());
            let layout = batch.sims()[0].layout();
            let width = |f: &crate::sim::FieldSpec| n * f.shape.iter().product::<usize>();
            Self {
                map: vec![0; n * s.map.iter().product::<usize>()],
                global_map: vec![0; n * s.global_map.iter().product::<usize>()],
                frontiers: vec![0.0; n * s.frontiers.iter().product::<usize>()],
                state: vec![0.0; n * s.state],
                reward: vec![0.0; n],
                terminated: vec![false; n],
                truncated: vec![false; n],
                floats: layout
                    .info
                    .iter()
                    .filter(|f| f.dtype != Dtype::I64)
                    .map(|f| vec![f64::NAN; width(f)])
                    .collect(),
                ints: layout
                    .info
                    .iter()
                    .filter(|f| f.dtype == Dtype::I64)
                    .map(|f| vec![-1; width(f)])
                    .collect(),
            }
        }

        fn buffers(&mut self) -> BatchBuffers<'_> {
            BatchBuffers {
                map: &mut self.map,
                global_map: &mut self.global_map,
                frontiers: &mut self.frontiers,
                state: &mut self.state,
                reward: &mut self.reward,
                terminated: &mut self.terminated,
                truncated: &mut self.truncated,
                info_floats: self.floats.iter_mut().map(Vec::as_mut_slice).collect(),
                info_ints: self.ints.iter_mut().map(Vec::as_mut_slice).collect(),
            }
        }
    }

    fn small() -> Config {
        let table = toml::from_str("[world]\nwidth = 8.0\nheight = 8.0").unwrap();
        Config::load("office", Some(table)).unwrap()
    }

    #[test]
    fn rows_equal_single_simulators_and_skipped_rows_stay() {
        let config = small();
        let mut batch = SimBatch::new(&config, 3, 2).unwrap();
        let mut out = Owned::new(&batch);
        let resets: Vec<_> = (0..3).map(|i| Command::Reset(10 + i)).collect();
        batch.step(&resets, &mut out.buffers()).unwrap();
        let a = Action::Velocity([0.8, 0.3]);
        let commands = [Command::Step(a), Command::Skip, Command::Step(a)];
        let before = out.map.clone();
        batch.step(&commands, &mut out.buffers()).unwrap();

        let s = batch.shape();
        let per = s.map.iter().product::<usize>();
        for (i, command) in commands.iter().enumerate() {
            let mut sim = Sim::new(config.clone()).unwrap();
            sim.reset(10 + i as u64).unwrap();
            let r: Option<StepResult> =
                matches!(command, Command::Step(_)).then(|| sim.step(&[a]).unwrap());
            let mut obs = Observation::default();
            sim.observe(0, &mut obs).unwrap();
            assert_eq!(&out.map[i * per..(i + 1) * per], obs.map.as_slice(), "map of world {i}");
            assert_eq!(&out.state[i * s.state..(i + 1) * s.state], obs.state.as_slice());
            let k = s.frontiers.iter().product::<usize>();
            assert_eq!(&out.frontiers[i * k..(i + 1) * k], obs.frontiers.as_slice());
            match r {
                Some(r) => {
                    assert_eq!(out.reward[i].to_bits(), r.reward.to_bits());
                    let step = INFO
                        .iter()
                        .filter(|f| f.dtype == Dtype::I64)
                        .position(|f| f.name == "step");
                    assert_eq!(out.ints[step.unwrap()][i], 1);
                }
                None => {
                    assert_eq!(&out.map[i * per..(i + 1) * per], &before[i * per..(i + 1) * per]);
                }
            }
        }
        assert!(out.floats.iter().flatten().all(|v| v.is_finite()), "every info row written");
    }

    #[test]
    fn uneven_chunks_on_more_threads_give_the_serial_batch_bit_for_bit() {
        // 5 worlds on 3 threads: chunks of 2, 2 and 1, the first on the calling thread; and 8
        // threads for 5 worlds (one world per thread).
        let config = small();
        let run = |threads: usize| {
            let mut batch = SimBatch::new(&config, 5, threads).unwrap();
            let mut out = Owned::new(&batch);
            let resets: Vec<_> = (0..5).map(|i| Command::Reset(20 + i)).collect();
            batch.step(&resets, &mut out.buffers()).unwrap();
            let mut trace = Vec::new();
            for t in 0..15 {
                let w = if t % 2 == 0 { 0.5 } else { -0.4 };
                let commands: Vec<_> = (0..5)
                    .map(|i| Command::Step(Action::Velocity([0.9, w * f64::from(i)])))
                    .collect();
                batch.step(&commands, &mut out.buffers()).unwrap();
                trace.push((
                    out.map.clone(),
                    out.reward.iter().map(|r| r.to_bits()).collect::<Vec<_>>(),
                ));
            }
            trace
        };
        let serial = run(1);
        for threads in [3, 8] {
            for (t, (a, b)) in serial.iter().zip(&run(threads)).enumerate() {
                assert!(a == b, "{threads} threads: step {t} differs from the serial batch");
            }
        }
    }

    #[test]
    fn zero_threads_means_one_per_core() {
        let batch = SimBatch::new(&small(), 2, 0).unwrap();
        let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
        assert_eq!(batch.threads(), cores);
        assert_eq!(SimBatch::new(&small(), 2, 3).unwrap().threads(), 3);
    }

    #[test]
    fn bad_buffers_and_actions_fail_before_any_world_moves() {
        let mut batch = SimBatch::new(&small(), 2, 1).unwrap();
        let mut out = Owned::new(&batch);
        batch.step(&[Command::Reset(1), Command::Reset(2)], &mut out.buffers()).unwrap();
        let bad = [Command::Step(Action::Velocity([0.0, 0.0])), Command::Step(Action::Discrete(0))];
        let e = batch.step(&bad, &mut out.buffers()).unwrap_err().to_string();
        assert!(e.contains("environment 1"), "{e}");
        out.ints.pop();
        let ok = [Command::Step(Action::Velocity([0.0, 0.0])); 2];
        let e = batch.step(&ok, &mut out.buffers()).unwrap_err().to_string();
        assert!(e.contains("info buffers"), "{e}");
        assert!(batch.sims().iter().all(|s| s.info().step == 0));
    }
}
