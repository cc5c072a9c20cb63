//! The 2D lidar: one grid traversal per beam, over the ground truth, feeding the belief map.

mod lidar;
mod traversal;

pub use lidar::{Lidar, SafeScan, Scan, ScanTarget, TeamScan};
pub use traversal::{ray_disc, traverse, TraversalEnd};
