//! Bug: teammates deadlocked in a narrow looping corridor. Two `FrontierTeam` robots (utility,
//! n = 1) pressed against each other 0.41–0.47 m apart (radius 0.2 m) from step ~1000 to
//! 3000, 1216 collisions; with `nearest`, hundreds to thousands of collisions: planning
//! ignored the other robots and nothing resolved a head-on meeting. Now paths keep clear of
//! teammates by priority and the lower-priority robot gives way (`agents::Traffic`).
//!
//! On a lattice of 0.7 m corridors with dead-end branches (robots of 0.2 m cannot pass each
//! other; a 3 m lidar), robots spawned facing each other, for two and four robots, utility
//! n = 1 and 2 and nearest, velocity and frontier (navigator) action modes: no pair stays
//! within 2.5 radii for more than 50 consecutive steps, robots touch each other at most
//! [`MAX_ROBOT_CONTACTS`] pair-steps, all contacts (walls included) stay below
//! [`MAX_COLLISIONS`], and the corridors get explored ([`MIN_EXPLORED`] by [`STEPS`]).
//! Before the rule, four robots spent 60–180 consecutive steps pressed together and 80–365
//! pair-steps in contact per episode; two robots up to 65 (utility n = 2, seed 3).

mod common;

use agents::FrontierTeam;
use env_core::Sim;

/// Step budget of an episode.
const STEPS: u32 = 1500;
/// Explored fraction every episode reaches within [`STEPS`].
const MIN_EXPLORED: f64 = 0.99;
/// Pair-steps with two robots touching allowed per episode.
const MAX_ROBOT_CONTACTS: u64 = 5;
/// Robot-steps in contact with anything (mostly grazed wall corners at crossings) allowed
/// per episode.
const MAX_COLLISIONS: u64 = 250;
/// Longest run of steps a pair may spend within 2.5 radii.
const MAX_CLOSE_STEPS: u32 = 50;

fn check(robots: usize, policy: &str, mode: &str) {
    let cfg = common::corridor_config(robots, STEPS, &format!("[action]\nmode = {mode:?}\n"));
    let seeds: &[u64] = if robots == 2 { &[2, 3] } else { &[1, 2] };
    for &seed in seeds {
        let mut sim = Sim::new(cfg.clone()).unwrap();
        let mut team = FrontierTeam::new(common::choice(policy));
        let r = common::run(&mut sim, &mut team, seed);
        let label = format!("{robots} robots, {policy}, {mode} mode, seed {seed}");
        assert!(
            r.longest_close.0 <= MAX_CLOSE_STEPS,
            "{label}: a pair of robots stayed within 2.5 radii for {} consecutive steps, \
             up to step {}",
            r.longest_close.0,
            r.longest_close.1
        );
        assert!(
            r.robot_contacts <= MAX_ROBOT_CONTACTS,
            "{label}: robots touched for {} pair-steps by step {}",
            r.robot_contacts,
            r.steps
        );
        assert!(
            r.collisions < MAX_COLLISIONS,
            "{label}: {} collisions by step {}",
            r.collisions,
            r.steps
        );
        assert!(
            r.explored >= MIN_EXPLORED,
            "{label}: explored only {:.3} by step {} (explored {:.3} at step {})",
            r.explored,
            r.steps,
            r.coverage.get(STEPS as usize / 2).copied().unwrap_or(0.0),
            STEPS / 2
        );
    }
}

#[test]
fn two_robots_utility_n1_do_not_deadlock() {
    check(2, "utility_n1", "velocity");
}

#[test]
fn two_robots_utility_n2_do_not_deadlock() {
    check(2, "utility_n2", "velocity");
}

#[test]
fn two_robots_nearest_do_not_deadlock() {
    check(2, "nearest", "velocity");
}

#[test]
fn four_robots_utility_n1_do_not_deadlock() {
    check(4, "utility_n1", "velocity");
}

#[test]
fn four_robots_utility_n2_do_not_deadlock() {
    check(4, "utility_n2", "velocity");
}

#[test]
fn four_robots_nearest_do_not_deadlock() {
    check(4, "nearest", "velocity");
}

#[test]
fn two_robots_through_the_navigator_do_not_deadlock() {
    check(2, "utility_n1", "frontier");
}

#[test]
fn four_robots_through_the_navigator_do_not_deadlock() {
    check(4, "nearest", "frontier");
}
