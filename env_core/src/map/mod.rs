//! The belief map: quantized log-odds cells, the cells a step changed, entropy and block counts;
//! which robots observed each cell.

mod belief;
mod blocks;
mod model;
mod observers;

pub use belief::{entropy_difference_bits, fixed_to_bits, BeliefMap, ChangedCell};
pub use blocks::{BlockCounts, BlockLayout, BlockLevel, CellCounts};
pub use model::{CellState, SensorModel, ENTROPY_ONE_BIT, LOGODDS_SCALE, UNKNOWN};
pub use observers::Observers;
