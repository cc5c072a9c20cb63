//! Regression: a frontier no reachable pose can observe kept an episode alive to its budget,
//! and the baselines parked beside it; a frontier no robot reaches was never looked at.
//!
//! A room with an L-shaped slot in its east wall, narrower than the robot: lines of sight from
//! the room enter the slot's first leg, at angles from beside its mouth, but never the leg that
//! turns north. The baselines look into the slot from where they can (the goal has no
//! traversable block near it: `PlanningGrid::view_block`), and the episode ends by "no frontier
//! left" with the cluster at the turn still on the map: it borders only cells outside the
//! explorable area.

use agents::{Choice, FrontierTeam, Utility};
use env_core::sim::EndReason;
use env_core::world::{save_pgm, GroundTruth};
use env_core::{Config, GridSpec, Sim};

/// A 3 × 3 m room (0.05 m cells) with an L-slot 5 cells wide: east 0.6 m from the middle of
/// the east wall, then north 0.6 m. Saved as a PGM; the path.
fn room_with_l_slot() -> std::path::PathBuf {
    let (w, h) = (80, 70);
    let spec = GridSpec::new(w, h, 0.05, [0.0, 0.0]).unwrap();
    let mut truth = GroundTruth::filled(spec, true);
    let mut open = |xs: std::ops::Range<usize>, ys: std::ops::Range<usize>| {
        for iy in ys {
            for ix in xs.clone() {
                truth.set_occupied(ix, iy, false);
            }
        }
    };
    open(5..65, 5..65);
    open(65..77, 33..38);
    open(72..77, 38..50);
    let dir = std::env::temp_dir().join(format!("agents_l_slot_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("l_slot.pgm");
    save_pgm(&truth, &path).unwrap();
    path
}

#[test]
fn the_baselines_end_the_episode_with_only_unobservable_frontiers_left() {
    let text = format!(
        "[world]\ngenerator = \"file\"\nmap_file = {:?}\nresolution = 0.05\n\
         [robot]\nradius = 0.2\nspawn = [[1.0, 1.0, 0.0]]\n[lidar]\nnoise_std = 0.0\n\
         [episode]\nexplored_threshold = 0.0\nmax_steps = 3000\n",
        room_with_l_slot().to_str().unwrap()
    );
    for (name, choice) in
        [("nearest", Choice::Nearest), ("utility n=1", Choice::Utility(Utility::Power { n: 1.0 }))]
    {
        let config = Config::builtin("office", Some(text.parse().unwrap())).unwrap();
        let mut sim = Sim::new(config).unwrap();
        sim.reset(0).unwrap();
        let mut team = FrontierTeam::new(choice);
        let mut end = None;
        for step in 0..3000u32 {
            let actions = team.act(&sim.view());
            let r = sim.step(&actions).unwrap();
            if r.terminated || r.truncated {
                end = Some((step, r));
                break;
            }
        }
        let (step, r) = end.expect("the episode ends within its budget");
        assert_eq!(r.info.end_reason, EndReason::NoFrontierLeft, "{name}: ended at step {step}");
        assert!(
            r.info.frontier_clusters > 0,
            "{name}: the slot's cluster is on the map at step {step}"
        );
        assert!(
            r.info.explored_fraction > 0.99,
            "{name}: explored {} at step {step}",
            r.info.explored_fraction
        );
        assert!(
            r.info.total_collisions * 100 <= u64::from(step + 1),
            "{name}: {} collision steps in {}",
            r.info.total_collisions,
            step + 1
        );
    }
}
