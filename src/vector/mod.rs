//! Vector processing between the optimiser and the writers.

mod fit;
pub mod order;
pub mod smooth;
pub mod split;
