//! Start poses: configured, or drawn uniformly among free poses with clearance (on map files
//! in the largest region a robot can move in, [`crate::world::CellSet`]).

use rand::RngExt;

use crate::config::{RobotConfig, Spawn};
use crate::error::{CoreError, Result};
use crate::world::{CellSet, GroundTruth};

/// Draws tried per robot before giving up on a random spawn.
const SPAWN_TRIES: usize = 100_000;

/// One pose per robot; random poses keep `spawn_clearance` from walls and other robots, and
/// with a `region` their centres lie in its cells (drawn uniformly over the region's area:
/// a cell of it, then a point of the cell), else anywhere on the map.
pub fn spawn_poses(
    truth: &GroundTruth,
    robot: &RobotConfig,
    region: Option<&CellSet>,
    rng: &mut impl rand::Rng,
) -> Result<Vec<[f64; 3]>> {
    let spec = truth.spec();
    if region.is_some_and(CellSet::is_empty)
        && robot.spawn.iter().any(|s| !matches!(s, Spawn::Pose(_)))
    {
        return Err(CoreError::config(
            "robot.radius",
            format!(
                "a robot of radius {} m fits nowhere on this map (no free cell with every cell \
                 within the radius free) to draw a random spawn; lower robot.radius, or give \
                 robot.spawn poses",
                robot.radius
            ),
        ));
    }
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
                let res = spec.resolution();
                for _ in 0..SPAWN_TRIES {
                    let (x, y) = match region {
                        None => (ox + rng.random::<f64>() * w, oy + rng.random::<f64>() * h),
                        Some(cells) => {
                            let k = rng.random_range(0..cells.len());
                            let (ix, iy) = spec.cell(cells.nth(k).unwrap_or(0));
                            #[allow(clippy::cast_precision_loss)] // cell indices < 2²⁶
                            let (cx, cy) = (ix as f64, iy as f64);
                            (
                                ox + (cx + rng.random::<f64>()) * res,
                                oy + (cy + rng.random::<f64>()) * res,
                            )
                        }
                    };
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
                    #[allow(clippy::cast_precision_loss)] // cell counts < 2²⁶
                    let place = match region {
                        Some(cells) => format!(
                            " in the largest region a robot can move in ({:.1} m²)",
                            cells.len() as f64 * spec.cell_area()
                        ),
                        None => String::new(),
                    };
                    CoreError::config(
                        "robot.spawn_clearance",
                        format!(
                            "no free pose with {clearance:.2} m of clearance found for robot \
                             {i}{place}; lower robot.spawn_clearance or robot.radius"
                        ),
                    )
                })?
            }
        };
        poses.push(pose);
    }
    Ok(poses)
}
