//! The pose-noise model (`[pose_noise]`): the belief map built from an estimated pose while the
//! robots move and the lidar measures in the true world. Off by default and then the true pose;
//! on, episodes are deterministic per seed and differ between seeds, the true poses and the
//! measured ranges are those of the noise-free episode while the belief differs, the error
//! grows with the distance driven, a rotation-only model rotates the mapped walls about the
//! robot, mapping a scan from the true pose through the replay equals the fused walk, and
//! what a policy or navigator reads (the observation, the belief view) places the robot at its
//! estimate, not at its true pose.

use env_core::config::PoseNoiseConfig;
use env_core::map::{BeliefMap, BlockLayout, SensorModel, UNKNOWN};
use env_core::sensor::{Lidar, PoseNoise, Scan};
use env_core::sim::{Action, Observation, StepResult};
use env_core::world::{save_pgm, GroundTruth};
use env_core::{Config, GridSpec, Sim};
use rand::{RngExt, SeedableRng};

fn config(extra: &str) -> Config {
    let text = format!("[world]\nwidth = 12.0\nheight = 12.0\n{extra}");
    Config::builtin("office", Some(text.parse().unwrap())).unwrap()
}

const NOISY: &str = "[pose_noise]\ntranslation = 0.05\nrotation = 0.05\nheading_drift = 0.02\n\
                     jitter_xy = 0.01\njitter_theta = 0.005\n";

/// A fixed wall-seeking action sequence: drive, turn, reverse now and then.
fn action(t: u32) -> Action {
    let t = f64::from(t);
    Action::Velocity([if (t / 37.0).sin() > -0.8 { 1.0 } else { -0.6 }, (t * 0.13).sin() * 0.9])
}

/// What an episode produced, step by step: rewards and flags, true and estimated poses, the
/// measured ranges, and the final belief's log-odds.
#[derive(Debug, PartialEq)]
struct Run {
    results: Vec<(f64, bool, bool)>,
    poses: Vec<Vec<[f64; 3]>>,
    estimates: Vec<Vec<[f64; 3]>>,
    ranges: Vec<Vec<f32>>,
    logodds: Vec<i16>,
}

fn run(c: &Config, seed: u64, steps: u32) -> Run {
    let mut sim = Sim::new(c.clone()).unwrap();
    sim.reset(seed).unwrap();
    let mut out = Run {
        results: Vec::new(),
        poses: Vec::new(),
        estimates: Vec::new(),
        ranges: Vec::new(),
        logodds: Vec::new(),
    };
    for t in 0..steps {
        let r: StepResult = sim.step(&[action(t)]).unwrap();
        out.results.push((r.reward, r.terminated, r.truncated));
        out.poses.push(sim.poses().to_vec());
        out.estimates.push(sim.estimated_poses().to_vec());
        out.ranges.push(sim.scans()[0].ranges.clone());
        if r.terminated || r.truncated {
            break;
        }
    }
    out.logodds = sim.belief().logodds().to_vec();
    out
}

#[test]
#[allow(clippy::float_cmp)] // the very same poses: bit-equal
fn off_by_default_and_then_the_estimate_is_the_true_pose() {
    let c = config("");
    assert_eq!(c.pose_noise, PoseNoiseConfig::default());
    assert!(!c.pose_noise.is_on());
    // An explicit all-zero table is the default.
    let zero = config(
        "[pose_noise]\ntranslation = 0.0\nrotation = 0.0\nheading_drift = 0.0\n\
         jitter_xy = 0.0\njitter_theta = 0.0\n",
    );
    assert_eq!(zero, c);
    let mut sim = Sim::new(c).unwrap();
    sim.reset(3).unwrap();
    for t in 0..30 {
        sim.step(&[action(t)]).unwrap();
        assert_eq!(sim.estimated_poses(), sim.poses());
        assert_eq!(sim.scans()[0].pose, sim.poses()[0], "mapped from the true pose");
    }
}

#[test]
fn keys_are_range_checked_by_name() {
    let err = Config::builtin("office", Some("[pose_noise]\ntranslation = -0.1".parse().unwrap()))
        .unwrap_err()
        .to_string();
    assert!(err.contains("pose_noise.translation"), "{err}");
    let err = Config::builtin("office", Some("[pose_noise]\ndrift = 0.1".parse().unwrap()))
        .unwrap_err()
        .to_string();
    assert!(err.contains("pose_noise.drift"), "{err}");
}

#[test]
fn noisy_episodes_replay_bit_for_bit_and_differ_between_seeds() {
    let c = config(NOISY);
    let a = run(&c, 5, 150);
    let b = run(&c, 5, 150);
    assert_eq!(a, b, "same seed, same actions: the same episode");
    let other = run(&c, 6, 150);
    assert_ne!(a.estimates, other.estimates);
    assert_ne!(a.logodds, other.logodds);
    // A replayed log (a copy of the environment) is the same episode too.
    let mut sim = Sim::new(c.clone()).unwrap();
    sim.reset(5).unwrap();
    for t in 0..40 {
        sim.step(&[action(t)]).unwrap();
    }
    let mut copy = Sim::new(c).unwrap();
    copy.replay(sim.episode_log().unwrap()).unwrap();
    assert_eq!(copy.estimated_poses(), sim.estimated_poses());
    assert_eq!(copy.belief().logodds(), sim.belief().logodds());
}

#[test]
fn the_noisy_belief_differs_while_true_poses_and_ranges_do_not() {
    let (clean, noisy) = (run(&config(""), 9, 150), run(&config(NOISY), 9, 150));
    assert_eq!(clean.poses, noisy.poses, "the robot moves in the true world");
    assert_eq!(clean.ranges, noisy.ranges, "the lidar measures in the true world");
    assert_ne!(clean.logodds, noisy.logodds, "the belief is mapped from the estimate");
    let last = noisy.estimates.len() - 1;
    let (p, e) = (noisy.poses[last][0], noisy.estimates[last][0]);
    assert!((p[0] - e[0]).hypot(p[1] - e[1]) > 0.0, "{p:?} vs {e:?}");
    assert_eq!(clean.estimates, clean.poses);
}

/// Mean squared position error of the estimate after `steps` steps of driving a circle,
/// over `seeds` seeds (translation drift only).
fn mean_squared_error(steps: u32, seeds: u64) -> f64 {
    let c = config("[pose_noise]\ntranslation = 0.1\n");
    let mut sum = 0.0;
    for seed in 0..seeds {
        let mut sim = Sim::new(c.clone()).unwrap();
        sim.reset(seed).unwrap();
        for _ in 0..steps {
            sim.step(&[Action::Velocity([1.0, 0.7])]).unwrap();
        }
        let (p, e) = (sim.poses()[0], sim.estimated_poses()[0]);
        sum += (p[0] - e[0]).powi(2) + (p[1] - e[1]).powi(2);
    }
    #[allow(clippy::cast_precision_loss)]
    let n = seeds as f64;
    sum / n
}

#[test]
fn the_error_grows_with_the_distance_driven() {
    let (short, long) = (mean_squared_error(10, 24), mean_squared_error(80, 24));
    assert!(long > 2.0 * short, "mean squared error {short} after 10 steps, {long} after 80");
}

#[test]
#[allow(clippy::float_cmp)] // zero motion adds exactly zero
fn the_drift_variance_is_linear_in_distance_and_angle() {
    // Straight driving, one robot: the per-axis position variance after L metres is
    // translation² · L, whatever the step length.
    let (sigma, n) = (0.1, 2000_u32);
    for (steps, step_len) in [(10_u32, 0.1), (40, 0.025), (20, 0.2)] {
        let mut sq = 0.0;
        for seed in 0..n {
            let c = PoseNoiseConfig { translation: sigma, ..PoseNoiseConfig::default() };
            let mut m = PoseNoise::new(&c);
            m.reset(u64::from(seed), &[[0.0, 0.0, 0.0]]);
            for k in 1..=steps {
                m.advance(&[[f64::from(k) * step_len, 0.0, 0.0]]);
            }
            let e = m.estimates().unwrap()[0];
            sq += (e[0] - f64::from(steps) * step_len).powi(2) + e[1].powi(2);
        }
        let variance = sq / f64::from(2 * n);
        let expected = sigma * sigma * f64::from(steps) * step_len;
        assert!(
            (variance / expected - 1.0).abs() < 0.1,
            "{steps} steps of {step_len} m: variance {variance}, expected {expected}"
        );
    }
    // Turning in place: the heading variance after A radians is rotation² · A.
    let mut sq = 0.0;
    for seed in 0..n {
        let c = PoseNoiseConfig { rotation: 0.2, ..PoseNoiseConfig::default() };
        let mut m = PoseNoise::new(&c);
        m.reset(u64::from(seed), &[[0.0, 0.0, 0.0]]);
        for k in 1..=10 {
            m.advance(&[[0.0, 0.0, f64::from(k) * 0.1]]);
        }
        let e = m.estimates().unwrap()[0];
        assert_eq!([e[0], e[1]], [0.0, 0.0], "no translation, no position error");
        sq += (e[2] - 1.0).powi(2);
    }
    let variance = sq / f64::from(n);
    assert!((variance / 0.04 - 1.0).abs() < 0.1, "heading variance {variance}, expected 0.04");
}

/// A 6 m × 6 m box, walls 4 cells thick, written as a PGM; one robot at its centre turning in
/// place, noise-free ranges, plus `extra` TOML.
fn box_config(extra: &str) -> Config {
    let (n, res) = (120, 0.05);
    let spec = GridSpec::new(n, n, res, [0.0, 0.0]).unwrap();
    let mut truth = GroundTruth::filled(spec, false);
    for iy in 0..n {
        for ix in 0..n {
            truth.set_occupied(ix, iy, ix < 4 || iy < 4 || ix >= n - 4 || iy >= n - 4);
        }
    }
    let dir = std::env::temp_dir().join(format!("env_core_pose_noise_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("box.pgm");
    save_pgm(&truth, &path).unwrap();
    let text = format!(
        "[world]\ngenerator = \"file\"\nmap_file = {:?}\nresolution = {res}\n\
         [robot]\nspawn = [[3.0, 3.0, 0.0]]\n[lidar]\nnoise_std = 0.0\n{extra}",
        path.to_str().unwrap()
    );
    Config::builtin("office", Some(text.parse().unwrap())).unwrap()
}

/// The cells `sim`'s last step made more likely occupied (hit more than missed), as world
/// points.
fn new_hits(sim: &Sim) -> Vec<[f64; 2]> {
    let b = sim.belief();
    let spec = b.spec();
    b.changed()
        .iter()
        .filter(|c| {
            let after = b.logodds()[c.index as usize];
            if c.before == UNKNOWN {
                after > 0
            } else {
                after > c.before
            }
        })
        .map(|c| {
            let (ix, iy) = spec.cell(c.index as usize);
            spec.cell_center(ix, iy)
        })
        .collect()
}

/// Whether cell `(ix, iy)` of `truth` is a wall cell with a free 8-neighbour: the walls'
/// surface a beam ends on.
fn surface(truth: &GroundTruth, ix: usize, iy: usize) -> bool {
    truth.is_occupied(ix, iy)
        && truth.spec().neighbors8(ix, iy).any(|(x, y)| !truth.is_occupied(x, y))
}

/// The fraction of `points` that, rotated by `angle` about `centre`, fall within a cell of the
/// walls' surface in `truth`.
fn on_walls(truth: &GroundTruth, points: &[[f64; 2]], centre: [f64; 2], angle: f64) -> f64 {
    let spec = truth.spec();
    let (s, c) = angle.sin_cos();
    let near = points
        .iter()
        .filter(|p| {
            let (dx, dy) = (p[0] - centre[0], p[1] - centre[1]);
            let (x, y) = (centre[0] + c * dx - s * dy, centre[1] + s * dx + c * dy);
            spec.world_to_cell(x, y).is_some_and(|(ix, iy)| {
                surface(truth, ix, iy) || spec.neighbors8(ix, iy).any(|(a, b)| surface(truth, a, b))
            })
        })
        .count();
    #[allow(clippy::cast_precision_loss)]
    let f = near as f64 / points.len() as f64;
    f
}

#[test]
fn a_rotation_only_model_rotates_the_mapped_walls_about_the_robot() {
    let mut sim = Sim::new(box_config("[pose_noise]\nrotation = 0.5\n")).unwrap();
    sim.reset(1).unwrap();
    // Turn in place until the heading error is clearly more than a beam's resolution.
    let mut error = 0.0_f64;
    for _ in 0..40 {
        sim.step(&[Action::Velocity([0.0, 1.0])]).unwrap();
        error = sim.estimated_poses()[0][2] - sim.poses()[0][2];
        error = error.sin().atan2(error.cos());
        if error.abs() > 0.15 {
            break;
        }
    }
    assert!(error.abs() > 0.15, "heading error {error}");
    let (p, e) = (sim.poses()[0], sim.estimated_poses()[0]);
    assert!((p[0] - e[0]).hypot(p[1] - e[1]) < 1e-3, "the position stays: {p:?} vs {e:?}");
    let hits = new_hits(&sim);
    assert!(hits.len() > 50, "{} new wall cells", hits.len());
    let centre = [e[0], e[1]];
    // Rotated back by the heading error about the robot the new walls lie on the true walls'
    // surface; as mapped, most do not (only beams near a side's normal end near the side).
    let back = on_walls(sim.truth(), &hits, centre, -error);
    let mapped = on_walls(sim.truth(), &hits, centre, 0.0);
    assert!(back > 0.95, "{back} of the new walls on the true walls after rotating back");
    assert!(mapped < 0.5, "{mapped} of the new walls on the true walls as mapped");
}

#[test]
fn mapping_from_the_true_pose_through_the_replay_equals_the_fused_walk() {
    let c = config("[lidar]\nnoise_std = 0.0\n");
    let mut sim = Sim::new(c.clone()).unwrap();
    sim.reset(2).unwrap();
    let truth = sim.truth();
    let spec = truth.spec();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(4);
    let mut lidar = Lidar::new(&c.lidar);
    let new_map = || BeliefMap::new(spec, SensorModel::new(&c.map), BlockLayout::uniform(4));
    let (mut fused, mut replayed) = (new_map(), new_map());
    let (mut a, mut b) = (Scan::default(), Scan::default());
    let mut scans = 0;
    while scans < 20 {
        let (x, y) = (rng.random_range(0.5..11.5), rng.random_range(0.5..11.5));
        if !truth.is_free_world(x, y) {
            continue;
        }
        let pose = [x, y, rng.random_range(-3.1..3.1)];
        let disc = [([x + 0.7, y], 0.2)];
        let mut draws = rand_pcg::Pcg64::seed_from_u64(0);
        lidar.scan(truth, &mut fused, pose, &disc, &mut draws, &mut a);
        lidar.scan_mapped(truth, &mut replayed, pose, Some(pose), &disc, &mut draws, &mut b);
        assert_eq!(a, b);
        scans += 1;
    }
    assert_eq!(fused.logodds(), replayed.logodds());
}

#[test]
fn observations_and_the_view_place_the_robot_at_its_estimate() {
    let c = config(NOISY);
    let mut sim = Sim::new(c.clone()).unwrap();
    sim.reset(3).unwrap();
    for t in 0..150 {
        sim.step(&[action(t)]).unwrap();
    }
    let (truth, estimate) = (sim.poses()[0], sim.estimated_poses()[0]);
    let error = (truth[0] - estimate[0]).hypot(truth[1] - estimate[1]);
    assert!(error > 0.02, "after 150 steps the estimate should have drifted; error {error} m");
    assert_eq!(
        sim.view().poses(),
        sim.estimated_poses(),
        "the belief view must carry the estimates"
    );

    let mut obs = Observation::default();
    sim.observe(0, &mut obs).unwrap();
    let spec = sim.belief().spec();
    let ([w, h], [ox, oy]) = (spec.extent(), spec.origin());
    #[allow(clippy::cast_possible_truncation)]
    let expected = [
        estimate[2].cos() as f32,
        estimate[2].sin() as f32,
        ((estimate[0] - ox) / w * 2.0 - 1.0) as f32,
        ((estimate[1] - oy) / h * 2.0 - 1.0) as f32,
    ];
    let seen = [obs.state[0], obs.state[1], obs.state[4], obs.state[5]].map(f32::to_bits);
    let expected = expected.map(f32::to_bits);
    assert_eq!(
        seen, expected,
        "heading and position features must be the estimate's (true pose {truth:?})"
    );
}
