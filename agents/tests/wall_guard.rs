//! Regression: robots pressed against walls they knew (shelves of aisles a hand wider than the
//! robot, a box's corner at a wedge's mouth): pure pursuit cut corners and planning on blocks
//! let paths pass closer than the robot's radius. Every command now goes through
//! `navigation::keep_off_walls`, a one-step look-ahead against the belief's wall cells: the
//! disc never reaches the wall, and drives on instead of standing before it.

mod common;

use agents::navigation::{keep_off_walls, wall_clearance, WALL_MARGIN};
use env_core::sim::Action;
use env_core::Sim;

/// A 2 × 2 m room (0.05 m cells), a robot of 0.2 m at `spawn`, the lidar exact.
fn room(spawn: [f64; 3]) -> Sim {
    common::open_room(40, &[spawn], 1000)
}

#[test]
fn a_robot_told_to_drive_into_a_wall_stops_short_and_turns() {
    // Facing the east wall (its face at x = 1.9 m) from 0.5 m.
    let mut sim = room([1.4, 1.0, 0.0]);
    let (mut nearest, mut contacts) = (f64::INFINITY, 0);
    for step in 0..30 {
        let command = keep_off_walls(&sim.view(), 0, [1.0, 0.0]);
        let r = sim.step(&[Action::Velocity(command)]).unwrap();
        contacts = r.info.total_collisions;
        let p = sim.poses()[0];
        let clearance = wall_clearance(sim.view().belief_of(0), [p[0], p[1]], 1.0) - 0.2;
        assert!(clearance > 0.0, "step {step}: the disc overlaps the wall by {} m", -clearance);
        nearest = nearest.min(clearance);
    }
    // Told to drive on into the wall, it slides along it within the margin (the physics counts
    // that as contact, within 2 cm), but it never stands pressed against it.
    assert!(contacts < 30, "in contact on every step");
    // It came within 10 cm, then turned away rather than standing before the wall.
    assert!(nearest < 0.1, "the robot approached the wall (closest {nearest} m)");
    let heading = sim.poses()[0][2];
    assert!(
        heading.abs() > 0.5,
        "the robot turned after it stopped short of the wall (heading {heading})"
    );
}

#[test]
fn a_robot_closer_than_the_margin_backs_away_from_the_wall_ahead() {
    // 5 mm from the east wall, facing it: whatever is commanded, it first reverses.
    let sim = room([1.695, 1.0, 0.0]);
    let p = sim.poses()[0];
    let before = wall_clearance(sim.view().belief_of(0), [p[0], p[1]], 1.0) - 0.2;
    assert!(before < WALL_MARGIN, "the robot starts within the margin ({before} m)");
    let [v, _] = keep_off_walls(&sim.view(), 0, [0.0, 0.0]);
    assert!(v < 0.0, "backs away: v = {v}");
    let [v, _] = keep_off_walls(&sim.view(), 0, [1.0, 0.0]);
    assert!(v < 0.0, "a forward command into the wall becomes a reverse: v = {v}");
}
