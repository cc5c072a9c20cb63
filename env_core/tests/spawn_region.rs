//! Random spawns on map files land in the largest region a robot can move in: on a building
//! bitmap without unknown grey (a closed room and the outdoors are free space too) every robot
//! of every seed starts in the building, printed labels and all; generated worlds and explicit
//! poses are as before; `robot.spawn_region = "anywhere"` draws anywhere free.

use std::path::{Path, PathBuf};

use env_core::world::{save_ros_map, GroundTruth};
use env_core::{Config, GridSpec, Sim};

const RES: f64 = 0.05;

/// Sets the cells of the rectangle `[x0, x1) × [y0, y1)` (metres) to `wall`.
fn paint(truth: &mut GroundTruth, [x0, y0, x1, y1]: [f64; 4], wall: bool) {
    let cell = |v: f64| {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let c = (v / RES).round() as usize;
        c
    };
    for iy in cell(y0)..cell(y1) {
        for ix in cell(x0)..cell(x1) {
            truth.set_occupied(ix, iy, wall);
        }
    }
}

/// A 26 × 16 m floor as a building bitmap is drawn: white outside and in, no grey. The
/// building (x 0.5–25.5 m, y 2–15.5 m, walls 0.2 m) has a corridor wall with two doors and, in
/// its north-east corner, a closed 7 × 7 m room without a door; outside, a 2 m strip along the
/// south and a 0.5 m margin around. Printed labels (letters of 0.05–0.1 m strokes, rings
/// among them) stand in the rooms, the closed room and outdoors.
fn building() -> GroundTruth {
    let spec = GridSpec::new(520, 320, RES, [0.0, 0.0]).unwrap();
    let mut t = GroundTruth::filled(spec, false);
    // Outer walls.
    paint(&mut t, [0.5, 2.0, 25.5, 2.2], true);
    paint(&mut t, [0.5, 15.3, 25.5, 15.5], true);
    paint(&mut t, [0.5, 2.0, 0.7, 15.5], true);
    paint(&mut t, [25.3, 2.0, 25.5, 15.5], true);
    // The corridor wall at y = 8.1 m with doors at x 3–4 m and 12–13 m.
    paint(&mut t, [0.7, 8.1, 18.3, 8.3], true);
    paint(&mut t, [3.0, 8.1, 4.0, 8.3], false);
    paint(&mut t, [12.0, 8.1, 13.0, 8.3], false);
    // The closed room: x 18.3–25.3 m, y 8.3–15.3 m.
    paint(&mut t, [18.1, 8.1, 25.3, 8.3], true);
    paint(&mut t, [18.1, 8.1, 18.3, 15.3], true);
    for [x, y] in [[2.0, 4.0], [9.0, 11.0], [15.0, 5.0], [20.0, 12.0], [6.0, 0.8], [22.0, 1.0]] {
        label(&mut t, x, y);
    }
    t
}

/// "ROOM 0": six letters 0.25 × 0.4 m from (x, y), strokes one or two cells wide.
fn label(t: &mut GroundTruth, x: f64, y: f64) {
    for k in 0..6 {
        let x0 = x + 0.35 * f64::from(k);
        if k == 4 {
            continue; // the space
        }
        // A ring (O, 0, the bowl of R): four strokes round a pocket.
        paint(t, [x0, y, x0 + 0.25, y + 0.05], true);
        paint(t, [x0, y + 0.35, x0 + 0.25, y + 0.4], true);
        paint(t, [x0, y, x0 + 0.1, y + 0.4], true);
        paint(t, [x0 + 0.2, y, x0 + 0.25, y + 0.4], true);
    }
}

/// Inside the building and outside the closed room, where the largest region lies.
fn in_building(p: [f64; 3]) -> bool {
    let inside = (0.7..25.3).contains(&p[0]) && (2.2..15.3).contains(&p[1]);
    inside && !(p[0] >= 18.1 && p[1] >= 8.1)
}

fn folder(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("env_core_spawn_{}_{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn file_config(yaml: &Path, extra: &str) -> Config {
    let text = format!(
        "[world]\ngenerator = \"file\"\nmap_file = {:?}\nresolution = {RES}\n{extra}",
        yaml.to_str().unwrap()
    );
    Config::builtin("office", Some(text.parse().unwrap())).unwrap()
}

#[test]
fn every_robot_of_every_seed_spawns_in_the_building() {
    let yaml = folder("file").join("floor.yaml");
    save_ros_map(&building(), &yaml).unwrap();
    let mut sim =
        Sim::new(file_config(&yaml, "[robot]\ncount = 3\nspawn = [\"random\"]\n")).unwrap();
    for seed in 0..300 {
        sim.reset(seed).unwrap();
        for (i, &p) in sim.poses().iter().enumerate() {
            assert!(in_building(p), "seed {seed}: robot {i} at {p:?}");
        }
        // One region: every robot's cell is explorable from every other's.
        let spec = sim.truth().spec();
        for p in sim.poses() {
            let (ix, iy) = spec.world_to_cell(p[0], p[1]).unwrap();
            assert!(sim.explorable()[spec.index(ix, iy)]);
        }
    }
    // The same seed, the same spawns (the region is kept, not redrawn).
    sim.reset(17).unwrap();
    let a = sim.poses().to_vec();
    let mut other = Sim::new(file_config(&yaml, "[robot]\ncount = 3\n")).unwrap();
    other.reset(17).unwrap();
    assert_eq!(a, other.poses());
}

#[test]
fn anywhere_draws_outdoors_and_in_the_closed_room_too() {
    let yaml = folder("anywhere").join("floor.yaml");
    save_ros_map(&building(), &yaml).unwrap();
    let config = file_config(&yaml, "[robot]\nspawn_region = \"anywhere\"\n");
    let mut sim = Sim::new(config).unwrap();
    let outside = (0..300)
        .filter(|&seed| {
            sim.reset(seed).unwrap();
            !in_building(sim.poses()[0])
        })
        .count();
    // Outdoors and the closed room are a third of the free area.
    assert!(outside > 30, "{outside} of 300 spawns outside the building's region");
}

#[test]
fn a_dataset_world_spawns_in_the_building_and_explicit_poses_stay() {
    let dir = folder("dataset");
    for name in ["a", "b", "c", "d", "e"] {
        save_ros_map(&building(), &dir.join(format!("{name}.yaml"))).unwrap();
    }
    let text = format!(
        "[world]\ngenerator = \"dataset\"\nmap_dir = {:?}\nresolution = {RES}\n\
         test_fraction = 0.0\n[robot]\ncount = 2\n",
        dir.to_str().unwrap()
    );
    let mut sim =
        Sim::new(Config::builtin("office", Some(text.parse().unwrap())).unwrap()).unwrap();
    for seed in 0..100 {
        sim.reset(seed).unwrap();
        assert!(sim.poses().iter().all(|&p| in_building(p)), "seed {seed}: {:?}", sim.poses());
    }
    // A pose in the closed room is kept: explicit poses are not moved.
    let yaml = dir.join("a.yaml");
    let mut fixed = Sim::new(file_config(&yaml, "[robot]\nspawn = [[21.0, 11.0, 0.5]]\n")).unwrap();
    fixed.reset(3).unwrap();
    assert_eq!(fixed.poses(), [[21.0, 11.0, 0.5]]);
}

#[test]
fn a_map_where_no_robot_fits_says_so() {
    let spec = GridSpec::new(40, 40, RES, [0.0, 0.0]).unwrap();
    let mut t = GroundTruth::filled(spec, true);
    paint(&mut t, [0.5, 0.5, 1.5, 0.75], false); // a 0.25 m slot: no 0.2 m radius robot fits
    let yaml = folder("narrow").join("slot.yaml");
    save_ros_map(&t, &yaml).unwrap();
    let mut sim = Sim::new(file_config(&yaml, "")).unwrap();
    let e = sim.reset(0).unwrap_err().to_string();
    assert!(e.contains("robot.radius") && e.contains("fits nowhere"), "{e}");
}

/// The region's cost at reset (`cargo test -p env_core --test spawn_region -- --ignored
/// --nocapture`): building-like maps of 400 × 400 and 2000 × 2000 cells, the region alone and
/// the first and a later reset on the map file.
#[test]
#[ignore = "a measurement"]
fn the_region_costs_o_cells_at_the_first_reset_only() {
    for n in [400usize, 2000] {
        let spec = GridSpec::new(n, n, RES, [0.0, 0.0]).unwrap();
        let mut t = GroundTruth::filled(spec, false);
        // Rooms of 5 m behind walls of 0.2 m with 1 m doors, a closed room in one corner.
        #[allow(clippy::cast_precision_loss)]
        let side = n as f64 * RES;
        let mut x = 5.0;
        while x < side {
            paint(&mut t, [x, 0.0, x + 0.2, side], true);
            let mut y = 2.0;
            while y < side {
                paint(&mut t, [x, y, x + 0.2, y + 1.0], false);
                y += 5.0;
            }
            paint(&mut t, [0.0, x, side, x + 0.2], true);
            let mut y = 2.0;
            while y < side {
                paint(&mut t, [y, x, y + 1.0, x + 0.2], false);
                y += 5.0;
            }
            x += 5.0;
        }
        paint(&mut t, [0.0, 4.8, 5.0, 5.0], true);
        let start = std::time::Instant::now();
        let region = t.largest_clear_region(0.2);
        let alone = start.elapsed();
        let yaml = folder(&format!("cost{n}")).join("big.yaml");
        save_ros_map(&t, &yaml).unwrap();
        let mut sim = Sim::new(file_config(&yaml, "[lidar]\nbeams = 60\n")).unwrap();
        let start = std::time::Instant::now();
        sim.reset(1).unwrap();
        let first = start.elapsed();
        let start = std::time::Instant::now();
        sim.reset(2).unwrap();
        let later = start.elapsed();
        let mut anywhere = Sim::new(file_config(
            &yaml,
            "[lidar]\nbeams = 60\n[robot]\nspawn_region = \"anywhere\"\n",
        ))
        .unwrap();
        anywhere.reset(1).unwrap();
        let start = std::time::Instant::now();
        anywhere.reset(2).unwrap();
        let plain = start.elapsed();
        println!(
            "{n} × {n}: region {alone:?} ({} of {} cells, {} KiB); reset: first {first:?}, \
             later {later:?}, later with \"anywhere\" {plain:?}",
            region.len(),
            spec.len(),
            region.heap_bytes() / 1024
        );
    }
}
