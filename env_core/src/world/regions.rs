//! Labelled floor plans: the region of every cell, and a painter of axis-aligned rectangles
//! given in metres, shared by the generators that label their worlds (hotel, warehouse).

use crate::geometry::GridSpec;

use super::GroundTruth;

/// What a cell of a labelled world is, for metrics that split exploration by region.
///
/// The labels mean the same in every labelled world: `Room` is space behind a door off the
/// passages (the share of explored area in rooms is what evaluation reports), `Lobby` the open
/// hall the robots start in, `Corridor` every passage between them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Region {
    /// Wall (or anything occupied: shelving racks too).
    Wall = 0,
    /// The open hall the robots start in: the hotel's lobby, the warehouse's loading dock.
    Lobby = 1,
    /// Passages: corridors, aisles between racks, cross aisles, doorways.
    Corridor = 2,
    /// Rooms.
    Room = 3,
}

/// A ground truth and its labels under construction; rectangles are metres from the origin,
/// half-open, rounded to cells the same way everywhere so that shared edges meet exactly.
pub(super) struct Carver {
    truth: GroundTruth,
    regions: Vec<u8>,
    res: f64,
}

impl Carver {
    /// All wall.
    pub(super) fn new(spec: GridSpec) -> Self {
        Self {
            truth: GroundTruth::filled(spec, true),
            regions: vec![Region::Wall as u8; spec.len()],
            res: spec.resolution(),
        }
    }

    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // metres ≥ 0 on the map
    fn cell(&self, m: f64) -> usize {
        (m / self.res).round().max(0.0) as usize
    }

    /// Paints `[x0, x1) × [y0, y1)` (metres): free space of `region`, or wall for
    /// [`Region::Wall`].
    pub(super) fn carve(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, region: Region) {
        let spec = self.truth.spec();
        let (cx0, cx1) = (self.cell(x0), self.cell(x1).min(spec.width()));
        let (cy0, cy1) = (self.cell(y0), self.cell(y1).min(spec.height()));
        let wall = region == Region::Wall;
        for iy in cy0..cy1 {
            for ix in cx0..cx1 {
                self.truth.set_occupied(ix, iy, wall);
                self.regions[spec.index(ix, iy)] = region as u8;
            }
        }
    }

    /// The occupancy and one label per cell.
    pub(super) fn into_parts(self) -> (GroundTruth, Vec<u8>) {
        (self.truth, self.regions)
    }
}
