//! Why an episode ended: `info.end_reason` names the condition that ended it (no frontier
//! left, the explored threshold, the step budget), no frontier left wins over the threshold in
//! the same step, an explored threshold of 0 is off, and the same seed ends the same way.

use env_core::sim::{Action, EndReason, StepResult, INFO};
use env_core::world::{save_pgm, GroundTruth};
use env_core::{Config, GridSpec, Sim};

/// A closed 1.6 × 1.6 m room (0.05 m cells, walls 4 cells thick) saved as a PGM in a folder of
/// this test process; the path.
fn closed_room() -> std::path::PathBuf {
    let n = 40;
    let spec = GridSpec::new(n, n, 0.05, [0.0, 0.0]).unwrap();
    let mut truth = GroundTruth::filled(spec, false);
    for iy in 0..n {
        for ix in 0..n {
            truth.set_occupied(ix, iy, ix < 4 || iy < 4 || ix >= n - 4 || iy >= n - 4);
        }
    }
    let dir = std::env::temp_dir().join(format!("env_core_end_reason_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("closed_room.pgm");
    save_pgm(&truth, &path).unwrap();
    path
}

fn room_config(extra: &str) -> Config {
    let text = format!(
        "[world]\ngenerator = \"file\"\nmap_file = {:?}\nresolution = 0.05\n\
         [robot]\nspawn = [[1.0, 1.0, 0.0]]\n[lidar]\nnoise_std = 0.0\n{extra}",
        closed_room().to_str().unwrap()
    );
    Config::builtin("office", Some(text.parse().unwrap())).unwrap()
}

fn office(extra: &str) -> Config {
    let text = format!("[world]\nwidth = 10.0\nheight = 10.0\n{extra}");
    Config::builtin("office", Some(text.parse().unwrap())).unwrap()
}

/// Turn in place (the room) or drive a fixed, wall-seeking pattern.
fn action(t: u32) -> Action {
    let t = f64::from(t);
    Action::Velocity([if (t / 37.0).sin() > -0.8 { 1.0 } else { -0.6 }, (t * 0.13).sin() * 0.9])
}

/// The episode from `seed` to its end (at most `limit` steps): every step's result.
fn play(config: Config, seed: u64, limit: u32, act: fn(u32) -> Action) -> Vec<StepResult> {
    let mut sim = Sim::new(config).unwrap();
    sim.reset(seed).unwrap();
    assert_eq!(sim.info().end_reason, EndReason::Running, "a reset is running");
    let mut out = Vec::new();
    for t in 0..limit {
        let r = sim.step(&[act(t)]).unwrap();
        let done = r.terminated || r.truncated;
        out.push(r);
        if done {
            break;
        }
    }
    assert!(sim.is_done(), "the episode ended within {limit} steps");
    out
}

/// Every step before the last is running; the last ends with `reason`, flagged as it says.
fn ends_with(steps: &[StepResult], reason: EndReason) {
    let (last, before) = steps.split_last().unwrap();
    assert!(before.iter().all(|r| r.info.end_reason == EndReason::Running));
    assert!(before.iter().all(|r| !r.terminated && !r.truncated));
    assert_eq!(last.info.end_reason, reason, "after {} steps", steps.len());
    assert_eq!(last.terminated, reason.is_termination());
    assert_eq!(last.truncated, reason == EndReason::Budget);
}

#[test]
fn a_closed_room_runs_out_of_frontiers() {
    let turn = |_| Action::Velocity([0.0, 1.0]);
    let steps = play(room_config("[episode]\nexplored_threshold = 0.0\n"), 0, 500, turn);
    ends_with(&steps, EndReason::NoFrontierLeft);
    assert_eq!(steps.last().unwrap().info.frontier_clusters, 0);
}

#[test]
fn no_frontier_left_wins_over_the_threshold_in_the_same_step() {
    let turn = |_| Action::Velocity([0.0, 1.0]);
    // The room is known after the first step: no frontier is left, and the known fraction is
    // far past 1 %; both hold in that step.
    let off = play(room_config("[episode]\nexplored_threshold = 0.0\n"), 0, 500, turn);
    let both = play(room_config("[episode]\nexplored_threshold = 0.01\n"), 0, 500, turn);
    assert_eq!((off.len(), both.len()), (1, 1));
    assert!(both[0].info.explored_fraction >= 0.01);
    ends_with(&both, EndReason::NoFrontierLeft);
}

#[test]
fn the_explored_threshold_ends_an_episode() {
    let steps = play(office("[episode]\nexplored_threshold = 0.3\n"), 3, 2000, action);
    ends_with(&steps, EndReason::ExploredThreshold);
    let last = steps.last().unwrap();
    assert!(last.info.explored_fraction >= 0.3);
    assert!(last.info.frontier_clusters > 0, "frontiers are left");
}

#[test]
fn the_budget_truncates() {
    let steps = play(office("[episode]\nmax_steps = 7\n"), 3, 100, action);
    assert_eq!(steps.len(), 7);
    ends_with(&steps, EndReason::Budget);
}

#[test]
fn a_threshold_of_zero_is_off() {
    // Without it (and without the frontier rule) only the budget ends the episode.
    let config = office("[episode]\nmax_steps = 60\nexplored_threshold = 0.0\n");
    let steps = play(config, 3, 100, action);
    assert_eq!(steps.len(), 60);
    ends_with(&steps, EndReason::Budget);
    let schema = env_core::config::config_schema();
    let row = schema.iter().find(|f| f.path == "episode.explored_threshold").unwrap();
    assert_eq!(row.range, "[0, 1]; 0 = off");
    for bad in ["-0.01", "1.01", "nan"] {
        let text = format!("[episode]\nexplored_threshold = {bad}\n");
        let e = Config::builtin("office", Some(text.parse().unwrap())).unwrap_err().to_string();
        assert!(e.contains("episode.explored_threshold") && e.contains("[0, 1]"), "{e}");
    }
}

#[test]
fn the_same_seed_ends_the_same_way() {
    for seed in [0, 1, 2] {
        let config = || office("[episode]\nexplored_threshold = 0.2\nmax_steps = 400\n");
        let a: Vec<_> =
            play(config(), seed, 400, action).iter().map(|r| r.info.end_reason).collect();
        let b: Vec<_> =
            play(config(), seed, 400, action).iter().map(|r| r.info.end_reason).collect();
        assert_eq!(a, b, "seed {seed}");
    }
}

#[test]
fn the_codes_and_names_are_the_layouts() {
    for (code, reason) in EndReason::ALL.iter().enumerate() {
        assert_eq!(usize::from(reason.code()), code);
        assert_eq!(reason.name(), EndReason::NAMES[code]);
    }
    assert_eq!(EndReason::NAMES, ["running", "no_frontier_left", "explored_threshold", "budget"]);
    let field = INFO.iter().find(|f| f.name == "end_reason").unwrap();
    assert_eq!((field.low, field.high), (0.0, 3.0));
    assert!(!field.step_only, "a reset reports 0 (running)");
}
