//! How much of the explorable area the robots know, counted from the changed cells.

use crate::frontier::FrontierCluster;
use crate::map::{CellState, UNKNOWN};
use crate::world::GroundTruth;

use super::explorable::ExplorableCache;
use super::maps::MapSet;

/// The explorable cells of an episode (the free cells the robots' lidars can observe from the
/// poses they can reach, see [`super::explorable`]) and how many of them some robot's map
/// knows; with a map per robot also which cells any map knows.
#[derive(Debug, Default)]
pub(crate) struct Coverage {
    /// Explorable mask (row-major), kept for the next reset on the same map.
    explorable: ExplorableCache,
    explorable_cells: u64,
    /// Cells per row of the grid.
    width: usize,
    explored_cells: u64,
    /// Whether some robot's map knows each cell (only with a map per robot), and how many do.
    known_any: Vec<bool>,
    known_cells: u64,
}

impl Coverage {
    /// A new episode: the explorable area of `truth` for robots of `radius` metres at `poses`
    /// with a lidar of `range` metres.
    pub fn reset(
        &mut self,
        truth: &GroundTruth,
        poses: &[[f64; 3]],
        team: bool,
        radius: f64,
        range: f64,
    ) {
        let spec = truth.spec();
        self.width = spec.width();
        let seeds: Vec<usize> = poses
            .iter()
            .filter_map(|p| spec.world_to_cell(p[0], p[1]))
            .map(|(ix, iy)| spec.index(ix, iy))
            .collect();
        let explorable = self.explorable.get(truth, &seeds, radius, range);
        self.explorable_cells = explorable.iter().filter(|&&e| e).count() as u64;
        self.explored_cells = 0;
        self.known_any.clear();
        if !team {
            self.known_any.resize(spec.len(), false);
        }
        self.known_cells = 0;
    }

    /// The coverage stage: count the explorable cells this step's changes made known. A cell is
    /// explored when the first robot's map learns it (by a scan or a merge).
    pub fn update(&mut self, maps: &MapSet) {
        let explorable = self.explorable.mask();
        if maps.is_team() {
            for c in maps.maps[0].belief.changed() {
                if c.before == UNKNOWN && explorable[c.index as usize] {
                    self.explored_cells += 1;
                }
            }
            return;
        }
        for m in &maps.maps {
            for c in m.belief.changed() {
                let i = c.index as usize;
                if c.before == UNKNOWN && !self.known_any[i] {
                    self.known_any[i] = true;
                    self.known_cells += 1;
                    self.explored_cells += u64::from(explorable[i]);
                }
            }
        }
    }

    /// The explorable mask (row-major).
    pub fn explorable(&self) -> &[bool] {
        self.explorable.mask()
    }

    /// Whether some cluster of `clusters` has a cell beside an unknown explorable cell (on the
    /// belief map of `logodds`): one a robot can still learn from. Stops at the first such
    /// cell: `O(cells of the clusters before it)`, all of them only when none is left.
    pub fn any_observable(&self, clusters: &[FrontierCluster], logodds: &[i16]) -> bool {
        let explorable = self.explorable.mask();
        let (w, n) = (self.width, explorable.len());
        let open = |j: usize| logodds[j] == UNKNOWN && explorable[j];
        clusters.iter().flat_map(|c| c.cells.iter()).any(|&i| {
            let i = i as usize;
            let ix = i % w;
            (ix > 0 && open(i - 1))
                || (ix + 1 < w && open(i + 1))
                || (i >= w && open(i - w))
                || (i + w < n && open(i + w))
        })
    }

    /// Known fraction of the explorable area (1 when nothing is explorable).
    #[allow(clippy::cast_precision_loss)] // cell counts < 2²⁶
    pub fn explored_fraction(&self) -> f64 {
        if self.explorable_cells == 0 {
            1.0
        } else {
            self.explored_cells as f64 / self.explorable_cells as f64
        }
    }

    /// Cells known to some robot's map. Observed by any robot = touched by some scan = known
    /// (a touched cell never returns to the unknown sentinel).
    pub fn known_cells(&self, maps: &MapSet) -> u64 {
        if maps.is_team() {
            let b = &maps.maps[0].belief;
            b.spec().len() as u64 - b.state_counts()[CellState::Unknown as usize]
        } else {
            self.known_cells
        }
    }
}
