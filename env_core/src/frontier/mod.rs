//! Frontier detection: one trait, interchangeable backends, canonical clusters for everyone.
//!
//! A *frontier cell* is an unknown cell with at least one free edge-neighbour (one of its 4
//! neighbours). Every backend maintains the same [`FrontierSet`]; [`FrontierClusters`] turns it
//! into the 8-connected clusters observations and agents see, so what a policy observes does
//! not depend on the backend that found the cells.
//!
//! # Why edge-neighbours
//!
//! Keidar & Kaminka (§3.1) test the 8 neighbours. With an exact beam traversal that definition
//! has frontier cells no scan can ever observe: an unknown cell whose only free neighbours are
//! diagonal (a wall cell of a thick diagonal or staircase wall) touches the seen free space at a
//! single corner, and a beam enters it only through that corner point, which no beam of finite
//! count hits. Such cells stay frontier cells forever, so "no frontier left" never ends the
//! episode and frontier-driven agents keep being drawn to them. An unknown cell that shares an
//! *edge* with a free cell can be entered by beams crossing that edge, so every frontier cell of
//! this definition can be observed from the free space next to it. Clusters stay 8-connected,
//! so a diagonal run of frontier cells along a slanted free boundary is one frontier. ROS
//! `explore_lite` uses the same pair (4-neighbour test, 8-connected frontiers).
//!
//! # Safe regions
//!
//! With `frontier.model = "safe_region"` the detectors run on a second grid, built from the
//! same scans cut at `frontier.safe_range` (Visser & Slamet §1.2.1): its frontiers lie on the
//! boundary of the safe region, and [`BeyondSafeGain`] measures A(f) on the belief map.

mod beyond;
mod cluster;
mod ffd;
mod local;
mod naive;
mod set;
mod wfd;
mod wfd_inc;
mod wfd_ip;

pub use beyond::{disc_cells_squared, is_beyond, BeyondSafeGain};
pub use cluster::{FrontierCluster, FrontierClusters};
pub use ffd::{bresenham, polar_cmp, FfdDetector, FfdMode, FfdStats};
pub use local::LocalDetector;
pub use naive::NaiveDetector;
pub use set::FrontierSet;
pub use wfd::WfdDetector;
pub use wfd_inc::WfdIncDetector;
pub use wfd_ip::WfdIpDetector;

use crate::config::DetectorKind;
use crate::map::{BeliefMap, CellState, ChangedCell};
use crate::sensor::Scan;

/// What a detector sees each step.
#[derive(Debug, Clone, Copy)]
pub struct DetectorInput<'a> {
    /// The belief map after this step's scans.
    pub map: &'a BeliefMap,
    /// This step's scans, one per robot (pose, one range per beam, whether it returned).
    pub scans: &'a [Scan],
    /// Beam angles relative to the heading, one per entry of `Scan::ranges`.
    pub beam_offsets: &'a [f64],
    /// The lidar's maximum range in metres (beams that did not return report it).
    pub max_range: f64,
    /// Cells this step's scans touched, with their log-odds before the step.
    pub changed: &'a [ChangedCell],
}

/// A frontier detection algorithm run inside the step.
pub trait FrontierDetector: Send + Sync + std::fmt::Debug {
    /// Which backend this is.
    fn kind(&self) -> DetectorKind;
    /// Forget all state (new episode).
    fn reset(&mut self);
    /// Bring `frontier` up to date with `input.map`; `frontier` holds last step's result.
    fn update(&mut self, input: &DetectorInput<'_>, frontier: &mut FrontierSet);
}

/// The backend for a configuration value.
pub fn make_detector(kind: DetectorKind) -> Box<dyn FrontierDetector> {
    match kind {
        DetectorKind::Naive => Box::new(NaiveDetector),
        DetectorKind::Local => Box::new(LocalDetector),
        DetectorKind::Wfd => Box::new(WfdDetector::new()),
        DetectorKind::WfdInc => Box::new(WfdIncDetector::new()),
        DetectorKind::WfdIp => Box::new(WfdIpDetector::new()),
        DetectorKind::Ffd => Box::new(FfdDetector::new(FfdMode::Exact)),
        DetectorKind::FfdPaper => Box::new(FfdDetector::new(FfdMode::Paper)),
    }
}

/// Every frontier cell of `map` by the definition, ascending by flat index: the whole-map scan
/// (O(map)) that tests, the bindings' oracle and the benchmarks compare the backends with.
pub fn reference_cells(map: &BeliefMap) -> Vec<u32> {
    let spec = map.spec();
    (0..spec.len())
        .filter(|&i| {
            let (ix, iy) = spec.cell(i);
            is_frontier_cell(map, ix, iy)
        })
        // Grids hold at most MAX_CELLS = 2²⁶ cells.
        .map(|i| u32::try_from(i).unwrap_or(u32::MAX))
        .collect()
}

/// The definition: `(ix, iy)` is unknown and has a free edge-neighbour (module docs).
///
/// A cell's status depends on its own state and its 4 edge-neighbours' alone, so when a cell's
/// state changes only it and its edge-neighbours can change status.
#[inline]
pub fn is_frontier_cell(map: &BeliefMap, ix: usize, iy: usize) -> bool {
    map.state_at(ix, iy) == CellState::Unknown
        && map.spec().neighbors4(ix, iy).any(|(nx, ny)| map.is_free(nx, ny))
}
