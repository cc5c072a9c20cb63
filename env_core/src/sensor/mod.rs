//! The 2D lidar: one grid traversal per beam, over the ground truth, feeding the belief map;
//! and the optional error of the pose the belief map is built from (`pose_noise`).

mod lidar;
pub mod pose_noise;
mod traversal;

pub use lidar::{Lidar, SafeScan, Scan, ScanTarget, TeamScan};
pub use pose_noise::PoseNoise;
pub use traversal::{ray_disc, traverse, TraversalEnd};
