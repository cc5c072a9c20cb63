//! Inverse sensor model on quantized log-odds, with lookup tables for state and entropy.
//!
//! Log-odds are stored as `i16` in units of `1 / LOGODDS_SCALE` nats, so updates are integer
//! additions and clamping, bit-for-bit reproducible on every machine. A never-observed cell holds
//! the sentinel [`UNKNOWN`]; it has the entropy of p = 0.5 but is *unknown*, not free or occupied
//! (Keidar & Kaminka's "not covered by the sensors yet").
//!
//! Per-cell entropy comes from a table in fixed point (units of 2⁻³² bit), so the map's total
//! entropy is an exact integer sum: maintaining it incrementally gives exactly the value a
//! from-scratch recomputation gives.

use crate::config::{EntropyKind, MapConfig};
use crate::error::{CoreError, Result};

/// Quantization of log-odds: stored value = round(nats × `LOGODDS_SCALE`).
pub const LOGODDS_SCALE: f64 = 128.0;
/// Sentinel log-odds of a never-observed cell.
pub const UNKNOWN: i16 = i16::MIN;
/// One bit of entropy in the fixed-point unit of the entropy tables.
pub const ENTROPY_ONE_BIT: u64 = 1 << 32;

/// What a cell of the belief map is, by its log-odds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum CellState {
    /// Never observed.
    Unknown = 0,
    /// Observed, probability of occupancy below the free threshold (open space).
    Free = 1,
    /// Observed, probability above the occupied threshold.
    Occupied = 2,
    /// Observed, between the thresholds: neither free nor occupied.
    Uncertain = 3,
}

impl CellState {
    /// Number of states (size of per-state count arrays).
    pub const COUNT: usize = 4;
    /// Every state, in index order.
    pub const ALL: [CellState; 4] = [Self::Unknown, Self::Free, Self::Occupied, Self::Uncertain];
}

/// The inverse sensor model and the tables derived from a [`MapConfig`].
#[derive(Debug, Clone)]
pub struct SensorModel {
    l_hit: i16,
    l_miss: i16,
    l_min: i16,
    l_max: i16,
    free_below: i16,
    occupied_above: i16,
    /// Entropy of each clamped log-odds value, indexed by `l - l_min`.
    entropy: Vec<u64>,
    unknown_entropy: u64,
}

fn logit(p: f64) -> f64 {
    (p / (1.0 - p)).ln()
}

fn quantize(nats: f64) -> i16 {
    // Validated probabilities in [0.001, 0.999] give |logit| ≤ 6.9 nats: far inside i16.
    #[allow(clippy::cast_possible_truncation)]
    let q = (nats * LOGODDS_SCALE).round() as i16;
    q
}

/// Entropy in bits of a cell with occupancy probability `p`.
pub(crate) fn entropy_bits(p: f64, kind: EntropyKind) -> f64 {
    let term = |q: f64| if q <= 0.0 { 0.0 } else { -q * q.log2() };
    match kind {
        EntropyKind::Binary => term(p) + term(1.0 - p),
        EntropyKind::Paper => term(p),
    }
}

fn to_fixed(bits: f64) -> u64 {
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss, clippy::cast_precision_loss)]
    let f = (bits * ENTROPY_ONE_BIT as f64).round() as u64; // bits ∈ [0, 1]
    f
}

impl SensorModel {
    /// Whether every cell state can be reached once the thresholds are quantized: a cell
    /// clamped at `p_min` must lie strictly below the free threshold, one clamped at `p_max`
    /// strictly above the occupied one. Otherwise no cell would ever be free (the episode
    /// ends at once with nothing explorable) or occupied; the error names the threshold.
    pub fn check_reachable(c: &MapConfig) -> Result<()> {
        let (l_min, l_max) = (quantize(logit(c.p_min)), quantize(logit(c.p_max)));
        let free_below = quantize(logit(c.free_threshold));
        let occupied_above = quantize(logit(c.occupied_threshold));
        if l_min >= free_below {
            return Err(CoreError::config(
                "map.free_threshold",
                format!(
                    "must be above map.p_min ({}) by at least one log-odds step (1/{LOGODDS_SCALE} \
                     nat), else no cell can ever be free; got {}",
                    c.p_min, c.free_threshold
                ),
            ));
        }
        if l_max <= occupied_above {
            return Err(CoreError::config(
                "map.occupied_threshold",
                format!(
                    "must be below map.p_max ({}) by at least one log-odds step (1/{LOGODDS_SCALE} \
                     nat), else no cell can ever be occupied; got {}",
                    c.p_max, c.occupied_threshold
                ),
            ));
        }
        Ok(())
    }

    /// Build the model and its tables from a validated map configuration.
    pub fn new(c: &MapConfig) -> Self {
        let l_min = quantize(logit(c.p_min));
        let l_max = quantize(logit(c.p_max));
        let entropy = (l_min..=l_max)
            .map(|l| {
                let p = 1.0 / (1.0 + (-f64::from(l) / LOGODDS_SCALE).exp());
                to_fixed(entropy_bits(p, c.entropy))
            })
            .collect();
        Self {
            l_hit: quantize(logit(c.p_hit)).max(1),
            l_miss: quantize(logit(c.p_miss)).min(-1),
            l_min,
            l_max,
            // Strict comparisons on the quantized thresholds.
            free_below: quantize(logit(c.free_threshold)),
            occupied_above: quantize(logit(c.occupied_threshold)),
            entropy,
            unknown_entropy: to_fixed(entropy_bits(0.5, c.entropy)),
        }
    }

    /// Log-odds after a hit (`occupied = true`) or a miss, clamped.
    #[inline]
    pub fn update(&self, l: i16, occupied: bool) -> i16 {
        let base = if l == UNKNOWN { 0 } else { l };
        let delta = if occupied { self.l_hit } else { self.l_miss };
        base.saturating_add(delta).clamp(self.l_min, self.l_max)
    }

    /// State of a cell with log-odds `l`.
    #[inline]
    pub fn state(&self, l: i16) -> CellState {
        if l == UNKNOWN {
            CellState::Unknown
        } else if l < self.free_below {
            CellState::Free
        } else if l > self.occupied_above {
            CellState::Occupied
        } else {
            CellState::Uncertain
        }
    }

    /// Entropy of a cell in fixed point (2⁻³² bit).
    #[inline]
    pub fn entropy(&self, l: i16) -> u64 {
        if l == UNKNOWN {
            return self.unknown_entropy;
        }
        let i = usize::try_from(i32::from(l) - i32::from(self.l_min)).unwrap_or(0);
        self.entropy.get(i).copied().unwrap_or(0)
    }

    /// Entropy of a never-observed cell in fixed point.
    pub fn unknown_entropy(&self) -> u64 {
        self.unknown_entropy
    }

    /// Clamp bounds `(l_min, l_max)` of the stored log-odds.
    pub fn bounds(&self) -> (i16, i16) {
        (self.l_min, self.l_max)
    }

    /// Occupancy probability of a stored log-odds (0.5 for unknown).
    pub fn probability(l: i16) -> f64 {
        if l == UNKNOWN {
            0.5
        } else {
            1.0 / (1.0 + (-f64::from(l) / LOGODDS_SCALE).exp())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn model() -> SensorModel {
        SensorModel::new(&MapConfig::default())
    }

    #[test]
    fn one_miss_makes_free_and_one_hit_makes_occupied() {
        let m = model();
        assert_eq!(m.state(m.update(UNKNOWN, false)), CellState::Free);
        assert_eq!(m.state(m.update(UNKNOWN, true)), CellState::Occupied);
        assert_eq!(m.state(UNKNOWN), CellState::Unknown);
        // A hit then a miss cancels out to p = 0.5: observed, but neither free nor occupied.
        assert_eq!(m.state(m.update(m.update(UNKNOWN, true), false)), CellState::Uncertain);
    }

    #[test]
    fn unknown_cell_has_one_bit_and_clamped_cells_less() {
        let m = model();
        assert_eq!(m.entropy(UNKNOWN), ENTROPY_ONE_BIT);
        let (lo, hi) = m.bounds();
        assert!(m.entropy(lo) < ENTROPY_ONE_BIT / 4, "p_min = 0.03 has ≈ 0.19 bit");
        assert!(m.entropy(hi) < ENTROPY_ONE_BIT / 4);
        assert_eq!(m.entropy(0), ENTROPY_ONE_BIT);
    }

    #[test]
    fn paper_entropy_scores_free_and_occupied_unequally() {
        let c = MapConfig { entropy: EntropyKind::Paper, ..MapConfig::default() };
        let m = SensorModel::new(&c);
        let (lo, hi) = m.bounds();
        assert_ne!(m.entropy(lo), m.entropy(hi));
        assert_eq!(m.entropy(UNKNOWN), ENTROPY_ONE_BIT / 2, "-0.5·log2(0.5) = 0.5 bit");
    }

    proptest! {
        #[test]
        fn updates_stay_clamped(hits in proptest::collection::vec(any::<bool>(), 0..200)) {
            let m = model();
            let (lo, hi) = m.bounds();
            let mut l = UNKNOWN;
            for h in hits {
                l = m.update(l, h);
                prop_assert!((lo..=hi).contains(&l), "log-odds {} left [{}, {}]", l, lo, hi);
            }
        }

        #[test]
        fn binary_entropy_is_symmetric_and_at_most_one_bit(l in -400i16..400) {
            let m = model();
            let (lo, hi) = m.bounds();
            let l = l.clamp(lo, hi);
            prop_assert!(m.entropy(l) <= ENTROPY_ONE_BIT);
            if (lo..=hi).contains(&-l) {
                let d = m.entropy(l).abs_diff(m.entropy(-l));
                prop_assert!(d <= 1 << 8, "H({}) and H({}) differ by {}", l, -l, d);
            }
        }
    }
}
