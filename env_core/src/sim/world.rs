//! The ground truth of an episode: generated at each reset, or a map file (the scenario's, one
//! of its dataset folder's, or one given to the reset), loaded once and kept.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::config::{Config, Spawn, SpawnRegion};
use crate::error::{CoreError, Result};
use crate::geometry::GridSpec;
use crate::world::{pick, split_names, CellSet, GroundTruth, MapCache, WorldSource};

/// The world the robots move in and scan; what they decide on never reads it.
#[derive(Debug)]
pub(crate) struct World {
    /// The occupancy grid of the current episode.
    pub truth: GroundTruth,
    /// Region label per cell (`world::Region`), for generators that make them.
    pub regions: Option<Vec<u8>>,
    /// The map file of the current episode, when it is one.
    pub map_file: Option<PathBuf>,
    /// The maps of a dataset's split (`world.map_dir`), in name order.
    dataset: Vec<PathBuf>,
    /// `world.skip_bad_maps`: a dataset map that does not load is skipped.
    skip_bad_maps: bool,
    /// The dataset maps skipped so far, with why, in the order they were met.
    skipped: Vec<(PathBuf, String)>,
    /// The map files played last.
    cache: MapCache,
    /// The largest region a robot fits in of each map file played, where random spawns are
    /// drawn (see [`World::spawn_region`]).
    spawn_regions: HashMap<PathBuf, Arc<CellSet>>,
}

impl World {
    /// The world of `world.seed` (0 unset) until the first reset: the map file, the dataset's
    /// map of that seed or the generated world.
    pub fn new(config: &Config) -> Result<Self> {
        let (dataset, skip_bad_maps) =
            match (&config.world.source, config.world.map_dir(config.base_dir.as_deref())) {
                (WorldSource::Dataset { split, test_fraction, skip_bad_maps, .. }, Some(dir)) => {
                    let names = split_names(&dir, *split, *test_fraction, *skip_bad_maps)?;
                    (names.into_iter().map(|n| dir.join(n)).collect(), *skip_bad_maps)
                }
                _ => (Vec::new(), false),
            };
        let placeholder = GroundTruth::filled(GridSpec::new(1, 1, 1.0, [0.0, 0.0])?, true);
        let mut world = Self {
            truth: placeholder,
            regions: None,
            map_file: None,
            dataset,
            skip_bad_maps,
            skipped: Vec::new(),
            cache: MapCache::default(),
            spawn_regions: HashMap::new(),
        };
        world.reset(config, config.world.seed.unwrap_or(0), None)?;
        Ok(world)
    }

    /// The world of an episode seeded by `seed` (`world.seed` fixes it when set): `map_file`
    /// when given, else the scenario's map file, the dataset's map of the seed
    /// ([`crate::world::pick`]) or the generated world of the seed. Map files are read once
    /// and kept. With `world.skip_bad_maps`, a dataset map that does not load is recorded in
    /// [`World::skipped`] and the next map of the split (in name order, wrapping) plays; an
    /// error only when none loads.
    pub fn reset(&mut self, config: &Config, seed: u64, map_file: Option<&Path>) -> Result<()> {
        let seed = config.world.seed.unwrap_or(seed);
        if map_file.is_none() && !self.dataset.is_empty() {
            let first = pick(seed, self.dataset.len());
            let mut failure = None;
            for k in 0..self.dataset.len() {
                let path = self.dataset[(first + k) % self.dataset.len()].clone();
                if self.skipped.iter().any(|(p, _)| *p == path) {
                    continue;
                }
                match self.load(config, path.clone()) {
                    Ok(()) => return Ok(()),
                    Err(e) if self.skip_bad_maps => {
                        self.skipped.push((path, e.to_string()));
                        failure.get_or_insert(e);
                    }
                    Err(e) => return Err(e),
                }
            }
            let n = self.dataset.len();
            let first_error = failure.map_or_else(|| self.skipped[0].1.clone(), |e| e.to_string());
            return Err(CoreError::config(
                "world.map_dir",
                format!(
                    "none of the {n} maps of the split loads, so none can be skipped to \
                     (world.skip_bad_maps); the first error: {first_error}"
                ),
            ));
        }
        let path = map_file
            .map(Path::to_path_buf)
            .or_else(|| config.world.map_path(config.base_dir.as_deref()));
        if let Some(path) = path {
            return self.load(config, path);
        }
        (self.truth, self.regions) = config.world.generate(seed)?;
        self.map_file = None;
        Ok(())
    }

    /// The map file at `path` as the current world (read once, then kept while it is among
    /// the maps played last and its file is unchanged: [`MapCache`]).
    fn load(&mut self, config: &Config, path: PathBuf) -> Result<()> {
        let w = &config.world;
        let (map, loaded) = self.cache.get(&path, w.resolution, w.image_resolution())?;
        if loaded {
            // A new or changed file: its spawn region is the new map's to compute.
            self.spawn_regions.remove(&path);
            let cache = &self.cache;
            self.spawn_regions.retain(|p, _| cache.holds(p));
        }
        if loaded || self.map_file.as_deref() != Some(path.as_path()) {
            self.truth = GroundTruth::clone(&map);
            self.regions = None;
            self.map_file = Some(path);
        }
        Ok(())
    }

    /// The dataset maps skipped so far (`world.skip_bad_maps`), each with the error it gave,
    /// in the order they were met.
    pub fn skipped(&self) -> &[(PathBuf, String)] {
        &self.skipped
    }

    /// Where the random spawns of the current world are drawn: on a map file, with
    /// `robot.spawn_region = "largest"` and some `"random"` spawn, the largest region a robot
    /// of `robot.radius` can move in ([`GroundTruth::largest_clear_region`], `O(cells)`),
    /// computed at the first reset on the map and kept for later ones (a simulator's radius
    /// and cells never change); `None` (anywhere free) otherwise, and for generated worlds.
    pub fn spawn_region(&mut self, config: &Config) -> Option<Arc<CellSet>> {
        let r = &config.robot;
        let random = r.spawn.iter().any(|s| matches!(s, Spawn::Keyword(_)));
        let path = self.map_file.as_ref()?;
        if !random || r.spawn_region != SpawnRegion::Largest {
            return None;
        }
        let region = self
            .spawn_regions
            .entry(path.clone())
            .or_insert_with(|| Arc::new(self.truth.largest_clear_region(r.radius)));
        Some(Arc::clone(region))
    }
}
