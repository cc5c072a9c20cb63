//! Start poses: configured, or drawn uniformly among free poses with clearance.

use rand::RngExt;

use crate::config::{RobotConfig, Spawn};
use crate::error::{CoreError, Result};
use crate::world::GroundTruth;

/// Draws tried per robot before giving up on a random spawn.
const SPAWN_TRIES: usize = 100_000;

/// One pose per robot; random poses keep `spawn_clearance` from walls and other robots.
pub fn spawn_poses(
    truth: &GroundTruth,
    robot: &RobotConfig,
    rng: &mut impl rand::Rng,
) -> Result<Vec<[f64; 3]>> {
    let spec = truth.spec();
    let clearance = robot.radius + robot.spawn_clearance;
    let mut poses: Vec<[f64; 3]> = Vec::with_capacity(robot.count);
    for i in 0..robot.count {
        let spawn = robot.spawn.get(i).unwrap_or(&robot.spawn[0]);
        let pose = match spawn {
            Spawn::Pose(p) => {
                if !truth.is_clear(p[0], p[1], robot.radius) {
                    return Err(CoreError::config(
                        format!("robot.spawn[{i}]"),
                        format!("pose {p:?} is not free space at least robot.radius from walls"),
                    ));
                }
                *p
            }
            Spawn::Keyword(_) => {
                let [w, h] = spec.extent();
                let [ox, oy] = spec.origin();
                let mut found = None;
                for _ in 0..SPAWN_TRIES {
                    let x = ox + rng.random::<f64>() * w;
                    let y = oy + rng.random::<f64>() * h;
                    let far_from_others = poses.iter().all(|p| {
                        (p[0] - x).hypot(p[1] - y) >= 2.0 * robot.radius + robot.spawn_clearance
                    });
                    if far_from_others && truth.is_clear(x, y, clearance) {
                        let theta = (rng.random::<f64>() * 2.0 - 1.0) * std::f64::consts::PI;
                        found = Some([x, y, theta]);
                        break;
                    }
                }
                found.ok_or_else(|| {
                    CoreError::config(
                        "robot.spawn_clearance",
                        format!(
                            "no free pose with {clearance:.2} m of clearance found for robot {i}; \
                             lower robot.spawn_clearance or robot.radius"
                        ),
                    )
                })?
            }
        };
        poses.push(pose);
    }
    Ok(poses)
}
