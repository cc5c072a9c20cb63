//! Inputs that were once accepted and did the wrong thing, each now refused or handled:
//! tables given as arrays (read field by field), short spawn poses (an untagged-enum message),
//! overlapping spawn poses, one spawn pose for a whole team (the robots stacked), sensor models under which no cell can become free, map origins far
//! from (0, 0) (robots froze: physics ran in f32 world coordinates), special files as
//! scenarios (a FIFO blocked). And the episode log that copies of a running episode replay.

use env_core::sim::{Action, EpisodeLog};
use env_core::{Config, CoreError, Sim};

fn config(text: &str) -> Result<Config, CoreError> {
    Config::from_toml_str(text, "test", None)
}

fn field_of(err: CoreError) -> String {
    match err {
        CoreError::Config { field, .. } => field,
        other => panic!("expected a config error, got {other}"),
    }
}

#[test]
fn an_array_for_a_table_is_refused_not_read_positionally() {
    for (text, field) in [
        ("lidar = [1, 2]", "lidar"),
        ("[world]\ngenerator = \"rooms\"\nrooms = [1, 2]", "world.rooms"),
        ("episode = 3", "episode"),
    ] {
        let err = config(text).expect_err(text);
        let message = err.to_string();
        assert_eq!(field_of(err), field, "{text}");
        assert!(message.contains("must be a table"), "{text}: {message}");
    }
}

#[test]
fn a_short_spawn_pose_says_what_a_pose_is() {
    let err = config("[robot]\nspawn = [[1.0, 1.0]]").unwrap_err();
    let message = err.to_string();
    assert!(message.contains("three numbers") && !message.contains("untagged"), "{message}");
    assert!(config("[robot]\nspawn = [[1, 1, 0]]").is_ok(), "integers are numbers");
}

#[test]
fn robots_spawned_inside_each_other_are_refused() {
    let text = "[robot]\ncount = 2\nradius = 0.2\nspawn = [[3.0, 3.0, 0.0], [3.3, 3.0, 0.0]]";
    assert_eq!(field_of(config(text).unwrap_err()), "robot.spawn[1]");
    let apart = "[robot]\ncount = 2\nradius = 0.2\nspawn = [[3.0, 3.0, 0.0], [3.5, 3.0, 0.0]]";
    assert!(config(apart).is_ok(), "two radii apart is allowed");
}

#[test]
fn one_spawn_pose_for_a_team_is_refused() {
    let text = "[robot]\ncount = 8\nspawn = [[27.0, 3.0, 1.5708]]";
    let err = config(text).unwrap_err();
    let message = err.to_string();
    assert!(
        message.contains("one pose for 8 robots") && message.contains("one pose per robot"),
        "{message}"
    );
    assert_eq!(field_of(err), "robot.spawn");
    assert!(
        config("[robot]\ncount = 8\nspawn = [\"random\"]").is_ok(),
        "one random entry serves all"
    );
    assert!(
        config("[robot]\ncount = 1\nspawn = [[1.0, 1.0, 0.0]]").is_ok(),
        "one pose for one robot"
    );
}

#[test]
fn a_sensor_model_where_no_cell_becomes_free_or_occupied_is_refused() {
    // Checked when the simulator builds its sensor model from the (range-checked) config.
    let sim = |text: &str| Sim::new(config(text).unwrap());
    let free = "[map]\np_miss = 0.3\np_min = 0.3\nfree_threshold = 0.3";
    assert_eq!(field_of(sim(free).unwrap_err()), "map.free_threshold");
    let occupied = "[map]\np_hit = 0.5001\np_max = 0.5001\noccupied_threshold = 0.5001";
    assert_eq!(field_of(sim(occupied).unwrap_err()), "map.occupied_threshold");
    // One log-odds step of room is enough.
    assert!(sim("[map]\np_miss = 0.3\np_min = 0.29\nfree_threshold = 0.3").is_ok());
}

#[test]
fn a_fifo_as_scenario_file_is_refused_without_blocking() {
    let dir = std::env::temp_dir().join(format!("frontier-gym-fifo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("scenario.toml");
    let _ = std::fs::remove_file(&fifo);
    let status = std::process::Command::new("mkfifo").arg(&fifo).status();
    if !status.is_ok_and(|s| s.success()) {
        return; // no mkfifo on this system
    }
    let message = Config::load(fifo.to_str().unwrap(), None).unwrap_err().to_string();
    assert!(message.contains("not a regular file"), "{message}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A 20 m square room as a PGM with its ROS YAML at `origin`, in a fresh folder.
fn room_map(name: &str, origin: f64) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("frontier-gym-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let side = 400;
    let mut pgm = format!("P5\n{side} {side}\n255\n").into_bytes();
    for y in 0..side {
        for x in 0..side {
            let wall = x == 0 || y == 0 || x == side - 1 || y == side - 1;
            pgm.push(if wall { 0 } else { 254 });
        }
    }
    std::fs::write(dir.join("room.pgm"), pgm).unwrap();
    let yaml = format!(
        "image: room.pgm\nresolution: 0.05\norigin: [{origin:?}, {origin:?}, 0.0]\nnegate: 0\n\
         occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    );
    std::fs::write(dir.join("room.yaml"), yaml).unwrap();
    dir.join("room.yaml")
}

#[test]
fn robots_move_the_same_far_from_the_origin() {
    let mut travelled = Vec::new();
    for origin in [0.0, 1e6, 1e8] {
        let yaml = room_map(&format!("origin-{origin}"), origin);
        let text = format!(
            "[world]\ngenerator = \"file\"\nmap_file = {:?}\n[robot]\nspawn = [[{}, {}, 0.0]]",
            yaml.display().to_string(),
            origin + 2.5,
            origin + 2.5
        );
        let mut sim = Sim::new(config(&text).unwrap()).unwrap();
        sim.reset(0).unwrap();
        let start = sim.poses()[0];
        for step in 0..20 {
            let r = sim.step(&[Action::Velocity([1.0, 0.0])]).unwrap();
            assert!(!r.terminated && !r.truncated, "origin {origin}: ended at step {step}");
        }
        let end = sim.poses()[0];
        travelled.push(((end[0] - start[0]), (end[1] - start[1])));
        std::fs::remove_dir_all(yaml.parent().unwrap()).unwrap();
    }
    let (dx0, _) = travelled[0];
    assert!((dx0 - 1.2).abs() < 1e-3, "20 steps at 0.6 m/s: {dx0}");
    for (i, &(dx, dy)) in travelled.iter().enumerate() {
        assert!((dx - dx0).abs() < 1e-6 && dy.abs() < 1e-6, "origin #{i}: moved ({dx}, {dy})");
    }
}

#[test]
fn an_origin_beyond_a_billion_metres_is_refused() {
    let yaml = room_map("far", 1e12);
    let text =
        format!("[world]\ngenerator = \"file\"\nmap_file = {:?}", yaml.display().to_string());
    let err = Sim::new(config(&text).unwrap()).unwrap_err();
    assert!(matches!(err, CoreError::MapFile { .. }), "{err}");
    assert!(err.to_string().contains("origin"), "{err}");
    std::fs::remove_dir_all(yaml.parent().unwrap()).unwrap();
}

#[test]
fn replaying_the_episode_log_rebuilds_the_episode() {
    let cfg = config("[lidar]\nbeams = 90").unwrap();
    let mut sim = Sim::new(cfg.clone()).unwrap();
    assert!(sim.episode_log().is_none(), "no log before the first reset");
    sim.reset(21).unwrap();
    for i in 0..30 {
        let turn = f64::from(i % 7) / 3.0 - 1.0;
        sim.step(&[Action::Velocity([0.8, turn])]).unwrap();
    }
    let log: EpisodeLog = sim.episode_log().unwrap().clone();
    assert_eq!((log.seed, log.actions.len()), (21, 30));
    let mut copy = Sim::new(cfg).unwrap();
    copy.replay(&log).unwrap();
    assert_eq!(copy.poses(), sim.poses(), "poses after the replay");
    assert_eq!(copy.belief().entropy_fixed(), sim.belief().entropy_fixed(), "entropy");
    assert_eq!(copy.frontier().sorted(), sim.frontier().sorted(), "frontier cells");
    for step in 0..10 {
        let a = [Action::Velocity([0.5, -0.3])];
        let (x, y) = (sim.step(&a).unwrap(), copy.step(&a).unwrap());
        assert_eq!(x.reward.to_bits(), y.reward.to_bits(), "reward at step {step} after");
        assert_eq!(copy.poses(), sim.poses(), "poses at step {step} after");
    }
}
