//! `[world]`: the grid, and where its ground truth comes from — one generator with its own
//! parameter table, or a map file — and the dispatch from that choice to the generator or to
//! the map-file loader.
//!
//! A new generator is one line of the `world_sources!` list below and its module: a parameter
//! struct (`Default`, serde with `deny_unknown_fields`) implementing [`Generator`].

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{
    load_map_file, CaveParams, FloorplanParams, GroundTruth, HotelParams, OpenFieldParams,
    RoomsParams, WarehouseParams,
};
use crate::error::{CoreError, Result};
use crate::geometry::{GridSpec, MAX_CELLS};
use crate::schema::{config_enum, in_range};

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
        }

        config_enum! {
            /// `world.generator`: which [`WorldSource`] a scenario uses; a generator's
            /// parameters are the table of the same name (`[world.rooms]`).
            pub enum GeneratorKind in "world.generator" {
                $( $(#[$doc])* $variant = stringify!($key), )+
                /// A map file (`world.map_file`).
                File = "file",
            }
        }

        impl WorldSource {
            /// The `world.generator` value of this source.
            pub fn generator(&self) -> GeneratorKind {
                match self {
                    $( WorldSource::$variant(_) => GeneratorKind::$variant, )+
                    WorldSource::File { .. } => GeneratorKind::File,
                }
            }

            /// Checks the chosen generator's parameters (a map file has none); errors name
            /// `world.<generator>.<field>`, the allowed range and the value.
            pub fn validate(&self) -> Result<()> {
                match self {
                    $( WorldSource::$variant(p) => p.validate(concat!("world.", stringify!($key))), )+
                    WorldSource::File { .. } => Ok(()),
                }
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
                    WorldSource::File { .. } => Err(not_generated()),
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
                };
                Ok(WorldConfig {
                    source,
                    width: t.width,
                    height: t.height,
                    resolution: t.resolution,
                    seed: t.seed,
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
                    $( $key: None, )+
                };
                match w.source {
                    $( WorldSource::$variant(p) => t.$key = Some(p), )+
                    WorldSource::File { map_file } => t.map_file = Some(map_file),
                }
                t
            }
        }
    };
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
    CoreError::config("world.generator", "file worlds are loaded, not generated")
}

/// `[world]`: the grid and where its ground truth comes from.
///
/// Written as `generator = "…"` beside `width`, `height`, `resolution` and `seed`, plus either
/// `map_file` (`generator = "file"`) or the chosen generator's parameter table
/// (`[world.rooms]` for `"rooms"`; defaults when absent). A key of another source is an
/// error naming it.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(try_from = "WorldTable", into = "WorldTable")]
pub struct WorldConfig {
    /// The generator with its parameters, or the map file.
    pub source: WorldSource,
    /// Width in metres (generators).
    pub width: f64,
    /// Height in metres (generators).
    pub height: f64,
    /// Belief-map cell size in metres; ground truth uses the same grid.
    pub resolution: f64,
    /// Fixed world seed: the same world every episode. Unset: each episode seed makes its world.
    pub seed: Option<u64>,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            source: WorldSource::Rooms(RoomsParams::default()),
            width: 20.0,
            height: 20.0,
            resolution: 0.05,
            seed: None,
        }
    }
}

impl WorldConfig {
    /// The `world.generator` value.
    pub fn generator(&self) -> GeneratorKind {
        self.source.generator()
    }

    /// Checks the grid (size and cell count for generators) and the chosen generator's
    /// parameters; the first violation is returned, naming its field.
    pub fn validate(&self) -> Result<()> {
        in_range("world.resolution", self.resolution, 0.005..=1.0, "")?;
        if !matches!(self.source, WorldSource::File { .. }) {
            in_range("world.width", self.width, 2.0..=2000.0, "")?;
            in_range("world.height", self.height, 2.0..=2000.0, "")?;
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

    /// The generated world of `seed` and its region labels (hotel, warehouse); an error for a
    /// map file, which [`WorldConfig::load_map`] reads once.
    pub fn generate(&self, seed: u64) -> Result<(GroundTruth, Option<Vec<u8>>)> {
        match &self.source {
            WorldSource::File { .. } => Err(not_generated()),
            source => source.generate(self.grid_spec()?, seed),
        }
    }

    /// `world.map_file` resolved against `base_dir` (the scenario file's folder) when relative;
    /// `None` for generators.
    pub fn map_path(&self, base_dir: Option<&Path>) -> Option<PathBuf> {
        let WorldSource::File { map_file } = &self.source else {
            return None;
        };
        Some(match base_dir {
            Some(base) if map_file.is_relative() => base.join(map_file),
            _ => map_file.clone(),
        })
    }

    /// For a map file: its ground truth at `world.resolution` (the file's cells, upsampled when
    /// they are a whole multiple of it; otherwise an error naming both), read from
    /// [`WorldConfig::map_path`]; `None` for generators, whose worlds come from
    /// [`WorldConfig::generate`].
    pub fn load_map(&self, base_dir: Option<&Path>) -> Result<Option<GroundTruth>> {
        let Some(path) = self.map_path(base_dir) else {
            return Ok(None);
        };
        let truth = load_map_file(&path, self.resolution)?;
        fit_resolution(truth, self.resolution).map(Some)
    }
}

/// A map file's ground truth at `resolution`: used as is, or upsampled when its cells are a
/// whole multiple of it; anything else is an error naming both resolutions.
fn fit_resolution(truth: GroundTruth, resolution: f64) -> Result<GroundTruth> {
    let want = resolution;
    let have = truth.spec().resolution();
    let ratio = have / want;
    if (ratio - 1.0).abs() < 1e-9 {
        return Ok(truth);
    }
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // saturating; k ≥ 2 checked
    let k = ratio.round() as usize;
    if k >= 2 && (ratio - ratio.round()).abs() < 1e-6 {
        return truth.upsample(k);
    }
    Err(CoreError::config(
        "world.resolution",
        format!(
            "{want} m does not fit the map file's {have} m cells: use {have} or {have}/k for a \
             whole number k (the file is upsampled by k)"
        ),
    ))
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
        WorldConfig { source, width, height, resolution, seed: None }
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
    fn a_map_file_is_fitted_to_the_resolution() {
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
        let e = at(0.07).unwrap_err();
        assert_eq!(config_field(&e), "world.resolution");
        assert!(e.to_string().contains("0.07 m does not fit the map file's 0.1 m cells"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
