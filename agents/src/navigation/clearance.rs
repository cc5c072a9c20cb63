//! Keeping a robot's disc off the walls it knows: a command is checked one step ahead
//! against the belief's occupied cells, and a robot that stands too close backs away first.
//!
//! Planning on blocks and pure pursuit's look-ahead cut corners by a few centimetres: enough
//! for a robot whose aisle is a hand wider than itself, or that looks into a wedge from its
//! mouth, to touch the wall. The guard is the last word on the forward speed.

use env_core::map::{BeliefMap, CellState};
use env_core::sim::BeliefView;

/// Clearance, metres, the guard keeps between the robot's disc and a known wall cell: a little
/// more than the physics' contact prediction distance (2 cm, rapier's default), within which
/// a disc already counts as in contact.
pub const WALL_MARGIN: f64 = 0.021;

/// Metres a step may close the gap to a wall inside the margin (sliding along it).
const SLIDE: f64 = 0.002;

/// Speed (normalized) at which a robot closer than [`WALL_MARGIN`] to a wall backs away.
const BACK_AWAY_SPEED: f64 = 0.4;

/// The distance from `p` to the nearest cell of `belief` that is occupied (its square, not its
/// centre; uncertain cells block the planner's blocks but are not walls here), or to the grid's edge; at most `reach` (nothing within it).
/// `O((reach / resolution)²)`.
pub fn wall_clearance(belief: &BeliefMap, p: [f64; 2], reach: f64) -> f64 {
    let spec = belief.spec();
    let res = spec.resolution();
    let o = spec.origin();
    let ext = spec.extent();
    let edge = (p[0] - o[0]).min(p[1] - o[1]).min(o[0] + ext[0] - p[0]).min(o[1] + ext[1] - p[1]);
    let mut best = reach.min(edge.max(0.0));
    let (cx, cy) = spec.world_to_cell_signed(p[0], p[1]);
    #[allow(clippy::cast_possible_truncation)]
    let k = (reach / res).ceil() as i64 + 1;
    for iy in cy - k..=cy + k {
        for ix in cx - k..=cx + k {
            let Some((x, y)) = spec.checked_cell(ix, iy) else { continue };
            if belief.state_at(x, y) != CellState::Occupied {
                continue;
            }
            let c = spec.cell_center(x, y);
            let dx = ((p[0] - c[0]).abs() - res / 2.0).max(0.0);
            let dy = ((p[1] - c[1]).abs() - res / 2.0).max(0.0);
            best = best.min(dx.hypot(dy));
        }
    }
    best
}

/// `command` (normalized `(v, ω)`) for `robot`, kept off the walls of its belief map, a
/// small dynamic window: the commanded motion if one step of it keeps the disc at least
/// [`WALL_MARGIN`] from every known wall (or opens the gap it has); else, of the speeds
/// 3/4, 1/2, 1/4 of it and turn rates around it, the one nearest the command that does; else
/// backing away from the nearest wall (reversing when it is ahead) if that opens the gap;
/// else turning in place towards the side with more room.
pub fn keep_off_walls(view: &BeliefView<'_>, robot: usize, command: [f64; 2]) -> [f64; 2] {
    let belief = view.belief_of(robot);
    let r = view.robot_radius();
    let step = view.step_length();
    let pose = view.poses()[robot];
    let p = [pose[0], pose[1]];
    let reach = r + WALL_MARGIN + step;
    let clearance = |q: [f64; 2]| wall_clearance(belief, q, reach) - r;
    let here = clearance(p);
    // Where one step of (v, ω) ends: the heading turns while the robot drives; its midpoint
    // heading is close enough for one step.
    let end = |[v, w]: [f64; 2]| {
        let (sin, cos) = (pose[2] + w * TURN_PER_STEP / 2.0).sin_cos();
        [p[0] + v * step * cos, p[1] + v * step * sin]
    };
    let safe = |c: [f64; 2]| {
        if c[0] == 0.0 {
            // Turning in place keeps the gap: enough, unless the disc already touches.
            return here >= WALL_MARGIN;
        }
        let there = clearance(end(c));
        // Clear of the margin, opening the gap, or sliding along a wall at about the gap it
        // has (a passage a little wider than the robot), never closer than half the margin.
        there >= WALL_MARGIN
            || there > here
            || (there >= here - SLIDE && there >= WALL_MARGIN / 2.0)
    };
    let [v, w] = command;
    if safe(command) {
        return command;
    }
    let mut best: Option<(f64, [f64; 2])> = None;
    for scale in [0.75, 0.5, 0.25] {
        for dw in [0.0, 0.25, -0.25, 0.5, -0.5, 1.0, -1.0] {
            let c = [v * scale, (w + dw).clamp(-1.0, 1.0)];
            let cost = (1.0 - scale) + (c[1] - w).abs();
            if best.is_none_or(|(b, _)| cost < b) && safe(c) {
                best = Some((cost, c));
            }
        }
    }
    if let Some((_, c)) = best {
        return c;
    }
    if here < WALL_MARGIN {
        let (back, forth) =
            (clearance(end([-BACK_AWAY_SPEED, 0.0])), clearance(end([BACK_AWAY_SPEED, 0.0])));
        if back > here && back >= forth {
            return [-BACK_AWAY_SPEED, w];
        }
        if forth > here {
            return [BACK_AWAY_SPEED, w];
        }
    }
    // Turn in place towards the side with more room: the follower then drives along the wall
    // at an angle until its way is clear (a robot that stands facing a wall would never move).
    let side = |a: f64| {
        let (sin, cos) = (pose[2] + a).sin_cos();
        clearance([p[0] + step * cos, p[1] + step * sin])
    };
    let (left, right) = (side(SIDE_LOOK), side(-SIDE_LOOK));
    [0.0, if left >= right { 1.0 } else { -1.0 }]
}

/// Radians to either side of the heading where a blocked robot looks for room.
const SIDE_LOOK: f64 = std::f64::consts::FRAC_PI_4;

/// A guess of the heading change of a full turn command over one step, radians, for the
/// window's prediction (the default 1.5 rad/s over 0.1 s); only the shape of the arc.
const TURN_PER_STEP: f64 = 0.15;
