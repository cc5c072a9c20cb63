//! Helpers shared by the integration tests: worlds with a known answer for the episode tests
//! of several robots, and fresh folders of map files for the map-file tests.

// Each test crate uses part of this module.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use env_core::world::{save_pgm, GroundTruth};
use env_core::{Config, GridSpec};

/// Cell side of the boxed worlds, metres.
const RES: f64 = 0.05;

/// A 6 × 4 m box with walls 4 cells thick; with `divided`, a wall 8 cells thick at x = 3 m
/// seals it into two rooms.
pub fn boxed_world(divided: bool) -> GroundTruth {
    let (w, h) = (120, 80);
    let spec = GridSpec::new(w, h, RES, [0.0, 0.0]).unwrap();
    let mut truth = GroundTruth::filled(spec, false);
    for iy in 0..h {
        for ix in 0..w {
            let border = ix < 4 || iy < 4 || ix >= w - 4 || iy >= h - 4;
            let divider = divided && (56..64).contains(&ix);
            truth.set_occupied(ix, iy, border || divider);
        }
    }
    truth
}

/// Two robots at `spawn` on `truth` (written as a PGM named `name` in a folder of this test
/// process), noise-free lidar, plus `extra` TOML.
pub fn file_config(truth: &GroundTruth, name: &str, spawn: [[f64; 3]; 2], extra: &str) -> Config {
    let dir = std::env::temp_dir().join(format!("env_core_tests_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path: PathBuf = dir.join(format!("{name}.pgm"));
    save_pgm(truth, &path).unwrap();
    let text = format!(
        "[world]\ngenerator = \"file\"\nmap_file = {:?}\nresolution = {RES}\n\
         [robot]\ncount = 2\nspawn = {spawn:?}\n[lidar]\nnoise_std = 0.0\n{extra}",
        path.to_str().unwrap()
    );
    Config::builtin("office", Some(text.parse().unwrap())).unwrap()
}

/// A fresh, empty folder `frontier-gym-{prefix}-{name}-{pid}` in the temporary directory (tests
/// run in parallel, so each names its own).
pub fn fresh_dir(prefix: &str, name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("frontier-gym-{prefix}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `bytes` to `dir/name` and returns the path.
pub fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}
