//! Bug: a map folder read outside itself. A dataset folder (`world.generator = "dataset"`)
//! holding a symbolic link `x.pgm -> /outside/private.pgm`, or to `/etc/passwd`, listed the
//! link as a map and played (opened) the file outside the folder, although a ROS YAML's image
//! may not leave the YAML's folder. Every entry must now resolve inside the folder: a link out
//! is refused, naming the entry, when the folder is listed.
#![cfg(unix)]

use std::os::unix::fs::symlink;
use std::path::{Path, PathBuf};

use env_core::world::{map_names, save_pgm, save_ros_map, split_names, GroundTruth, MapSplit};
use env_core::{Config, CoreError, GridSpec, Sim};

/// A fresh `maps/` folder holding one ROS map `a.yaml` (+ `a.pgm`), and an `outside/` folder
/// beside it holding `private.pgm` and `private.yaml` (+ its image).
fn folders(name: &str) -> (PathBuf, PathBuf) {
    let root =
        std::env::temp_dir().join(format!("frontier-gym-links-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let (maps, outside) = (root.join("maps"), root.join("outside"));
    std::fs::create_dir_all(&maps).unwrap();
    std::fs::create_dir_all(&outside).unwrap();
    save_ros_map(&room(), &maps.join("a.yaml")).unwrap();
    save_pgm(&room(), &outside.join("private.pgm")).unwrap();
    save_ros_map(&room(), &outside.join("private_map.yaml")).unwrap();
    (maps, outside)
}

/// A 60 × 60 room with a wall border, 0.1 m cells.
fn room() -> GroundTruth {
    let spec = GridSpec::new(60, 60, 0.1, [0.0, 0.0]).unwrap();
    let mut gt = GroundTruth::filled(spec, false);
    for i in 0..60 {
        for (x, y) in [(i, 0), (i, 59), (0, i), (59, i)] {
            gt.set_occupied(x, y, true);
        }
    }
    gt
}

/// The map-file error of listing `maps`, with the entry it names.
fn refusal(maps: &Path) -> (PathBuf, String) {
    match map_names(maps, false) {
        Err(CoreError::MapFile { path, message }) => (path, message),
        Err(other) => panic!("expected a map file error, got {other}"),
        Ok(names) => panic!("expected the folder refused, got the maps {names:?}"),
    }
}

#[test]
fn a_link_to_a_file_outside_the_folder_is_refused() {
    let (maps, outside) = folders("pgm");
    symlink(outside.join("private.pgm"), maps.join("x.pgm")).unwrap();
    let (path, message) = refusal(&maps);
    assert_eq!(path, maps.join("x.pgm"), "expected the error to name the entry");
    assert!(message.contains("outside the map folder"), "expected the rule, got `{message}`");
    let e = split_names(&maps, MapSplit::All, 0.2, false).unwrap_err();
    assert!(matches!(e, CoreError::MapFile { .. }), "the split is refused too: {e}");
    // The simulator of such a folder is not built: it would have played the outside file.
    let toml = format!(
        "[world]\ngenerator = \"dataset\"\nmap_dir = {:?}\nsplit = \"all\"\n",
        maps.display().to_string()
    );
    let config = Config::from_toml_str(&toml, "test", None).unwrap();
    let e = Sim::new(config).unwrap_err().to_string();
    assert!(e.contains("x.pgm") && e.contains("outside the map folder"), "{e}");
}

#[test]
fn a_link_to_a_system_file_is_refused() {
    let (maps, _) = folders("passwd");
    let target = Path::new("/etc/passwd");
    if !target.exists() {
        return;
    }
    symlink(target, maps.join("passwd.pgm")).unwrap();
    let (path, message) = refusal(&maps);
    assert_eq!(path, maps.join("passwd.pgm"), "expected the error to name the entry");
    assert!(!message.contains("root:"), "expected no content of the file, got `{message}`");
}

#[test]
fn a_yaml_linked_out_or_with_its_image_linked_out_is_refused() {
    let (maps, outside) = folders("yaml");
    symlink(outside.join("private_map.yaml"), maps.join("b.yaml")).unwrap();
    let (path, _) = refusal(&maps);
    assert_eq!(path, maps.join("b.yaml"), "a YAML that links out is refused by its name");
    std::fs::remove_file(maps.join("b.yaml")).unwrap();
    // A YAML of the folder whose image is a link out: the YAML rule refuses it.
    std::fs::write(
        maps.join("c.yaml"),
        "image: c.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\n\
         free_thresh: 0.196\n",
    )
    .unwrap();
    symlink(outside.join("private.pgm"), maps.join("c.pgm")).unwrap();
    let (path, message) = refusal(&maps);
    assert!(path.ends_with("c.yaml") || path.ends_with("c.pgm"), "names the map: {path:?}");
    assert!(message.contains("outside"), "expected the containment rule, got `{message}`");
}

#[test]
fn links_between_files_of_the_folder_still_work() {
    let (maps, _) = folders("inside");
    std::fs::create_dir(maps.join("raw")).unwrap();
    save_pgm(&room(), &maps.join("raw").join("r.pgm")).unwrap();
    symlink(maps.join("raw").join("r.pgm"), maps.join("r.pgm")).unwrap();
    symlink("a.yaml", maps.join("a_again.yaml")).unwrap();
    assert_eq!(
        map_names(&maps, false).unwrap(),
        ["a.yaml", "a_again.yaml", "r.pgm"],
        "links that stay inside the folder are maps as before"
    );
    // The folder itself may be a link.
    let alias = maps.with_file_name("maps_link");
    symlink(&maps, &alias).unwrap();
    assert_eq!(map_names(&alias, false).unwrap().len(), 3, "a linked folder lists the same maps");
}
