//! Regression: the explorable area was the free space 4-connected to the spawn, so a pocket no
//! robot enters and no beam reaches counted, and its frontier kept an episode alive to the
//! budget (the episode side is `agents/tests/unobservable_frontier.rs`).
//!
//! A room with an L-shaped slot in its east wall, narrower than the robot: lines of sight from
//! the room enter the slot's first leg but not the leg that turns north, which is therefore
//! not explorable.

use env_core::world::{save_pgm, GroundTruth};
use env_core::{Config, GridSpec, Sim};

/// A 3 × 3 m room (0.05 m cells) with an L-slot 5 cells wide: east 0.6 m from the middle of
/// the east wall, then north 0.6 m. Saved as a PGM; the path.
pub fn room_with_l_slot() -> std::path::PathBuf {
    let (w, h) = (80, 70);
    let spec = GridSpec::new(w, h, 0.05, [0.0, 0.0]).unwrap();
    let mut truth = GroundTruth::filled(spec, true);
    for iy in 5..65 {
        for ix in 5..65 {
            truth.set_occupied(ix, iy, false);
        }
    }
    // First leg: rows 33..38, from the wall (x 65) to x 77; second leg: x 72..77, rows 38..50.
    for iy in 33..38 {
        for ix in 65..77 {
            truth.set_occupied(ix, iy, false);
        }
    }
    for iy in 38..50 {
        for ix in 72..77 {
            truth.set_occupied(ix, iy, false);
        }
    }
    let dir = std::env::temp_dir().join(format!("env_core_l_slot_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("l_slot.pgm");
    save_pgm(&truth, &path).unwrap();
    path
}

#[test]
fn the_leg_no_line_of_sight_enters_is_not_explorable() {
    let text = format!(
        "[world]\ngenerator = \"file\"\nmap_file = {:?}\nresolution = 0.05\n\
         [robot]\nradius = 0.2\nspawn = [[1.75, 1.75, 0.0]]\n[lidar]\nnoise_std = 0.0\n\
         [episode]\nexplored_threshold = 0.0\n",
        room_with_l_slot().to_str().unwrap()
    );
    let config = Config::builtin("office", Some(text.parse().unwrap())).unwrap();
    let mut sim = Sim::new(config).unwrap();
    sim.reset(0).unwrap();
    let spec = sim.truth().spec();
    let explorable = sim.explorable().to_vec();
    // The far end of the north leg is free but hidden from every pose in the room.
    let hidden = spec.index(74, 47);
    assert!(
        !sim.truth().occupied()[hidden] && !explorable[hidden],
        "the hidden leg is not explorable"
    );
    let visible = spec.index(68, 35);
    assert!(explorable[visible], "the slot's first leg is seen from the room");
    // Only free cells: the explored fraction counts what a scan can learn.
    assert!(explorable.iter().zip(sim.truth().occupied()).all(|(&e, &o)| !(e && o)));
}
