//! WFD-IP, the Incremental-Parallel Wavefront Frontier Detector (Keidar & Kaminka 2014, §6.3,
//! Algorithm 6.2).
//!
//! The paper keeps one WFD-INC instance per particle of a particle-filter SLAM, so that no
//! instance ever sees its map re-oriented (lines 2–5 of Algorithm 6.1 never run) and each keeps
//! its frontier database between calls. Here the map hypotheses are the robots' own maps when
//! robots keep individual maps (`map.sharing = "individual"` or `"comm_range"`): the simulator
//! holds one [`WfdIpDetector`] per robot map, each a WFD-INC over that map alone, and runs the
//! per-map updates in parallel (rayon; each instance reads and writes only its own map's state,
//! so the result does not depend on the thread count or timing). With one team map WFD-IP is
//! WFD-INC on that map.

use crate::config::DetectorKind;

use super::{DetectorInput, FrontierDetector, FrontierSet, WfdIncDetector};

/// One WFD-INC instance of Algorithm 6.2: the detector of one map hypothesis.
#[derive(Debug, Clone, Default)]
pub struct WfdIpDetector {
    inc: WfdIncDetector,
}

impl WfdIpDetector {
    /// The instance for one map (the exact WFD-INC, see [`WfdIncDetector`]).
    pub fn new() -> Self {
        Self::default()
    }
}

impl FrontierDetector for WfdIpDetector {
    fn kind(&self) -> DetectorKind {
        DetectorKind::WfdIp
    }

    fn reset(&mut self) {
        self.inc.reset();
    }

    fn update(&mut self, input: &DetectorInput<'_>, frontier: &mut FrontierSet) {
        self.inc.update(input, frontier);
    }
}
