//! The local detector: the definition re-tested only where the map changed.

use crate::config::DetectorKind;

use super::{is_frontier_cell, DetectorInput, FrontierDetector, FrontierSet};

/// Re-tests the frontier definition on every cell whose state changed this step and on its
/// edge-neighbours, the only cells whose frontier status can have changed (a cell's status
/// depends on its own state and its edge-neighbours' alone). Exact, and O(changed cells),
/// never O(map).
///
/// Not one of Keidar & Kaminka's algorithms: it needs the list of changed cells, which an
/// occupancy-grid mapper that does not track its updates cannot give; it is the natural
/// "work proportional to the change" baseline for them.
#[derive(Debug, Clone, Copy, Default)]
pub struct LocalDetector;

impl FrontierDetector for LocalDetector {
    fn kind(&self) -> DetectorKind {
        DetectorKind::Local
    }

    fn reset(&mut self) {}

    fn update(&mut self, input: &DetectorInput<'_>, frontier: &mut FrontierSet) {
        let map = input.map;
        let model = map.model();
        let spec = map.spec();
        for c in input.changed {
            let i = c.index as usize;
            let now = map.logodds()[i];
            if model.state(c.before) == model.state(now) {
                continue;
            }
            let (ix, iy) = spec.cell(i);
            frontier.set(i, is_frontier_cell(map, ix, iy));
            for (nx, ny) in spec.neighbors4(ix, iy) {
                frontier.set(spec.index(nx, ny), is_frontier_cell(map, nx, ny));
            }
        }
    }
}
