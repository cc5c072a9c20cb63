//! A map folder with a few bad maps in it (a YAML naming a missing image, a damaged PGM): by
//! default the run stops, naming the map; with `world.skip_bad_maps` every reset plays a good
//! map, each bad one is recorded once with its error, and the same seed plays the same map. A
//! folder of `HouseExpo` plans (`*.json`) is a dataset too, its `manifest.json` never a map.

use std::path::Path;

use env_core::world::{map_names, save_ros_map, GroundTruth};
use env_core::{Config, GridSpec, Sim};

mod common;
use common::{fresh_dir, write};

/// A 3 × 3 m room at 0.05 m, walled.
fn room() -> GroundTruth {
    let spec = GridSpec::new(60, 60, 0.05, [0.0, 0.0]).unwrap();
    let mut truth = GroundTruth::filled(spec, false);
    for i in 0..60 {
        for j in [0, 1, 58, 59] {
            truth.set_occupied(i, j, true);
            truth.set_occupied(j, i, true);
        }
    }
    truth
}

/// Two good ROS maps, a YAML whose image is missing and a PGM that is not one.
fn folder(name: &str) -> std::path::PathBuf {
    let dir = fresh_dir("skip", name);
    save_ros_map(&room(), &dir.join("a_good.yaml")).unwrap();
    save_ros_map(&room(), &dir.join("d_good.yaml")).unwrap();
    write(&dir, "b_missing.yaml", "image: gone.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
    write(&dir, "c_damaged.pgm", b"P5 garbage");
    dir
}

fn config(dir: &Path, skip: bool) -> Config {
    let text = format!(
        "[world]\ngenerator = \"dataset\"\nmap_dir = {:?}\nresolution = 0.05\nskip_bad_maps = {skip}\n\
         [robot]\nradius = 0.15\n[lidar]\nmax_range = 3.0\nbeams = 90\n",
        dir.to_str().unwrap()
    );
    Config::builtin("office", Some(text.parse().unwrap())).unwrap()
}

fn name_of(path: Option<&Path>) -> String {
    path.and_then(Path::file_name).map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()
}

#[test]
fn without_the_option_a_bad_map_stops_the_run_and_is_named() {
    let dir = folder("off");
    let errors: Vec<String> = (0..40)
        .filter_map(|seed| {
            let mut sim = Sim::new(config(&dir, false)).ok()?;
            sim.reset(seed).err().map(|e| e.to_string())
        })
        .collect();
    assert!(!errors.is_empty(), "some of 40 seeds play a bad map, and that reset must fail");
    for e in &errors {
        assert!(
            e.contains("b_missing.yaml") || e.contains("c_damaged.pgm"),
            "the error must name the bad map: {e}"
        );
    }
    // A YAML that is not one stops the listing itself, before any episode.
    write(&dir, "e_not_yaml.yaml", "image: [unclosed");
    let e = Sim::new(config(&dir, false)).map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("e_not_yaml.yaml"), "the listing must name the YAML it cannot read: {e}");
    assert!(Sim::new(config(&dir, true)).is_ok(), "with the option the listing goes on");
}

#[test]
fn with_the_option_every_reset_plays_a_good_map_and_each_bad_one_is_recorded_once() {
    let dir = folder("on");
    let mut sim = Sim::new(config(&dir, true)).unwrap();
    let mut played = Vec::new();
    for seed in 0..40 {
        sim.reset(seed).unwrap_or_else(|e| panic!("reset {seed} must skip to a good map: {e}"));
        played.push(name_of(sim.map_file()));
    }
    assert!(
        played.iter().all(|n| n == "a_good.yaml" || n == "d_good.yaml"),
        "only good maps may play: {played:?}"
    );
    assert!(played.iter().any(|n| n == "d_good.yaml"), "the good map after the bad ones plays");
    let skipped: Vec<String> = sim.skipped_maps().iter().map(|(p, _)| name_of(Some(p))).collect();
    assert_eq!(skipped.len(), 2, "each bad map once: {skipped:?}");
    assert!(skipped.contains(&"b_missing.yaml".to_owned()));
    assert!(skipped.contains(&"c_damaged.pgm".to_owned()));
    for (path, error) in sim.skipped_maps() {
        assert!(error.contains(&*name_of(Some(path))), "the error names its map: {error}");
    }

    // The same seed plays the same map in a fresh simulator, whatever was skipped before.
    let mut again = Sim::new(config(&dir, true)).unwrap();
    for seed in (0..40).rev() {
        again.reset(seed).unwrap();
        let seed_index = usize::try_from(seed).unwrap();
        assert_eq!(name_of(again.map_file()), played[seed_index], "seed {seed} plays another map");
    }
}

#[test]
fn a_folder_of_bad_maps_only_is_an_error_that_says_so() {
    let dir = fresh_dir("skip", "all-bad");
    write(&dir, "x.pgm", b"P5 1 1 255\n");
    write(&dir, "y.png", b"not a png");
    let e = Sim::new(config(&dir, true)).map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("none of the 2 maps"), "the error must say no map loads: {e}");
    assert!(e.contains("world.skip_bad_maps"), "and name the option: {e}");
}

#[test]
fn houseexpo_plans_are_maps_of_a_folder_and_the_manifest_is_not() {
    let dir = fresh_dir("skip", "houseexpo");
    let plan = r#"{"id": "p", "room_num": 1, "bbox": {"min": [0, 0], "max": [4, 3]},
                   "verts": [[0, 0], [4, 0], [4, 3], [0, 3]], "room_category": {}}"#;
    write(&dir, "house_1.json", plan);
    write(&dir, "house_2.JSON", plan);
    write(&dir, "manifest.json", r#"{"maps": []}"#);
    assert_eq!(map_names(&dir, false).unwrap(), ["house_1.json", "house_2.JSON"]);
    let mut sim = Sim::new(config(&dir, false)).unwrap();
    for seed in 0..6 {
        sim.reset(seed).unwrap();
        assert!(name_of(sim.map_file()).starts_with("house_"), "seed {seed} plays a plan");
    }
    assert!(sim.skipped_maps().is_empty());
}

#[test]
fn the_image_of_a_yaml_that_cannot_be_read_is_not_a_map_of_its_own() {
    // With the option the broken YAML is listed (to be skipped when played); its PGM, which it
    // would have named, must not become a bare map at the wrong scale and origin.
    let dir = fresh_dir("skip", "stem");
    save_ros_map(&room(), &dir.join("a_good.yaml")).unwrap();
    save_ros_map(&room(), &dir.join("b_broken.yaml")).unwrap();
    write(&dir, "b_broken.yaml", "image: [unclosed");
    write(&dir, "c_bare.pgm", std::fs::read(dir.join("a_good.pgm")).unwrap());
    assert_eq!(map_names(&dir, true).unwrap(), ["a_good.yaml", "b_broken.yaml", "c_bare.pgm"]);
    assert!(map_names(&dir, false).is_err(), "without the option the listing names the YAML");
}
