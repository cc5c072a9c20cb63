//! Bug: map-file errors quoted the file's content. The flat YAML reader put lines and values in
//! its errors, so a "map" that is a link to a secret text file answered with the secret (a
//! `MapFileError` ending in "got SECRET-TOKEN-…"), and the PGM reader did the same with header
//! and pixel tokens. Errors now name the file, the key and the problem; the one value shown
//! (the name of a missing image) is cut to 60 characters. Also: a YAML `resolution: 1e300` gave
//! a 300-digit number blamed on `world.resolution`, `resolution: 1e-300` a spawn-clearance
//! error, and an origin beyond 10⁹ m was reported against the image instead of the YAML.

use std::path::{Path, PathBuf};

use env_core::world::{load_map_file, load_resampled};
use env_core::CoreError;

mod common;
use common::write;

const SECRET: &str = "SECRET-TOKEN-7f3a9c";

fn folder(name: &str) -> PathBuf {
    let dir = common::fresh_dir("noquote", name);
    write(&dir, "m.pgm", b"P2 2 1 255\n0 255\n");
    dir
}

const GOOD: &str = "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n\
                    occupied_thresh: 0.65\nfree_thresh: 0.196\n";

/// The whole text of the error of loading `path` (as a user sees it).
fn error_text(path: &Path) -> String {
    load_map_file(path, 0.05).expect_err("expected the load to fail").to_string()
}

#[test]
fn yaml_errors_never_quote_the_yaml() {
    let dir = folder("yaml");
    let cases = [
        SECRET.to_owned(),
        format!("{SECRET}: 1\n"),
        format!("password: {SECRET}\n"),
        format!("{SECRET}\n  - broken: [\n"),
        GOOD.replace("0.05", SECRET),
        GOOD.replace("[0, 0, 0]", &format!("[{SECRET}, 0, 0]")),
        GOOD.replace("[0, 0, 0]", &format!("'{SECRET}'")),
        GOOD.replace("negate: 0", &format!("negate: {SECRET}")),
        GOOD.replace("0.65", SECRET),
        format!("{GOOD}mode: {SECRET}\n"),
        GOOD.replace("m.pgm", &format!("/{SECRET}.pgm")),
        GOOD.replace("m.pgm", &format!("../{SECRET}.pgm")),
        GOOD.replace("image: m.pgm", &format!("image: [{SECRET}]")),
    ];
    for (i, text) in cases.iter().enumerate() {
        let yaml = write(&dir, &format!("case{i}.yaml"), text.as_bytes());
        let message = error_text(&yaml);
        assert!(!message.contains("SECRET"), "case {i}: expected no file content in `{message}`");
        assert!(message.contains(&format!("case{i}.yaml")), "case {i}: expected the file named");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[cfg(unix)]
#[test]
fn a_yaml_linked_to_a_secret_file_does_not_reveal_it() {
    let dir = folder("link");
    let secret = write(&dir, "secret.txt", format!("{SECRET}\nline two: {SECRET}\n").as_bytes());
    let yaml = dir.join("map.yaml");
    std::os::unix::fs::symlink(&secret, &yaml).unwrap();
    let message = error_text(&yaml);
    assert!(!message.contains("SECRET"), "expected no file content in `{message}`");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn pgm_errors_never_quote_the_image() {
    let dir = folder("pgm");
    let cases: [&[u8]; 4] = [
        b"P2 SECRET-TOKEN 2 255\n",
        b"P5 3 SECRET-TOKEN 255\n",
        b"P2 3 2 SECRET\n",
        b"P2 2 1 255\n0 SECRET-TOKEN\n",
    ];
    for (i, bytes) in cases.iter().enumerate() {
        let p = write(&dir, &format!("case{i}.pgm"), bytes);
        let message = error_text(&p);
        assert!(!message.contains("SECRET"), "case {i}: expected no file content in `{message}`");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_huge_resolution_names_the_yaml_key_briefly() {
    let dir = folder("huge");
    let yaml = write(&dir, "m.yaml", GOOD.replace("0.05", "1e300").as_bytes());
    for err in
        [load_map_file(&yaml, 0.05).unwrap_err(), load_resampled(&yaml, 0.05, 0.05).unwrap_err()]
    {
        let message = err.to_string();
        assert!(matches!(err, CoreError::MapFile { .. }), "expected a map file error: {message}");
        assert!(message.contains("key `resolution`"), "expected the key named: {message}");
        assert!(
            message.contains("[0.0001, 100] metres per pixel"),
            "expected the range: {message}"
        );
        assert!(message.contains("got 1e300"), "expected the value in short: {message}");
        assert!(!message.contains("world.resolution"), "not the scenario's field: {message}");
        assert!(message.len() < 300, "expected a short message, got {} bytes", message.len());
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_tiny_resolution_names_the_key_and_the_range() {
    let dir = folder("tiny");
    for (i, value) in ["1e-300", "0", "-0.05", "0.00009", "100.5"].iter().enumerate() {
        let yaml = write(&dir, &format!("m{i}.yaml"), GOOD.replace("0.05", value).as_bytes());
        let message = load_resampled(&yaml, 0.05, 0.05).unwrap_err().to_string();
        assert!(
            message.contains("key `resolution` must be in [0.0001, 100] metres per pixel"),
            "{value}: expected the key and its range, got `{message}`"
        );
    }
    for value in ["0.0001", "100"] {
        let yaml = write(&dir, "edge.yaml", GOOD.replace("0.05", value).as_bytes());
        assert!(load_map_file(&yaml, 0.05).is_ok(), "{value} m per pixel is in the range");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_far_origin_names_the_yaml_origin() {
    let dir = folder("origin");
    for origin in ["[2e9, 0, 0]", "[0, -1.5e9, 0]", "[1e300, 1e300, 0]"] {
        let yaml = write(&dir, "m.yaml", GOOD.replace("[0, 0, 0]", origin).as_bytes());
        match load_map_file(&yaml, 0.05).unwrap_err() {
            CoreError::MapFile { path, message } => {
                assert_eq!(path, yaml, "{origin}: expected the YAML blamed, not its image");
                assert!(
                    message.contains("key `origin`") && message.contains("1e9 m"),
                    "{origin}: expected the key and the bound, got `{message}`"
                );
                assert!(message.len() < 200, "{origin}: expected a short message: `{message}`");
            }
            other => panic!("{origin}: expected a map file error, got {other}"),
        }
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_missing_image_shows_its_name_cut_short() {
    let dir = folder("long");
    let long = format!("{}.pgm", "a".repeat(100));
    let yaml = write(&dir, "m.yaml", GOOD.replace("m.pgm", &long).as_bytes());
    match load_map_file(&yaml, 0.05).unwrap_err() {
        CoreError::NotFound { what } => {
            assert!(what.contains(&"a".repeat(60)), "expected the start of the name: `{what}`");
            assert!(!what.contains(&"a".repeat(61)), "expected the name cut at 60: `{what}`");
            assert!(what.contains('…'), "expected the cut marked: `{what}`");
        }
        other => panic!("expected a not-found error, got {other}"),
    }
    let _ = std::fs::remove_dir_all(dir);
}
