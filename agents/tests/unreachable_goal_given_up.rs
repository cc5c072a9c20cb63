//! Bug: `NearestFrontier` and `FrontierTeam` kept choosing goals they could not reach or
//! observe, and dithered between two goals for hundreds of steps. Now a goal without
//! progress for `PROGRESS_TIMEOUT` steps is given up for the episode (`agents::blacklist`,
//! as ROS `explore_lite` does), identified by its position within `GOAL_RADIUS` (cluster
//! indices change every step), counted, and forgotten at reset.
//!
//! The goals are made unreachable by a robot that cannot move (a top speed of 1 mm/s): it
//! stands, so each goal it is sent to is given up `STAND_TIMEOUT` steps after it was first
//! chosen (a robot that moves without getting nearer: `PROGRESS_TIMEOUT`), and is not chosen
//! again while other goals are left.

mod common;

use agents::blacklist::{Blacklist, GOAL_RADIUS, PROGRESS_TIMEOUT, STAND_TIMEOUT};
use agents::{FrontierTeam, NearestFrontier};
use env_core::sim::Action;
use env_core::Sim;

fn stuck_sim() -> Sim {
    let cfg = common::corridor_config_with(1, 2000, "max_linear_speed = 0.001", "");
    let mut sim = Sim::new(cfg).unwrap();
    sim.reset(1).unwrap();
    sim
}

fn near(a: [f64; 2], b: [f64; 2]) -> bool {
    (a[0] - b[0]).hypot(a[1] - b[1]) < GOAL_RADIUS
}

#[test]
fn a_team_gives_up_an_unreachable_goal_after_the_timeout_and_never_returns_to_it() {
    for policy in ["utility_n1", "nearest"] {
        let mut sim = stuck_sim();
        let mut team = FrontierTeam::new(common::choice(policy));
        let mut first: Option<([f64; 2], u32)> = None;
        let mut given_up_at = None;
        for _ in 0..2 * STAND_TIMEOUT {
            let step = sim.step_id().step;
            let actions = team.act(&sim.view());
            let chosen = team.last_assignment[0].map(|j| sim.clusters().as_slice()[j].goal);
            if let (Some(g), None) = (chosen, first) {
                first = Some((g, step));
            }
            let (goal, since) = first.expect("the robot is sent to a goal at once");
            if given_up_at.is_none() && team.given_up() == 1 {
                given_up_at = Some(step);
                assert!(
                    near(team.given_up_goals()[0], goal),
                    "{policy}: step {step}: gave up {:?}, not the goal {goal:?} it was stuck on",
                    team.given_up_goals()[0]
                );
                assert!(
                    step - since <= STAND_TIMEOUT + 1,
                    "{policy}: step {step}: gave up only {} steps after choosing the goal",
                    step - since
                );
            }
            if given_up_at.is_some() {
                if let Some(g) = chosen {
                    assert!(
                        !near(g, goal),
                        "{policy}: step {step}: chose the given-up goal {goal:?} again ({g:?})"
                    );
                }
            }
            sim.step(&actions).unwrap();
        }
        assert!(given_up_at.is_some(), "{policy}: the unreachable goal was never given up");
        sim.reset(2).unwrap();
        team.act(&sim.view());
        assert_eq!(team.given_up(), 0, "{policy}: the blacklist survived the reset");
    }
}

#[test]
fn nearest_frontier_gives_up_an_unreachable_goal() {
    let mut sim = stuck_sim();
    let mut policy = NearestFrontier::new();
    let mut step = 0;
    while policy.given_up() == 0 {
        let a: Action = policy.act(&sim.view(), 0);
        sim.step(&[a]).unwrap();
        step += 1;
        assert!(step <= STAND_TIMEOUT + 2, "not given up by step {step}");
    }
    assert!(step >= STAND_TIMEOUT, "given up at step {step}, before the timeout");
}

#[test]
fn a_blacklist_follows_a_moving_goal_and_resets_per_episode() {
    let mut sim = stuck_sim();
    let mut list = Blacklist::default();
    list.sync(&sim.view());
    // The goal drifts by a few centimetres a step (its cluster shrinks): still the same goal.
    let mut given_up = None;
    for t in 0..=PROGRESS_TIMEOUT {
        #[allow(clippy::cast_precision_loss)]
        let goal = [5.0 + 0.002 * f64::from(t), 1.0];
        if list.report(0, t, goal, 3.0, false) {
            given_up = Some(t);
        }
    }
    assert_eq!(given_up, Some(PROGRESS_TIMEOUT), "a stalled goal is given up at the timeout");
    assert!(list.contains([5.2, 1.1]) && !list.contains([6.0, 1.0]));
    // Progress restarts the clock.
    for t in 0..=PROGRESS_TIMEOUT {
        assert!(
            !list.report(0, t, [1.0, 1.0], 10.0 - 0.2 * f64::from(t), false),
            "step {t}: progress"
        );
    }
    sim.step(&[Action::Velocity([0.0, 0.0])]).unwrap();
    sim.reset(3).unwrap();
    list.sync(&sim.view());
    assert_eq!(list.given_up(), 0, "a new episode starts with an empty blacklist");
    assert!(!list.contains([5.2, 1.1]));
}

#[test]
fn a_robot_standing_where_its_route_ends_gives_the_goal_up_after_the_arrival_timeout() {
    // Regression: the highest-priority robot of a safe-region team stood 124 steps at the block
    // it looked at its goal from, 2.4 m away, the frontier staying; the route cost to that
    // block wobbled by more than PROGRESS_STEP as teammates moved, which passed for progress.
    let sim = stuck_sim();
    let mut list = Blacklist::default();
    list.sync(&sim.view());
    let goal = [5.0, 1.0];
    let mut given_up = None;
    for t in 0..=PROGRESS_TIMEOUT {
        let wobble = if t % 2 == 0 { 0.4 } else { 0.1 };
        if list.report(0, t, goal, wobble, true) {
            given_up = Some(t);
            break;
        }
    }
    assert_eq!(
        given_up,
        Some(STAND_TIMEOUT),
        "standing at its path's end: given up at the arrival timeout"
    );
    // A robot still on its way keeps the goal while it progresses.
    let mut list = Blacklist::default();
    list.sync(&sim.view());
    for t in 0..=PROGRESS_TIMEOUT {
        assert!(
            !list.report(0, t, goal, 20.0 - 0.12 * f64::from(t), false),
            "step {t}: on its way, progressing"
        );
    }
}
