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

impl Action {
    /// The command as fractions of the limits, after checking it against the action mode.
    pub fn normalized(self, mode: ActionMode) -> Result<[f64; 2]> {
        match (self, mode) {
            (Action::Velocity(a), ActionMode::Velocity) => {
                if a.iter().any(|v| !v.is_finite()) {
                    return Err(CoreError::Action(format!(
                        "velocity action {a:?} has a non-finite value; expected two finite numbers in [-1, 1]"
                    )));
                }
                // Out-of-range values are clipped, as Gymnasium's Box actions usually are.
                Ok([a[0].clamp(-1.0, 1.0), a[1].clamp(-1.0, 1.0)])
            }
            (Action::Discrete(i), ActionMode::Discrete) => usize::try_from(i)
                .ok()
                .and_then(|i| DISCRETE_ACTIONS.get(i))
                .map(|(_, c)| *c)
                .ok_or_else(|| {
                    CoreError::Action(format!(
                        "discrete action {i} is out of range; expected an integer in [0, {})",
                        DISCRETE_ACTIONS.len()
                    ))
                }),
            (Action::Velocity(_), ActionMode::Discrete) => Err(CoreError::Action(
                "got a velocity action but the action mode is `discrete` (an integer in [0, 5))"
                    .into(),
            )),
            (Action::Discrete(_), ActionMode::Velocity) => Err(CoreError::Action(
                "got a discrete action but the action mode is `velocity` (two numbers in [-1, 1])"
                    .into(),
            )),
        }
    }

    /// `(v, ω)` in m/s and rad/s.
    pub fn command(self, mode: ActionMode, robot: &RobotConfig) -> Result<(f64, f64)> {
        let [v, w] = self.normalized(mode)?;
        Ok((v * robot.max_linear_speed, w * robot.max_angular_speed))
    }
}
