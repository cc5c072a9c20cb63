//! Planning on grids of blocks kept in step with the belief map, and following the path.

mod clearance;
mod grid;
mod navigator;
mod pursuit;
mod search;
mod traffic;

pub use clearance::{keep_off_walls, wall_clearance, WALL_MARGIN};
pub use grid::{PlanningGrid, SyncedGrid, HARD_PENALTY, MARGIN, SOFT_PENALTY};
pub use navigator::GridNavigator;
pub use pursuit::{face, follow, pursuit_target, steer, wrap_angle, LOOKAHEAD};
pub use search::{view_distance, CostMap, Planner, RobotDisc, Route, Search, MAX_VIEW_DISTANCE};
pub use traffic::{Traffic, KEEP_APART, ROBOT_PENALTY, YIELD_DISTANCE, YIELD_HOLD, YIELD_HORIZON};
