//! What an agent can ask of a robot, validated before anything moves.

use crate::config::{ActionMode, RobotConfig};
use crate::error::{CoreError, Result};

/// One robot's action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// Forward speed and turn rate as fractions of the robot's limits, each in [-1, 1].
    Velocity([f64; 2]),
    /// Index into [`DISCRETE_ACTIONS`].
    Discrete(i64),
    /// Row of the robot's frontier table (`frontier` mode).
    Frontier(i64),
    /// A point in the robot's frame as fractions of the lidar range, each in [-1, 1]
    /// (`waypoint` mode).
    Waypoint([f64; 2]),
}

/// The motion primitives of the `discrete` action mode: name and `(v, ω)` as fractions of the
/// limits.
pub const DISCRETE_ACTIONS: [(&str, [f64; 2]); 5] = [
    ("forward", [1.0, 0.0]),
    ("forward_left", [0.5, 1.0]),
    ("forward_right", [0.5, -1.0]),
    ("turn_left", [0.0, 1.0]),
    ("turn_right", [0.0, -1.0]),
];

/// What the action of each mode looks like, for error messages.
fn expected(mode: ActionMode, frontier_rows: usize) -> String {
    match mode {
        ActionMode::Velocity | ActionMode::Waypoint => "two finite numbers in [-1, 1]".into(),
        ActionMode::Discrete => format!("an integer in [0, {})", DISCRETE_ACTIONS.len()),
        ActionMode::Frontier => format!("an integer in [0, {frontier_rows})"),
    }
}

fn finite_pair(kind: &str, a: [f64; 2], mode: ActionMode) -> Result<[f64; 2]> {
    if a.iter().any(|v| !v.is_finite()) {
        return Err(CoreError::Action(format!(
            "{kind} action {a:?} has a non-finite value; expected {}",
            expected(mode, 0)
        )));
    }
    // Out-of-range values are clipped, as Gymnasium's Box actions usually are.
    Ok([a[0].clamp(-1.0, 1.0), a[1].clamp(-1.0, 1.0)])
}

fn index_in(kind: &str, i: i64, len: usize, mode: ActionMode) -> Result<usize> {
    usize::try_from(i).ok().filter(|&i| i < len).ok_or_else(|| {
        CoreError::Action(format!(
            "{kind} action {i} is out of range; expected {}",
            expected(mode, len)
        ))
    })
}

impl Action {
    /// The action after checking it against the action mode: pairs finite and clipped to
    /// [-1, 1], indices in range (`frontier_rows`: rows of the frontier table).
    pub fn checked(self, mode: ActionMode, frontier_rows: usize) -> Result<Action> {
        let kind = match self {
            Action::Velocity(_) => ActionMode::Velocity,
            Action::Discrete(_) => ActionMode::Discrete,
            Action::Frontier(_) => ActionMode::Frontier,
            Action::Waypoint(_) => ActionMode::Waypoint,
        };
        if kind != mode {
            return Err(CoreError::Action(format!(
                "got a {} action but the action mode is `{}` ({})",
                kind.name(),
                mode.name(),
                expected(mode, frontier_rows)
            )));
        }
        Ok(match self {
            Action::Velocity(a) => Action::Velocity(finite_pair("velocity", a, mode)?),
            Action::Waypoint(a) => Action::Waypoint(finite_pair("waypoint", a, mode)?),
            Action::Discrete(i) => {
                index_in("discrete", i, DISCRETE_ACTIONS.len(), mode)?;
                self
            }
            Action::Frontier(i) => {
                index_in("frontier", i, frontier_rows, mode)?;
                self
            }
        })
    }

    /// `(v, ω)` as fractions of the limits for a checked motion action (`velocity`,
    /// `discrete`); `None` for the goal-directed ones, which a navigator turns into motion.
    pub fn motion(self) -> Option<[f64; 2]> {
        match self {
            Action::Velocity(a) => Some(a),
            #[allow(clippy::cast_sign_loss, clippy::cast_possible_truncation)] // checked index
            Action::Discrete(i) => DISCRETE_ACTIONS.get(i as usize).map(|(_, c)| *c),
            Action::Frontier(_) | Action::Waypoint(_) => None,
        }
    }
}

/// `(v, ω)` in m/s and rad/s from fractions of the limits.
pub(crate) fn to_command(normalized: [f64; 2], robot: &RobotConfig) -> (f64, f64) {
    (normalized[0] * robot.max_linear_speed, normalized[1] * robot.max_angular_speed)
}
