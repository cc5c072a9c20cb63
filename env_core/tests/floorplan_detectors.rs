//! Every exact detector equals the definition after every step on floor plans: rotated rooms,
//! thick slanted and staircase walls, one-cell slits and dead ends (the shapes of real building
//! maps, where frontier cells that touch the seen space only at a corner used to appear).

use env_core::frontier::reference_cells;
use env_core::map::CellState;
use env_core::sim::Action;
use env_core::{Config, Sim};

/// The incremental exact backends (`naive` is the definition's own scan).
const EXACT: [&str; 5] = ["local", "wfd", "wfd_inc", "wfd_ip", "ffd"];

fn config(detector: &str, resolution: f64, noise: f64) -> Config {
    let text = format!(
        "[world]\ngenerator = \"floorplan\"\nwidth = 14.0\nheight = 10.0\nresolution = {resolution}\n\
         [lidar]\nbeams = 180\nmax_range = 5.0\nnoise_std = {noise}\n\
         [frontier]\ndetector = \"{detector}\"\n\
         [episode]\nend_without_frontiers = false\nexplored_threshold = 1.0\n"
    );
    Config::builtin("office", Some(text.parse().unwrap())).unwrap()
}

fn action(t: u32) -> Action {
    let t = f64::from(t);
    Action::Velocity([if (t / 29.0).sin() > -0.7 { 1.0 } else { -0.5 }, (t * 0.11).sin()])
}

#[test]
fn exact_detectors_equal_the_definition_on_floor_plans() {
    for (seed, resolution, noise) in [(1, 0.05, 0.0), (2, 0.05, 0.02), (3, 0.025, 0.01)] {
        for detector in EXACT {
            let mut sim = Sim::new(config(detector, resolution, noise)).unwrap();
            sim.reset(seed).unwrap();
            for t in 0..90 {
                sim.step(&[action(t)]).unwrap();
                let want = reference_cells(sim.belief());
                assert_eq!(
                    sim.frontier().sorted(),
                    want,
                    "{detector}, floor plan {seed} at {resolution} m: frontier set at step {t}"
                );
            }
        }
    }
}

#[test]
fn no_frontier_cell_touches_free_space_only_at_a_corner() {
    // The definition the detectors follow: an unknown cell is a frontier cell only with a free
    // edge-neighbour, so a wall cell meeting the seen space at a corner is not one.
    let mut sim = Sim::new(config("ffd", 0.05, 0.0)).unwrap();
    sim.reset(4).unwrap();
    let mut corner_only_seen = 0;
    for t in 0..200 {
        sim.step(&[action(t)]).unwrap();
        let b = sim.belief();
        let spec = *b.spec();
        for i in 0..spec.len() {
            let (ix, iy) = spec.cell(i);
            if b.state_at(ix, iy) != CellState::Unknown {
                continue;
            }
            let edge = spec.neighbors4(ix, iy).any(|(x, y)| b.is_free(x, y));
            let corner = spec.neighbors8(ix, iy).any(|(x, y)| b.is_free(x, y));
            corner_only_seen += usize::from(corner && !edge);
            assert_eq!(sim.frontier().contains(i), edge, "cell ({ix}, {iy}) at step {t}");
        }
    }
    assert!(corner_only_seen > 0, "the floor plan never showed a corner-only unknown cell");
}
