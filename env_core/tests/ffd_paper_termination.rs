//! Regression: `ffd_paper`, inexact by design, ended cave episodes (seeds 3 and 4) at step 1
//! with "no frontier left" while the definition still had frontiers: termination read the
//! inexact backend's clusters. Termination now reads the definition's clusters (kept beside an
//! inexact backend), so `ffd_paper` ends an episode exactly when an exact backend would.

use env_core::frontier::{reference_cells, FrontierClusters, FrontierSet};
use env_core::map::BlockLevel;
use env_core::sim::Action;
use env_core::{Config, Sim};

fn config(detector: &str) -> Config {
    let text = format!(
        "[frontier]\ndetector = \"{detector}\"\n[episode]\nexplored_threshold = 1.0\n\
         max_steps = 120\n"
    );
    Config::builtin("cave", Some(text.parse().unwrap())).unwrap()
}

/// Clusters of the definition's frontier cells of `sim`'s belief, from scratch.
fn reference_clusters(sim: &Sim) -> usize {
    let b = sim.belief();
    let mut set = FrontierSet::new(b.spec().len());
    for c in reference_cells(b) {
        set.insert(c as usize);
    }
    let mut clusters = FrontierClusters::new(b.spec().len());
    clusters.rebuild(
        &set,
        b,
        b.blocks(BlockLevel::Gain),
        sim.config().gain_radius(),
        sim.config().frontier.min_cluster_cells,
    );
    clusters.as_slice().len()
}

fn action(t: u32) -> Action {
    let t = f64::from(t);
    Action::Velocity([0.6, (t * 0.11).sin() * 0.8])
}

#[test]
fn ffd_paper_never_ends_an_episode_while_the_definition_has_frontiers() {
    for seed in [3, 4] {
        let mut paper = Sim::new(config("ffd_paper")).unwrap();
        let mut exact = Sim::new(config("local")).unwrap();
        paper.reset(seed).unwrap();
        exact.reset(seed).unwrap();
        for t in 0..120 {
            let p = paper.step(&[action(t)]).unwrap();
            let e = exact.step(&[action(t)]).unwrap();
            let left = reference_clusters(&paper);
            assert!(
                !p.terminated || left == 0,
                "cave seed {seed}: ffd_paper terminated at step {t} with {left} clusters left"
            );
            assert_eq!(
                p.terminated, e.terminated,
                "cave seed {seed}: ffd_paper and local disagree on termination at step {t}"
            );
            if p.terminated || p.truncated {
                break;
            }
        }
    }
}
