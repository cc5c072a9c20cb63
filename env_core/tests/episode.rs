//! Whole-episode invariants of the step: incremental bookkeeping equals recomputation after
//! every step, the frontier set equals the definition, episodes replay bit for bit, and robots
//! stay out of walls.

use env_core::frontier::{reference_cells, FrontierClusters};
use env_core::map::BlockLevel;
use env_core::map::CellState;
use env_core::sim::{Action, StepResult};
use env_core::{Config, Sim};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn small(name: &str, extra: &str) -> Config {
    let text = format!("[world]\nwidth = 10.0\nheight = 10.0\n{extra}");
    Config::builtin(name, Some(text.parse().unwrap())).unwrap()
}

/// A fixed, wall-seeking action sequence: drive, turn, reverse now and then.
fn action(t: u32) -> Action {
    let t = f64::from(t);
    Action::Velocity([if (t / 37.0).sin() > -0.8 { 1.0 } else { -0.6 }, (t * 0.13).sin() * 0.9])
}

fn strip_times(mut r: StepResult) -> StepResult {
    r.info.times = env_core::sim::StageTimes::default();
    r
}

#[test]
fn bookkeeping_matches_recomputation_after_every_step() {
    const STEPS: u32 = 250;
    for (name, detector) in
        [("office", "local"), ("cave", "local"), ("open_field", "local"), ("office", "naive")]
    {
        let mut sim =
            Sim::new(small(name, &format!("[frontier]\ndetector = \"{detector}\"\n"))).unwrap();
        sim.reset(11).unwrap();
        let h0 = sim.belief().entropy_fixed();
        let mut reward_sum = 0.0;
        let mut explored = sim.info().explored_fraction;
        for t in 0..STEPS {
            let r = sim.step(&[action(t)]).unwrap();
            let b = sim.belief();
            assert_eq!(
                b.entropy_fixed(),
                b.recompute_entropy_fixed(),
                "{name}: entropy drifted at step {t}"
            );
            reward_sum += r.reward;
            assert!(
                r.info.explored_fraction >= explored,
                "{name}: explored fraction fell at step {t}"
            );
            explored = r.info.explored_fraction;

            let spec = *b.spec();
            let reference = reference_cells(b);
            assert_eq!(sim.frontier().sorted(), reference, "{name}: frontier set at step {t}");

            // The incrementally maintained clusters equal a rebuild from scratch.
            let mut fresh = FrontierClusters::new(spec.len());
            fresh.rebuild(
                sim.frontier(),
                b,
                b.blocks(BlockLevel::Gain),
                sim.config().gain_radius(),
                sim.config().frontier.min_cluster_cells,
            );
            assert_eq!(sim.clusters().as_slice(), fresh.as_slice(), "{name}: clusters at step {t}");

            // State counts equal a recount; every 10th and the last step (five O(map)
            // recounts), block counts of every size equal a recount of their blocks' cells.
            let mut counts = [0u64; 4];
            for i in 0..spec.len() {
                counts[b.state(i) as usize] += 1;
            }
            assert_eq!(b.state_counts(), counts, "{name}: state counts at step {t}");
            let done = r.terminated || r.truncated;
            for level in
                BlockLevel::ALL.into_iter().filter(|_| t % 10 == 9 || done || t + 1 == STEPS)
            {
                let blocks = b.blocks(level);
                let k = blocks.block_cells();
                let mut expected = vec![[0u32; 4]; blocks.blocks_x() * blocks.blocks_y()];
                for i in 0..spec.len() {
                    let (ix, iy) = spec.cell(i);
                    expected[(iy / k) * blocks.blocks_x() + ix / k][b.state(i) as usize] += 1;
                }
                let got: Vec<[u32; 4]> =
                    blocks.as_slice().iter().map(|c| CellState::ALL.map(|s| c.of(s))).collect();
                assert_eq!(got, expected, "{name}: block counts {level:?} at step {t}");
            }
            if done {
                break;
            }
        }
        let drop = env_core::map::entropy_difference_bits(h0, sim.belief().entropy_fixed())
            * sim.belief().spec().cell_area();
        assert!(
            (reward_sum - drop).abs() < 1e-9 * drop.abs().max(1.0),
            "{name}: rewards {reward_sum} vs drop {drop}"
        );
    }
}

#[test]
fn frontier_block_counts_follow_the_frontier_set() {
    let mut sim = Sim::new(small("office", "")).unwrap();
    sim.reset(3).unwrap();
    for t in 0..80 {
        sim.step(&[action(t)]).unwrap();
    }
    let b = sim.belief();
    let spec = *b.spec();
    for g in BlockLevel::ALL {
        let blocks = b.blocks(g);
        let k = blocks.block_cells();
        let mut expected = vec![0u32; blocks.blocks_x() * blocks.blocks_y()];
        for &c in sim.frontier().cells() {
            let (ix, iy) = spec.cell(c as usize);
            expected[(iy / k) * blocks.blocks_x() + ix / k] += 1;
        }
        let got: Vec<u32> = blocks.as_slice().iter().map(|c| c.frontier).collect();
        assert_eq!(got, expected, "frontier counts of block level {g:?}");
    }
}

#[test]
fn same_seed_same_episode_different_seed_different_episode() {
    let run = |seed: u64| {
        let mut sim = Sim::new(small("office", "")).unwrap();
        sim.reset(seed).unwrap();
        let mut out = vec![];
        for t in 0..120 {
            out.push(strip_times(sim.step(&[action(t)]).unwrap()));
            if sim.is_done() {
                break;
            }
        }
        (out, sim.belief().logodds().to_vec(), sim.poses().to_vec())
    };
    let a = run(42);
    let b = run(42);
    assert_eq!(a.0, b.0, "step results differ between identical runs");
    assert_eq!(a.1, b.1, "belief maps differ between identical runs");
    assert_eq!(a.2, b.2, "poses differ between identical runs");
    let c = run(43);
    assert_ne!(a.1, c.1, "different seeds gave the same map");
}

#[test]
fn every_detector_gives_the_same_observations() {
    let run = |detector: &str| {
        let mut sim =
            Sim::new(small("office", &format!("[frontier]\ndetector = \"{detector}\"\n"))).unwrap();
        sim.reset(8).unwrap();
        let mut obs = env_core::sim::Observation::default();
        let mut all = vec![];
        for t in 0..150 {
            let r = strip_times(sim.step(&[action(t)]).unwrap());
            sim.observe(0, &mut obs).unwrap();
            all.push((r, obs.clone()));
            if sim.is_done() {
                break;
            }
        }
        all
    };
    let naive = run("naive");
    let local = run("local");
    assert_eq!(naive.len(), local.len());
    for (t, (a, b)) in naive.iter().zip(&local).enumerate() {
        assert_eq!(a, b, "naive and local differ at step {t}");
    }
}

#[test]
fn robots_never_enter_walls_under_random_actions() {
    let mut sim = Sim::new(small("office", "")).unwrap();
    let radius = sim.config().robot.radius;
    let mut rng = Pcg64Mcg::seed_from_u64(0x2545_f491_4f6c_dd1d);
    let mut next = || rng.random_range(-1.0..1.0);
    let mut contacts = 0;
    for episode in 0..3 {
        sim.reset(episode).unwrap();
        for t in 0..1500 {
            let r = sim.step(&[Action::Velocity([next(), next()])]).unwrap();
            contacts += r.info.collisions;
            let [x, y, _] = sim.poses()[0];
            // Every cell whose centre lies well inside the disc must be free.
            assert!(
                sim.truth().is_clear(x, y, radius - 0.03),
                "episode {episode} step {t}: robot at ({x:.3}, {y:.3}) overlaps a wall"
            );
            if r.terminated || r.truncated {
                break;
            }
        }
    }
    // The check means something only if the robot was pushed against walls.
    assert!(contacts > 0, "random actions never brought the robot into contact with a wall");
}

#[test]
fn step_errors_are_reported_not_panicked() {
    let mut sim = Sim::new(small("office", "")).unwrap();
    let err = sim.step(&[Action::Velocity([0.0, 0.0])]).unwrap_err();
    assert!(err.to_string().contains("before reset"), "{err}");
    sim.reset(0).unwrap();
    let err = sim.step(&[Action::Velocity([f64::NAN, 0.0])]).unwrap_err();
    assert!(err.to_string().contains("non-finite"), "{err}");
    let err = sim.step(&[Action::Discrete(1)]).unwrap_err();
    assert!(err.to_string().contains("velocity"), "{err}");
    let err = sim.step(&[]).unwrap_err();
    assert!(err.to_string().contains("one action per robot"), "{err}");
}

#[test]
fn episode_ends_and_further_steps_are_refused() {
    let mut sim = Sim::new(small("office", "[episode]\nmax_steps = 4")).unwrap();
    sim.reset(0).unwrap();
    let mut last = None;
    for t in 0..4 {
        last = Some(sim.step(&[action(t)]).unwrap());
    }
    let last = last.unwrap();
    // Four steps of a 10 m office leave frontiers and unexplored space: truncation ends it.
    assert!(last.truncated && !last.terminated, "step 4 of 4: {last:?}");
    let err = sim.step(&[action(5)]).unwrap_err();
    assert!(err.to_string().contains("episode ended"), "{err}");
}

#[test]
fn the_first_observation_already_shows_the_initial_scan() {
    let mut sim = Sim::new(small("office", "")).unwrap();
    sim.reset(5).unwrap();
    assert!(sim.belief().state_counts()[CellState::Free as usize] > 100);
    assert!(sim.info().frontier_cells > 0);
    let mut obs = env_core::sim::Observation::default();
    sim.observe(0, &mut obs).unwrap();
    let shape = sim.observation_shape();
    assert_eq!(obs.map.len(), shape.map.iter().product::<usize>());
    let plane = shape.map[1] * shape.map[2];
    let centre = (shape.map[1] / 2) * shape.map[2] + shape.map[2] / 2;
    assert_eq!(obs.map[4 * plane + centre], 255, "robot channel marks the crop centre");
    assert!(obs.map[..plane].iter().any(|&v| v > 200), "free space around the robot");
    assert!((obs.frontiers[0] - 1.0).abs() < f32::EPSILON, "nearest frontier row is valid");
}
