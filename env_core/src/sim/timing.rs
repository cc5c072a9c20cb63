//! Wall-clock counters of the step's stages, like rapier's pipeline counters.

use std::time::Instant;

/// Wall-clock time of each stage of the last step, in nanoseconds. With a map per robot,
/// `frontier` and `clusters` are summed over the maps (for `wfd_ip` the maps' work runs
/// concurrently, so their sum can exceed the stage's share of `total`), and `lidar` includes
/// merging maps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StageTimes {
    /// Turning goal-directed actions into motion (the navigator; 0 in the motion modes).
    pub navigation: u64,
    /// Rapier step.
    pub physics: u64,
    /// Lidar traversal fused with the belief update, and merging maps in range.
    pub lidar: u64,
    /// Counting the explorable cells the step made known (from the changed cells).
    pub coverage: u64,
    /// Frontier detector.
    pub frontier: u64,
    /// Frontier clustering and features.
    pub clusters: u64,
    /// The whole step.
    pub total: u64,
}

/// Nanoseconds since `t`, saturating.
pub(crate) fn elapsed(t: Instant) -> u64 {
    u64::try_from(t.elapsed().as_nanos()).unwrap_or(u64::MAX)
}

/// Run `stage`, adding its wall time to `counter`.
pub(crate) fn timed<T>(counter: &mut u64, stage: impl FnOnce() -> T) -> T {
    let t = Instant::now();
    let out = stage();
    *counter = counter.saturating_add(elapsed(t));
    out
}
