//! Episode digests: seeded episodes in every scenario, action mode, map-sharing mode and
//! detector, hashed (observations, rewards, ends, info without wall times) and compared with
//! recorded digests. A refactor of the step must leave every episode bit for bit as it was; a
//! deliberate behaviour change updates the table and says why in its commit (last: a robot
//! that gives way to a teammate moves until every point of its block is clear of the other's
//! path, while it holds it follows its own path if that leads away, and where it waits it turns
//! to face its own path: `warehouse frontier` and `hotel team utility`; before that the navigator's paths no longer entered blocks
//! within a robot radius of a wall from open ground, looked at goals no robot reaches from a
//! block that sees them, and every command was checked one step ahead against the known
//! walls: the three waypoint cases).
//!
//! `FRONTIER_GYM_PRINT_DIGESTS=1 cargo test -p agents --test digests -- --nocapture` prints
//! the table.

// Digests are opaque hashes, kept as printed so a new table can be pasted in.
#![allow(clippy::unreadable_literal)]

use agents::navigation::GridNavigator;
use agents::{Choice, FrontierTeam, NearestFrontier, Utility};
use env_core::sim::{Action, Observation};
use env_core::{Config, Sim};

/// FNV-1a, 64 bit: stable across platforms and Rust versions, unlike `DefaultHasher`.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn f64(&mut self, v: f64) {
        self.bytes(&v.to_bits().to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }
}

/// How the actions of an episode are chosen.
#[derive(Clone, Copy, Debug)]
enum Driver {
    /// A fixed, seed-free sequence in the configured mode.
    Scripted,
    /// `NearestFrontier` per robot.
    Nearest,
    /// `FrontierTeam` with Visser & Slamet's utility, n = 1.
    Team,
}

fn scripted(mode: &str, step: u32, robot: usize) -> Action {
    let k = step as usize + 17 * robot;
    let t = f64::from(step) + 17.0 * f64::from(u32::try_from(robot).unwrap());
    match mode {
        "velocity" => Action::Velocity([
            if (t / 37.0).sin() > -0.8 { 1.0 } else { -0.6 },
            (t * 0.13).sin() * 0.9,
        ]),
        "discrete" => Action::Discrete([0, 0, 1, 0, 2, 3, 0, 4][(k / 5) % 8]),
        "frontier" => Action::Frontier([0, 1, 0, 2][(k / 10) % 4]),
        "waypoint" => Action::Waypoint([(t * 0.05).cos() * 0.8, (t * 0.07).sin() * 0.8]),
        other => panic!("unknown mode {other}"),
    }
}

fn config(scenario: &str, overrides: &str) -> Config {
    let table: toml::Table = overrides.parse().unwrap();
    Config::builtin(scenario, Some(table)).unwrap()
}

/// The digest of `steps` steps from `seed` (or fewer, when the episode ends first).
fn digest(scenario: &str, overrides: &str, driver: Driver, seed: u64, steps: u32) -> u64 {
    let cfg = config(scenario, overrides);
    let mode = cfg.action.mode.name();
    let mut sim = Sim::new(cfg).unwrap();
    sim.set_navigator(Box::new(GridNavigator::new()));
    sim.reset(seed).unwrap();
    let n = sim.poses().len();
    let mut h = Fnv::new();
    let mut obs = Observation::default();
    let mut nearest: Vec<NearestFrontier> = (0..n).map(|_| NearestFrontier::new()).collect();
    let mut team = FrontierTeam::new(Choice::Utility(Utility::Power { n: 1.0 }));
    for t in 0..steps {
        for robot in 0..n {
            sim.observe(robot, &mut obs).unwrap();
            h.bytes(&obs.map);
            h.bytes(&obs.global_map);
            for v in obs.frontiers.iter().chain(&obs.state) {
                h.bytes(&v.to_le_bytes());
            }
            for m in sim.action_mask(robot).unwrap() {
                h.bytes(&[u8::from(m)]);
            }
        }
        let actions: Vec<Action> = match driver {
            Driver::Scripted => (0..n).map(|r| scripted(mode, t, r)).collect(),
            Driver::Nearest => (0..n).map(|r| nearest[r].act(&sim.view(), r)).collect(),
            Driver::Team => team.act(&sim.view()),
        };
        let r = sim.step(&actions).unwrap();
        h.f64(r.reward);
        for &x in &r.robot_rewards {
            h.f64(x);
        }
        h.bytes(&[u8::from(r.terminated), u8::from(r.truncated)]);
        let i = &r.info;
        for v in [i.explored_fraction, i.entropy, i.information_gain, i.overlap_area] {
            h.f64(v);
        }
        h.f64(i.overlap_fraction);
        for &v in i.robot_gains.iter().chain(&i.robot_path_lengths) {
            h.f64(v);
        }
        for v in [
            u64::from(i.collisions),
            i.total_collisions,
            i.frontier_cells as u64,
            i.frontier_clusters as u64,
            i.changed_cells as u64,
            i.merged_cells as u64,
            u64::from(i.step),
        ] {
            h.u64(v);
        }
        for p in sim.poses() {
            for &x in p {
                h.f64(x);
            }
        }
        if r.terminated || r.truncated {
            break;
        }
    }
    h.0
}

/// Episodes covering every scenario × action mode, every detector, every sharing mode and the
/// baseline policies; (label, scenario, overrides, driver, seed, steps, recorded digest).
#[allow(clippy::type_complexity)]
const CASES: &[(&str, &str, &str, Driver, u64, u32, u64)] = &[
    ("office velocity", "office", "", Driver::Scripted, 3, 60, 0x0e91f43d6d0d372b),
    (
        "office discrete",
        "office",
        "action.mode = \"discrete\"",
        Driver::Scripted,
        3,
        60,
        0xabcdd0bc8f7fe16d,
    ),
    (
        "office frontier",
        "office",
        "action.mode = \"frontier\"",
        Driver::Scripted,
        3,
        60,
        0xa31d9e90e39d8a29,
    ),
    (
        "office waypoint",
        "office",
        "action.mode = \"waypoint\"",
        Driver::Scripted,
        3,
        60,
        0x0af15ac9bb7f4410,
    ),
    ("cave velocity", "cave", "", Driver::Scripted, 1, 60, 0x53577218bc50aed8),
    (
        "cave discrete",
        "cave",
        "action.mode = \"discrete\"",
        Driver::Scripted,
        1,
        60,
        0xd04d0ce351d4aa91,
    ),
    (
        "cave frontier",
        "cave",
        "action.mode = \"frontier\"",
        Driver::Scripted,
        1,
        60,
        0x371192c52503bbaf,
    ),
    (
        "cave waypoint",
        "cave",
        "action.mode = \"waypoint\"",
        Driver::Scripted,
        1,
        60,
        0x1cc08c26008d30e9,
    ),
    ("open_field velocity", "open_field", "", Driver::Scripted, 2, 60, 0x65b85ef36aba9650),
    (
        "open_field frontier",
        "open_field",
        "action.mode = \"frontier\"",
        Driver::Scripted,
        2,
        60,
        0x0173f62624926d67,
    ),
    (
        "open_field waypoint",
        "open_field",
        "action.mode = \"waypoint\"",
        Driver::Scripted,
        2,
        60,
        0xb3d635da1d876486,
    ),
    ("hotel velocity", "hotel", "", Driver::Scripted, 4, 40, 0x6fc8b6721314c7e1),
    (
        "hotel discrete",
        "hotel",
        "action.mode = \"discrete\"",
        Driver::Scripted,
        4,
        40,
        0xa85d65a59ccd5084,
    ),
    (
        "hotel frontier",
        "hotel",
        "action.mode = \"frontier\"",
        Driver::Scripted,
        4,
        40,
        0xbabdb3cd297ad5f0,
    ),
    (
        "hotel waypoint",
        "hotel",
        "action.mode = \"waypoint\"",
        Driver::Scripted,
        4,
        40,
        0x83f697e2c57f374d,
    ),
    ("warehouse velocity", "warehouse", "", Driver::Scripted, 5, 25, 0x6d27dc2f0b9342d8),
    (
        "warehouse frontier",
        "warehouse",
        "action.mode = \"frontier\"",
        Driver::Scripted,
        5,
        25,
        0xe0e8b544aae284eb,
    ),
    (
        "detector naive",
        "office",
        "frontier.detector = \"naive\"",
        Driver::Scripted,
        7,
        50,
        0x3699682a460a05b7,
    ),
    (
        "detector wfd",
        "office",
        "frontier.detector = \"wfd\"",
        Driver::Scripted,
        7,
        50,
        0x3699682a460a05b7,
    ),
    (
        "detector wfd_inc",
        "office",
        "frontier.detector = \"wfd_inc\"",
        Driver::Scripted,
        7,
        50,
        0x3699682a460a05b7,
    ),
    (
        "detector wfd_ip",
        "office",
        "frontier.detector = \"wfd_ip\"",
        Driver::Scripted,
        7,
        50,
        0x3699682a460a05b7,
    ),
    (
        "detector ffd",
        "office",
        "frontier.detector = \"ffd\"",
        Driver::Scripted,
        7,
        50,
        0x3699682a460a05b7,
    ),
    (
        "detector ffd_paper",
        "office",
        "frontier.detector = \"ffd_paper\"",
        Driver::Scripted,
        7,
        50,
        0x00438aeb2767ac91,
    ),
    (
        "detector local",
        "office",
        "frontier.detector = \"local\"",
        Driver::Scripted,
        7,
        50,
        0x3699682a460a05b7,
    ),
    (
        "cave ffd",
        "cave",
        "frontier.detector = \"ffd\"",
        Driver::Scripted,
        8,
        50,
        0x0f7655e696540e02,
    ),
    (
        "cave ffd_paper",
        "cave",
        "frontier.detector = \"ffd_paper\"",
        Driver::Scripted,
        8,
        50,
        0x50d9d059031b13c1,
    ),
    (
        "hotel individual",
        "hotel",
        "map.sharing = \"individual\"",
        Driver::Team,
        2,
        60,
        0x20659daad828451e,
    ),
    (
        "hotel comm_range",
        "hotel",
        "map.sharing = \"comm_range\"",
        Driver::Team,
        2,
        60,
        0x0a52934760c16e22,
    ),
    (
        "hotel comm_range wfd_ip frontier",
        "hotel",
        "map.sharing = \"comm_range\"\nfrontier.detector = \"wfd_ip\"\naction.mode = \"frontier\"",
        Driver::Team,
        6,
        60,
        0xb89b736546ae27f0,
    ),
    ("hotel team utility", "hotel", "", Driver::Team, 2, 80, 0xc52909348aba6fa4),
    (
        "hotel team utility discrete",
        "hotel",
        "action.mode = \"discrete\"",
        Driver::Team,
        2,
        60,
        0x59a2f896cb43b681,
    ),
    ("warehouse team utility", "warehouse", "", Driver::Team, 1, 30, 0x95b91d36bb280d30),
    ("office nearest", "office", "", Driver::Nearest, 9, 120, 0x86c14097cc56a672),
    (
        "office nearest frontier",
        "office",
        "action.mode = \"frontier\"",
        Driver::Nearest,
        9,
        120,
        0x86c14097cc56a672,
    ),
    (
        "cave nearest waypoint",
        "cave",
        "action.mode = \"waypoint\"",
        Driver::Nearest,
        9,
        80,
        0xbb51e3755fca8e22,
    ),
    (
        "office penalties",
        "office",
        "reward.collision_penalty = 0.5\nreward.time_penalty = 0.01\nmap.entropy = \"paper\"",
        Driver::Scripted,
        10,
        60,
        0x15b693c5d9595f0e,
    ),
];

#[test]
fn episodes_match_their_recorded_digests() {
    let print = std::env::var_os("FRONTIER_GYM_PRINT_DIGESTS").is_some();
    let mut wrong = Vec::new();
    for &(label, scenario, overrides, driver, seed, steps, want) in CASES {
        let got = digest(scenario, overrides, driver, seed, steps);
        if print {
            println!("{label:40} {got:#018x}");
        }
        if got != want {
            wrong.push(format!("{label}: digest {got:#018x}, recorded {want:#018x}"));
        }
    }
    assert!(wrong.is_empty(), "episodes changed:\n{}", wrong.join("\n"));
}

#[test]
fn the_digest_sees_a_change_of_seed_and_of_action() {
    let a = digest("office", "", Driver::Scripted, 3, 20);
    assert_eq!(a, digest("office", "", Driver::Scripted, 3, 20), "same seed, same digest");
    assert_ne!(a, digest("office", "", Driver::Scripted, 4, 20), "another seed");
    assert_ne!(a, digest("office", "action.mode = \"discrete\"", Driver::Scripted, 3, 20));
}

#[test]
fn nearest_frontier_is_the_teams_nearest_choice_in_every_mode() {
    // The navigator of the frontier mode drives as the policy does in the velocity mode.
    let velocity = digest("office", "", Driver::Nearest, 5, 80);
    let frontier = digest("office", "action.mode = \"frontier\"", Driver::Nearest, 5, 80);
    assert_eq!(velocity, frontier, "NearestFrontier: velocity and frontier episodes differ");
    // Per-robot policies on a team take their robot's part of the team's decision.
    let mut sim = Sim::new(config("hotel", "")).unwrap();
    sim.reset(2).unwrap();
    let mut own: Vec<NearestFrontier> = (0..2).map(|_| NearestFrontier::new()).collect();
    let mut team = FrontierTeam::new(Choice::Nearest);
    for t in 0..60 {
        let want = team.act(&sim.view());
        let got: Vec<Action> = (0..2).map(|r| own[r].act(&sim.view(), r)).collect();
        assert_eq!(got, want, "step {t}: per-robot NearestFrontier differs from the team's");
        sim.step(&got).unwrap();
    }
}
