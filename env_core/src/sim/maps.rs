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

use rand_pcg::Pcg64;
use rayon::prelude::*;

use crate::config::{Config, DetectorKind, FrontierModel, MapSharing};
use crate::error::{CoreError, Result};
use crate::frontier::{
    make_detector, BeyondSafeGain, DetectorInput, FrontierClusters, FrontierDetector, FrontierSet,
    LocalDetector,
};
use crate::geometry::GridSpec;
use crate::map::{
    entropy_difference_bits, BeliefMap, BlockLayout, BlockLevel, Observers, SensorModel, UNKNOWN,
};
use crate::sensor::{Lidar, SafeScan, Scan, ScanTarget, TeamScan};
use crate::world::GroundTruth;

use super::paint::{repaint, MAP_CHANNELS};
use super::timing::elapsed;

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
    /// The definition's frontiers on the belief map beside an inexact detector's (`ffd_paper`)
    /// or the safe-region model's, for termination.
    exact: Option<Box<ExactFrontiers>>,
    /// The safe-region grid (`frontier.model = "safe_region"`): the detector runs on it.
    safe: Option<Box<SafeRegion>>,
}

/// Visser & Slamet's safe region: a grid built from the same scans as the belief map, cut at
/// the safety distance. The detector, and so `frontier` and `clusters`, work on this grid; A(f)
/// is the free space of the belief map beyond it ([`BeyondSafeGain`]).
#[derive(Debug)]
pub(crate) struct SafeRegion {
    pub belief: BeliefMap,
    /// `r_safe` in metres.
    range: f32,
    /// This step's scans cut at `range` (what the detector sees).
    scans: Vec<Scan>,
    gain: BeyondSafeGain,
}

impl SafeRegion {
    /// `scans` as a lidar of range `range` reports them: longer ranges become `range`, beams
    /// that returned beyond it did not return.
    fn cut(&mut self, scans: &[Scan]) {
        self.scans.resize_with(scans.len(), Scan::default);
        for (cut, s) in self.scans.iter_mut().zip(scans) {
            cut.pose = s.pose;
            cut.ranges.clear();
            cut.returned.clear();
            for (&r, &hit) in s.ranges.iter().zip(&s.returned) {
                cut.ranges.push(r.min(self.range));
                cut.returned.push(hit && r <= self.range);
            }
        }
    }
}

/// The definition's frontier cells and clusters of the belief map, kept by the local detector
/// (O(changed cells)) beside an inexact backend or the safe-region model: termination ("no
/// frontier left") reads these (clusters without gains), so what a policy observes never ends
/// an episode while frontiers remain.
#[derive(Debug)]
struct ExactFrontiers {
    detector: LocalDetector,
    frontier: FrontierSet,
    clusters: FrontierClusters,
}

/// Brings `clusters` of `frontier` up to date with this step's changes of `belief`, with the
/// unknown-area gain of A(f), or (`unknown_area_gain` false) without gains: the safe-region
/// model sets its own, and termination's shadow needs none.
fn update_clusters(
    clusters: &mut FrontierClusters,
    frontier: &FrontierSet,
    belief: &BeliefMap,
    p: &DetectParams<'_>,
    unknown_area_gain: bool,
) {
    let gain = unknown_area_gain.then(|| (belief.blocks(BlockLevel::Gain), p.gain_radius));
    clusters.update(frontier, belief, belief.changed(), gain, p.min_cluster_cells);
}

/// What the per-map detection stage needs besides the map.
#[derive(Debug, Clone, Copy)]
pub(crate) struct DetectParams<'a> {
    pub detector: DetectorKind,
    pub beam_offsets: &'a [f64],
    pub max_range: f64,
    pub gain_radius: f64,
    pub min_cluster_cells: usize,
    pub global_size: usize,
}

/// Nanoseconds of the detector and of the clustering of one map.
pub(crate) type DetectTimes = (u64, u64);

impl RobotMap {
    pub fn new(belief: BeliefMap, config: &Config) -> Self {
        let cells = belief.spec().len();
        let safe_model = config.frontier.model == FrontierModel::SafeRegion;
        Self {
            detector: make_detector(config.frontier.detector),
            frontier: FrontierSet::new(cells),
            clusters: FrontierClusters::new(cells),
            global_image: Vec::new(),
            dirty_blocks: Vec::new(),
            log: Vec::new(),
            exact: (!config.frontier.detector.is_exact() || safe_model).then(|| {
                Box::new(ExactFrontiers {
                    detector: LocalDetector,
                    frontier: FrontierSet::new(cells),
                    clusters: FrontierClusters::new(cells),
                })
            }),
            safe: safe_model.then(|| {
                let spec = *belief.spec();
                let gain_cells = belief.blocks(BlockLevel::Gain).block_cells();
                Box::new(SafeRegion {
                    belief: belief.clone(),
                    #[allow(clippy::cast_possible_truncation)] // metres, as the scans' ranges
                    range: config.frontier.safe_range as f32,
                    scans: Vec::new(),
                    gain: BeyondSafeGain::new(&spec, gain_cells),
                })
            }),
            belief,
        }
    }

    /// The safe-region grid, with `frontier.model = "safe_region"`.
    pub fn safe_belief(&self) -> Option<&BeliefMap> {
        self.safe.as_ref().map(|s| &s.belief)
    }

    /// Floods of A(f) the safe-region model ran in the last step (0 for the standard model).
    pub fn safe_gain_floods(&self) -> usize {
        self.safe.as_ref().map_or(0, |s| s.gain.floods())
    }

    /// The clusters a policy sees (the frontier table, the `frontier` action, the baselines):
    /// [`Self::clusters`], except that the safe-region model falls back to the belief map's own
    /// clusters ([`Self::exact_clusters`], without gains) when its safe grid has none left while
    /// the belief still has some: the episode's end reads the belief's, so a robot that saw
    /// the safe region's frontiers through has those left to finish (a frontier can be a
    /// cluster of `frontier.min_cluster_cells` on the belief and smaller on the safe grid).
    pub fn table(&self) -> &FrontierClusters {
        if self.safe.is_some() && self.clusters.as_slice().is_empty() {
            self.exact_clusters()
        } else {
            &self.clusters
        }
    }

    /// The clusters of the definition's frontier cells: [`Self::clusters`] for an exact
    /// detector, the shadow's for an inexact one.
    pub fn exact_clusters(&self) -> &FrontierClusters {
        self.exact.as_ref().map_or(&self.clusters, |e| &e.clusters)
    }

    /// Forget the episode: all cells unknown, no frontier, an unpainted view.
    pub fn reset(&mut self, global_size: usize) {
        self.belief.reset();
        let g = global_size;
        // Off-map pixels of the whole-map view read as wall; on-map ones are repainted from
        // the (all dirty) block counts by the first scan.
        self.global_image.clear();
        self.global_image.resize(MAP_CHANNELS * g * g, 0);
        self.global_image[g * g..2 * g * g].fill(255);
        self.frontier.clear();
        self.clusters.clear();
        self.detector.reset();
        self.log.clear();
        if let Some(e) = &mut self.exact {
            e.frontier.clear();
            e.clusters.clear();
        }
        if let Some(s) = &mut self.safe {
            s.belief.reset();
            s.gain.reset();
        }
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
        if let Some(s) = &mut self.safe {
            s.cut(scans);
            let safe_input = DetectorInput {
                map: &s.belief,
                scans: &s.scans,
                max_range: f64::from(s.range),
                changed: s.belief.changed(),
                ..input
            };
            self.detector.update(&safe_input, &mut self.frontier);
        } else {
            self.detector.update(&input, &mut self.frontier);
        }
        if let Some(e) = &mut self.exact {
            e.frontier.begin_step();
            e.detector.update(&input, &mut e.frontier);
        }
        for k in 0..self.frontier.removed().len() {
            let c = self.frontier.removed()[k] as usize;
            self.belief.record_frontier(c, false);
        }
        for k in 0..self.frontier.added().len() {
            let c = self.frontier.added()[k] as usize;
            self.belief.record_frontier(c, true);
        }
        let frontier = elapsed(t);
        let t = std::time::Instant::now();
        if let Some(s) = &mut self.safe {
            update_clusters(&mut self.clusters, &self.frontier, &s.belief, p, false);
            s.gain.refresh(&mut self.clusters, &self.belief, &s.belief, p.gain_radius);
        } else {
            update_clusters(&mut self.clusters, &self.frontier, &self.belief, p, true);
        }
        if let Some(e) = &mut self.exact {
            // Termination reads only whether clusters are left: no gains.
            update_clusters(&mut e.clusters, &e.frontier, &self.belief, p, false);
        }
        let clusters = elapsed(t);
        self.belief.take_dirty_blocks(BlockLevel::Global, &mut self.dirty_blocks);
        repaint(
            self.belief.blocks(BlockLevel::Global),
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

/// The belief maps of a simulator (the team's, or one per robot) and the bookkeeping that
/// spans them: who observed each cell (overlap), how far each pair has merged.
#[derive(Debug)]
pub(crate) struct MapSet {
    /// The team's map, or one map per robot (`map.sharing`).
    pub maps: Vec<RobotMap>,
    /// How the maps are shared (`Team` whenever there is one map).
    sharing: MapSharing,
    /// `merged[i * n + j]`: how far robot `i`'s map has merged robot `j`'s log.
    merged: Vec<usize>,
    /// Which robot observed each cell first, and which cells several did (teams only).
    pub observers: Observers,
    /// The entropy each robot's scan removed in the last step, m² (see `StepInfo`).
    pub robot_gains: Vec<f64>,
    /// Cells changed by merges in the last step.
    pub merged_cells: usize,
}

/// Bytes a simulator holds per cell of its world besides its belief maps (ground truth,
/// explorable area, coverage, region labels), and per cell of each belief map (log-odds, state
/// counts, observers, the frontier detector's tables, the planner's grid). Measured as RSS
/// after the first reset on 100 m × 100 m `office` worlds: 29.5 B/cell (local), 33.8 (ffd),
/// 37.5 (wfd), 129.7 with four robots each keeping a map; rounded up.
const BYTES_PER_CELL: u64 = 16;
const BYTES_PER_MAP_CELL: u64 = 32;
/// What the safe-region model adds per map cell: the safe grid (log-odds, stamps, counts), the
/// beyond and flood bitsets of A(f) (a bit each), and the belief map's own frontier set and clusters
/// kept for termination.
const BYTES_PER_SAFE_CELL: u64 = 24;

/// Number of belief maps of `config`: the team's one, or one per robot.
fn map_count(config: &Config) -> usize {
    match config.map.sharing {
        MapSharing::Team => 1,
        MapSharing::Individual | MapSharing::CommRange => config.robot.count.max(1),
    }
}

/// Bytes of one block of a block level per belief map: its cell counts (16), dirty flag and
/// dirty-list entry, and for the planning levels the navigator's grid cell; rounded up.
const BYTES_PER_BLOCK: u64 = 40;

/// A `MemoryError` before the allocations of a world on `spec` rather than an abort in the
/// middle of them: the address space the simulator will need is reserved once and given back
/// (nothing is touched, so this costs no memory), and a refusal names the size. An upper
/// bound at every resolution: besides the per-cell costs, each map's block levels cost
/// [`BYTES_PER_BLOCK`] per block, which is per cell at a coarse resolution where blocks are a
/// cell wide, counted twice (a reset builds new counts while the old live).
pub(crate) fn check_memory(config: &Config, spec: &GridSpec) -> Result<()> {
    let cells = spec.len();
    let maps = map_count(config);
    let layout = BlockLayout::for_scenario(config, spec);
    let cells_u = u64::try_from(cells).unwrap_or(u64::MAX);
    let side = |n: usize| u64::try_from(n).unwrap_or(u64::MAX);
    let blocks: u64 = BlockLevel::ALL
        .iter()
        .map(|&level| {
            let k = side(layout.cells(level)).max(1);
            side(spec.width()).div_ceil(k).saturating_mul(side(spec.height()).div_ceil(k))
        })
        .fold(0, u64::saturating_add);
    let per_map = cells_u
        .saturating_mul(
            BYTES_PER_MAP_CELL
                + if config.frontier.model == FrontierModel::SafeRegion {
                    BYTES_PER_SAFE_CELL
                } else {
                    0
                },
        )
        .saturating_add(blocks.saturating_mul(2 * BYTES_PER_BLOCK));
    let bytes = cells_u
        .saturating_mul(BYTES_PER_CELL)
        .saturating_add(per_map.saturating_mul(u64::try_from(maps).unwrap_or(u64::MAX)));
    let fits = usize::try_from(bytes).is_ok_and(|b| Vec::<u8>::new().try_reserve_exact(b).is_ok());
    if fits {
        Ok(())
    } else {
        Err(CoreError::OutOfMemory {
            what: format!("a world of {cells} cells with {maps} belief map(s)"),
            bytes,
        })
    }
}

impl MapSet {
    /// The team's map, or one per robot (`map.sharing`; one robot has one map either way).
    pub fn new(config: &Config, truth: &GroundTruth) -> Self {
        let n = map_count(config);
        let maps: Vec<RobotMap> =
            (0..n).map(|_| RobotMap::new(new_belief(config, truth), config)).collect();
        let sharing = if maps.len() > 1 { config.map.sharing } else { MapSharing::Team };
        Self {
            maps,
            sharing,
            merged: Vec::new(),
            observers: Observers::default(),
            robot_gains: Vec::new(),
            merged_cells: 0,
        }
    }

    /// How the robots share maps.
    pub fn sharing(&self) -> MapSharing {
        self.sharing
    }

    /// Whether all robots write into one map.
    pub fn is_team(&self) -> bool {
        self.maps.len() == 1
    }

    /// Which map `robot` uses.
    pub fn index_of(&self, robot: usize) -> usize {
        if robot < self.maps.len() {
            robot
        } else {
            0
        }
    }

    /// Forget the episode: every map unknown, no overlap, nothing merged.
    pub fn reset(&mut self, cells: usize, robots: usize, global_size: usize) {
        self.observers.reset(cells, robots);
        for m in &mut self.maps {
            m.reset(global_size);
        }
        self.merged.clear();
        if self.sharing == MapSharing::CommRange {
            self.merged.resize(robots * robots, 0);
        }
        self.robot_gains.clear();
        self.merged_cells = 0;
    }

    /// Total entropy over the maps, fixed point.
    pub fn entropy_fixed(&self) -> u64 {
        self.maps.iter().map(|m| m.belief.entropy_fixed()).sum()
    }

    /// The lidar stage: a scan from every robot (in robot order) into its map, then the
    /// merges of maps in range. Fills `robot_gains` and `merged_cells`. Scans measure from the
    /// true `poses`; with `estimates` (pose noise on) each is mapped from the robot's estimated
    /// pose ([`Lidar::scan_mapped`]).
    #[allow(clippy::too_many_arguments)]
    pub fn sense(
        &mut self,
        truth: &GroundTruth,
        poses: &[[f64; 3]],
        estimates: Option<&[[f64; 3]]>,
        radius: f64,
        comm_range: f64,
        lidar: &mut Lidar,
        rng: &mut Pcg64,
        scans: &mut [Scan],
    ) {
        for m in &mut self.maps {
            m.belief.begin_step();
            if let Some(s) = &mut m.safe {
                s.belief.begin_step();
            }
        }
        let team = self.is_team();
        let map_before: Vec<u64> = self.maps.iter().map(|m| m.belief.entropy_fixed()).collect();
        self.robot_gains.clear();
        let area = truth.spec().cell_area();
        for i in 0..poses.len() {
            let k = self.index_of(i);
            let map = &mut self.maps[k];
            let (belief, safe) = (&mut map.belief, map.safe.as_deref_mut());
            let before = belief.entropy_fixed();
            let discs: Vec<([f64; 2], f64)> = poses
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, p)| ([p[0], p[1]], radius))
                .collect();
            let pose = Pose { truth: poses[i], mapped_from: estimates.map(|e| e[i]) };
            // Robot ids fit u16 (at most 64 robots); scans of a single robot are not marked.
            match u16::try_from(i) {
                Ok(robot) if self.observers.is_tracking() => {
                    let target = TeamScan { belief, observers: &mut self.observers, robot };
                    scan_into(lidar, truth, target, safe, pose, &discs, rng, &mut scans[i]);
                }
                _ => scan_into(lidar, truth, belief, safe, pose, &discs, rng, &mut scans[i]),
            }
            if team {
                let after = self.maps[0].belief.entropy_fixed();
                self.robot_gains.push(entropy_difference_bits(before, after) * area);
            }
        }
        self.merged_cells = self.merge_in_range(poses, comm_range);
        if !team {
            for (m, &before) in self.maps.iter().zip(&map_before) {
                let after = m.belief.entropy_fixed();
                self.robot_gains.push(entropy_difference_bits(before, after) * area);
            }
        }
    }

    /// With `map.sharing = "comm_range"`: log this step's changes of every map, then merge the
    /// maps of every pair of robots (in index order) within `range`, repeated until no merge
    /// changes a cell. Returns the cells changed by merges.
    fn merge_in_range(&mut self, poses: &[[f64; 3]], range: f64) -> usize {
        if self.sharing != MapSharing::CommRange {
            return 0;
        }
        for m in &mut self.maps {
            m.log_changes();
        }
        let n = self.maps.len();
        let pairs: Vec<(usize, usize)> = (0..n)
            .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
            .filter(|&(i, j)| {
                let (p, q) = (poses[i], poses[j]);
                (p[0] - q[0]).hypot(p[1] - q[1]) <= range
            })
            .collect();
        // Passes until nothing changes: a chain of robots in range relays what its ends learned
        // (robot 1 between 0 and 2 passes 2's news on to 0), so every pair in range ends the
        // step with equal maps. A pass only reads log entries added since the last one.
        let mut changed = 0;
        loop {
            let mut pass = 0;
            for &(i, j) in &pairs {
                let (head, tail) = self.maps.split_at_mut(j);
                let (mut ij, mut ji) = (self.merged[i * n + j], self.merged[j * n + i]);
                pass += merge_pair(&mut head[i], &mut tail[0], &mut ij, &mut ji);
                self.merged[i * n + j] = ij;
                self.merged[j * n + i] = ji;
            }
            changed += pass;
            if pass == 0 {
                return changed;
            }
        }
    }

    /// The frontier and clustering stages of every map; returns their summed nanoseconds.
    pub fn detect(&mut self, scans: &[Scan], params: &DetectParams<'_>) -> DetectTimes {
        if self.is_team() {
            return self.maps[0].detect(scans, params);
        }
        // Each map sees its own robot's scan. Algorithm 6.2 runs the per-map WFD-INC instances
        // in parallel; each touches only its own map, so any schedule gives the same result.
        let times: Vec<DetectTimes> = if params.detector == DetectorKind::WfdIp {
            self.maps
                .par_iter_mut()
                .enumerate()
                .map(|(k, m)| m.detect(&scans[k..=k], params))
                .collect()
        } else {
            self.maps.iter_mut().enumerate().map(|(k, m)| m.detect(&scans[k..=k], params)).collect()
        };
        times.iter().fold((0, 0), |(f, c), &(a, b)| (f + a, c + b))
    }
}

/// Where a scan is taken from (`truth`) and, with pose noise, mapped from.
#[derive(Debug, Clone, Copy)]
struct Pose {
    truth: [f64; 3],
    mapped_from: Option<[f64; 3]>,
}

/// One scan into `target`, and, cut at `r_safe`, into the safe-region grid if there is one.
#[allow(clippy::too_many_arguments)]
fn scan_into<T: ScanTarget>(
    lidar: &mut Lidar,
    truth: &GroundTruth,
    mut target: T,
    safe: Option<&mut SafeRegion>,
    pose: Pose,
    discs: &[([f64; 2], f64)],
    rng: &mut Pcg64,
    out: &mut Scan,
) {
    let Pose { truth: at, mapped_from } = pose;
    match safe {
        Some(s) => {
            let mut both = SafeScan { full: target, safe: &mut s.belief, range: s.range };
            lidar.scan_mapped(truth, &mut both, at, mapped_from, discs, rng, out);
        }
        None => lidar.scan_mapped(truth, &mut target, at, mapped_from, discs, rng, out),
    }
}

/// A belief map with the block levels `config` needs.
fn new_belief(config: &Config, truth: &GroundTruth) -> BeliefMap {
    let spec = truth.spec();
    BeliefMap::new(spec, SensorModel::new(&config.map), BlockLayout::for_scenario(config, &spec))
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
        let belief =
            BeliefMap::new(spec, SensorModel::new(&MapConfig::default()), BlockLayout::uniform(4));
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
