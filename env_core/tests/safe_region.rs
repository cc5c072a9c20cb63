//! The safe-region model (`frontier.model = "safe_region"`, Visser & Slamet §1.2.1): the safe
//! grid is the scans cut at `frontier.safe_range`, every exact backend finds the definition's
//! frontier cells on it, A(f) equals a brute-force flood of the free space beyond the safe
//! region, and termination still reads the belief map's own frontiers.

use env_core::frontier::{disc_cells_squared, is_beyond, reference_cells};
use env_core::map::{BeliefMap, BlockLayout, SensorModel};
use env_core::sensor::{traverse, TraversalEnd};
use env_core::sim::Action;
use env_core::{Config, Sim};
use proptest::prelude::*;

/// The incremental exact backends and the definition's own scan.
const EXACT: [&str; 6] = ["naive", "local", "wfd", "wfd_inc", "wfd_ip", "ffd"];

fn config(detector: &str, safe_range: f64, extra: &str) -> Config {
    let text = format!(
        "[world]\ngenerator = \"floorplan\"\nwidth = 12.0\nheight = 9.0\n\
         [lidar]\nbeams = 180\nmax_range = 5.0\nnoise_std = 0.0\n\
         [frontier]\ndetector = \"{detector}\"\nmodel = \"safe_region\"\nsafe_range = {safe_range}\n\
         [episode]\nexplored_threshold = 1.0\n{extra}"
    );
    Config::builtin("office", Some(text.parse().unwrap())).unwrap()
}

fn action(t: u32, turn: f64) -> Action {
    let t = f64::from(t);
    Action::Velocity([if (t / 23.0).sin() > -0.6 { 1.0 } else { -0.5 }, (t * turn).sin()])
}

/// The safe grid recomputed from the step's scans alone: each beam walked again over the
/// ground truth, its cells missed where the beam leaves them within both the measured range
/// and `range`, its wall cell hit where the measured end lies within `range`.
fn replay_cut_scans(sim: &Sim, oracle: &mut BeliefMap, range: f32) {
    let truth = sim.truth();
    let spec = truth.spec();
    let offsets = sim.lidar_offsets();
    let max_range = sim.config().lidar.max_range;
    oracle.begin_step();
    for scan in sim.scans() {
        let (sin, cos) = scan.pose[2].sin_cos();
        for (b, &offset) in offsets.iter().enumerate() {
            let (s, c) = offset.sin_cos();
            let dir = [cos * c - sin * s, sin * c + cos * s];
            let mut ray: Vec<(usize, f32)> = Vec::new();
            #[allow(clippy::cast_possible_truncation)]
            let end = traverse(&spec, [scan.pose[0], scan.pose[1]], dir, max_range, |i, t| {
                ray.push((i, t as f32));
                !truth.occupied()[i]
            });
            let (measured, returned) = (scan.ranges[b], scan.returned[b]);
            let limit = measured.min(range);
            for (k, &(cell, _)) in ray.iter().enumerate() {
                let exit = match ray.get(k + 1) {
                    Some(next) => next.1,
                    None if returned => f32::INFINITY,
                    None => measured,
                };
                if exit <= limit {
                    oracle.observe(cell, false);
                }
            }
            let wall = matches!(end, TraversalEnd::Stopped(_));
            if returned && wall && measured <= range {
                oracle.observe(ray.last().unwrap().0, true);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    #[test]
    fn the_safe_grid_equals_the_scans_cut_at_the_safe_range(
        seed in 0u64..1000,
        safe_range in 0.5f64..4.5,
        turn in 0.03f64..0.3,
    ) {
        let mut sim = Sim::new(config("local", safe_range, "")).unwrap();
        sim.reset(seed).unwrap();
        let b = sim.belief();
        let mut oracle = BeliefMap::new(*b.spec(), SensorModel::new(&sim.config().map), BlockLayout::uniform(4));
        #[allow(clippy::cast_possible_truncation)]
        let range = safe_range as f32;
        // The reset's scan comes first.
        replay_cut_scans(&sim, &mut oracle, range);
        prop_assert_eq!(sim.safe_belief_of(0).unwrap().logodds(), oracle.logodds(), "after the reset");
        for t in 0..60 {
            sim.step(&[action(t, turn)]).unwrap();
            replay_cut_scans(&sim, &mut oracle, range);
            let safe = sim.safe_belief_of(0).unwrap();
            prop_assert!(safe.logodds() == oracle.logodds(), "seed {}: safe grid differs at step {}", seed, t);
            prop_assert_eq!(safe.entropy_fixed(), safe.recompute_entropy_fixed());
        }
        // The safe region is a subset of the free space: every safe free cell is free on the map.
        let (safe, full) = (sim.safe_belief_of(0).unwrap(), sim.belief());
        let spec = *full.spec();
        let (mut safe_free, mut full_free) = (0, 0);
        for i in 0..spec.len() {
            let (ix, iy) = spec.cell(i);
            safe_free += usize::from(safe.is_free(ix, iy));
            full_free += usize::from(full.is_free(ix, iy));
            prop_assert!(!safe.is_free(ix, iy) || full.is_free(ix, iy), "safe free cell {} not free on the map", i);
        }
        prop_assert!(safe_free > 0 && safe_free < full_free, "safe {} of {} free cells", safe_free, full_free);
    }
}

#[test]
fn every_exact_backend_finds_the_definition_on_the_safe_grid() {
    for seed in [1, 2] {
        let runs: Vec<Vec<Vec<u32>>> = EXACT
            .iter()
            .map(|detector| {
                let mut sim = Sim::new(config(detector, 2.0, "")).unwrap();
                sim.reset(seed).unwrap();
                (0..80)
                    .map(|t| {
                        sim.step(&[action(t, 0.11)]).unwrap();
                        let want = reference_cells(sim.safe_belief_of(0).unwrap());
                        assert_eq!(
                            sim.frontier().sorted(),
                            want,
                            "{detector}, floor plan {seed}: safe-region frontier set at step {t}"
                        );
                        sim.clusters().as_slice().iter().map(|c| c.goal_cell).collect()
                    })
                    .collect()
            })
            .collect();
        for (k, r) in runs.iter().enumerate().skip(1) {
            assert_eq!(
                r, &runs[0],
                "{} and naive: cluster goals differ on floor plan {seed}",
                EXACT[k]
            );
        }
    }
}

/// The free area beyond the safe region 4-connected to `cells` through such cells whose centre
/// lies within `radius` of the goal cell's: every component of those cells labelled over the
/// whole map, then the components holding a frontier cell summed.
fn brute_force_gain(
    full: &BeliefMap,
    safe: &BeliefMap,
    cells: &[u32],
    goal_cell: u32,
    radius: f64,
) -> f64 {
    let spec = *full.spec();
    let (gx, gy) = spec.cell(goal_cell as usize);
    let r2 = disc_cells_squared(&spec, radius);
    let admitted: Vec<bool> = (0..spec.len())
        .map(|i| {
            let (ix, iy) = spec.cell(i);
            let (dx, dy) = (ix.abs_diff(gx), iy.abs_diff(gy));
            #[allow(clippy::cast_precision_loss)]
            let d2 = (dx * dx + dy * dy) as f64;
            is_beyond(full, safe, i) && d2 <= r2
        })
        .collect();
    let mut label = vec![usize::MAX; spec.len()];
    let mut sizes = Vec::new();
    for start in 0..spec.len() {
        if !admitted[start] || label[start] != usize::MAX {
            continue;
        }
        let id = sizes.len();
        let mut stack = vec![start];
        label[start] = id;
        let mut size = 0usize;
        while let Some(c) = stack.pop() {
            size += 1;
            let (ix, iy) = spec.cell(c);
            for (nx, ny) in spec.neighbors4(ix, iy) {
                let n = spec.index(nx, ny);
                if admitted[n] && label[n] == usize::MAX {
                    label[n] = id;
                    stack.push(n);
                }
            }
        }
        sizes.push(size);
    }
    let mut ids: Vec<usize> =
        cells.iter().map(|&c| label[c as usize]).filter(|&l| l != usize::MAX).collect();
    ids.sort_unstable();
    ids.dedup();
    #[allow(clippy::cast_precision_loss)]
    let area = ids.iter().map(|&l| sizes[l]).sum::<usize>() as f64 * spec.cell_area();
    area
}

#[test]
fn the_gain_is_the_free_space_beyond_the_safe_region_reachable_from_the_frontier() {
    // One robot without noise at two gain radii; a team of two on one map with a noisy lidar,
    // over two episodes of one simulator (the gains kept from one step to the next must not
    // outlive a reset).
    let cases: [(&[u64], f64, usize, f64); 3] =
        [(&[3], 0.0, 1, 0.0), (&[4], 2.5, 1, 0.0), (&[7, 8], 0.0, 2, 0.02)];
    for (seeds, gain_radius, robots, noise) in cases {
        let extra = format!("[robot]\ncount = {robots}\nspawn = {:?}\n", vec!["random"; robots]);
        let mut cfg = config("ffd", 1.5, &extra);
        cfg.frontier.gain_radius = gain_radius;
        cfg.lidar.noise_std = noise;
        let mut sim = Sim::new(cfg).unwrap();
        let radius = sim.config().gain_radius();
        for &seed in seeds {
            sim.reset(seed).unwrap();
            let (mut positive, mut reused) = (0, 0);
            for t in 0..120 {
                let actions: Vec<Action> =
                    (0..robots).map(|k| action(t + 31 * u32::try_from(k).unwrap(), 0.07)).collect();
                sim.step(&actions).unwrap();
                let (full, safe) = (sim.belief(), sim.safe_belief_of(0).unwrap());
                for c in sim.clusters().as_slice() {
                    let want = brute_force_gain(full, safe, &c.cells, c.goal_cell, radius);
                    assert!(
                        (c.gain - want).abs() < 1e-9,
                        "seed {seed}, {robots} robot(s), gain radius {radius}: cluster at {:?} has A(f) {} m², \
                         the flood {want} m² (step {t})",
                        c.goal,
                        c.gain
                    );
                    positive += usize::from(want > 0.0);
                }
                reused += sim.clusters().as_slice().len().saturating_sub(sim.safe_gain_floods());
            }
            assert!(positive > 0, "seed {seed}: no frontier ever had free space beyond it");
            assert!(reused > 0, "seed {seed}: no gain was ever reused from the step before");
        }
    }
}

#[test]
fn the_belief_map_reward_and_termination_are_the_standard_models() {
    // Same seed, same actions: the safe-region model adds a grid beside the belief map and
    // changes what the policy observes, never the map, the reward or when the episode ends.
    for seed in [5, 6] {
        let extra = "max_steps = 300\n";
        let mut safe = Sim::new(config("ffd", 1.0, extra)).unwrap();
        let mut standard_cfg = config("ffd", 1.0, extra);
        standard_cfg.frontier.model = env_core::config::FrontierModel::Standard;
        let mut standard = Sim::new(standard_cfg).unwrap();
        safe.reset(seed).unwrap();
        standard.reset(seed).unwrap();
        assert!(standard.safe_belief_of(0).is_none());
        let mut differed = false;
        for t in 0..300 {
            let a = safe.step(&[action(t, 0.09)]).unwrap();
            let b = standard.step(&[action(t, 0.09)]).unwrap();
            assert_eq!(
                safe.belief().logodds(),
                standard.belief().logodds(),
                "seed {seed}: belief at step {t}"
            );
            assert_eq!(a.reward.to_bits(), b.reward.to_bits(), "seed {seed}: reward at step {t}");
            assert_eq!(
                (a.terminated, a.truncated),
                (b.terminated, b.truncated),
                "seed {seed}: episode end at step {t}"
            );
            differed |= safe.frontier().sorted() != standard.frontier().sorted();
            if a.terminated || a.truncated {
                break;
            }
        }
        assert!(
            differed,
            "seed {seed}: the safe-region frontiers never differed from the standard ones"
        );
    }
}

#[test]
fn safe_regions_are_refused_with_merged_maps_and_beyond_the_lidar() {
    let err = Config::builtin(
        "office",
        Some(
            "[frontier]\nmodel = \"safe_region\"\n[robot]\ncount = 2\n[map]\nsharing = \"comm_range\"\n"
                .parse()
                .unwrap(),
        ),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("frontier.model") && err.contains("comm_range"), "{err}");
    let safe = "[frontier]\nmodel = \"safe_region\"\nsafe_range = 9.0\n";
    let err = Config::builtin("office", Some(safe.parse().unwrap())).unwrap_err().to_string();
    assert!(err.contains("frontier.safe_range") && err.contains('9'), "{err}");
    // The standard model does not use it: a lidar shorter than the default 3 m is fine.
    let short = "[lidar]\nmax_range = 2.0\n";
    assert!(Config::builtin("office", Some(short.parse().unwrap())).is_ok());
}
