//! A narrow looping corridor world, an open room and a team runner shared by the regression
//! tests (and the measurement example, which includes this file).
#![allow(dead_code)]

use std::path::PathBuf;

use agents::navigation::GridNavigator;
use agents::{Choice, FrontierTeam, Utility};
use env_core::world::{save_ros_map, GroundTruth};
use env_core::{Config, GridSpec, Sim};

/// Cell side of the corridor world, metres.
pub const RES: f64 = 0.05;
/// Width of its corridors, metres: below two robot diameters plus clearance (0.2 m robots
/// cannot pass each other).
pub const CORRIDOR: f64 = 0.7;

/// Lines of the corridor lattice (their lower edges), metres: multiples of 0.4 m, the
/// robot-sized route blocks.
const COLUMNS: [f64; 5] = [0.4, 3.6, 6.8, 10.0, 13.2];
const ROWS: [f64; 4] = [0.4, 3.2, 6.0, 8.8];

/// A 14.4 × 10 m lattice of [`CORRIDOR`]-wide corridors (five north–south, four east–west:
/// twelve loops), and in each of the twelve blocks between them a dead-end branch 1.3 m long
/// going north from the corridor below; everything else wall. With a short lidar the robots
/// have to drive the corridors, meet at crossings and head-on in the dead ends.
pub fn corridor_world() -> GroundTruth {
    let (w, h) = (288, 200);
    let spec = GridSpec::new(w, h, RES, [0.0, 0.0]).unwrap();
    let mut truth = GroundTruth::filled(spec, true);
    let within = |v: f64, lo: f64, hi: f64| v >= lo && v < hi;
    let (x_end, y_end) = (COLUMNS[4] + CORRIDOR, ROWS[3] + CORRIDOR);
    for iy in 0..h {
        for ix in 0..w {
            #[allow(clippy::cast_precision_loss)]
            let (x, y) = ((ix as f64 + 0.5) * RES, (iy as f64 + 0.5) * RES);
            let column =
                COLUMNS.iter().any(|&c| within(x, c, c + CORRIDOR)) && within(y, ROWS[0], y_end);
            let row =
                ROWS.iter().any(|&r| within(y, r, r + CORRIDOR)) && within(x, COLUMNS[0], x_end);
            let branch = COLUMNS[..4].iter().any(|&c| within(x, c + 1.6, c + 1.6 + CORRIDOR))
                && ROWS[..3].iter().any(|&r| within(y, r + CORRIDOR, r + 2.0));
            if column || row || branch {
                truth.set_occupied(ix, iy, false);
            }
        }
    }
    truth
}

/// Spawn poses in the corridor world: robots 0 and 1 face each other in the south corridor,
/// robots 2 and 3 in the west corridor.
pub const SPAWN: [[f64; 3]; 4] = [
    [1.5, 0.75, 0.0],
    [3.0, 0.75, std::f64::consts::PI],
    [0.75, 1.8, std::f64::consts::FRAC_PI_2],
    [0.75, 2.9, -std::f64::consts::FRAC_PI_2],
];

/// The corridor world (written as a ROS map in a folder of this process) with `robots` robots
/// of radius 0.2 m, a 3 m lidar, `max_steps` steps, plus `extra` TOML.
pub fn corridor_config(robots: usize, max_steps: u32, extra: &str) -> Config {
    corridor_config_with(robots, max_steps, "", extra)
}

/// [`corridor_config`] with `robot` TOML lines added to its `[robot]` table.
pub fn corridor_config_with(robots: usize, max_steps: u32, robot: &str, extra: &str) -> Config {
    static FILES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!("agents_corridor_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let k = FILES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path: PathBuf = dir.join(format!("corridor_{k}.yaml"));
    save_ros_map(&corridor_world(), &path).unwrap();
    let text = format!(
        "[world]\ngenerator = \"file\"\nmap_file = {:?}\nresolution = {RES}\n\
         [robot]\ncount = {robots}\nradius = 0.2\nspawn = {:?}\n{robot}\n[lidar]\nmax_range = 3.0\n\
         [episode]\nmax_steps = {max_steps}\nexplored_threshold = 0.99\n{extra}",
        path.to_str().unwrap(),
        &SPAWN[..robots],
    );
    Config::builtin("office", Some(text.parse().unwrap())).unwrap()
}

/// The policies the tests and measurements run, by name.
pub fn choice(name: &str) -> Choice {
    match name {
        "utility_n1" => Choice::Utility(Utility::Power { n: 1.0 }),
        "utility_n2" => Choice::Utility(Utility::Power { n: 2.0 }),
        "nearest" => Choice::Nearest,
        other => panic!("unknown policy {other}"),
    }
}

/// What an episode of a team showed.
#[derive(Debug, Clone, Default)]
pub struct Run {
    pub steps: u32,
    pub explored: f64,
    pub steps_to_99: Option<u32>,
    /// Robot-steps in contact with a wall or a robot (the simulator's `total_collisions`).
    pub collisions: u64,
    /// Pair-steps with two robots closer than 2.05 radii (touching, up to the contact
    /// margin): the robot-robot part of the collisions.
    pub robot_contacts: u64,
    /// The longest run of consecutive steps some pair of robots spent within 2.5 radii of each
    /// other, and the step it ended at.
    pub longest_close: (u32, u32),
    /// Explored fraction after each step.
    pub coverage: Vec<f64>,
}

/// One episode of `team` on `sim` (reset with `seed`), in its action mode (the simulator's
/// `GridNavigator` drives goal-directed modes).
pub fn run(sim: &mut Sim, team: &mut FrontierTeam, seed: u64) -> Run {
    sim.set_navigator(Box::new(GridNavigator::new()));
    sim.reset(seed).unwrap();
    let radius = sim.config().robot.radius;
    let n = sim.poses().len();
    let mut close = vec![0u32; n * n];
    let mut out = Run::default();
    loop {
        let actions = team.act(&sim.view());
        let r = sim.step(&actions).unwrap();
        let poses = sim.poses();
        for i in 0..n {
            for j in i + 1..n {
                let d = (poses[i][0] - poses[j][0]).hypot(poses[i][1] - poses[j][1]);
                out.robot_contacts += u64::from(d < 2.05 * radius);
                let c = &mut close[i * n + j];
                *c = if d < 2.5 * radius { *c + 1 } else { 0 };
                if *c > out.longest_close.0 {
                    out.longest_close = (*c, r.info.step);
                }
            }
        }
        out.coverage.push(r.info.explored_fraction);
        if out.steps_to_99.is_none() && r.info.explored_fraction >= 0.99 {
            out.steps_to_99 = Some(r.info.step);
        }
        out.steps = r.info.step;
        out.explored = r.info.explored_fraction;
        out.collisions = r.info.total_collisions;
        if r.terminated || r.truncated {
            return out;
        }
    }
}

/// A simulator (reset with seed 0) on an open square room of `cells` × `cells` cells of 0.05 m
/// with a wall two cells thick around it, robots of 0.2 m at `spawn`, an exact lidar, and
/// episodes that do not end when the room is known (at `max_steps` only).
pub fn open_room(cells: usize, spawn: &[[f64; 3]], max_steps: u32) -> Sim {
    static FILES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let spec = GridSpec::new(cells, cells, 0.05, [0.0, 0.0]).unwrap();
    let mut truth = GroundTruth::filled(spec, true);
    for iy in 2..cells - 2 {
        for ix in 2..cells - 2 {
            truth.set_occupied(ix, iy, false);
        }
    }
    let dir = std::env::temp_dir().join(format!("agents_room_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let k = FILES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = dir.join(format!("room_{k}.pgm"));
    env_core::world::save_pgm(&truth, &path).unwrap();
    let text = format!(
        "[world]\ngenerator = \"file\"\nmap_file = {:?}\nresolution = 0.05\n\
         [robot]\ncount = {}\nradius = 0.2\nspawn = {spawn:?}\n[lidar]\nnoise_std = 0.0\n\
         [episode]\nexplored_threshold = 0.0\nend_without_frontiers = false\nmax_steps = {max_steps}\n",
        path.to_str().unwrap(),
        spawn.len(),
    );
    let mut sim =
        Sim::new(Config::builtin("office", Some(text.parse().unwrap())).unwrap()).unwrap();
    sim.reset(0).unwrap();
    sim
}
