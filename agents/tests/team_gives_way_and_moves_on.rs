//! Bug: a robot that gave way to a teammate stood still while the teammate worked nearby, up
//! to 53 steps in a row (10–19 % of short team episodes on the real-style maps). It drove to
//! the nearest block whose *centre* was clear of the other's path; standing in that block, its
//! own position could still be within the keep-apart distance, so it stayed in conflict and
//! "gave way" to the block it stood in, not moving. Then, clear, it waited out the hold even
//! when its own path led away from the other's.
//!
//! Now the block it gives way to is clear in every point, while it holds it follows its own
//! path if that path's first stretch keeps clear of the other's, and where it waits it turns
//! to face its own path, to drive off at once (`agents::Traffic`).

mod common;

use agents::navigation::{SyncedGrid, KEEP_APART};
use agents::Traffic;
use env_core::sim::Action;
use env_core::Sim;

const RADIUS: f64 = 0.2;
/// Where robot 0 stands and the height of the lane it drives east along, metres.
const LANE_START: [f64; 2] = [1.0, 2.03];

/// A 5 × 5 m open room (0.05 m cells), two robots of [`RADIUS`]: robot 0 at [`LANE_START`]
/// facing east, robot 1 at `(2.0, y)` facing north.
fn room(y: f64) -> Sim {
    let spawn = [[LANE_START[0], LANE_START[1], 0.0], [2.0, y, std::f64::consts::FRAC_PI_2]];
    common::open_room(100, &spawn, 100)
}

/// Robot 0's path: east along the lane, 2.5 m.
fn lane() -> Vec<[f64; 2]> {
    (0..=50).map(|k| [LANE_START[0] + 0.05 * f64::from(k), LANE_START[1]]).collect()
}

/// A straight path of robot 1 from its block's centre `from`, 1.5 m towards `dy` (±1).
fn own_path(from: [f64; 2], dy: f64) -> Vec<[f64; 2]> {
    (0..=30).map(|k| [from[0], from[1] + dy * 0.05 * f64::from(k)]).collect()
}

/// A height for robot 1 within the keep-apart distance of the lane while the centre of its
/// planning block is beyond it (the blocks' side read from the grid).
fn height_in_conflict_with_a_clear_centre() -> f64 {
    let sim = room(3.0);
    let mut grids = SyncedGrid::default();
    let grid = grids.get(&sim.view(), 1);
    let keep = KEEP_APART * RADIUS;
    let side = grid.side();
    // The first block whose centre is at least `keep` above the lane; stand in its lower part.
    let (_, by) = grid.block_of([2.0, LANE_START[1] + keep + side / 2.0]).unwrap();
    let centre = grid.center((grid.block_of([2.0, 0.0]).unwrap().0, by))[1];
    assert!(centre - LANE_START[1] >= keep, "block centre {centre} within the keep-apart distance");
    let y = centre - side * 0.45;
    assert!(y - LANE_START[1] < keep, "the robot at {y} is not in conflict");
    y
}

#[test]
fn a_robot_giving_way_moves_until_it_stands_clear() {
    let y = height_in_conflict_with_a_clear_centre();
    let sim = room(y);
    let view = sim.view();
    let mut grids = SyncedGrid::default();
    let grid = grids.get(&view, 1);
    let mut traffic = Traffic::default();
    traffic.begin(&view);
    traffic.record(0, &lane());
    let start = grid.center(grid.block_of([2.0, y]).unwrap());
    let path = traffic
        .give_way(&view, 1, grid, &own_path(start, 1.0))
        .expect("robot 1 stands within the keep-apart distance of robot 0's lane: it gives way");
    assert!(
        path.len() > 1,
        "robot 1 at y = {y:.3} gives way to the block it stands in (path {path:?}): it would stand still"
    );
    let end = *path.last().unwrap();
    let worst = end[1] - grid.side() * std::f64::consts::FRAC_1_SQRT_2 - LANE_START[1];
    assert!(
        worst >= KEEP_APART * RADIUS - 1e-9,
        "the block robot 1 gives way to (centre {end:?}) has points within {worst:.3} m of the lane"
    );
}

#[test]
fn after_giving_way_a_robot_leaves_along_its_own_path_if_it_leads_away() {
    let y = height_in_conflict_with_a_clear_centre();
    let mut sim = room(y);
    let mut grids = SyncedGrid::default();
    let mut traffic = Traffic::default();
    {
        let view = sim.view();
        traffic.begin(&view);
        traffic.record(0, &lane());
        let grid = grids.get(&view, 1);
        let start = grid.center(grid.block_of([2.0, y]).unwrap());
        assert!(
            traffic.give_way(&view, 1, grid, &own_path(start, 1.0)).is_some(),
            "step 0: no conflict"
        );
    }
    // Robot 1 drives north, out of the lane's reach; robot 0 stands at its start.
    let mut cleared = None;
    for step in 1..=10 {
        sim.step(&[Action::Velocity([0.0, 0.0]), Action::Velocity([0.5, 0.0])]).unwrap();
        let p = sim.poses()[1];
        if p[1] - LANE_START[1] >= KEEP_APART * RADIUS + 0.05 {
            cleared = Some(step);
            break;
        }
    }
    let step = cleared.expect("robot 1 did not get clear of the lane in 10 steps");
    let view = sim.view();
    traffic.begin(&view);
    traffic.record(0, &lane());
    let grid = grids.get(&view, 1);
    let p = sim.poses()[1];
    let start = grid.center(grid.block_of([p[0], p[1]]).unwrap());
    assert_eq!(
        traffic.give_way(&view, 1, grid, &own_path(start, -1.0)),
        Some(Vec::new()),
        "step {step}: robot 1's own path crosses robot 0's lane within its hold: it must wait"
    );
    assert_eq!(
        traffic.give_way(&view, 1, grid, &own_path(start, 1.0)),
        None,
        "step {step}: robot 1's own path leads away from robot 0's lane: it must not stand still"
    );
    assert_eq!(
        traffic.give_way(&view, 1, grid, &[start]),
        None,
        "step {step}: robot 1 turns in place (a one-block path): that keeps out of the lane"
    );
}

#[test]
fn a_waiting_robot_turns_to_face_its_own_path() {
    // Facing east at (2, 2); its own path leads north; it waits where it stands.
    let pose = [2.0, 2.0, 0.0];
    let own = own_path([2.0, 2.0], 1.0);
    let [v, w] = Traffic::giving_way(pose, &[[2.0, 2.0]], &own);
    assert!(
        v == 0.0 && w > 0.5,
        "a robot waiting to go north from facing east: got ({v}, {w}), want a left turn in place"
    );
    let [v, w] = Traffic::giving_way([2.0, 2.0, std::f64::consts::FRAC_PI_2], &[], &own);
    assert!(v == 0.0 && w.abs() < 1e-9, "already facing its path: it stands, got ({v}, {w})");
    let [v, w] = Traffic::giving_way(pose, &[], &[]);
    assert!(v == 0.0 && w == 0.0, "no path of its own: it stands, got ({v}, {w})");
    // Giving way along a path of its own: it drives.
    let [v, _] = Traffic::giving_way([2.0, 2.0, 0.0], &[[2.0, 2.0], [2.5, 2.0], [3.0, 2.0]], &own);
    assert!(v > 0.5, "giving way along a path east while facing east: got v = {v}");
}
