//! Differential evolution, DE/rand/1/bin (Storn & Price 1997, "Differential
//! Evolution – A Simple and Efficient Heuristic for Global Optimization over
//! Continuous Spaces", J. Global Optim. 11).
//!
//! For every target vector `x_i` of the population a mutant is built from
//! three other members chosen at random, pairwise distinct and distinct from
//! `i`:
//!
//! ```text
//! v_i = x_r1 + F · (x_r2 − x_r3)
//! ```
//!
//! and crossed with the target by binomial crossover, one coordinate `j` at a
//! time, with one coordinate `j_rand` forced to come from the mutant so that
//! the trial always differs from its parent:
//!
//! ```text
//! u_ij = v_ij   if rand_j ≤ CR or j = j_rand
//!        x_ij   otherwise
//! ```
//!
//! Selection is greedy and one-to-one: the trial replaces its parent when it
//! is at least as good (`f(u_i) ≥ f(x_i)` with fitness maximised).
//!
//! Because the landscape changes between generations, the parent's score from
//! the generation it won is stale. So each generation asks for the `N` parents
//! *and* the `N` trials (`2N` points, parents first), and selection compares
//! two scores from the same batch.
//!
//! Bound handling, which the original leaves open: trial vectors are clamped
//! into the search space.

use super::{Backbone, BackboneParams, Generation, Rng, worst_indices};
use kurbo::Point;
use rand::RngExt;

/// Differential weight `F`.
pub const F: f64 = 0.5;
/// Crossover probability `CR`.
pub const CR: f64 = 0.9;

/// The `de` backbone: DE/rand/1/bin with [`F`] and [`CR`].
pub struct DifferentialEvolution {
    size: usize,
    /// The current parents `x_i`.
    population: Vec<Point>,
    /// The trial vectors `u_i` asked for this generation.
    trials: Vec<Point>,
    /// Fresh fitness of each member, from the last selection.
    fitness: Vec<f64>,
}

impl DifferentialEvolution {
    /// A population of `params.population` members.
    pub fn new(params: &BackboneParams) -> Self {
        Self {
            size: params.population,
            population: Vec::new(),
            trials: Vec::new(),
            fitness: Vec::new(),
        }
    }

    /// The trial vector `u_i` for target `i` (mutation, then binomial
    /// crossover).
    fn trial(&self, i: usize, generation: &Generation, rng: &mut Rng) -> Point {
        let [r1, r2, r3] = distinct_others(i, self.population.len(), rng);
        let (x1, x2, x3) = (
            self.population[r1],
            self.population[r2],
            self.population[r3],
        );
        let mutant = x1 + (x2 - x3) * F;
        let target = self.population[i];
        let j_rand = rng.random_range(0..2usize);
        let mut pick = |j: usize, v: f64, x: f64| {
            if j == j_rand || rng.random::<f64>() <= CR {
                v
            } else {
                x
            }
        };
        let u = Point::new(pick(0, mutant.x, target.x), pick(1, mutant.y, target.y));
        generation.space.clamp(u)
    }
}

/// Three indices in `0..n`, pairwise distinct and distinct from `i`, drawn
/// uniformly. With fewer than four members that is impossible; then indices
/// repeat (and with a single member all are `i`, so the mutant is `x_i`).
fn distinct_others(i: usize, n: usize, rng: &mut Rng) -> [usize; 3] {
    let mut out = [i; 3];
    if n < 2 {
        return out;
    }
    for k in 0..3 {
        loop {
            let r = rng.random_range(0..n);
            let taken = out[..k].contains(&r);
            if r != i && (!taken || n < 4) {
                out[k] = r;
                break;
            }
        }
    }
    out
}

impl Backbone for DifferentialEvolution {
    fn ask(&mut self, generation: &Generation, rng: &mut Rng) -> Vec<Point> {
        if self.population.is_empty() {
            self.population = (0..self.size)
                .map(|_| generation.space.sample(rng))
                .collect();
        }
        self.trials = (0..self.population.len())
            .map(|i| self.trial(i, generation, rng))
            .collect();
        let mut asked = self.population.clone();
        asked.extend_from_slice(&self.trials);
        asked
    }

    fn tell(&mut self, fitness: &[f64], _generation: &Generation, _rng: &mut Rng) {
        let n = self.population.len();
        debug_assert_eq!(fitness.len(), 2 * n);
        let (parents, trials) = fitness.split_at(n);
        self.fitness = parents.to_vec();
        for i in 0..n {
            if trials[i] >= parents[i] {
                self.population[i] = self.trials[i];
                self.fitness[i] = trials[i];
            }
        }
    }

    /// The worst parents make way; `ask` asks the parents first.
    fn immigrate(&mut self, points: &[Point]) -> Vec<usize> {
        let slots = worst_indices(&self.fitness, points.len());
        for (&i, &p) in slots.iter().zip(points) {
            self.population[i] = p;
        }
        slots
    }
}
