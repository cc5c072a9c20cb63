//! The ground truth of an episode: loaded once from a map file, or generated at each reset.

use crate::config::Config;
use crate::error::Result;
use crate::world::GroundTruth;

/// The world the robots move in and scan; what they decide on never reads it.
#[derive(Debug)]
pub(crate) struct World {
    /// The occupancy grid of the current episode.
    pub truth: GroundTruth,
    /// Region label per cell (`world::Region`), for generators that make them.
    pub regions: Option<Vec<u8>>,
    /// Whether each episode makes its own world (a generator); a map file is loaded once.
    generated: bool,
}

impl World {
    /// The map file, or the world of `world.seed` (0 unset) until the first reset.
    pub fn new(config: &Config) -> Result<Self> {
        if let Some(truth) = config.world.load_map(config.base_dir.as_deref())? {
            return Ok(Self { truth, regions: None, generated: false });
        }
        let (truth, regions) = config.world.generate(config.world.seed.unwrap_or(0))?;
        Ok(Self { truth, regions, generated: true })
    }

    /// The world of an episode seeded by `seed` (unless `world.seed` fixes it); a loaded map
    /// stays as it is.
    pub fn reset(&mut self, config: &Config, seed: u64) -> Result<()> {
        if self.generated {
            (self.truth, self.regions) =
                config.world.generate(config.world.seed.unwrap_or(seed))?;
        }
        Ok(())
    }
}
