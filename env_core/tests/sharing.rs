//! Map sharing modes (`map.sharing`): a map per robot stays private, robot rewards are each
//! map's entropy drop, maps of robots in communication range are merged with the documented
//! rule, every map's bookkeeping and frontier set stay exact after every step (also for the
//! per-map WFD-IP), and episodes replay bit for bit whatever the thread count.

use env_core::config::{DetectorKind, MapSharing};
use env_core::frontier::{reference_cells, FrontierClusters};
use env_core::map::{entropy_difference_bits, BeliefMap, BlockLevel, CellState, UNKNOWN};
use env_core::sim::{Action, StageTimes, StepResult};
use env_core::{Config, Sim};

mod common;

use common::{boxed_world, file_config};

fn small(robots: usize, extra: &str) -> Config {
    let text = format!("[world]\nwidth = 10.0\nheight = 10.0\n[robot]\ncount = {robots}\n{extra}");
    Config::builtin("office", Some(text.parse().unwrap())).unwrap()
}

/// `small` at 0.1 m: a quarter of the cells, for tests that recompute whole maps every step.
fn coarse(robots: usize, extra: &str) -> Config {
    let text = format!(
        "[world]\nwidth = 10.0\nheight = 10.0\nresolution = 0.1\n[observation]\n\
         crop_resolution = 0.3\n[robot]\ncount = {robots}\n{extra}"
    );
    Config::builtin("office", Some(text.parse().unwrap())).unwrap()
}

fn spin() -> Action {
    Action::Velocity([0.0, 1.0])
}

/// A fixed wall-seeking action per robot and step, different for each robot.
fn action(robot: usize, t: u32) -> Action {
    let t = f64::from(t) + 53.0 * f64::from(u32::try_from(robot).unwrap());
    Action::Velocity([if (t / 37.0).sin() > -0.8 { 1.0 } else { -0.6 }, (t * 0.13).sin() * 0.9])
}

fn actions(sim: &Sim, t: u32) -> Vec<Action> {
    (0..sim.poses().len()).map(|i| action(i, t)).collect()
}

fn strip_times(mut r: StepResult) -> StepResult {
    r.info.times = StageTimes::default();
    r
}

/// Cells known in `b` with x at least `x0` cells.
fn known_from_column(b: &BeliefMap, x0: usize) -> usize {
    let spec = b.spec();
    (0..spec.len()).filter(|&i| spec.cell(i).0 >= x0 && b.logodds()[i] != UNKNOWN).count()
}

#[test]
fn a_robots_scan_never_changes_another_robots_map() {
    let truth = boxed_world(true);
    for (sharing, extra) in [
        ("individual", "[map]\nsharing = \"individual\"\n"),
        // In range through the wall would merge: out of range here.
        ("comm_range", "[map]\nsharing = \"comm_range\"\ncomm_range = 1.0\n"),
    ] {
        let spawn = [[1.5, 2.0, 0.0], [4.5, 2.0, 0.0]];
        let mut sim =
            Sim::new(file_config(&truth, &format!("sealed_{sharing}"), spawn, extra)).unwrap();
        sim.reset(0).unwrap();
        assert_eq!(sim.map_count(), 2);
        for t in 0..30 {
            let done = sim.step(&[spin(), spin()]).unwrap();
            // Robot 0's room ends at x = 56 cells, robot 1's starts at x = 64.
            assert_eq!(known_from_column(sim.belief_of(0), 64), 0, "{sharing}: step {t}");
            let spec = *sim.belief_of(1).spec();
            let left = (0..spec.len())
                .filter(|&i| spec.cell(i).0 < 56 && sim.belief_of(1).logodds()[i] != UNKNOWN)
                .count();
            assert_eq!(left, 0, "{sharing}: robot 0's room in robot 1's map at step {t}");
            assert!(known_from_column(sim.belief_of(1), 64) > 0, "{sharing}: step {t}");
            if done.terminated {
                // Both rooms explored: the team's coverage counts cells known to either map.
                assert!(done.info.explored_fraction >= sim.config().episode.explored_threshold);
                break;
            }
        }
        assert_ne!(sim.belief_of(0).logodds(), sim.belief_of(1).logodds());
        // Each map knows its own robot's room: robot 0's left of x = 56 cells.
        let spec = *sim.belief_of(0).spec();
        let own = (0..spec.len())
            .filter(|&i| spec.cell(i).0 < 56 && sim.belief_of(0).state(i) != CellState::Unknown)
            .count();
        assert!(own > 500, "{sharing}: robot 0 knows only {own} cells of its room");
        assert!(known_from_column(sim.belief_of(1), 64) > 500, "{sharing}: robot 1's room");
        let overlap_free = sim.info().overlap_fraction;
        assert!(overlap_free.abs() < 1e-12, "{sharing}: sealed rooms never overlap");
    }
}

#[test]
fn the_same_sealed_rooms_in_comm_range_end_with_identical_maps() {
    let truth = boxed_world(true);
    let spawn = [[1.5, 2.0, 0.0], [4.5, 2.0, 0.0]];
    let extra = "[map]\nsharing = \"comm_range\"\ncomm_range = 5.0\n";
    let mut sim = Sim::new(file_config(&truth, "sealed_merge", spawn, extra)).unwrap();
    sim.reset(0).unwrap();
    for _ in 0..10 {
        let r = sim.step(&[spin(), spin()]).unwrap();
        assert_eq!(sim.belief_of(0).logodds(), sim.belief_of(1).logodds());
        assert!(known_from_column(sim.belief_of(0), 64) > 0, "robot 1's room merged into 0's");
        if r.terminated {
            break;
        }
    }
}

#[test]
fn robot_rewards_are_each_maps_entropy_drop_and_the_team_reward_their_sum() {
    for sharing in ["individual", "comm_range"] {
        let mut sim = Sim::new(small(3, &format!("[map]\nsharing = \"{sharing}\"\n"))).unwrap();
        sim.reset(5).unwrap();
        let area = sim.belief().spec().cell_area();
        for t in 0..120 {
            let before: Vec<u64> = (0..3).map(|r| sim.belief_of(r).entropy_fixed()).collect();
            let r = sim.step(&actions(&sim, t)).unwrap();
            let mut sum = 0.0;
            for (i, &b) in before.iter().enumerate() {
                let drop = entropy_difference_bits(b, sim.belief_of(i).entropy_fixed()) * area;
                assert!(
                    (r.robot_rewards[i] - drop).abs() < 1e-9,
                    "{sharing}: robot {i} at step {t}: {} vs {drop}",
                    r.robot_rewards[i]
                );
                sum += drop;
            }
            assert!((r.reward - sum).abs() < 1e-9, "{sharing}: team reward at step {t}");
            if r.terminated || r.truncated {
                break;
            }
        }
    }
}

/// Every map's frontier set equals the definition and its clusters a rebuild; with
/// `bookkeeping`, also its entropy, state counts and block counts a recomputation.
fn check_maps(sim: &Sim, what: &str, bookkeeping: bool) {
    for robot in 0..sim.map_count() {
        let b = sim.belief_of(robot);
        let spec = *b.spec();
        if bookkeeping {
            let e = b.entropy_fixed();
            assert_eq!(e, b.recompute_entropy_fixed(), "{what}: entropy of {robot}");
            let mut counts = [0u64; 4];
            for i in 0..spec.len() {
                counts[b.state(i) as usize] += 1;
            }
            assert_eq!(b.state_counts(), counts, "{what}: state counts of {robot}");
            for level in BlockLevel::ALL {
                let mut total = [0u64; 4];
                for c in b.blocks(level).as_slice() {
                    for s in CellState::ALL {
                        total[s as usize] += u64::from(c.of(s));
                    }
                }
                assert_eq!(total, counts, "{what}: block counts {level:?} of {robot}");
            }
        }
        let frontier = sim.frontier_of(robot);
        assert_eq!(frontier.sorted(), reference_cells(b), "{what}: frontier set of {robot}");
        let frontier_blocks: u64 =
            b.blocks(BlockLevel::Crop).as_slice().iter().map(|c| u64::from(c.frontier)).sum();
        assert_eq!(frontier_blocks, frontier.len() as u64, "{what}: frontier block counts");
        let mut fresh = FrontierClusters::new(spec.len());
        fresh.rebuild(
            frontier,
            b,
            b.blocks(BlockLevel::Gain),
            sim.config().gain_radius(),
            sim.config().frontier.min_cluster_cells,
        );
        assert_eq!(sim.clusters_of(robot).as_slice(), fresh.as_slice(), "{what}: clusters");
    }
}

/// At 0.1 m (whole-map recounts every step) the robots of seed 7 meet from step 18 to 48 and
/// part after: 60 steps cover merging and maps drifting apart. The maps do not depend on the detector (the actions are fixed), so
/// their bookkeeping is recomputed with the first detector and the other runs are checked to
/// end with the same maps.
#[test]
fn merged_maps_keep_exact_bookkeeping_and_frontiers_with_every_detector() {
    let (mut met, mut apart, mut merged) = (0, 0, 0);
    let mut first_maps: Vec<Vec<Vec<i16>>> = Vec::new();
    for (k, &detector) in DetectorKind::ALL.iter().filter(|d| d.is_exact()).enumerate() {
        for (m, sharing) in ["individual", "comm_range"].into_iter().enumerate() {
            let extra = format!(
                "[map]\nsharing = \"{sharing}\"\ncomm_range = 4.0\n[frontier]\ndetector = \"{}\"\n",
                detector.name()
            );
            let mut sim = Sim::new(coarse(3, &extra)).unwrap();
            sim.reset(7).unwrap();
            check_maps(&sim, &format!("{sharing}/{} at reset", detector.name()), k == 0);
            for t in 0..60 {
                let r = sim.step(&actions(&sim, t)).unwrap();
                let what = format!("{sharing}/{} step {t}", detector.name());
                check_maps(&sim, &what, k == 0);
                if sharing == "comm_range" {
                    merged += r.info.merged_cells;
                    let p = sim.poses();
                    for i in 0..3 {
                        for j in i + 1..3 {
                            let d = (p[i][0] - p[j][0]).hypot(p[i][1] - p[j][1]);
                            if d <= 4.0 {
                                met += 1;
                                assert_eq!(
                                    sim.belief_of(i).logodds(),
                                    sim.belief_of(j).logodds(),
                                    "{what}: robots {i} and {j} in range"
                                );
                            } else {
                                apart += 1;
                            }
                        }
                    }
                }
                if r.terminated || r.truncated {
                    break;
                }
            }
            let maps: Vec<Vec<i16>> = (0..3).map(|r| sim.belief_of(r).logodds().to_vec()).collect();
            if k == 0 {
                first_maps.push(maps);
            } else {
                assert!(
                    maps == first_maps[m],
                    "{sharing}/{}: maps differ from the first detector's",
                    detector.name()
                );
            }
        }
    }
    assert!(met > 0 && apart > 0 && merged > 0, "met {met}, apart {apart}, merged {merged}");
}

#[test]
fn out_of_range_robots_keep_different_maps_and_merging_is_what_makes_them_equal() {
    let extra = "[map]\nsharing = \"comm_range\"\ncomm_range = 4.0\n";
    let mut sim = Sim::new(small(3, extra)).unwrap();
    sim.reset(7).unwrap();
    let mut differed = 0;
    for t in 0..150 {
        sim.step(&actions(&sim, t)).unwrap();
        let p = sim.poses();
        let d = (p[0][0] - p[1][0]).hypot(p[0][1] - p[1][1]);
        if d > 4.0 && sim.belief_of(0).logodds() != sim.belief_of(1).logodds() {
            differed += 1;
        }
    }
    assert!(differed > 0, "robots apart never had different maps");
}

#[test]
fn wfd_ip_on_a_team_map_is_wfd_inc() {
    let run = |detector: &str| {
        let mut sim =
            Sim::new(coarse(2, &format!("[frontier]\ndetector = \"{detector}\"\n"))).unwrap();
        sim.reset(3).unwrap();
        (0..60).map(|t| strip_times(sim.step(&actions(&sim, t)).unwrap())).collect::<Vec<_>>()
    };
    assert_eq!(run("wfd_ip"), run("wfd_inc"));
}

#[test]
fn episodes_replay_bit_for_bit_whatever_the_thread_count() {
    let run = |threads: usize, sharing: &str| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let extra = format!(
                "[map]\nsharing = \"{sharing}\"\ncomm_range = 4.0\n[frontier]\ndetector = \"wfd_ip\"\n"
            );
            let mut sim = Sim::new(coarse(3, &extra)).unwrap();
            sim.reset(7).unwrap();
            let results: Vec<StepResult> =
                (0..60).map(|t| strip_times(sim.step(&actions(&sim, t)).unwrap())).collect();
            let maps: Vec<Vec<i16>> =
                (0..3).map(|r| sim.belief_of(r).logodds().to_vec()).collect();
            (results, maps)
        })
    };
    for sharing in ["individual", "comm_range"] {
        let one = run(1, sharing);
        assert_eq!(one, run(4, sharing), "{sharing}: 1 vs 4 threads");
        assert_eq!(one, run(1, sharing), "{sharing}: replay");
        // Seed 7's robots meet from step 18: the replayed episodes include merges.
        let merged: usize = one.0.iter().map(|r| r.info.merged_cells).sum();
        assert_eq!(merged > 0, sharing == "comm_range", "{sharing}: {merged} cells merged");
    }
}

#[test]
fn one_robot_has_one_map_in_every_mode() {
    let base = {
        let mut sim = Sim::new(small(1, "")).unwrap();
        sim.reset(4).unwrap();
        (0..60).map(|t| strip_times(sim.step(&actions(&sim, t)).unwrap())).collect::<Vec<_>>()
    };
    for sharing in ["individual", "comm_range"] {
        let mut sim = Sim::new(small(1, &format!("[map]\nsharing = \"{sharing}\"\n"))).unwrap();
        assert_eq!(sim.sharing(), MapSharing::Team);
        sim.reset(4).unwrap();
        let got: Vec<_> =
            (0..60).map(|t| strip_times(sim.step(&actions(&sim, t)).unwrap())).collect();
        assert_eq!(got, base, "{sharing}");
    }
}
