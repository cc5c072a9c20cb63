//! Map datasets (`world.generator = "dataset"`): a folder of map files, a reproducible
//! train/test split by file name, the map of an episode seed, and loaded maps shared between
//! the simulators of a process.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock, Weak};

use super::mapfile::{resolves_outside, ros_image_path};
use super::{load_map_file, GroundTruth};
use crate::error::{CoreError, Result};
use crate::schema::{closed, config_enum, in_range, Interval};

config_enum! {
    /// `world.split`: which maps of the folder a dataset world draws from.
    pub enum MapSplit in "world.split" {
        /// Every map of the folder.
        All = "all",
        /// The maps not in the test split.
        Train = "train",
        /// The maps whose name hashes below `world.test_fraction` (see [`split_of`]).
        Test = "test",
    }
}

/// The range of `world.test_fraction`: `[0, 1]`.
pub(crate) fn test_fraction_range() -> Interval<f64> {
    closed(0.0, 1.0)
}

/// 64-bit FNV-1a of `bytes`: a fixed hash, the same on every platform and run.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes
        .iter()
        .fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

/// The split of the map file `name` (its file name, e.g. `house_007.yaml`): test when the
/// FNV-1a hash of the name, as a fraction of 2⁶⁴, is below `test_fraction`, else train. A
/// file's split depends on its name alone, so adding or removing other files never moves it.
pub fn split_of(name: &str, test_fraction: f64) -> MapSplit {
    #[allow(clippy::cast_precision_loss)] // a fraction; rounding at 2⁻⁵³ is irrelevant
    let u = fnv1a(name.as_bytes()) as f64 / 18_446_744_073_709_551_616.0;
    if u < test_fraction {
        MapSplit::Test
    } else {
        MapSplit::Train
    }
}

/// The file extensions a map in a dataset folder may have (`json`: `HouseExpo` floor plans;
/// [`MANIFEST`] is not one).
pub const MAP_EXTENSIONS: &[&str] = &["yaml", "yml", "pgm", "png", "json"];

/// The file `frontier-gym maps` writes beside the maps it generates (their styles and split):
/// never a map itself, though it ends in `.json`.
pub const MANIFEST: &str = "manifest.json";

fn extension(name: &str) -> Option<String> {
    Path::new(name).extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase)
}

fn dir_err(dir: &Path, source: std::io::Error) -> CoreError {
    if source.kind() == std::io::ErrorKind::NotFound {
        CoreError::NotFound { what: format!("map folder {}", dir.display()) }
    } else {
        CoreError::Io { path: dir.to_path_buf(), source }
    }
}

/// The maps in `dir`, file names sorted: every `*.yaml` / `*.yml` (a ROS `map_server` map),
/// every `*.json` but [`MANIFEST`] (a `HouseExpo` floor plan), and every `*.pgm` / `*.png` that
/// no YAML of the folder names as its `image` (extensions in any case). Sub-folders and hidden
/// files (`.…`) are not read. A YAML whose image cannot be read from it is an error naming it,
/// unless `lenient` (`world.skip_bad_maps`): it is then listed, and skipped when played.
///
/// A map folder is data someone else may have written, so its maps must lie in it, as a ROS
/// YAML's image must lie in the YAML's folder: an entry that is a symbolic link to a file
/// outside the folder (`x.pgm -> /etc/passwd`) is a [`CoreError::MapFile`] naming the entry,
/// and so is a YAML whose image links out. The whole listing is refused rather than the entry
/// skipped, so that a folder never plays fewer maps than it seems to hold without saying so.
/// Links between files of the folder are followed as usual.
pub fn map_names(dir: &Path, lenient: bool) -> Result<Vec<String>> {
    let meta = std::fs::metadata(dir).map_err(|e| dir_err(dir, e))?;
    if !meta.is_dir() {
        return Err(CoreError::config(
            "world.map_dir",
            format!("{} is not a folder: give a folder of map files", dir.display()),
        ));
    }
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| dir_err(dir, e))? {
        let entry = entry.map_err(|e| dir_err(dir, e))?;
        let Some(name) = entry.file_name().to_str().map(str::to_owned) else { continue };
        let is_file =
            entry.file_type().map_err(|e| dir_err(dir, e))?.is_file() || entry.path().is_file();
        let is_map = extension(&name).is_some_and(|e| MAP_EXTENSIONS.contains(&e.as_str()));
        let manifest = name.eq_ignore_ascii_case(MANIFEST);
        if is_file && is_map && !manifest && !name.starts_with('.') {
            if resolves_outside(dir, &entry.path()) {
                return Err(CoreError::MapFile {
                    path: entry.path(),
                    message: format!(
                        "is a link to a file outside the map folder {}; a dataset's maps must \
                         be in its folder (copy the file in)",
                        dir.display()
                    ),
                });
            }
            names.push(name);
        }
    }
    let canonical = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let mut images = Vec::new();
    // With `lenient`, the stems of YAMLs whose image could not be read: an image of the same
    // stem is most likely theirs, and is not a bare map of its own.
    let mut unread = Vec::new();
    let stem = |name: &str| Path::new(name).file_stem().map(std::ffi::OsStr::to_os_string);
    for name in &names {
        if matches!(extension(name).as_deref(), Some("yaml" | "yml")) {
            match ros_image_path(&dir.join(name)) {
                Ok(image) => images.push(canonical(&image)),
                Err(_) if lenient => unread.push(stem(name)),
                Err(e) => return Err(e),
            }
        }
    }
    names.retain(|name| match extension(name).as_deref() {
        Some("yaml" | "yml" | "json") => true,
        _ => !images.contains(&canonical(&dir.join(name))) && !unread.contains(&stem(name)),
    });
    names.sort();
    Ok(names)
}

/// The maps of `split` in `dir` (see [`map_names`], `lenient` as there, [`split_of`]), sorted;
/// an error naming the folder when there are none, or `world.test_fraction` outside [0, 1].
pub fn split_names(
    dir: &Path,
    split: MapSplit,
    test_fraction: f64,
    lenient: bool,
) -> Result<Vec<String>> {
    in_range("world.test_fraction", test_fraction, test_fraction_range(), "")?;
    let all = map_names(dir, lenient)?;
    let total = all.len();
    let names: Vec<String> = all
        .into_iter()
        .filter(|n| split == MapSplit::All || split_of(n, test_fraction) == split)
        .collect();
    if names.is_empty() {
        let exts = MAP_EXTENSIONS.iter().map(|e| format!("*.{e}")).collect::<Vec<_>>().join(", ");
        let message = if total == 0 {
            format!(
                "{} holds no map file: a dataset folder holds ROS map_server maps (YAML + \
                 image) or bare images ({exts})",
                dir.display()
            )
        } else {
            format!(
                "none of the {total} maps in {} is in the {split} split (world.test_fraction \
                 = {test_fraction}): use split = \"all\", another split or another test_fraction",
                dir.display()
            )
        };
        return Err(CoreError::config("world.map_dir", message));
    }
    Ok(names)
}

/// Which of `n` maps the episode seed `seed` plays on: a fixed mix of the seed (the
/// `SplitMix64` finalizer) scaled to `0..n`.
pub fn pick(seed: u64, n: usize) -> usize {
    let mut z = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    let n = u128::try_from(n).unwrap_or(u128::MAX);
    usize::try_from((u128::from(z) * n) >> 64).unwrap_or(0)
}

/// What identifies a loaded map: the file, its size and modification time, and the cell sizes.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
struct MapKey {
    path: PathBuf,
    len: u64,
    modified: Option<std::time::SystemTime>,
    resolution: u64,
    image_resolution: u64,
}

type Shared = Mutex<HashMap<MapKey, Weak<GroundTruth>>>;

fn shared() -> &'static Shared {
    static SHARED: OnceLock<Shared> = OnceLock::new();
    SHARED.get_or_init(|| Mutex::new(HashMap::new()))
}

/// The map file at `path` resampled to cells of `resolution` metres
/// ([`GroundTruth::resample`]); bare images have `image_resolution` metres per pixel. A map
/// another simulator of the process holds (same file, size, modification time and cell sizes)
/// is shared, not read again.
pub fn load_resampled(
    path: &Path,
    resolution: f64,
    image_resolution: f64,
) -> Result<Arc<GroundTruth>> {
    let meta = std::fs::metadata(path).ok();
    let key = MapKey {
        path: std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()),
        len: meta.as_ref().map_or(0, std::fs::Metadata::len),
        modified: meta.and_then(|m| m.modified().ok()),
        resolution: resolution.to_bits(),
        image_resolution: image_resolution.to_bits(),
    };
    let lock = |m: &'static Shared| m.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(map) = lock(shared()).get(&key).and_then(Weak::upgrade) {
        return Ok(map);
    }
    let map = Arc::new(load_map_file(path, image_resolution)?.resample(resolution)?);
    let mut table = lock(shared());
    table.retain(|_, w| w.strong_count() > 0);
    table.insert(key, Arc::downgrade(&map));
    Ok(map)
}

/// How many maps a simulator keeps loaded ([`MapCache`]): the most recently played ones.
pub const MAP_CACHE_MAPS: usize = 16;

/// A loaded map as a simulator keeps it: the map, the file's size and modification time when it
/// was read, and when it was last played.
#[derive(Debug)]
struct Cached {
    map: Arc<GroundTruth>,
    stamp: (u64, Option<std::time::SystemTime>),
    used: u64,
}

/// The size and modification time of `path` (zeros when it cannot be read: the load then
/// fails with the reason).
fn stamp_of(path: &Path) -> (u64, Option<std::time::SystemTime>) {
    let meta = std::fs::metadata(path).ok();
    (meta.as_ref().map_or(0, std::fs::Metadata::len), meta.and_then(|m| m.modified().ok()))
}

/// A simulator's own maps: the [`MAP_CACHE_MAPS`] it played most recently, by path (what makes
/// a repeated map cost no more than a generated world), on top of the process-wide sharing of
/// [`load_resampled`]. A map whose file changed on disk (size or modification time) since it was
/// read is read again; the least recently played map makes room for a new one, so a dataset of
/// thousands of maps keeps a bounded few in memory.
#[derive(Debug, Default)]
pub struct MapCache {
    maps: HashMap<PathBuf, Cached>,
    clock: u64,
}

impl MapCache {
    /// The map at `path` (see [`load_resampled`]), loaded on first use or when its file
    /// changed; the flag says whether it was loaded now (not held, or changed).
    pub fn get(
        &mut self,
        path: &Path,
        resolution: f64,
        image_resolution: f64,
    ) -> Result<(Arc<GroundTruth>, bool)> {
        self.clock += 1;
        let stamp = stamp_of(path);
        if let Some(c) = self.maps.get_mut(path) {
            if c.stamp == stamp {
                c.used = self.clock;
                return Ok((Arc::clone(&c.map), false));
            }
        }
        let map = load_resampled(path, resolution, image_resolution)?;
        if !self.maps.contains_key(path) && self.maps.len() >= MAP_CACHE_MAPS {
            if let Some(oldest) =
                self.maps.iter().min_by_key(|(_, c)| c.used).map(|(p, _)| p.clone())
            {
                self.maps.remove(&oldest);
            }
        }
        let cached = Cached { map: Arc::clone(&map), stamp, used: self.clock };
        self.maps.insert(path.to_path_buf(), cached);
        Ok((map, true))
    }

    /// Whether the map at `path` is held.
    pub fn holds(&self, path: &Path) -> bool {
        self.maps.contains_key(path)
    }

    /// Number of maps held.
    pub fn len(&self) -> usize {
        self.maps.len()
    }

    /// Whether no map is held.
    pub fn is_empty(&self) -> bool {
        self.maps.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::GridSpec;
    use crate::world::save_ros_map;

    fn tmp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir()
            .join(format!("frontier_gym_dataset_{}_{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn small_map(seed: usize) -> GroundTruth {
        let spec = GridSpec::new(9 + seed % 5, 7 + seed % 3, 0.1, [0.0, 0.0]).unwrap();
        let mut gt = GroundTruth::filled(spec, false);
        gt.set_occupied(seed % 7, 0, true);
        gt
    }

    #[test]
    fn fnv1a_is_the_published_hash() {
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn splits_are_disjoint_and_stable_when_files_are_added() {
        let names: Vec<String> = (0..400).map(|i| format!("map_{i:03}.yaml")).collect();
        let test: Vec<&String> =
            names.iter().filter(|n| split_of(n, 0.2) == MapSplit::Test).collect();
        assert!((50..110).contains(&test.len()), "about a fifth: {}", test.len());
        for n in &names {
            assert_ne!(split_of(n, 0.2), MapSplit::All);
            assert_eq!(split_of(n, 0.0), MapSplit::Train);
            assert_eq!(split_of(n, 1.0), MapSplit::Test);
        }
        // Folder listings: adding files never moves a file between splits.
        let dir = tmp("split");
        for i in 0..20 {
            save_ros_map(&small_map(i), &dir.join(format!("m{i:02}.yaml"))).unwrap();
        }
        let before_test = split_names(&dir, MapSplit::Test, 0.3, false).unwrap();
        let before_train = split_names(&dir, MapSplit::Train, 0.3, false).unwrap();
        assert_eq!(before_test.len() + before_train.len(), 20);
        assert!(before_test.iter().all(|n| !before_train.contains(n)), "disjoint");
        for i in 20..40 {
            save_ros_map(&small_map(i), &dir.join(format!("m{i:02}.yaml"))).unwrap();
        }
        let after_test = split_names(&dir, MapSplit::Test, 0.3, false).unwrap();
        let after_train = split_names(&dir, MapSplit::Train, 0.3, false).unwrap();
        assert!(before_test.iter().all(|n| after_test.contains(n)));
        assert!(before_train.iter().all(|n| after_train.contains(n)));
        assert_eq!(after_test.len() + after_train.len(), 40);
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn listing_counts_each_ros_map_once_and_bare_images() {
        let dir = tmp("list");
        save_ros_map(&small_map(1), &dir.join("a.yaml")).unwrap(); // writes a.pgm, its image
        crate::world::save_pgm(&small_map(2), &dir.join("b.PGM")).unwrap();
        std::fs::write(dir.join("notes.txt"), "not a map").unwrap();
        std::fs::write(dir.join(".hidden.pgm"), "skipped").unwrap();
        std::fs::create_dir(dir.join("sub.yaml")).unwrap();
        assert_eq!(map_names(&dir, false).unwrap(), ["a.yaml", "b.PGM"]);
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn empty_folders_and_splits_are_errors_naming_the_folder() {
        let dir = tmp("empty");
        let e = split_names(&dir, MapSplit::All, 0.2, false).unwrap_err().to_string();
        assert!(e.contains("world.map_dir") && e.contains(&dir.display().to_string()), "{e}");
        assert!(
            e.contains("holds no map file") && e.contains("*.yaml, *.yml, *.pgm, *.png"),
            "{e}"
        );
        save_ros_map(&small_map(1), &dir.join("a.yaml")).unwrap();
        let e = split_names(&dir, MapSplit::Test, 0.0, false).unwrap_err().to_string();
        assert!(e.contains("none of the 1 maps") && e.contains("test split"), "{e}");
        assert!(matches!(
            split_names(&dir.join("absent"), MapSplit::All, 0.2, false),
            Err(CoreError::NotFound { .. })
        ));
        let e = map_names(&dir.join("a.yaml"), false).unwrap_err().to_string();
        assert!(e.contains("is not a folder"), "{e}");
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn pick_is_a_fixed_function_of_the_seed() {
        assert_eq!(pick(7, 50), pick(7, 50));
        let mut seen = [0u32; 10];
        for s in 0..10_000u64 {
            seen[pick(s, 10)] += 1;
        }
        assert!(seen.iter().all(|&c| (800..1200).contains(&c)), "{seen:?}");
        assert_eq!(pick(u64::MAX, 1), 0);
    }

    #[test]
    fn loaded_maps_are_shared_and_cached() {
        let dir = tmp("cache");
        let yaml = dir.join("a.yaml");
        save_ros_map(&small_map(3), &yaml).unwrap();
        let a = load_resampled(&yaml, 0.05, 0.05).unwrap();
        let b = load_resampled(&yaml, 0.05, 0.05).unwrap();
        assert!(Arc::ptr_eq(&a, &b), "a map held elsewhere is shared");
        assert_eq!(*a, small_map(3).upsample(2).unwrap());
        let c = load_resampled(&yaml, 0.1, 0.05).unwrap();
        assert!(!Arc::ptr_eq(&a, &c), "another resolution is another map");
        let mut cache = MapCache::default();
        let (d, loaded) = cache.get(&yaml, 0.05, 0.05).unwrap();
        assert!(Arc::ptr_eq(&a, &d) && loaded);
        assert!(!cache.get(&yaml, 0.05, 0.05).unwrap().1, "held: not loaded again");
        assert_eq!(cache.len(), 1);
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn the_cache_keeps_the_maps_played_last_and_reads_a_changed_file_again() {
        let dir = tmp("lru");
        let paths: Vec<PathBuf> = (0..=MAP_CACHE_MAPS)
            .map(|k| {
                let p = dir.join(format!("m{k:02}.yaml"));
                save_ros_map(&small_map(k), &p).unwrap();
                p
            })
            .collect();
        let mut cache = MapCache::default();
        for p in &paths[..MAP_CACHE_MAPS] {
            cache.get(p, 0.1, 0.1).unwrap();
        }
        cache.get(&paths[0], 0.1, 0.1).unwrap(); // played again: now the most recent
        cache.get(&paths[MAP_CACHE_MAPS], 0.1, 0.1).unwrap();
        assert_eq!(cache.len(), MAP_CACHE_MAPS, "bounded");
        assert!(cache.holds(&paths[0]), "the map played last is kept");
        assert!(!cache.holds(&paths[1]), "the least recently played map made room");

        // The file of a held map changes on disk: the next get reads the new map.
        let before = cache.get(&paths[0], 0.1, 0.1).unwrap().0;
        let bigger = GroundTruth::filled(GridSpec::new(20, 20, 0.1, [0.0, 0.0]).unwrap(), false);
        save_ros_map(&bigger, &paths[0]).unwrap();
        let (after, loaded) = cache.get(&paths[0], 0.1, 0.1).unwrap();
        assert!(loaded && *after == bigger && *before != bigger, "a changed file is read again");
        let _ = std::fs::remove_dir_all(dir);
    }
}
