//! The baseline: every generation a fresh population drawn from the search
//! space, the same evaluation budget as a real backbone and no learning.
//! Whatever a backbone achieves beyond this is the value of its update rules.

use super::{Backbone, BackboneParams, Generation, Rng};
use kurbo::Point;

/// The `random` baseline: a fresh population from the search space every
/// generation, nothing learnt.
pub struct RandomSearch {
    size: usize,
}

impl RandomSearch {
    /// A population of `params.population` candidates.
    pub fn new(params: &BackboneParams) -> Self {
        Self {
            size: params.population,
        }
    }
}

impl Backbone for RandomSearch {
    fn ask(&mut self, generation: &Generation, rng: &mut Rng) -> Vec<Point> {
        (0..self.size)
            .map(|_| generation.space.sample(rng))
            .collect()
    }

    fn tell(&mut self, _fitness: &[f64], _generation: &Generation, _rng: &mut Rng) {}

    /// Every generation is fresh already.
    fn immigrate(&mut self, _points: &[Point]) -> Vec<usize> {
        Vec::new()
    }

    fn takes_immigrants(&self) -> bool {
        false
    }
}
