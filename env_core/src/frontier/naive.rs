//! The naive detector: every cell tested against the definition, every step.

use crate::config::DetectorKind;

use super::{is_frontier_cell, DetectorInput, FrontierDetector, FrontierSet};

/// Scans the whole map each step (O(map)): the paper's baseline and every test's oracle.
#[derive(Debug, Clone, Copy, Default)]
pub struct NaiveDetector;

impl FrontierDetector for NaiveDetector {
    fn kind(&self) -> DetectorKind {
        DetectorKind::Naive
    }

    fn reset(&mut self) {}

    fn update(&mut self, input: &DetectorInput<'_>, frontier: &mut FrontierSet) {
        let map = input.map;
        let spec = map.spec();
        for iy in 0..spec.height() {
            for ix in 0..spec.width() {
                frontier.set(spec.index(ix, iy), is_frontier_cell(map, ix, iy));
            }
        }
    }
}
