//! Overlap between robots: the area observed by the scans of two or more distinct robots.
//!
//! The step keeps it incrementally (first observer per cell, a shared mark, a counter); these
//! tests check it against situations with a known answer and against a recount from scratch
//! (each robot's scans replayed into a map of its own) after every step.

use env_core::map::{BeliefMap, BlockLayout, CellState, SensorModel};
use env_core::sensor::{Lidar, Scan};
use env_core::sim::{Action, StepInfo};
use env_core::{Config, Sim};
use proptest::prelude::*;
use rand::SeedableRng;

mod common;

use common::{boxed_world, file_config};

/// A cell count as f64 (counts are below 2²⁶, exact in f64).
fn count_f64(n: u64) -> f64 {
    f64::from(u32::try_from(n).expect("cell counts fit u32"))
}

fn known_area(sim: &Sim) -> f64 {
    let b = sim.belief();
    let known = b.spec().len() as u64 - b.state_counts()[CellState::Unknown as usize];
    count_f64(known) * b.spec().cell_area()
}

fn spin() -> Action {
    Action::Velocity([0.0, 1.0])
}

#[test]
#[allow(clippy::float_cmp)] // equal cell counts times the same cell area: bit-equal
fn two_robots_side_by_side_overlap_most_of_what_they_observe() {
    // Nearly as close as spawns may be (two radii, centre to centre): the scans see mostly the
    // same room; each robot hides a part of it from the other. (Coincident spawns, which
    // observed exactly the same cells, are refused.)
    let truth = boxed_world(false);
    let mut sim =
        Sim::new(file_config(&truth, "near", [[2.0, 2.0, 0.3], [2.0, 2.45, 0.3]], "")).unwrap();
    sim.reset(0).unwrap();
    let info = sim.info();
    assert!(info.overlap_area > 1.0, "the scans observe a room: {}", info.overlap_area);
    assert!(info.overlap_area <= known_area(&sim), "overlap within what is known");
    assert!(info.overlap_fraction > 0.7, "most of it observed twice: {}", info.overlap_fraction);
}

#[test]
fn robots_in_two_sealed_rooms_never_overlap() {
    let spawn = [[1.5, 2.0, 0.0], [4.5, 2.0, 0.0]];
    let mut sealed = Sim::new(file_config(&boxed_world(true), "sealed", spawn, "")).unwrap();
    let mut open = Sim::new(file_config(&boxed_world(false), "open", spawn, "")).unwrap();
    for (sim, divided) in [(&mut sealed, true), (&mut open, false)] {
        sim.reset(0).unwrap();
        let mut info = sim.info().clone();
        // The rooms are small: the episode may end (explored) within these steps.
        for _ in 0..20 {
            let step = info.step;
            if divided {
                assert_eq!((info.overlap_area, info.overlap_fraction), (0.0, 0.0), "step {step}");
            } else {
                assert!(info.overlap_fraction > 0.2, "one room without the wall, step {step}");
            }
            if sim.is_done() {
                break;
            }
            info = sim.step(&[spin(), spin()]).unwrap().info;
        }
    }
    // Each robot observed its own room: some cells on each side of the divider are known.
    let b = sealed.belief();
    let half = |left: bool| {
        (0..b.spec().len())
            .filter(|&i| (b.spec().cell(i).0 < 60) == left && b.state(i) != CellState::Unknown)
            .count()
    };
    assert!(half(true) > 500 && half(false) > 500, "{} / {}", half(true), half(false));
}

#[test]
fn a_single_robot_has_no_overlap() {
    let text = "[world]\nwidth = 10.0\nheight = 10.0\n";
    let mut sim =
        Sim::new(Config::builtin("office", Some(text.parse().unwrap())).unwrap()).unwrap();
    sim.reset(4).unwrap();
    for t in 0..80u32 {
        let a = Action::Velocity([0.8, (f64::from(t) * 0.1).sin()]);
        let r = sim.step(&[a]).unwrap();
        let overlap = (r.info.overlap_area, r.info.overlap_fraction);
        assert_eq!(overlap, (0.0, 0.0), "one robot overlapping itself at step {t}");
        if r.terminated || r.truncated {
            break;
        }
    }
    assert!(known_area(&sim) > 1.0, "the robot did observe something");
}

/// Each robot's own scans, replayed into a map of its own: the cells it observed are the cells
/// its map knows.
struct Recount {
    lidar: Lidar,
    maps: Vec<BeliefMap>,
    scan: Scan,
    radius: f64,
}

impl Recount {
    fn new(sim: &Sim) -> Self {
        let c = sim.config();
        let spec = *sim.belief().spec();
        Self {
            lidar: Lidar::new(&c.lidar),
            maps: (0..sim.poses().len())
                .map(|_| BeliefMap::new(spec, SensorModel::new(&c.map), BlockLayout::uniform(1)))
                .collect(),
            scan: Scan::default(),
            radius: c.robot.radius,
        }
    }

    /// Replay the scans the simulator just took (noise-free: the same cells).
    fn replay(&mut self, sim: &Sim) {
        let poses = sim.poses();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(0);
        for (i, map) in self.maps.iter_mut().enumerate() {
            let discs: Vec<([f64; 2], f64)> = poses
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, p)| ([p[0], p[1]], self.radius))
                .collect();
            map.begin_step();
            self.lidar.scan(sim.truth(), map, poses[i], &discs, &mut rng, &mut self.scan);
            assert_eq!(self.scan, sim.scans()[i], "the replay takes the same scan");
        }
    }

    /// (cells observed by two or more robots, cells observed by any), from scratch.
    fn count(&self) -> (u64, u64) {
        let (mut shared, mut any) = (0, 0);
        for i in 0..self.maps[0].spec().len() {
            let k = self.maps.iter().filter(|m| m.state(i) != CellState::Unknown).count();
            shared += u64::from(k >= 2);
            any += u64::from(k >= 1);
        }
        (shared, any)
    }

    #[allow(clippy::float_cmp)] // equal cell counts times the same cell area: bit-equal
    fn check(&self, sim: &Sim, info: &StepInfo, when: &str) -> Result<(), TestCaseError> {
        let (shared, any) = self.count();
        let area = sim.belief().spec().cell_area();
        prop_assert_eq!(info.overlap_area, count_f64(shared) * area, "overlap {}", when);
        prop_assert_eq!(
            known_area(sim),
            count_f64(any) * area,
            "observed by any robot = known, {}",
            when
        );
        let fraction = if any == 0 { 0.0 } else { count_f64(shared) / count_f64(any) };
        prop_assert_eq!(info.overlap_fraction, fraction, "fraction {}", when);
        Ok(())
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    /// After reset and after every step of an episode, the incremental overlap equals the
    /// recount from each robot's own replayed scans.
    #[test]
    fn incremental_overlap_equals_a_recount_after_every_step(
        seed in 0u64..1000,
        robots in 2usize..=3,
        turn in -1.0f64..1.0,
    ) {
        let text = format!(
            "[world]\nwidth = 10.0\nheight = 10.0\n[robot]\ncount = {robots}\n\
             [lidar]\nnoise_std = 0.0\nmax_range = 4.0\n"
        );
        let mut sim = Sim::new(Config::builtin("office", Some(text.parse().unwrap())).unwrap())
            .unwrap();
        sim.reset(seed).unwrap();
        let mut recount = Recount::new(&sim);
        recount.replay(&sim);
        recount.check(&sim, sim.info(), "after reset")?;
        let mut overlap = 0.0;
        for t in 0..60u32 {
            let actions: Vec<Action> = (0..robots)
                .map(|i| {
                    let phase = f64::from(t) * 0.11 + f64::from(u32::try_from(i).unwrap());
                    Action::Velocity([0.9, (turn + phase.sin()).clamp(-1.0, 1.0)])
                })
                .collect();
            let r = sim.step(&actions).unwrap();
            recount.replay(&sim);
            recount.check(&sim, &r.info, &format!("at step {t}"))?;
            prop_assert!(r.info.overlap_area >= overlap, "overlap never shrinks");
            overlap = r.info.overlap_area;
            if r.terminated || r.truncated {
                break;
            }
        }
    }
}
