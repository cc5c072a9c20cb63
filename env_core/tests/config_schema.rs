//! The schema of every scenario key ([`config_schema`]) against the loader: every key of
//! every shipped scenario and of every world source is in the schema and every schema path is
//! accepted; every finite bound is where validation draws it (just outside refused, naming the
//! key; the bound accepted); every default is the loader's default; every enum choice loads.

use std::collections::{BTreeSet, HashSet};

use env_core::config::{config_schema, GeneratorKind};
use env_core::schema::{End, Field, Kind};
use env_core::{Config, CoreError};

/// The keys of a TOML table as dotted paths, down to values that are not tables.
fn flatten(prefix: &str, table: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (key, value) in table {
        let path = if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") };
        match value {
            toml::Value::Table(inner) => flatten(&path, inner, out),
            other => out.push((path, other.clone())),
        }
    }
}

/// `text` with `value` set at the dotted `path` (tables created as needed).
fn with(text: &str, path: &str, value: toml::Value) -> String {
    let mut table: toml::Table = text.parse().unwrap();
    let mut keys: Vec<&str> = path.split('.').collect();
    let last = keys.pop().unwrap();
    let mut at = &mut table;
    for key in keys {
        at = at
            .entry(key)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .unwrap();
    }
    at.insert(last.to_owned(), value);
    toml::to_string(&table).unwrap()
}

/// A scenario choosing `generator`, with the key that source requires.
fn world_of(generator: &str) -> String {
    let extra = match generator {
        "file" => "\nmap_file = \"m.pgm\"",
        "dataset" => "\nmap_dir = \"maps\"",
        _ => "",
    };
    format!("[world]\ngenerator = \"{generator}\"{extra}\n")
}

/// The smallest scenario in which `path` is read: the generator its table or key belongs to.
fn base_for(path: &str) -> String {
    let generator = match path.split('.').collect::<Vec<_>>()[..] {
        ["world", "map_file" | "map_resolution"] => "file",
        ["world", "map_dir" | "split" | "test_fraction" | "skip_bad_maps"] => "dataset",
        ["world", table, _] => table,
        _ => "rooms",
    };
    world_of(generator)
}

fn load(text: &str) -> Result<Config, CoreError> {
    Config::from_toml_str(text, "test", None)
}

fn schema_paths() -> BTreeSet<String> {
    config_schema().into_iter().map(|f| f.path).collect()
}

/// The effective configuration of `text` as dotted paths and values.
fn effective(text: &str) -> Vec<(String, toml::Value)> {
    let c = load(text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let table: toml::Table = c.to_toml_string().unwrap().parse().unwrap();
    let mut out = Vec::new();
    flatten("", &table, &mut out);
    out
}

#[test]
fn the_schema_lists_each_key_once_with_a_doc() {
    let rows = config_schema();
    let mut seen = HashSet::new();
    for f in &rows {
        assert!(seen.insert(f.path.clone()), "{} is listed twice", f.path);
        assert!(!f.doc.is_empty() && !f.doc.contains('\n'), "{}: one line of doc", f.path);
        assert!(!f.doc.contains("[`"), "{}: no intra-doc links: {}", f.path, f.doc);
    }
    // Every generator has its table.
    for name in GeneratorKind::NAMES.iter().filter(|n| !matches!(**n, "file" | "dataset")) {
        let prefix = format!("world.{name}.");
        assert!(rows.iter().any(|f| f.path.starts_with(&prefix)), "no [world.{name}] keys");
    }
}

#[test]
fn every_key_of_every_shipped_scenario_and_world_source_is_in_the_schema() {
    let paths = schema_paths();
    let mut texts: Vec<String> = Config::builtin_names()
        .map(|name| Config::builtin(name, None).unwrap().to_toml_string().unwrap())
        .collect();
    texts.extend(GeneratorKind::NAMES.iter().map(|g| world_of(g)));
    // The keys of map files that are unset by default.
    texts.push(format!("{}map_resolution = 0.05\n", world_of("file")));
    texts.push(format!("{}seed = 3\n", world_of("dataset")));
    let mut covered = BTreeSet::new();
    for text in &texts {
        for (path, _) in effective(text) {
            assert!(paths.contains(&path), "`{path}` is not in the schema");
            covered.insert(path);
        }
    }
    // ...and the schema lists nothing the loader never writes.
    let missing: Vec<&String> = paths.difference(&covered).collect();
    assert!(missing.is_empty(), "schema keys no effective configuration has: {missing:?}");
}

/// A value of `f`'s type for a key without a default.
fn sample(f: &Field) -> toml::Value {
    match f.kind {
        Kind::Integer => toml::Value::Integer(7),
        Kind::Float => toml::Value::Float(f.min.as_ref().map_or(1.0, |e| e.value)),
        Kind::Path => toml::Value::String("maps/m.pgm".into()),
        other => panic!("{}: no sample value of kind {other:?}", f.path),
    }
}

#[test]
fn every_schema_path_is_accepted_by_the_loader() {
    for f in config_schema() {
        let value = f.default.clone().unwrap_or_else(|| sample(&f));
        let text = with(&base_for(&f.path), &f.path, value);
        if let Err(e) = load(&text) {
            panic!("{}: {e}\n{text}", f.path);
        }
    }
}

#[test]
fn every_default_is_the_loaders_default() {
    for f in config_schema() {
        let base = base_for(&f.path);
        let loaded = effective(&base).into_iter().find(|(p, _)| *p == f.path).map(|(_, v)| v);
        match (&f.default, f.path.as_str()) {
            // Required by the source the base chooses: set by the base, no default.
            (None, "world.map_file" | "world.map_dir") => assert!(loaded.is_some()),
            (default, _) => assert_eq!(default.as_ref(), loaded.as_ref(), "{}", f.path),
        }
    }
}

/// Keys set with a key at a bound so that rules across keys (another key's bound that depends
/// on this one) still hold: the bound of the key itself is what is tested.
fn companions(path: &str, value: &toml::Value) -> Vec<(&'static str, toml::Value)> {
    let v = value.clone();
    let f = |x: f64| toml::Value::Float(x);
    let map = vec![
        ("map.p_min", f(0.001)),
        ("map.p_max", f(0.999)),
        ("map.free_threshold", f(0.5)),
        ("map.occupied_threshold", f(0.5)),
    ];
    match path {
        // Few enough cells, and the robot and the crop at least one cell.
        "world.width" | "world.height" | "world.resolution" => vec![
            ("world.resolution", f(1.0)),
            ("robot.radius", f(1.0)),
            ("observation.crop_resolution", f(1.0)),
        ],
        p if p.starts_with("map.p_") => map,
        "world.rooms.room_min" => {
            vec![("world.rooms.room_max", v.clone()), ("world.rooms.door_width", v)]
        }
        "world.open_field.min_size" => vec![("world.open_field.max_size", v)],
        "world.floorplan.room_min" => vec![("world.floorplan.room_max", v)],
        "world.floorplan.wall_min" => vec![("world.floorplan.wall_max", v)],
        "world.hotel.room_width_min" => {
            vec![("world.hotel.room_width_max", v.clone()), ("world.hotel.door_width", f(0.3))]
        }
        "world.warehouse.racks_min" => vec![("world.warehouse.racks_max", v)],
        "world.warehouse.cross_aisles_min" => vec![("world.warehouse.cross_aisles_max", v)],
        "world.warehouse.room_width_min" => vec![
            ("world.warehouse.room_width_max", v.clone()),
            ("world.warehouse.office_width", v),
            ("world.warehouse.door_width", f(0.3)),
        ],
        "world.warehouse.office_corridor_width" => vec![("world.warehouse.office_depth", f(100.0))],
        _ => Vec::new(),
    }
}

/// The key's number nearest `x` on the side `up` (a float's next one, an integer's neighbour).
fn step(f: &Field, x: f64, up: bool) -> toml::Value {
    match f.kind {
        #[allow(clippy::cast_possible_truncation)] // bounds of integer keys are small integers
        Kind::Integer => toml::Value::Integer(x as i64 + if up { 1 } else { -1 }),
        _ => toml::Value::Float(if up { x.next_up() } else { x.next_down() }),
    }
}

fn number(f: &Field, x: f64) -> toml::Value {
    match f.kind {
        #[allow(clippy::cast_possible_truncation)] // bounds of integer keys are small integers
        Kind::Integer => toml::Value::Integer(x as i64),
        _ => toml::Value::Float(x),
    }
}

/// Keys whose bound cannot be reached alone: a rule across keys refuses values near it (the
/// schema's range says so after the interval).
const CROSS_RULES: &[(&str, &str)] = &[
    ("robot.radius", "at least world.resolution"),
    ("observation.crop_resolution", "a whole multiple of world.resolution"),
];

#[test]
fn every_finite_bound_is_the_one_validation_checks() {
    let mut tested = 0;
    for f in config_schema() {
        for (end, is_min) in [(&f.min, true), (&f.max, false)] {
            let Some(End { value, inclusive, depends_on: None }) = end else { continue };
            let (value, inclusive) = (*value, *inclusive);
            assert!(value.is_finite(), "{}: an infinite bound is no bound", f.path);
            // Just outside: refused, naming the key (a range error, or a value the key's type
            // cannot hold, such as -1 for a count).
            let outside = if inclusive { step(&f, value, !is_min) } else { number(&f, value) };
            let text = with(&base_for(&f.path), &f.path, outside.clone());
            match load(&text) {
                Err(CoreError::Config { field, message }) => {
                    assert_eq!(field, f.path, "{} = {outside}: {message}", f.path);
                    // Both ends constant: the error prints the interval the schema prints.
                    let constant =
                        |e: &Option<End>| e.as_ref().is_some_and(|e| e.depends_on.is_none());
                    if constant(&f.min) && constant(&f.max) && message.starts_with("must be in") {
                        let interval = f.range.split("; ").next().unwrap();
                        assert!(message.contains(interval), "{}: {message} vs {}", f.path, f.range);
                    }
                }
                other => {
                    panic!("{} = {outside}: expected an error naming it, got {other:?}", f.path)
                }
            }
            // The bound (or just inside an open bound): accepted, unless a rule across keys
            // the schema states refuses it.
            let inside = if inclusive { number(&f, value) } else { step(&f, value, is_min) };
            let cross = CROSS_RULES.iter().find(|(p, _)| *p == f.path);
            if let Some((_, rule)) = cross {
                assert!(f.range.contains(rule), "{}: the schema states {rule:?}", f.path);
                if !inclusive {
                    continue;
                }
            }
            let mut text = with(&base_for(&f.path), &f.path, inside.clone());
            for (key, v) in companions(&f.path, &inside) {
                if key != f.path {
                    text = with(&text, key, v);
                }
            }
            if let Err(e) = load(&text) {
                panic!("{} = {inside} is in the schema's range {}: {e}\n{text}", f.path, f.range);
            }
            tested += 1;
        }
    }
    assert!(tested > 100, "{tested} bounds tested");
}

/// A number's value (defaults of integer keys are small).
#[allow(clippy::cast_precision_loss)]
fn as_number(v: &toml::Value) -> Option<f64> {
    v.as_float().or(v.as_integer().map(|i| i as f64))
}

#[test]
fn ranges_name_the_keys_they_depend_on_and_hold_the_defaults() {
    let rows = config_schema();
    let row = |path: &str| rows.iter().find(|f| f.path == path).unwrap();
    assert_eq!(row("lidar.beams").range, "[1, 8192]");
    assert_eq!(row("map.p_min").range, "[0.001, map.p_miss]");
    assert_eq!(row("map.free_threshold").range, "[max(map.p_miss, map.p_min), 0.5]");
    assert_eq!(row("robot.radius").range, "(0, 5]; at least world.resolution");
    assert_eq!(row("world.rooms.door_width").range, "(0, world.rooms.room_min]");
    assert_eq!(row("frontier.min_cluster_cells").range, "[1, ∞)");
    assert_eq!((row("lidar.max_range").unit, row("robot.max_angular_speed").unit), ("m", "rad/s"));
    let paths = schema_paths();
    for f in &rows {
        // The default lies in the range (dependent bounds at their keys' defaults).
        if let Some(x) = f.default.as_ref().and_then(as_number) {
            let above =
                f.min.as_ref().is_none_or(|e| if e.inclusive { x >= e.value } else { x > e.value });
            let below =
                f.max.as_ref().is_none_or(|e| if e.inclusive { x <= e.value } else { x < e.value });
            assert!(above && below, "{}: default {x} outside {}", f.path, f.range);
        }
        for end in [&f.min, &f.max].into_iter().flatten() {
            let Some(names) = &end.depends_on else { continue };
            assert!(f.range.contains(names.as_str()), "{}: {}", f.path, f.range);
            // Every key a dependent bound names is a key of the schema.
            let words = names.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '.'));
            let keys: Vec<&str> = words.filter(|w| w.contains('.')).collect();
            assert!(!keys.is_empty(), "{}: {names}", f.path);
            for key in keys {
                assert!(paths.contains(key), "{}: {key} is not a key", f.path);
            }
        }
    }
}

#[test]
fn every_enum_choice_is_accepted_and_a_made_up_one_refused() {
    let mut enums = 0;
    for f in config_schema() {
        let Kind::Choice(choices) = f.kind else { continue };
        enums += 1;
        let default = f.default.as_ref().and_then(toml::Value::as_str).unwrap();
        assert!(choices.contains(&default), "{}: default {default}", f.path);
        for choice in choices {
            let text = if f.path == "world.generator" {
                world_of(choice)
            } else {
                with(&base_for(&f.path), &f.path, toml::Value::String((*choice).into()))
            };
            if let Err(e) = load(&text) {
                panic!("{} = {choice}: {e}", f.path);
            }
        }
        let text = with(&base_for(&f.path), &f.path, toml::Value::String("made_up".into()));
        match load(&text) {
            Err(CoreError::Config { field, message }) => {
                assert_eq!(field, f.path);
                assert!(choices.iter().all(|c| message.contains(&format!("`{c}`"))), "{message}");
            }
            other => panic!("{}: expected an error, got {other:?}", f.path),
        }
    }
    assert_eq!(enums, 8, "generator, split, spawn_region, entropy, sharing, detector, model, mode");
}
