//! The belief maps of a simulator: one for the team, or one per robot (`map.sharing`), each
//! with its own frontier detector, frontier set, clusters and whole-map view; and the merge of
//! two robots' maps when they are within communication range.
//!
//! **Merge rule** (`map.sharing = "comm_range"`). Every robot map keeps a log of the cells whose
//! log-odds changed (appended once per step from the changed-cell list, and by merges), and
//! every ordered pair of robots remembers how far into the other's log it has merged. When two
//! robots end a step within `map.comm_range` metres, each cell in either log past those marks
//! is set in both maps to the more confident of the two values: the larger |log-odds|, an
//! unknown cell losing to any known one, equal magnitudes of opposite sign resolved to the
//! larger value. Merging takes a per-cell maximum (of confidence), not a sum of evidence, so it
//! is idempotent and nothing is counted twice, however often two robots meet; after a merge both
//! maps agree on every cell either ever knew (by induction: cells neither changed since the last
//! merge were equal then). The cost is the number of log entries since the last contact, never
//! the map. Merged cells go through [`BeliefMap::adopt`], the same bookkeeping as a scan
//! (entropy, counts, this step's changed list), so detectors, clusters and planners see them.
//! Merges repeat until none changes a cell, so a chain of robots in range relays news from end
//! to end within the step and every pair in range ends it with equal maps. Logs live for an
//! episode: one entry per cell change.

use crate::frontier::{
    make_detector, DetectorInput, FrontierClusters, FrontierDetector, FrontierSet,
};
use crate::map::{BeliefMap, UNKNOWN};
use crate::sensor::Scan;

use super::step::{GAIN_BLOCKS, GLOBAL_BLOCKS};

/// One belief map and everything maintained from it.
#[derive(Debug)]
pub(crate) struct RobotMap {
    pub belief: BeliefMap,
    detector: Box<dyn FrontierDetector>,
    pub frontier: FrontierSet,
    pub clusters: FrontierClusters,
    /// The whole-map view without robots, repainted where blocks changed.
    pub global_image: Vec<u8>,
    dirty_blocks: Vec<u32>,
    /// Cells whose log-odds changed, in order (kept only when maps are merged).
    pub log: Vec<u32>,
}

/// What the per-map detection stage needs besides the map.
#[derive(Debug, Clone, Copy)]
pub(crate) struct DetectParams<'a> {
    pub beam_offsets: &'a [f64],
    pub max_range: f64,
    pub gain_radius: f64,
    pub min_cluster_cells: usize,
    pub global_size: usize,
}

/// Nanoseconds of the detector and of the clustering of one map.
pub(crate) type DetectTimes = (u64, u64);

impl RobotMap {
    pub fn new(belief: BeliefMap, config: &crate::config::Config) -> Self {
        let cells = belief.spec().len();
        Self {
            belief,
            detector: make_detector(config.frontier.detector),
            frontier: FrontierSet::new(cells),
            clusters: FrontierClusters::new(cells),
            global_image: Vec::new(),
            dirty_blocks: Vec::new(),
            log: Vec::new(),
        }
    }

    /// Forget the episode: all cells unknown, no frontier, an unpainted view.
    pub fn reset(&mut self, global_size: usize) {
        self.belief.reset();
        let g = global_size;
        // Off-map pixels of the whole-map view read as wall; on-map ones are repainted from
        // the (all dirty) block counts by the first scan.
        self.global_image.clear();
        self.global_image.resize(super::observation::MAP_CHANNELS * g * g, 0);
        self.global_image[g * g..2 * g * g].fill(255);
        self.frontier.clear();
        self.clusters.clear();
        self.detector.reset();
        self.log.clear();
    }

    /// Frontier detection, clusters and the whole-map view, after this step's map updates.
    pub fn detect(&mut self, scans: &[Scan], p: &DetectParams<'_>) -> DetectTimes {
        let t = std::time::Instant::now();
        self.frontier.begin_step();
        let input = DetectorInput {
            map: &self.belief,
            scans,
            beam_offsets: p.beam_offsets,
            max_range: p.max_range,
            changed: self.belief.changed(),
        };
        self.detector.update(&input, &mut self.frontier);
        for k in 0..self.frontier.removed().len() {
            let c = self.frontier.removed()[k] as usize;
            self.belief.record_frontier(c, false);
        }
        for k in 0..self.frontier.added().len() {
            let c = self.frontier.added()[k] as usize;
            self.belief.record_frontier(c, true);
        }
        let frontier = super::step::elapsed(t);
        let t = std::time::Instant::now();
        self.clusters.update(
            &self.frontier,
            &self.belief,
            self.belief.changed(),
            self.belief.blocks(GAIN_BLOCKS),
            p.gain_radius,
            p.min_cluster_cells,
        );
        let clusters = super::step::elapsed(t);
        self.belief.take_dirty_blocks(GLOBAL_BLOCKS, &mut self.dirty_blocks);
        super::observation::repaint(
            self.belief.blocks(GLOBAL_BLOCKS),
            &self.dirty_blocks,
            p.global_size,
            &mut self.global_image,
        );
        (frontier, clusters)
    }

    /// Append this step's changed cells to the log (before any merge of the step).
    pub fn log_changes(&mut self) {
        self.log.extend(self.belief.changed().iter().map(|c| c.index));
    }
}

/// The more confident of two log-odds of one cell (module docs): symmetric, so both maps of a
/// merge end with the same value.
pub(crate) fn more_confident(a: i16, b: i16) -> i16 {
    if a == UNKNOWN {
        return b;
    }
    if b == UNKNOWN {
        return a;
    }
    match a.unsigned_abs().cmp(&b.unsigned_abs()) {
        std::cmp::Ordering::Greater => a,
        std::cmp::Ordering::Less => b,
        std::cmp::Ordering::Equal => a.max(b),
    }
}

/// Merge maps `a` and `b` (module docs). `a_read` is how far `a` has merged `b`'s log and
/// `b_read` how far `b` has merged `a`'s; both are moved to the logs' ends. Returns the number
/// of cells whose value changed in either map.
pub(crate) fn merge_pair(
    a: &mut RobotMap,
    b: &mut RobotMap,
    a_read: &mut usize,
    b_read: &mut usize,
) -> usize {
    let (a_end, b_end) = (a.log.len(), b.log.len());
    let mut changed = 0;
    let mut settle = |a: &mut RobotMap, b: &mut RobotMap, cell: u32| {
        let i = cell as usize;
        let w = more_confident(a.belief.logodds()[i], b.belief.logodds()[i]);
        for m in [&mut *a, &mut *b] {
            if m.belief.adopt(i, w) {
                m.log.push(cell);
                changed += 1;
            }
        }
    };
    for k in *a_read..b_end {
        let cell = b.log[k];
        settle(a, b, cell);
    }
    for k in *b_read..a_end {
        let cell = a.log[k];
        settle(a, b, cell);
    }
    // Entries the merge itself appended hold values both maps now share.
    *a_read = b.log.len();
    *b_read = a.log.len();
    changed
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Config, MapConfig};
    use crate::geometry::GridSpec;
    use crate::map::SensorModel;

    fn robot_map() -> RobotMap {
        let spec = GridSpec::new(16, 12, 0.1, [0.0, 0.0]).unwrap();
        let belief = BeliefMap::new(spec, SensorModel::new(&MapConfig::default()), &[4]);
        RobotMap::new(belief, &Config::default())
    }

    /// Observe `cells` in one step and log the changes, as the step does before merging.
    fn scan(m: &mut RobotMap, cells: &[(usize, bool)]) {
        m.belief.begin_step();
        for &(i, hit) in cells {
            m.belief.observe(i, hit);
        }
        m.log_changes();
    }

    #[test]
    fn merging_is_idempotent_reads_only_new_entries_and_keeps_bookkeeping() {
        let (mut a, mut b) = (robot_map(), robot_map());
        let (mut ar, mut br) = (0, 0);
        scan(&mut a, &[(3, false), (4, true)]);
        scan(&mut b, &[(4, false), (4, true), (9, false)]);
        assert!(merge_pair(&mut a, &mut b, &mut ar, &mut br) > 0);
        assert_eq!(a.belief.logodds(), b.belief.logodds());
        let merged = a.belief.logodds().to_vec();
        for m in [&a, &b] {
            assert_eq!(m.belief.entropy_fixed(), m.belief.recompute_entropy_fixed());
        }
        assert_eq!(merge_pair(&mut a, &mut b, &mut ar, &mut br), 0, "a second merge is a no-op");
        assert_eq!(a.belief.logodds(), &merged[..]);
        // One new observation: the next merge reads one log entry and copies one cell.
        scan(&mut a, &[(20, true)]);
        scan(&mut b, &[]);
        let read = (b.log.len() - ar) + (a.log.len() - br);
        assert_eq!(read, 1);
        assert_eq!(merge_pair(&mut a, &mut b, &mut ar, &mut br), 1);
        assert_eq!(a.belief.logodds(), b.belief.logodds());
        assert!(b.belief.changed().iter().any(|c| c.index == 20 && c.before == UNKNOWN));
    }

    #[test]
    fn more_confident_is_symmetric_and_prefers_known_cells() {
        for &(a, b) in &[(UNKNOWN, 5), (-300, 200), (100, -100), (0, UNKNOWN), (7, 7)] {
            assert_eq!(more_confident(a, b), more_confident(b, a));
        }
        assert_eq!(more_confident(UNKNOWN, 0), 0);
        assert_eq!(more_confident(-300, 200), -300);
        assert_eq!(more_confident(100, -100), 100);
        assert_eq!(more_confident(UNKNOWN, UNKNOWN), UNKNOWN);
    }
}
