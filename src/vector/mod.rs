//! Vector processing between the optimiser and the writers.

mod fit;
mod grid;
pub mod order;
pub mod smooth;
pub mod split;

/// A deterministic scribble-like walk for tests: the heading turns by up to
/// `max_turn` radians each step, and steps are `steps.0` mm long, or drawn
/// from `steps.0..steps.1` when that range is not empty.
#[cfg(test)]
pub(crate) fn test_walk(
    n: usize,
    steps: (f64, f64),
    max_turn: f64,
    seed: u64,
) -> Vec<kurbo::Point> {
    let mut state = seed;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut heading: f64 = 0.0;
    let mut p = kurbo::Point::new(100.0, 100.0);
    (0..n)
        .map(|_| {
            heading += (next() * 2.0 - 1.0) * max_turn;
            let step = if steps.1 > steps.0 {
                steps.0 + (steps.1 - steps.0) * next()
            } else {
                steps.0
            };
            p += kurbo::Vec2::from_angle(heading) * step;
            p
        })
        .collect()
}
