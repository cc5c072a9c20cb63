//! FFD against the definition: a proptest over whole episodes (exact mode, every step, with the
//! invariant checker), one regression module per regime in which the paper's algorithm is not
//! exact here (the regime is shown on `ffd_paper`, the fix on `ffd`), and the paper mode's
//! precision and recall over episodes.

use env_core::config::{LidarConfig, MapConfig};
use env_core::frontier::{DetectorInput, FfdDetector, FfdMode, FrontierDetector, FrontierSet};
use env_core::map::{BeliefMap, BlockLayout, SensorModel};
use env_core::sensor::{Lidar, Scan};
use env_core::world::GroundTruth;
use env_core::{Config, GridSpec, Sim};
use proptest::prelude::*;
use rand::SeedableRng;

/// The reference: every cell tested against the definition.
fn definition(map: &BeliefMap) -> Vec<u32> {
    env_core::frontier::reference_cells(map)
}

/// Precision and recall of `got` against `truth` (both sorted).
fn precision_recall(got: &[u32], truth: &[u32]) -> (usize, usize, usize) {
    let t: std::collections::HashSet<u32> = truth.iter().copied().collect();
    let tp = got.iter().filter(|c| t.contains(c)).count();
    (tp, got.len() - tp, truth.len() - tp)
}

/// A detector with its own frontier set, fed like the step feeds it.
struct Run {
    det: FfdDetector,
    set: FrontierSet,
}

impl Run {
    fn new(mode: FfdMode, cells: usize) -> Self {
        Self { det: FfdDetector::new(mode), set: FrontierSet::new(cells) }
    }
    fn update(&mut self, input: &DetectorInput<'_>, what: &str) {
        self.set.begin_step();
        self.det.update(input, &mut self.set);
        if let Err(e) = self.det.check_invariants(&self.set) {
            panic!("{what}: {:?} invariants broken: {e}", self.det.mode());
        }
    }
}

/// A hand-built world (walls on the border), its belief, both FFD modes.
struct Rig {
    truth: GroundTruth,
    belief: BeliefMap,
    lidar: Lidar,
    exact: Run,
    paper: Run,
    rng: rand_pcg::Pcg64,
}

impl Rig {
    fn new(cells: usize, resolution: f64, lidar: &LidarConfig) -> Self {
        let spec = GridSpec::new(cells, cells, resolution, [0.0, 0.0]).unwrap();
        let mut truth = GroundTruth::filled(spec, false);
        for k in 0..cells {
            for (x, y) in [(k, 0), (k, cells - 1), (0, k), (cells - 1, k)] {
                truth.set_occupied(x, y, true);
            }
        }
        Self {
            truth,
            belief: BeliefMap::new(
                spec,
                SensorModel::new(&MapConfig::default()),
                BlockLayout::uniform(1),
            ),
            lidar: Lidar::new(lidar),
            exact: Run::new(FfdMode::Exact, spec.len()),
            paper: Run::new(FfdMode::Paper, spec.len()),
            rng: rand_pcg::Pcg64::seed_from_u64(7),
        }
    }

    /// One step with robots at `poses`; returns (definition, exact, paper) frontier cells.
    fn step(&mut self, poses: &[[f64; 3]], what: &str) -> (Vec<u32>, Vec<u32>, Vec<u32>) {
        self.belief.begin_step();
        let mut scans = vec![Scan::default(); poses.len()];
        for (i, &pose) in poses.iter().enumerate() {
            let discs: Vec<([f64; 2], f64)> = poses
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, p)| ([p[0], p[1]], 0.2))
                .collect();
            self.lidar.scan(
                &self.truth,
                &mut self.belief,
                pose,
                &discs,
                &mut self.rng,
                &mut scans[i],
            );
        }
        let input = DetectorInput {
            map: &self.belief,
            scans: &scans,
            beam_offsets: self.lidar.offsets(),
            max_range: self.lidar.max_range(),
            changed: self.belief.changed(),
        };
        self.exact.update(&input, what);
        self.paper.update(&input, what);
        (definition(&self.belief), self.exact.set.sorted(), self.paper.set.sorted())
    }
}

fn lidar(beams: usize, fov_deg: f64, max_range: f64) -> LidarConfig {
    LidarConfig { beams, fov_deg, max_range, noise_std: 0.0 }
}

// Regime 1.
mod interior_gaps {
    //! Bug: sparse beams at long range leave unknown cells *between* free beam cells, inside
    //! the contour. They are frontier cells by the definition; the paper's contour (chords
    //! between end-points) never visits them, so `ffd_paper` misses them.
    use super::*;

    #[test]
    fn sparse_beams_leave_interior_frontiers_that_only_the_exact_mode_finds() {
        let mut rig = Rig::new(100, 0.1, &lidar(16, 360.0, 4.0));
        let (truth, exact, paper) = rig.step(&[[5.0, 5.0, 0.3]], "step 0");
        assert_eq!(exact, truth, "ffd at step 0");
        let (_, _, missed) = precision_recall(&paper, &truth);
        assert!(missed > 0, "ffd_paper should miss interior frontiers at step 0 (regime gone?)");
        for t in 1..5 {
            let x = 5.0 + 0.13 * f64::from(t);
            let (truth, exact, _) = rig.step(&[[x, 5.0, 0.3 + 0.1 * f64::from(t)]], "step");
            assert_eq!(exact, truth, "ffd at step {t}");
        }
    }
}

// Regime 2.
mod max_range_beams {
    //! Bug: a beam with no return ends on a *free* cell at max range; the frontier is the
    //! unknown ring just beyond the end-points, but the chords between consecutive end-points
    //! run inside the seen disc, so even dense beams leave `ffd_paper` without that ring.
    use super::*;

    #[test]
    fn the_ring_beyond_max_range_end_points_is_found() {
        // 720 beams at 2 m: beam spacing 1.7 cm < one 10 cm cell, so no interior gaps.
        let mut rig = Rig::new(100, 0.1, &lidar(720, 360.0, 2.0));
        let (truth, exact, paper) = rig.step(&[[5.0, 5.0, 0.0]], "step 0");
        assert_eq!(exact, truth, "ffd at step 0");
        let (_, _, missed) = precision_recall(&paper, &truth);
        assert!(missed > truth.len() / 4, "ffd_paper should miss most of the ring at step 0");
        let (truth, exact, _) = rig.step(&[[5.5, 5.2, 0.0]], "step 1");
        assert_eq!(exact, truth, "ffd at step 1");
    }
}

// Regime 3.
mod limited_fov {
    //! Bug: with a limited field of view the contour is an open arc of end-points and the
    //! robot lies outside the readings' bounding box. Frontiers along the two edges of the view
    //! wedge, near the robot, are not on the contour: `ffd_paper` misses them. Cells a later
    //! scan covers near the robot are outside its active area too, so frontiers found there
    //! would go stale; the exact mode re-tests the ring of the changed cells, robot cell included.
    use super::*;

    #[test]
    fn turning_in_place_with_a_90_degree_view_is_exact() {
        let mut rig = Rig::new(100, 0.1, &lidar(90, 90.0, 4.0));
        let (truth, exact, paper) = rig.step(&[[5.0, 5.0, 0.0]], "step 0");
        assert_eq!(exact, truth, "ffd at step 0");
        let (_, _, missed0) = precision_recall(&paper, &truth);
        assert!(missed0 > 0, "ffd_paper should miss the wedge's edges at step 0");
        for t in 1..8 {
            let pose = [5.0, 5.0, std::f64::consts::FRAC_PI_4 * f64::from(t)];
            let (truth, exact, paper) = rig.step(&[pose], "step");
            assert_eq!(exact, truth, "ffd at step {t}");
            // Each turn opens a new wedge whose edges the paper's contour misses again.
            let (_, extra, missed) = precision_recall(&paper, &truth);
            assert!(missed > 0, "ffd_paper should miss the new wedge's edges at step {t}");
            // Stale cells need a frontier the paper mode found near the robot: it finds none.
            assert_eq!(extra, 0, "ffd_paper reported a non-frontier cell at step {t}");
        }
    }
}

// Regime 4.
mod cell_turns_non_free {
    //! Bug: a frontier cell stops being one when its only free neighbour turns occupied or
    //! uncertain (in the simulator: a noisy short return puts a hit on a free cell). That cell
    //! is an end-point, but the frontier cell next to it can lie one cell outside the readings'
    //! bounding box; `ffd_paper` never re-tests it (stale frontier). The exact mode re-tests the
    //! one-cell ring of every cell whose state changed.
    use super::*;

    fn synthetic(pose: [f64; 3], targets: &[[f64; 2]]) -> (Scan, Vec<f64>) {
        let mut scan = Scan { pose, ..Scan::default() };
        let mut offsets = Vec::new();
        for t in targets {
            let (dx, dy) = (t[0] - pose[0], t[1] - pose[1]);
            offsets.push(dy.atan2(dx) - pose[2]);
            #[allow(clippy::cast_possible_truncation)]
            scan.ranges.push(dx.hypot(dy) as f32);
            scan.returned.push(true);
        }
        (scan, offsets)
    }

    #[test]
    fn a_hit_on_a_free_cell_ends_the_frontier_beyond_the_box() {
        let spec = GridSpec::new(20, 20, 0.1, [0.0, 0.0]).unwrap();
        let mut map =
            BeliefMap::new(spec, SensorModel::new(&MapConfig::default()), BlockLayout::uniform(1));
        let mut exact = Run::new(FfdMode::Exact, spec.len());
        let mut paper = Run::new(FfdMode::Paper, spec.len());
        let pose = [0.25, 1.05, 0.0];
        let centre = |x: usize, y: usize| spec.cell_center(x, y);
        // Step 0: a free line (2..=10, 10) — one miss each; readings on the cells past its end.
        map.begin_step();
        for x in 2..=10 {
            map.observe(spec.index(x, 10), false);
        }
        let (scan, offsets) = synthetic(pose, &[centre(11, 9), centre(11, 10), centre(11, 11)]);
        for run in [&mut exact, &mut paper] {
            let input = DetectorInput {
                map: &map,
                scans: std::slice::from_ref(&scan),
                beam_offsets: &offsets,
                max_range: 4.0,
                changed: map.changed(),
            };
            run.update(&input, "step 0");
        }
        assert_eq!(exact.set.sorted(), definition(&map), "ffd at step 0");
        assert!(paper.set.contains(spec.index(11, 10)), "ffd_paper found (11, 10) at step 0");
        // Step 1: a short return puts a hit on (10, 10): free → uncertain. The only reading is
        // that end-point, so the box is the single cell (10, 10).
        map.begin_step();
        map.observe(spec.index(10, 10), true);
        assert!(!map.is_free(10, 10));
        let (scan, offsets) = synthetic(pose, &[centre(10, 10)]);
        for run in [&mut exact, &mut paper] {
            let input = DetectorInput {
                map: &map,
                scans: std::slice::from_ref(&scan),
                beam_offsets: &offsets,
                max_range: 4.0,
                changed: map.changed(),
            };
            run.update(&input, "step 1");
        }
        assert_eq!(exact.set.sorted(), definition(&map), "ffd at step 1");
        assert!(
            paper.set.contains(spec.index(11, 10)),
            "ffd_paper keeps the stale (11, 10) at step 1 (regime gone?)"
        );
    }
}

// Regime 5: several robots (no failure beyond regimes 1-4 found; pinned for the fix).
mod several_robots {
    //! Several robots in one step: each scan has its own contour and the map holds all scans;
    //! a robot's beams can end on another robot (a return that marks no hit, leaving the
    //! end-point cell unknown). The exact mode re-tests the changed cells of all scans at once,
    //! after every contour was extracted; splits and merges happen across robots' frontiers.
    use super::*;

    #[test]
    fn two_robots_facing_each_other_with_limited_views() {
        let mut rig = Rig::new(80, 0.1, &lidar(60, 180.0, 3.0));
        for t in 0..10 {
            let d = 0.1 * f64::from(t);
            let poses =
                [[2.0 + d, 4.0, 0.2 * f64::from(t)], [6.0 - d, 4.0, std::f64::consts::PI - d]];
            let (truth, exact, _) = rig.step(&poses, "step");
            assert_eq!(exact, truth, "ffd at step {t}");
        }
        let stats = rig.exact.det.stats();
        assert!(stats.eliminated > 0, "no frontier cell was eliminated in 10 steps");
        assert!(stats.merges > 0, "no frontiers were merged in 10 steps");
    }
}

fn episode_config(
    world: &str,
    detector: &str,
    lidar: &LidarConfig,
    res: f64,
    robots: usize,
) -> Config {
    let text = format!(
        "[world]\nwidth = 8.0\nheight = 8.0\nresolution = {res}\n\
         [robot]\ncount = {robots}\nspawn = [{spawn}]\nspawn_clearance = 0.3\n\
         [lidar]\nbeams = {}\nfov_deg = {}\nmax_range = {}\nnoise_std = {}\n\
         [observation]\ncrop_resolution = {crop}\n\
         [frontier]\ndetector = \"{detector}\"\n",
        lidar.beams,
        lidar.fov_deg,
        lidar.max_range,
        lidar.noise_std,
        spawn = vec!["\"random\""; robots].join(", "),
        crop = if res > 0.07 { 0.3 } else { 0.25 },
    );
    // Narrow gaps and the pockets behind them are the detectors' hard cases: keep them.
    let text =
        if world == "open_field" { text + "[world.open_field]\nmin_gap = 0.0\n" } else { text };
    Config::builtin(world, Some(text.parse().unwrap())).unwrap()
}

fn action(t: u32, k: usize) -> env_core::Action {
    #[allow(clippy::cast_precision_loss)]
    let t = f64::from(t) + 17.0 * k as f64;
    env_core::Action::Velocity([if (t / 23.0).sin() > -0.7 { 1.0 } else { -0.5 }, (t * 0.21).sin()])
}

/// Runs an episode with `sim`'s own detector and a second instance in `mode` fed the same
/// inputs (so the invariant checker can look at it); hands each step's (truth, sim's set, own
/// detector, own set) to `check`. False when the world has no spawn pose for this seed.
fn run_episode(
    config: Config,
    steps: u32,
    seed: u64,
    mode: FfdMode,
    mut check: impl FnMut(u32, &[u32], &[u32], &FfdDetector, &FrontierSet),
) -> bool {
    let robots = config.robot.count;
    let mut sim = Sim::new(config).unwrap();
    if sim.reset(seed).is_err() {
        return false; // no spawn pose with the required clearance in this world
    }
    let offsets = sim.lidar_offsets();
    let max_range = sim.config().lidar.max_range;
    let mut own = Run::new(mode, sim.belief().spec().len());
    for t in 0..=steps {
        if t > 0 {
            let actions: Vec<_> = (0..robots).map(|k| action(t, k)).collect();
            let r = sim.step(&actions).unwrap();
            if r.terminated || r.truncated {
                break;
            }
        }
        let input = DetectorInput {
            map: sim.belief(),
            scans: sim.scans(),
            beam_offsets: &offsets,
            max_range,
            changed: sim.belief().changed(),
        };
        own.update(&input, &format!("step {t}"));
        let truth = definition(sim.belief());
        check(t, &truth, &sim.frontier().sorted(), &own.det, &own.set);
    }
    true
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn ffd_equals_the_definition_after_every_step(
        world in prop::sample::select(vec!["office", "cave", "open_field"]),
        beams in 8usize..=360,
        fov in 90.0f64..=360.0,
        full in any::<bool>(),
        max_range in 2.0f64..8.0,
        fine in any::<bool>(),
        noisy in any::<bool>(),
        robots in 1usize..=2,
        seed in 0u64..1000,
    ) {
        let l = LidarConfig {
            beams,
            fov_deg: if full { 360.0 } else { fov },
            max_range,
            noise_std: if noisy { 0.02 } else { 0.0 },
        };
        let config = episode_config(world, "ffd", &l, if fine { 0.05 } else { 0.1 }, robots);
        let mut failure = None;
        let ran = run_episode(config, 60, seed, FfdMode::Exact, |t, truth, sim_set, det, set| {
            if failure.is_some() {
                return;
            }
            if sim_set != truth {
                let (_, fp, fn_) = precision_recall(sim_set, truth);
                failure = Some(format!("{world}: sim's ffd at step {t}: {fp} extra, {fn_} missing"));
            } else if set.sorted() != truth {
                failure = Some(format!("{world}: own ffd at step {t} differs"));
            } else if let Err(e) = det.check_invariants(set) {
                failure = Some(format!("{world}: invariants at step {t}: {e}"));
            }
        });
        prop_assume!(ran);
        prop_assert!(failure.is_none(), "{}", failure.unwrap_or_default());
    }
}

/// A weak sensor model and heavy noise: cells flip between free, uncertain and occupied.
#[test]
fn ffd_is_exact_with_flickering_cells() {
    let l = LidarConfig { beams: 240, fov_deg: 360.0, max_range: 6.0, noise_std: 0.3 };
    let mut config = episode_config("office", "ffd", &l, 0.05, 2);
    config.map.p_hit = 0.53;
    config.map.p_miss = 0.47;
    config.map.p_min = 0.2;
    config.map.p_max = 0.8;
    config.map.free_threshold = 0.47;
    config.map.occupied_threshold = 0.53;
    let ran = run_episode(config, 120, 3, FfdMode::Exact, |t, truth, sim_set, det, set| {
        assert_eq!(sim_set, truth, "sim's ffd at step {t}");
        assert_eq!(set.sorted(), truth, "own ffd at step {t}");
        det.check_invariants(set).unwrap_or_else(|e| panic!("invariants at step {t}: {e}"));
    });
    assert!(ran);
}

/// The paper mode's precision and recall over whole episodes, measured on a paper-mode
/// instance fed the inputs of an exact `ffd` in the step (a paper-mode step would end the
/// episode early: the frontiers it misses are the ones left). Each case shows a regime at long
/// range. With noise-free beams everything `ffd_paper` reports is a frontier cell (precision 1:
/// stale cells need a cell to turn non-free), it misses some from the first scan on and most
/// over the episode (recall below one half), and `ffd` is exact after every step.
#[test]
fn paper_mode_misses_frontiers_that_the_exact_mode_finds() {
    for (world, l, regime) in [
        ("office", lidar(360, 360.0, 8.0), "interior gaps between beams"),
        ("cave", lidar(90, 360.0, 6.0), "interior gaps between sparse beams"),
        ("open_field", lidar(120, 180.0, 4.0), "max-range end-points and a limited view"),
    ] {
        let (mut tp, mut fn_, mut steps) = (0usize, 0usize, 0u32);
        let config = episode_config(world, "ffd", &l, 0.05, 1);
        let ran = run_episode(config, 60, 3, FfdMode::Paper, |t, truth, sim_set, _, paper| {
            assert_eq!(sim_set, truth, "{world}: ffd at step {t}");
            let (a, extra, missed) = precision_recall(&paper.sorted(), truth);
            assert_eq!(
                extra, 0,
                "{world}: ffd_paper reported {extra} non-frontier cells at step {t}"
            );
            assert!(t > 0 || missed > 0, "{world}: ffd_paper missed nothing at step 0 ({regime})");
            tp += a;
            fn_ += missed;
            steps = t;
        });
        assert!(ran, "{world}: no spawn");
        #[allow(clippy::cast_precision_loss)]
        let recall = tp as f64 / (tp + fn_) as f64;
        assert!(
            recall < 0.5,
            "{world}: ffd_paper recall {recall:.3} over {steps} steps ({regime})"
        );
    }
}
