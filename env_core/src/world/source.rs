//! `[world]`: the grid, and where its ground truth comes from — one generator with its own
//! parameter table, or a map file — and the dispatch from that choice to the generator or to
//! the map-file loader.
//!
//! A new generator is one line of the `world_sources!` list below and its module: a parameter
//! struct (`Default`, serde with `deny_unknown_fields`) implementing [`Generator`].

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::dataset::{load_resampled, test_fraction_range, MapSplit};
use super::{
    CaveParams, FloorplanParams, GroundTruth, HotelParams, OpenFieldParams, RoomsParams,
    WarehouseParams,
};
use crate::error::{CoreError, Result};
use crate::geometry::{GridSpec, MAX_CELLS};
use crate::schema::{config_enum, config_table, in_range, plain, range, Field};

/// A generator's parameter table (`[world.<generator>]`): how it is checked and what it
/// builds.
pub trait Generator {
    /// Checks every field; errors name `{prefix}.field`, the allowed range and the value.
    /// Whether the map is large enough for the parameters is checked by
    /// [`Generator::generate`].
    fn validate(&self, prefix: &str) -> Result<()>;

    /// The world of `seed` on `spec`, and one region label per cell (`Region as u8`) when the
    /// generator labels its worlds.
    fn generate(&self, spec: GridSpec, seed: u64) -> Result<(GroundTruth, Option<Vec<u8>>)>;
}

/// Declares the generators once: each line `Variant(Params) = key` makes the
/// [`WorldSource`] variant, the [`GeneratorKind`] value `"key"`, the `[world.key]` table, its
/// validation (fields named `world.key.…`) and the dispatch to [`Generator::generate`].
macro_rules! world_sources {
    ($( $(#[$doc:meta])* $variant:ident($params:ty) = $key:ident, )+) => {
        /// Where the ground truth comes from: a generator with its parameters, or a map file.
        #[derive(Debug, Clone, PartialEq)]
        pub enum WorldSource {
            $( $(#[$doc])* $variant($params), )+
            /// A map file (ROS `map_server` YAML + PGM/PNG, or a plain PGM/PNG).
            File {
                /// `world.map_file`, relative to the scenario file's folder.
                map_file: PathBuf,
            },
            /// A folder of map files; each episode plays one map of the chosen split
            /// (`world.map_dir`, `world.split`, `world.test_fraction`).
            Dataset {
                /// `world.map_dir`, relative to the scenario file's folder.
                map_dir: PathBuf,
                /// `world.split`: which maps the episodes draw from.
                split: MapSplit,
                /// `world.test_fraction`: the share of file names in the test split.
                test_fraction: f64,
                /// `world.skip_bad_maps`: a map that does not load is skipped (the next map
                /// of the split plays) instead of failing the reset.
                skip_bad_maps: bool,
            },
        }

        config_enum! {
            /// `world.generator`: which [`WorldSource`] a scenario uses; a generator's
            /// parameters are the table of the same name (`[world.rooms]`).
            pub enum GeneratorKind in "world.generator" {
                $( $(#[$doc])* $variant = stringify!($key), )+
                /// A map file (`world.map_file`).
                File = "file",
                /// A folder of map files (`world.map_dir`).
                Dataset = "dataset",
            }
        }

        impl WorldSource {
            /// The `world.generator` value of this source.
            pub fn generator(&self) -> GeneratorKind {
                match self {
                    $( WorldSource::$variant(_) => GeneratorKind::$variant, )+
                    WorldSource::File { .. } => GeneratorKind::File,
                    WorldSource::Dataset { .. } => GeneratorKind::Dataset,
                }
            }

            /// Checks the chosen generator's parameters (a map file has none; a dataset its
            /// `test_fraction`); errors name `world.<generator>.<field>` (`world.<key>`), the
            /// allowed range and the value.
            pub fn validate(&self) -> Result<()> {
                match self {
                    $( WorldSource::$variant(p) => p.validate(concat!("world.", stringify!($key))), )+
                    WorldSource::File { .. } => Ok(()),
                    WorldSource::Dataset { test_fraction, .. } => {
                        in_range("world.test_fraction", *test_fraction, test_fraction_range(), "")
                    }
                }
            }

            /// Whether the ground truth comes from map files (a file or a dataset).
            pub fn is_map_file(&self) -> bool {
                matches!(self, WorldSource::File { .. } | WorldSource::Dataset { .. })
            }

            /// The world of `seed` on `spec` and its region labels; an error for a map file
            /// (see [`WorldConfig::load_map`]).
            pub fn generate(
                &self,
                spec: GridSpec,
                seed: u64,
            ) -> Result<(GroundTruth, Option<Vec<u8>>)> {
                match self {
                    $( WorldSource::$variant(p) => p.generate(spec, seed), )+
                    WorldSource::File { .. } | WorldSource::Dataset { .. } => Err(not_generated()),
                }
            }
        }

        /// `[world]` as written: every source's keys, each optional. [`WorldConfig`] is read
        /// through it, keeping only the chosen source's.
        #[derive(Deserialize, Serialize)]
        #[serde(deny_unknown_fields, default)]
        pub(crate) struct WorldTable {
            generator: GeneratorKind,
            width: f64,
            height: f64,
            resolution: f64,
            #[serde(skip_serializing_if = "Option::is_none")]
            seed: Option<u64>,
            #[serde(skip_serializing_if = "Option::is_none")]
            map_file: Option<PathBuf>,
            #[serde(skip_serializing_if = "Option::is_none")]
            map_dir: Option<PathBuf>,
            #[serde(skip_serializing_if = "Option::is_none")]
            split: Option<MapSplit>,
            #[serde(skip_serializing_if = "Option::is_none")]
            test_fraction: Option<f64>,
            #[serde(skip_serializing_if = "Option::is_none")]
            skip_bad_maps: Option<bool>,
            #[serde(skip_serializing_if = "Option::is_none")]
            map_resolution: Option<f64>,
            $(
                #[serde(skip_serializing_if = "Option::is_none")]
                $key: Option<$params>,
            )+
        }

        impl TryFrom<WorldTable> for WorldConfig {
            type Error = CoreError;

            /// Keeps the chosen source's keys; another source's key is an error naming it, so
            /// that parameters are never silently ignored.
            fn try_from(t: WorldTable) -> Result<Self> {
                let generator = t.generator;
                $(
                    if t.$key.is_some() && generator != GeneratorKind::$variant {
                        return Err(unread(concat!("world.", stringify!($key)), GeneratorKind::$variant, generator));
                    }
                )+
                if t.map_file.is_some() && generator != GeneratorKind::File {
                    return Err(unread("world.map_file", GeneratorKind::File, generator));
                }
                let dataset = generator == GeneratorKind::Dataset;
                for (key, set) in [
                    ("world.map_dir", t.map_dir.is_some()),
                    ("world.split", t.split.is_some()),
                    ("world.test_fraction", t.test_fraction.is_some()),
                    ("world.skip_bad_maps", t.skip_bad_maps.is_some()),
                ] {
                    if set && !dataset {
                        return Err(unread(key, GeneratorKind::Dataset, generator));
                    }
                }
                if t.map_resolution.is_some()
                    && !matches!(generator, GeneratorKind::File | GeneratorKind::Dataset)
                {
                    return Err(CoreError::config(
                        "world.map_resolution",
                        format!(
                            "is read only when world.generator = \"file\" or \"dataset\", got \
                             world.generator = \"{generator}\": remove it or choose one of those"
                        ),
                    ));
                }
                let source = match generator {
                    $( GeneratorKind::$variant => WorldSource::$variant(t.$key.unwrap_or_default()), )+
                    GeneratorKind::File => WorldSource::File {
                        map_file: t.map_file.ok_or_else(|| {
                            CoreError::config(
                                "world.map_file",
                                "must be set when generator = \"file\", got none",
                            )
                        })?,
                    },
                    GeneratorKind::Dataset => WorldSource::Dataset {
                        map_dir: t.map_dir.ok_or_else(|| {
                            CoreError::config(
                                "world.map_dir",
                                "must be set when generator = \"dataset\", got none",
                            )
                        })?,
                        split: t.split.unwrap_or(DEFAULT_SPLIT),
                        test_fraction: t.test_fraction.unwrap_or(DEFAULT_TEST_FRACTION),
                        skip_bad_maps: t.skip_bad_maps.unwrap_or(false),
                    },
                };
                Ok(WorldConfig {
                    source,
                    width: t.width,
                    height: t.height,
                    resolution: t.resolution,
                    seed: t.seed,
                    map_resolution: t.map_resolution,
                })
            }
        }

        impl Default for WorldTable {
            /// The default grid, and no source's keys: a table read with `generator` alone
            /// gets that generator's defaults.
            fn default() -> Self {
                let d = WorldConfig::default();
                WorldTable {
                    generator: d.generator(),
                    width: d.width,
                    height: d.height,
                    resolution: d.resolution,
                    seed: d.seed,
                    map_file: None,
                    map_dir: None,
                    split: None,
                    test_fraction: None,
                    skip_bad_maps: None,
                    map_resolution: None,
                    $( $key: None, )+
                }
            }
        }

        impl From<WorldConfig> for WorldTable {
            fn from(w: WorldConfig) -> Self {
                let mut t = WorldTable {
                    generator: w.source.generator(),
                    width: w.width,
                    height: w.height,
                    resolution: w.resolution,
                    seed: w.seed,
                    map_file: None,
                    map_dir: None,
                    split: None,
                    test_fraction: None,
                    skip_bad_maps: None,
                    map_resolution: w.map_resolution,
                    $( $key: None, )+
                };
                match w.source {
                    $( WorldSource::$variant(p) => t.$key = Some(p), )+
                    WorldSource::File { map_file } => t.map_file = Some(map_file),
                    WorldSource::Dataset { map_dir, split, test_fraction, skip_bad_maps } => {
                        t.map_dir = Some(map_dir);
                        t.split = Some(split);
                        t.test_fraction = Some(test_fraction);
                        t.skip_bad_maps = Some(skip_bad_maps);
                    }
                }
                t
            }
        }

        impl WorldConfig {
            /// The schema rows of `[world]`: `world.generator`, the grid's keys, the map
            /// files' keys and every generator's table (`world.rooms.…`), in that order.
            pub(crate) fn schema() -> Vec<Field> {
                let mut rows = vec![plain().row(
                    "world",
                    &[],
                    "generator",
                    &["Where the ground truth comes from: a generator (its parameters in the \
                       table of the same name, `[world.rooms]`), a map file (`map_file`) or a \
                       folder of map files (`map_dir`)."],
                    &WorldConfig::default().generator(),
                )];
                rows.extend(WorldConfig::schema_rows("world"));
                rows.extend(map_source_rows());
                $( rows.extend(<$params>::schema_rows(concat!("world.", stringify!($key)))); )+
                rows
            }
        }
    };
}

/// The schema rows of the map files' keys of `[world]` (`map_file`, `map_dir`, `split`,
/// `test_fraction`, `skip_bad_maps`), which [`WorldSource::File`] and [`WorldSource::Dataset`] hold.
fn map_source_rows() -> Vec<Field> {
    let none = None::<PathBuf>;
    vec![
        plain().also("required with generator = \"file\"").row(
            "world",
            &[],
            "map_file",
            &["A map file: ROS `map_server` YAML (with its PGM/PNG image) or a bare PGM/PNG \
               image, relative to the scenario file's folder."],
            &none,
        ),
        plain().also("required with generator = \"dataset\"").row(
            "world",
            &[],
            "map_dir",
            &["A folder of map files (YAML, PGM, PNG), relative to the scenario file's folder; \
               each episode plays one map of the chosen split."],
            &none,
        ),
        plain().also("with generator = \"dataset\"").row(
            "world",
            &[],
            "split",
            &["Which maps of `map_dir` the episodes draw from (split by the FNV-1a hash of the \
               file name against `test_fraction`)."],
            &DEFAULT_SPLIT,
        ),
        range(test_fraction_range()).also("with generator = \"dataset\"").row(
            "world",
            &[],
            "test_fraction",
            &["The share of the dataset's file names in the test split."],
            &DEFAULT_TEST_FRACTION,
        ),
        plain().also("with generator = \"dataset\"").row(
            "world",
            &[],
            "skip_bad_maps",
            &["A map of `map_dir` that does not load is skipped, the next map of the split \
               playing instead (listed by `Simulator.skipped_maps()`), rather than failing \
               the reset."],
            &false,
        ),
    ]
}

world_sources! {
    /// Rooms and corridors, doors connecting every room (`[world.rooms]`).
    Rooms(RoomsParams) = rooms,
    /// Cellular-automaton caves (`[world.cave]`).
    Cave(CaveParams) = cave,
    /// An open field with box and disc obstacles (`[world.open_field]`).
    OpenField(OpenFieldParams) = open_field,
    /// A hotel floor: lobby, central corridor, east/west corridors, rooms (region labels;
    /// `[world.hotel]`).
    Hotel(HotelParams) = hotel,
    /// A warehouse floor: loading dock, rack rows and aisles, cross aisles, an office block
    /// (region labels; `[world.warehouse]`).
    Warehouse(WarehouseParams) = warehouse,
    /// A floor plan with rotated rooms, thick slanted and staircase walls, slits and dead
    /// ends, the shapes of real building maps (`[world.floorplan]`).
    Floorplan(FloorplanParams) = floorplan,
}

/// The error of a key that only `wanted` reads, given with `generator`.
fn unread(field: &str, wanted: GeneratorKind, generator: GeneratorKind) -> CoreError {
    CoreError::config(
        field,
        format!(
            "is read only when world.generator = \"{wanted}\", got world.generator = \
             \"{generator}\": remove it or choose that generator"
        ),
    )
}

fn not_generated() -> CoreError {
    CoreError::config("world.generator", "map-file worlds are loaded, not generated")
}

/// `world.test_fraction` when not given.
pub const DEFAULT_TEST_FRACTION: f64 = 0.2;

/// `world.split` when not given.
const DEFAULT_SPLIT: MapSplit = MapSplit::All;

config_table! {
    /// `[world]`: the grid and where its ground truth comes from.
    ///
    /// Written as `generator = "…"` beside `width`, `height`, `resolution` and `seed`, plus
    /// `map_file` (`generator = "file"`), `map_dir`, `split`, `test_fraction` (`generator =
    /// "dataset"`) and `map_resolution` (either), or the chosen generator's parameter table
    /// (`[world.rooms]` for `"rooms"`; defaults when absent). A key of another source is an
    /// error naming it.
    ///
    /// Map files at any cell size play on the scenario's grid: they are resampled to
    /// `resolution` when loaded ([`GroundTruth::resample`]), so every map is seen at the same
    /// scale by the same observations.
    #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
    #[serde(try_from = "WorldTable", into = "WorldTable")]
    pub struct WorldConfig(w) {
        extra {
            /// The generator with its parameters, the map file or the map folder.
            source: WorldSource = WorldSource::Rooms(RoomsParams::default());
        }
        /// Width in metres (generators).
        width: f64 = 20.0,
            range(2.0..=2000.0).unit("m").when(!w.source.is_map_file()).also(at_most_max_cells());
        /// Height in metres (generators).
        height: f64 = 20.0,
            range(2.0..=2000.0).unit("m").when(!w.source.is_map_file()).also(at_most_max_cells());
        /// Belief-map cell size in metres; ground truth uses the same grid (map files are
        /// resampled to it).
        resolution: f64 = 0.05, range(0.005..=1.0).unit("m");
        /// Fixed world seed: the same world (or dataset map) every episode. Unset: each episode
        /// seed makes (or picks) its world.
        seed: Option<u64> = None;
        /// Metres per pixel of bare PGM/PNG map files (unset: `resolution`, one pixel per cell);
        /// ROS YAML maps carry their own.
        map_resolution: Option<f64> = None,
            range(0.0001..=100.0)
                .unit("m/px")
                .says(" metres per pixel")
                .also("with generator = \"file\" or \"dataset\", bare PGM/PNG images only");
    }
    check [resolution, map_resolution, width, height, seed]
}

/// The rule on the grid's size that `WorldConfig::validate` checks, in words.
fn at_most_max_cells() -> String {
    format!("(width / resolution) × (height / resolution) at most {MAX_CELLS} cells")
}

/// Whether `path` names a ROS YAML map (by its extension).
pub(crate) fn is_yaml(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("yaml") || e.eq_ignore_ascii_case("yml"))
}

impl WorldConfig {
    /// The `world.generator` value.
    pub fn generator(&self) -> GeneratorKind {
        self.source.generator()
    }

    /// Checks the grid (size and cell count for generators) and the chosen generator's
    /// parameters; the first violation is returned, naming its field.
    pub fn validate(&self) -> Result<()> {
        self.check_fields("world")?;
        if let WorldSource::File { map_file } = &self.source {
            if self.map_resolution.is_some() && is_yaml(map_file) {
                return Err(CoreError::config(
                    "world.map_resolution",
                    "is read only for bare PGM/PNG images; a ROS YAML map gives its own \
                     `resolution`: remove world.map_resolution",
                ));
            }
        }
        if !self.source.is_map_file() {
            let cells =
                (self.width / self.resolution).ceil() * (self.height / self.resolution).ceil();
            #[allow(clippy::cast_precision_loss)] // a power of two, exact in f64
            let max = MAX_CELLS as f64;
            in_range("world", cells, ..=max, " cells")?;
        }
        self.source.validate()
    }

    /// The grid of a generated world: `width × height` metres in cells of `resolution`
    /// (rounded), origin at (0, 0).
    pub fn grid_spec(&self) -> Result<GridSpec> {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // validated ranges
        let (w, h) = (
            (self.width / self.resolution).round() as usize,
            (self.height / self.resolution).round() as usize,
        );
        GridSpec::new(w, h, self.resolution, [0.0, 0.0])
    }

    /// The generated world of `seed` and its region labels (hotel, warehouse); an error for
    /// map files, which [`WorldConfig::load_map`] reads.
    pub fn generate(&self, seed: u64) -> Result<(GroundTruth, Option<Vec<u8>>)> {
        if self.source.is_map_file() {
            return Err(not_generated());
        }
        self.source.generate(self.grid_spec()?, seed)
    }

    fn resolve(base_dir: Option<&Path>, path: &Path) -> PathBuf {
        match base_dir {
            Some(base) if path.is_relative() => base.join(path),
            _ => path.to_path_buf(),
        }
    }

    /// `world.map_file` resolved against `base_dir` (the scenario file's folder) when relative;
    /// `None` for other sources.
    pub fn map_path(&self, base_dir: Option<&Path>) -> Option<PathBuf> {
        let WorldSource::File { map_file } = &self.source else {
            return None;
        };
        Some(Self::resolve(base_dir, map_file))
    }

    /// `world.map_dir` resolved against `base_dir` when relative; `None` for other sources.
    pub fn map_dir(&self, base_dir: Option<&Path>) -> Option<PathBuf> {
        let WorldSource::Dataset { map_dir, .. } = &self.source else {
            return None;
        };
        Some(Self::resolve(base_dir, map_dir))
    }

    /// Metres per pixel of bare images: `world.map_resolution`, else `world.resolution`.
    pub fn image_resolution(&self) -> f64 {
        self.map_resolution.unwrap_or(self.resolution)
    }

    /// For a map file: its ground truth resampled to `world.resolution`
    /// ([`GroundTruth::resample`]), read from [`WorldConfig::map_path`]; `None` for other
    /// sources.
    pub fn load_map(&self, base_dir: Option<&Path>) -> Result<Option<GroundTruth>> {
        let Some(path) = self.map_path(base_dir) else {
            return Ok(None);
        };
        let map = load_resampled(&path, self.resolution, self.image_resolution())?;
        Ok(Some(GroundTruth::clone(&map)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{cave, hotel, open_field, rooms, save_ros_map, warehouse};

    fn config_field(e: &CoreError) -> &str {
        match e {
            CoreError::Config { field, .. } => field,
            other => panic!("expected a config error, got {other}"),
        }
    }

    fn world(source: WorldSource, width: f64, height: f64, resolution: f64) -> WorldConfig {
        WorldConfig { source, width, height, resolution, seed: None, map_resolution: None }
    }

    #[test]
    fn generate_dispatches_to_the_chosen_generator() {
        let spec = GridSpec::new(400, 300, 0.1, [0.0, 0.0]).unwrap();
        let w = |source| world(source, 40.0, 30.0, 0.1);
        let r = RoomsParams::default();
        assert_eq!(
            w(WorldSource::Rooms(r.clone())).generate(5).unwrap(),
            (rooms(spec, &r, 5).unwrap(), None)
        );
        let c = CaveParams::default();
        assert_eq!(
            w(WorldSource::Cave(c.clone())).generate(5).unwrap(),
            (cave(spec, &c, 5).unwrap(), None)
        );
        let o = OpenFieldParams::default();
        let got = w(WorldSource::OpenField(o.clone())).generate(5).unwrap();
        assert_eq!(got, (open_field(spec, &o, 5).unwrap(), None));
        let h = HotelParams::default();
        let (truth, regions) = hotel(spec, &h, 5).unwrap();
        assert_eq!(w(WorldSource::Hotel(h)).generate(5).unwrap(), (truth, Some(regions)));
        let spec = GridSpec::new(600, 400, 0.1, [0.0, 0.0]).unwrap();
        let p = WarehouseParams::default();
        let (truth, regions) = warehouse(spec, &p, 5).unwrap();
        let got = world(WorldSource::Warehouse(p), 60.0, 40.0, 0.1).generate(5).unwrap();
        assert_eq!(got, (truth, Some(regions)));
    }

    #[test]
    fn only_the_chosen_parameters_are_validated() {
        let bad_cave = WorldSource::Cave(CaveParams { fill: 2.0, ..CaveParams::default() });
        assert_eq!(config_field(&bad_cave.validate().unwrap_err()), "world.cave.fill");
        let bad_hotel = HotelParams { door_width: 0.0, ..HotelParams::default() };
        let e = WorldSource::Hotel(bad_hotel).validate().unwrap_err();
        assert_eq!(config_field(&e), "world.hotel.door_width");
        assert!(e.to_string().contains("[0.3, 3] metres, got 0"), "{e}");
        let file = WorldSource::File { map_file: PathBuf::from("m.pgm") };
        assert!(file.validate().is_ok(), "a map file has no parameters");
        // A map file's grid comes from the file: width and height are not read.
        assert!(world(file.clone(), f64::NAN, 0.0, 0.05).validate().is_ok());
        let e = world(file, 20.0, 20.0, 2.0).validate().unwrap_err();
        assert_eq!(config_field(&e), "world.resolution");
        let e = world(WorldSource::Rooms(RoomsParams::default()), 1.0, 20.0, 0.05).validate();
        assert_eq!(config_field(&e.unwrap_err()), "world.width");
        let e = world(WorldSource::Rooms(RoomsParams::default()), 2000.0, 2000.0, 0.005);
        let e = e.validate().unwrap_err();
        assert_eq!(config_field(&e), "world");
        assert!(e.to_string().contains(&format!("must be at most {MAX_CELLS} cells")), "{e}");
    }

    #[test]
    fn map_files_are_loaded_not_generated() {
        let rooms_world = WorldConfig::default();
        assert_eq!(rooms_world.map_path(Some(Path::new("scenarios"))), None);
        assert_eq!(rooms_world.load_map(None).unwrap(), None, "generators load nothing");
        let file = world(WorldSource::File { map_file: "maps/a.pgm".into() }, 20.0, 20.0, 0.05);
        assert_eq!(file.map_path(Some(Path::new("s"))), Some(PathBuf::from("s/maps/a.pgm")));
        assert_eq!(file.map_path(None), Some(PathBuf::from("maps/a.pgm")));
        let abs = std::env::temp_dir().join("a.pgm");
        let file_abs = world(WorldSource::File { map_file: abs.clone() }, 20.0, 20.0, 0.05);
        assert_eq!(file_abs.map_path(Some(Path::new("s"))), Some(abs), "absolute paths stay");
        assert_eq!(config_field(&file.generate(0).unwrap_err()), "world.generator");
        assert_eq!(
            config_field(&file.source.generate(file.grid_spec().unwrap(), 0).unwrap_err()),
            "world.generator"
        );
    }

    #[test]
    fn a_map_file_is_resampled_to_the_resolution() {
        let dir = std::env::temp_dir().join(format!("frontier_gym_source_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let spec = GridSpec::new(30, 20, 0.1, [0.0, 0.0]).unwrap();
        let truth =
            rooms(spec, &RoomsParams { room_min: 1.0, room_max: 1.5, ..RoomsParams::default() }, 1);
        let truth = truth.unwrap();
        // A ROS map: the YAML carries the file's own 0.1 m cells.
        save_ros_map(&truth, &dir.join("m.yaml")).unwrap();
        let at = |resolution: f64| {
            world(WorldSource::File { map_file: "m.yaml".into() }, 2.0, 2.0, resolution)
                .load_map(Some(&dir))
        };
        assert!(at(0.1).unwrap() == Some(truth.clone()), "the file's own cells");
        assert!(at(0.05).unwrap() == Some(truth.upsample(2).unwrap()), "upsampled by 2");
        let odd = at(0.07).unwrap().unwrap();
        assert_eq!(odd, truth.resample(0.07).unwrap(), "any resolution: resampled");
        assert_eq!(
            (odd.spec().width(), odd.spec().height()),
            (43, 29),
            "⌈3 m / 0.07⌉ × ⌈2 m / 0.07⌉"
        );
        // A bare image: `map_resolution` metres per pixel, else one pixel per cell.
        crate::world::save_pgm(&truth, &dir.join("m.pgm")).unwrap();
        let mut bare = world(WorldSource::File { map_file: "m.pgm".into() }, 2.0, 2.0, 0.05);
        let one_to_one = bare.load_map(Some(&dir)).unwrap().unwrap();
        assert_eq!((one_to_one.spec().width(), one_to_one.spec().resolution()), (30, 0.05));
        bare.map_resolution = Some(0.1);
        assert!(bare.validate().is_ok());
        assert!(bare.load_map(Some(&dir)).unwrap() == Some(truth.upsample(2).unwrap()));
        let mut yaml = world(WorldSource::File { map_file: "m.yaml".into() }, 2.0, 2.0, 0.05);
        yaml.map_resolution = Some(0.1);
        let e = yaml.validate().unwrap_err();
        assert_eq!(config_field(&e), "world.map_resolution");
        assert!(e.to_string().contains("a ROS YAML map gives its own `resolution`"), "{e}");
        yaml.map_resolution = Some(0.0);
        assert_eq!(config_field(&yaml.validate().unwrap_err()), "world.map_resolution");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn dataset_keys_are_read_only_for_datasets() {
        let read = |text: &str| -> Result<WorldConfig> {
            let table: WorldTable =
                toml::from_str(text).map_err(|e| CoreError::config("world", e.to_string()))?;
            WorldConfig::try_from(table)
        };
        let w = read("generator = \"dataset\"\nmap_dir = \"maps\"\n").unwrap();
        assert_eq!(
            w.source,
            WorldSource::Dataset {
                map_dir: "maps".into(),
                split: MapSplit::All,
                test_fraction: 0.2,
                skip_bad_maps: false,
            }
        );
        assert_eq!(w.map_dir(Some(Path::new("s"))), Some(PathBuf::from("s/maps")));
        assert_eq!(w.map_path(None), None);
        let w = read(
            "generator = \"dataset\"\nmap_dir = \"m\"\nsplit = \"test\"\ntest_fraction = 0.5\n",
        );
        assert!(matches!(w.unwrap().source, WorldSource::Dataset { split: MapSplit::Test, .. }));
        let w = read("generator = \"dataset\"\nmap_dir = \"m\"\nskip_bad_maps = true\n");
        assert!(matches!(w.unwrap().source, WorldSource::Dataset { skip_bad_maps: true, .. }));
        let e = read("generator = \"rooms\"\nskip_bad_maps = true\n").unwrap_err();
        assert_eq!(config_field(&e), "world.skip_bad_maps");
        let e = read("generator = \"dataset\"\n").unwrap_err();
        assert_eq!(config_field(&e), "world.map_dir");
        let e = read("generator = \"rooms\"\nsplit = \"test\"\n").unwrap_err();
        assert_eq!(config_field(&e), "world.split");
        assert!(e.to_string().contains("world.generator = \"dataset\""), "{e}");
        let e = read("generator = \"file\"\nmap_file = \"a.pgm\"\nmap_dir = \"m\"\n").unwrap_err();
        assert_eq!(config_field(&e), "world.map_dir");
        let e = read("generator = \"cave\"\nmap_resolution = 0.1\n").unwrap_err();
        assert_eq!(config_field(&e), "world.map_resolution");
        let bad = read("generator = \"dataset\"\nmap_dir = \"m\"\ntest_fraction = 1.5\n").unwrap();
        let e = bad.validate().unwrap_err();
        assert_eq!(config_field(&e), "world.test_fraction");
        assert!(e.to_string().contains("[0, 1]"), "{e}");
        // Round trip through the table.
        let w = read("generator = \"dataset\"\nmap_dir = \"m\"\nmap_resolution = 0.04\n").unwrap();
        let text = toml::to_string(&WorldTable::from(w.clone())).unwrap();
        assert_eq!(read(&text).unwrap(), w);
    }
}
