//! Bug: ROS map YAML read only as a flat `key: value` subset. Map files that ROS `map_server`
//! reads were refused: `origin` written as a block list over three lines (as `PyYAML`'s
//! `yaml.dump` writes it), flow mappings, nested keys of other tools (which `map_server`
//! ignores), documents opened with `---` and closed with `...`. The YAML is now read by a YAML
//! 1.2 parser, with the same keys and meaning, and a bounded tree (aliases included).

use std::fmt::Write as _;
use std::path::PathBuf;

use env_core::world::load_map_file;
use env_core::CoreError;

mod common;
use common::write;

/// A fresh folder holding `m.pgm`: 4 × 1 pixels, grey 0 (wall), 100, 220, 255 (free).
fn folder(name: &str) -> PathBuf {
    let dir = common::fresh_dir("yaml", name);
    write(&dir, "m.pgm", b"P2 4 1 255\n0 100 220 255\n");
    dir
}

fn map_error(e: CoreError) -> String {
    match e {
        CoreError::MapFile { message, .. } => message,
        other => panic!("expected a map file error, got {other}"),
    }
}

/// The trinary reading of `m.pgm` with thresholds 0.65 / 0.196: wall, unknown (a wall), free,
/// free.
const TRINARY: [bool; 4] = [true, true, false, false];

#[test]
fn yaml_as_map_savers_and_other_tools_write_it_loads() {
    let dir = folder("writers");
    let cases: [(&str, &str); 9] = [
        // ROS 1 map_saver.
        (
            "ros1",
            "image: m.pgm\nresolution: 0.050000\norigin: [-2.000000, 1.500000, 0.000000]\n\
             negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n\n",
        ),
        // ROS 2 nav2 map_saver: mode first, integers in the origin.
        (
            "ros2",
            "image: m.pgm\nmode: trinary\nresolution: 0.05\norigin: [-2, 1.5, 0]\nnegate: 0\n\
             occupied_thresh: 0.65\nfree_thresh: 0.196",
        ),
        // PyYAML's yaml.dump: sorted keys, a block list.
        (
            "pyyaml",
            "free_thresh: 0.196\nimage: m.pgm\nnegate: 0\noccupied_thresh: 0.65\norigin:\n\
             - -2.0\n- 1.5\n- 0.0\nresolution: 0.05\n",
        ),
        // Indented block list, quoted values, comments everywhere.
        (
            "quoted",
            "# map of the office\nimage: \"m.pgm\"   # the image\nresolution: '0.05'\norigin:\n  \
             - -2.0  # x\n  - 1.5\n  - 0.0\nnegate: \"0\"\noccupied_thresh: 0.65\n\
             free_thresh: 0.196\nmode: 'trinary'\n",
        ),
        // A whole flow mapping.
        (
            "flow",
            "{image: m.pgm, resolution: 0.05, origin: [-2.0, 1.5, 0.0], negate: 0,\n \
             occupied_thresh: 0.65, free_thresh: 0.196}\n",
        ),
        // Explicit document markers, and keys of other tools nested below, ignored.
        (
            "document",
            "%YAML 1.2\n---\nimage: m.pgm\nresolution: 0.05\norigin: [-2.0, 1.5, 0.0]\n\
             negate: false\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmeta:\n  robot: \
             {name: r1, sensors: [lidar, imu]}\n  date: 2024-05-01\nsaved_by: [map_saver]\n...\n",
        ),
        // Windows line ends and a byte order mark.
        (
            "windows",
            "\u{feff}image: m.pgm\r\nresolution: 0.05\r\norigin:\r\n- -2.0\r\n- 1.5\r\n- 0.0\r\n\
             negate: 0\r\noccupied_thresh: 0.65\r\nfree_thresh: 0.196\r\n",
        ),
        // An anchor and its alias (the thresholds given once).
        (
            "alias",
            "image: m.pgm\nresolution: 0.05\norigin: &o [-2.0, 1.5, 0.0]\nnegate: 0\n\
             occupied_thresh: 0.65\nfree_thresh: 0.196\nlast_origin: *o\n",
        ),
        // A null mode (`mode:` with nothing after it) is the default, trinary.
        (
            "null_mode",
            "image: m.pgm\nresolution: 0.05\norigin: [-2.0, 1.5, 0.0]\nnegate: 0\n\
             occupied_thresh: 0.65\nfree_thresh: 0.196\nmode:\n",
        ),
    ];
    for (name, text) in cases {
        let yaml = write(&dir, &format!("{name}.yaml"), text.as_bytes());
        let gt = load_map_file(&yaml, 1.0)
            .unwrap_or_else(|e| panic!("{name}: a YAML that map_server reads must load: {e}"));
        assert_eq!(gt.occupied(), TRINARY, "{name}: the trinary reading of m.pgm");
        assert_eq!(gt.spec().resolution().to_bits(), 0.05f64.to_bits(), "{name}: resolution");
        let origin = gt.spec().origin().map(f64::to_bits);
        assert_eq!(origin, [-2.0f64, 1.5].map(f64::to_bits), "{name}: the origin's x and y");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_keys_keep_their_meaning() {
    let dir = folder("meaning");
    let base = "image: m.pgm\nresolution: 0.05\norigin:\n  - 0\n  - 0\n  - 0\n\
                occupied_thresh: 0.65\nfree_thresh: 0.196\n";
    let negated = write(&dir, "neg.yaml", format!("{base}negate: 1\nmode: scale\n").as_bytes());
    assert_eq!(
        load_map_file(&negated, 1.0).unwrap().occupied(),
        [false, true, true, true],
        "negate: 1 reads dark pixels as free"
    );
    let yml = write(&dir, "short.YML", format!("{base}negate: 0\n").as_bytes());
    assert_eq!(load_map_file(&yml, 1.0).unwrap().occupied(), TRINARY, "*.YML is a ROS map too");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn malformed_yaml_is_a_clear_error() {
    let dir = folder("malformed");
    let good = "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n\
                occupied_thresh: 0.65\nfree_thresh: 0.196\n";
    let cases = [
        (good.replace("[0, 0, 0]", "[0, 0"), "YAML syntax error at line"),
        (good.replace("m.pgm", "'m.pgm"), "YAML syntax error"),
        (format!("{good}image: m.pgm\n"), "key `image` is given twice"),
        ("- image: m.pgm\n- resolution: 0.05\n".to_owned(), "holds a YAML list, not a mapping"),
        ("just one line of text\n".to_owned(), "holds a single YAML value, not a mapping"),
        ("# only a comment\n".to_owned(), "holds no YAML document"),
        (good.replace("origin: [0, 0, 0]", "origin: {x: 0, y: 0}"), "key `origin` must be a list"),
        (good.replace("[0, 0, 0]", "[[0], 0, 0]"), "key `origin` must be a list of numbers"),
        (good.replace("image: m.pgm", "image: [m.pgm]"), "key `image` must be a single value"),
        (good.replace("image: m.pgm", "image: ~"), "missing required key `image`"),
    ];
    for (i, (text, want)) in cases.iter().enumerate() {
        let yaml = write(&dir, &format!("bad{i}.yaml"), text.as_bytes());
        let got = map_error(load_map_file(&yaml, 1.0).unwrap_err());
        assert!(got.contains(want), "case {i}: expected an error containing `{want}`, got `{got}`");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn alias_bombs_stop_at_the_node_cap() {
    let dir = folder("bomb");
    // Each line doubles the previous: 2^30 nodes if expanded in full.
    let mut text = String::from("a0: &a0 [x, x]\n");
    for i in 1..30 {
        writeln!(text, "a{i}: &a{i} [*a{p}, *a{p}]", p = i - 1).unwrap();
    }
    text.push_str("image: m.pgm\n");
    let yaml = write(&dir, "bomb.yaml", text.as_bytes());
    let started = std::time::Instant::now();
    let got = map_error(load_map_file(&yaml, 1.0).unwrap_err());
    assert!(got.contains("more than 10000 YAML nodes"), "expected the node cap, got `{got}`");
    assert!(started.elapsed().as_secs() < 5, "the cap stops the work early");
    let deep = format!("{}{}", "[".repeat(40), "]".repeat(40));
    let yaml = write(&dir, "deep.yaml", deep.as_bytes());
    let got = map_error(load_map_file(&yaml, 1.0).unwrap_err());
    assert!(got.contains("nested more than 32 deep"), "expected the depth cap, got `{got}`");
    // Far deeper: the parser's own limit on flow nesting comes first.
    let deeper = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
    let yaml = write(&dir, "deeper.yaml", deeper.as_bytes());
    let got = map_error(load_map_file(&yaml, 1.0).unwrap_err());
    assert!(got.contains("recursion limit"), "expected the parser's nesting limit, got `{got}`");
    let mut block = String::new();
    for i in 0..40 {
        writeln!(block, "{}k{i}:", " ".repeat(i)).unwrap();
    }
    let yaml = write(&dir, "block.yaml", block.as_bytes());
    let got = map_error(load_map_file(&yaml, 1.0).unwrap_err());
    assert!(got.contains("nested more than 32 deep"), "expected the depth cap, got `{got}`");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_missing_image_names_the_yaml_and_its_image_key() {
    let dir = folder("missing");
    let yaml = write(
        &dir,
        "office.yaml",
        b"image: nothere.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n\
          occupied_thresh: 0.65\nfree_thresh: 0.196\n",
    );
    match load_map_file(&yaml, 1.0).unwrap_err() {
        CoreError::NotFound { what } => {
            assert!(what.contains("office.yaml"), "expected the YAML named, got `{what}`");
            assert!(what.contains("key `image`"), "expected the key named, got `{what}`");
            assert!(what.contains("nothere.pgm"), "expected the image named, got `{what}`");
        }
        other => panic!("expected a not-found error, got {other}"),
    }
    let _ = std::fs::remove_dir_all(dir);
}
