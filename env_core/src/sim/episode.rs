//! Episodes: a simulator built from its configuration, reset from a seed (and a map file),
//! and an episode rebuilt from its log.

use rand::SeedableRng;
use rand_pcg::Pcg64;

use crate::config::Config;
use crate::error::{CoreError, Result};
use crate::sensor::{Lidar, PoseNoise, Scan};

use super::coverage::Coverage;
use super::fleet::Fleet;
use super::maps::{check_memory, MapSet};
use super::spawn::spawn_poses;
use super::state::{EpisodeLog, Phase, Sim, StepInfo};
use super::timing::StageTimes;
use super::world::World;

/// Source of [`StepId::episode`]: one number per reset in this process.
static EPISODES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

impl Sim {
    /// A simulator for a validated configuration; call [`Sim::reset`] before stepping.
    pub fn new(config: Config) -> Result<Self> {
        config.validate()?;
        crate::map::SensorModel::check_reachable(&config.map)?;
        if !config.world.source.is_map_file() {
            check_memory(&config, &config.world.grid_spec()?)?;
        }
        let world = World::new(&config)?;
        check_memory(&config, &world.truth.spec())?;
        let truth = &world.truth;
        Ok(Self {
            fleet: Fleet::new(truth, config.episode.dt),
            lidar: Lidar::new(&config.lidar),
            maps: MapSet::new(&config, truth),
            coverage: Coverage::default(),
            scans: Vec::new(),
            rng: Pcg64::seed_from_u64(0),
            pose_noise: PoseNoise::new(&config.pose_noise),
            phase: Phase::NeedsReset,
            steps: 0,
            episode_serial: 0,
            entropy_at_reset: 0,
            info: StepInfo::default(),
            navigator: None,
            log: None,
            goals: Vec::new(),
            world,
            config,
        })
    }

    /// Start an episode: world (for generators), spawn, an initial scan, frontiers.
    ///
    /// Same seed, same episode: the world (unless `world.seed` fixes it), the spawn and the
    /// sensor noise all come from streams seeded by `seed`.
    pub fn reset(&mut self, seed: u64) -> Result<()> {
        self.reset_on_map(seed, None)
    }

    /// [`Sim::reset`], on the map file `map_file` when given (whatever the scenario's world
    /// source; a relative path is taken as it is, from the working folder), resampled to
    /// `world.resolution` and kept for later resets. Without it, the scenario's world.
    pub fn reset_on_map(&mut self, seed: u64, map_file: Option<&std::path::Path>) -> Result<()> {
        self.phase = Phase::NeedsReset;
        self.log = None;
        self.world.reset(&self.config, seed, map_file)?;
        if self.world.truth.spec() != *self.maps.maps[0].belief.spec() {
            check_memory(&self.config, &self.world.truth.spec())?;
            self.maps = MapSet::new(&self.config, &self.world.truth);
        }
        self.rng = Pcg64::seed_from_u64(seed);
        let region = self.world.spawn_region(&self.config);
        let poses =
            spawn_poses(&self.world.truth, &self.config.robot, region.as_deref(), &mut self.rng)?;
        let n = poses.len();
        self.coverage.reset(
            &self.world.truth,
            &poses,
            self.maps.is_team(),
            self.config.robot.radius,
            self.config.lidar.max_range,
        );
        let (dt, radius) = (self.config.episode.dt, self.config.robot.radius);
        self.pose_noise.reset(seed, &poses);
        self.fleet.reset(&self.world.truth, dt, radius, poses);
        self.steps = 0;
        self.goals = vec![None; n];
        self.episode_serial = EPISODES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.maps.reset(self.world.truth.spec().len(), n, self.config.observation.global_size);
        self.scans = vec![Scan::default(); n];
        let mut times = StageTimes::default();
        self.sense_and_detect(&mut times);
        self.entropy_at_reset = self.maps.entropy_fixed();
        self.info = self.make_info(0.0, 0, times);
        self.phase = Phase::Running;
        self.log = Some(EpisodeLog {
            seed,
            map_file: map_file.map(std::path::Path::to_path_buf),
            actions: Vec::new(),
        });
        Ok(())
    }

    /// The reset and the actions of the current episode; None before the first reset or
    /// after a failed one.
    pub fn episode_log(&self) -> Option<&EpisodeLog> {
        self.log.as_ref()
    }

    /// Rebuild the episode of `log`: reset as it did, then step its actions. On a simulator
    /// of the same configuration (and navigator) the result is the logged episode exactly.
    pub fn replay(&mut self, log: &EpisodeLog) -> Result<()> {
        self.reset_on_map(log.seed, log.map_file.as_deref())?;
        let robots = self.fleet.poses.len();
        if log.actions.len() % robots != 0 {
            return Err(CoreError::State(format!(
                "an episode log of {} actions does not hold whole steps of {robots} robot(s)",
                log.actions.len()
            )));
        }
        for actions in log.actions.chunks(robots) {
            self.step(actions)?;
        }
        Ok(())
    }
}
