//! Vector processing between the optimiser and the writers.

mod fit;
mod grid;
pub mod order;
pub mod smooth;
pub mod split;
