//! WFD and WFD-INC against the definition after every step, over random sensor settings; the
//! published (paper) variants measured alongside, over episodes: each deviation the unit tests
//! in `frontier::wfd` and `frontier::wfd_inc` pin shows up in whole episodes too.

use std::fmt::Write as _;

use env_core::frontier::{
    DetectorInput, FrontierDetector, FrontierSet, WfdDetector, WfdIncDetector,
};
use env_core::sim::Action;
use env_core::{Config, Sim};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

const SCENARIOS: [&str; 3] = ["office", "cave", "open_field"];

/// Sensor and world settings of one case.
#[derive(Debug, Clone)]
struct Case {
    scenario: usize,
    robots: usize,
    beams: usize,
    fov_deg: f64,
    range: f64,
    resolution: f64,
    noise: f64,
    seed: u64,
}

fn config(c: &Case, detector: &str) -> Config {
    let mut text = String::new();
    writeln!(text, "[world]\nwidth = 8.0\nheight = 8.0\nresolution = {}", c.resolution).unwrap();
    if SCENARIOS[c.scenario] == "open_field" {
        // Narrow gaps and the pockets behind them are the detectors' hard cases: keep them.
        writeln!(text, "[world.open_field]\nmin_gap = 0.0").unwrap();
    }
    writeln!(text, "[robot]\ncount = {}\nspawn_clearance = 0.05", c.robots).unwrap();
    writeln!(
        text,
        "[lidar]\nbeams = {}\nfov_deg = {}\nmax_range = {}\nnoise_std = {}",
        c.beams, c.fov_deg, c.range, c.noise
    )
    .unwrap();
    writeln!(text, "[observation]\ncrop_resolution = 0.2").unwrap();
    writeln!(text, "[frontier]\ndetector = \"{detector}\"").unwrap();
    writeln!(text, "[episode]\nend_without_frontiers = false\nexplored_threshold = 1.0").unwrap();
    Config::builtin(SCENARIOS[c.scenario], Some(text.parse().unwrap())).unwrap()
}

/// A fixed, seeded action stream: drive, turn, reverse now and then.
struct Actions(Pcg64Mcg);
impl Actions {
    fn next(&mut self) -> f64 {
        self.0.random_range(-1.0..1.0)
    }
    fn step(&mut self, robots: usize) -> Vec<Action> {
        (0..robots).map(|_| Action::Velocity([self.next().max(-0.5), self.next()])).collect()
    }
}

fn naive(sim: &Sim) -> Vec<u32> {
    env_core::frontier::reference_cells(sim.belief())
}

/// Cells in one sorted list and not the other: (missing from `got`, extra in `got`).
fn diff(got: &[u32], want: &[u32]) -> (usize, usize) {
    let missing = want.iter().filter(|c| got.binary_search(c).is_err()).count();
    let extra = got.iter().filter(|c| want.binary_search(c).is_err()).count();
    (missing, extra)
}

/// A detector driven by hand on the simulator's state, with its own frontier set.
struct Shadow {
    det: Box<dyn FrontierDetector>,
    set: FrontierSet,
}

impl Shadow {
    fn new(det: Box<dyn FrontierDetector>, sim: &Sim) -> Self {
        Self { det, set: FrontierSet::new(sim.belief().spec().len()) }
    }
    fn update(&mut self, sim: &Sim) {
        let offsets = sim.lidar_offsets();
        let input = DetectorInput {
            map: sim.belief(),
            scans: sim.scans(),
            beam_offsets: &offsets,
            max_range: sim.config().lidar.max_range,
            changed: sim.belief().changed(),
        };
        self.set.begin_step();
        self.det.update(&input, &mut self.set);
    }
}

/// Runs a case with `detector` in the step, asserting it equals the definition after reset and
/// every step; with `shadows`, returns per-step (missing, extra) of the paper WFD and paper
/// WFD-INC fed the same inputs (empty without).
fn run_case(c: &Case, detector: &str, steps: u32, shadows: bool) -> Vec<[(usize, usize); 2]> {
    let mut sim = Sim::new(config(c, detector)).unwrap();
    // A world with no room for the robots is the generator's problem: take the next seed.
    let seed = (c.seed..c.seed + 20).find(|&s| sim.reset(s).is_ok()).expect("no spawnable seed");
    let c = &Case { seed, ..c.clone() };
    let mut paper_wfd = Shadow::new(Box::new(WfdDetector::paper()), &sim);
    let mut paper_inc = Shadow::new(Box::new(WfdIncDetector::paper()), &sim);
    let mut actions = Actions(Pcg64Mcg::seed_from_u64(c.seed));
    let mut out = Vec::new();
    for t in 0..=steps {
        if t > 0 {
            let r = sim.step(&actions.step(c.robots)).unwrap();
            if r.terminated || r.truncated {
                break;
            }
        }
        let want = naive(&sim);
        assert_eq!(sim.frontier().sorted(), want, "{detector} {c:?}: frontier set at step {t}");
        if !shadows {
            continue;
        }
        paper_wfd.update(&sim);
        paper_inc.update(&sim);
        out.push([diff(&paper_wfd.set.sorted(), &want), diff(&paper_inc.set.sorted(), &want)]);
    }
    out
}

fn case() -> impl Strategy<Value = Case> {
    (
        0usize..3,
        1usize..=2,
        8usize..=360,
        90.0f64..=360.0,
        2.0f64..=8.0,
        prop::bool::ANY,
        prop::bool::ANY,
        any::<u64>(),
    )
        .prop_map(|(scenario, robots, beams, fov, range, fine, noisy, seed)| Case {
            scenario,
            robots,
            beams,
            fov_deg: fov.round(),
            range: (range * 10.0).round() / 10.0,
            resolution: if fine { 0.05 } else { 0.1 },
            noise: if noisy { 0.02 } else { 0.0 },
            seed,
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn wfd_and_wfd_inc_equal_the_definition_after_every_step(c in case()) {
        run_case(&c, "wfd", 60, false);
        run_case(&c, "wfd_inc", 60, false);
    }
}

/// One robot with noisy beams (0.02 m) and `wfd` in the step, checked exact after every step;
/// per step (missing, extra) of the paper WFD and paper WFD-INC fed the same inputs.
fn measured(
    scenario: usize,
    (fov_deg, beams): (f64, usize),
    resolution: f64,
    seed: u64,
    steps: u32,
) -> Vec<[(usize, usize); 2]> {
    let c = Case { scenario, robots: 1, beams, fov_deg, range: 6.0, resolution, noise: 0.02, seed };
    run_case(&c, "wfd", steps, true)
}

/// With a 90° view the robot's cell and the wedge's edges lie outside the readings' box: paper
/// WFD-INC misses frontier cells after every step, and reports none that is not one.
#[test]
fn paper_wfd_inc_misses_frontiers_with_a_limited_view() {
    for (scenario, name) in SCENARIOS.iter().enumerate() {
        for (t, [_, inc]) in measured(scenario, (90.0, 90), 0.1, 5, 20).into_iter().enumerate() {
            assert!(inc.0 > 0, "{name}: paper WFD-INC missed nothing at step {t} (regime gone?)");
            assert_eq!(inc.1, 0, "{name}: paper WFD-INC reported a non-frontier at step {t}");
        }
    }
}

/// Sparse noisy beams in the open field leave free pockets: free cells no path of free cells
/// joins to the robot. Paper WFD, searching from the robot only, misses their frontier cells
/// (and never reports extra ones); the exact WFD in the step does not. Pockets need the right
/// noise draw, so a few trajectories are run and at least one must show the regime.
#[test]
fn paper_wfd_misses_the_frontiers_of_free_pockets() {
    let mut missed = 0;
    for seed in 0..4 {
        let d = measured(2, (360.0, 60), 0.05, seed, 22);
        for (t, [wfd, _]) in d.iter().enumerate() {
            assert_eq!(
                wfd.1, 0,
                "open_field seed {seed}: paper WFD reported a non-frontier at step {t}"
            );
        }
        missed += d.iter().filter(|[wfd, _]| wfd.0 > 0).count();
    }
    assert!(missed > 0, "open_field: paper WFD missed no pocket frontier on 4 trajectories");
}
