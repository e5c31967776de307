//! ScribGA: the real-coded genetic algorithm of the paper's Algorithm 1.
//!
//! Each generation the whole population is scored; the next one is bred from
//! it: the `elite` best survive unchanged, the rest are children of two parents
//! chosen by fitness-proportional (roulette-wheel) selection, blended by BLX-α
//! crossover with probability `crossover_rate` and moved by Gaussian mutation
//! with probability `mutation_rate`.
//!
//! A plain GA collapses onto the strongest edge: once the population has
//! converged there, nothing brings it to the rest of the subject. The
//! driver's random immigrants ([`Backbone::immigrate`]) replace the last
//! bred children each generation; those that land on unfinished edges win
//! selection and pull the population there.

use super::{Backbone, BackboneParams, Generation, Rng, best_indices};
use kurbo::Point;
use rand::RngExt;

/// ScribGA's settings.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaParams {
    /// Probability that a child is a blend of its parents (else a copy).
    pub crossover_rate: f64,
    /// Probability that a child is mutated.
    pub mutation_rate: f64,
    /// Standard deviation of the mutation as a fraction of the long side.
    pub mutation_scale: f64,
    /// Individuals carried unchanged into the next generation.
    pub elite: usize,
}

impl Default for GaParams {
    fn default() -> Self {
        Self {
            crossover_rate: 0.9,
            mutation_rate: 0.3,
            mutation_scale: 0.02,
            elite: 2,
        }
    }
}

/// BLX-α: children are drawn from the parents' interval widened by α on each side.
const BLEND_ALPHA: f64 = 0.25;

/// The `ga` backbone: ScribGA, the paper's Algorithm 1.
pub struct Ga {
    size: usize,
    params: GaParams,
    population: Vec<Point>,
}

impl Ga {
    /// A population of `params.population` members with `params.ga`'s
    /// settings.
    pub fn new(params: &BackboneParams) -> Self {
        Self {
            size: params.population,
            params: params.ga.clone(),
            population: Vec::new(),
        }
    }
}

impl Backbone for Ga {
    fn ask(&mut self, generation: &Generation, rng: &mut Rng) -> Vec<Point> {
        if self.population.is_empty() {
            self.population = (0..self.size)
                .map(|_| generation.space.sample(rng))
                .collect();
        }
        self.population.clone()
    }

    fn tell(&mut self, fitness: &[f64], generation: &Generation, rng: &mut Rng) {
        let space = generation.space;
        let roulette = Roulette::new(fitness);
        let sigma = self.params.mutation_scale * space.extent();
        let elite = self.params.elite.min(self.size);
        // The last children would make way for the immigrants: not bred.
        let bred = self.size - elite - generation.immigrants.min(self.size - elite);

        let mut next = Vec::with_capacity(self.size);
        next.extend(
            best_indices(fitness, elite)
                .iter()
                .map(|&i| self.population[i]),
        );
        for _ in 0..bred {
            let a = self.population[roulette.pick(rng)];
            let b = self.population[roulette.pick(rng)];
            let mut child = if rng.random_bool(self.params.crossover_rate) {
                Point::new(blend(a.x, b.x, rng), blend(a.y, b.y, rng))
            } else {
                a
            };
            if rng.random_bool(self.params.mutation_rate) {
                child.x += sigma * gaussian(rng);
                child.y += sigma * gaussian(rng);
            }
            next.push(space.clamp(child));
        }
        self.population = next;
    }

    /// The bred children are in random order and unscored, so the last ones
    /// make way (the elites at the front never do); `tell` has not bred the
    /// children the driver announced it would replace.
    fn immigrate(&mut self, points: &[Point]) -> Vec<usize> {
        let keep = self.size.saturating_sub(points.len());
        self.population.truncate(keep);
        self.population.extend_from_slice(points);
        (keep..self.population.len()).collect()
    }
}

/// Fitness-proportional selection on fitness shifted so the worst has weight 0
/// (uniform when all are equal).
struct Roulette {
    cumulative: Vec<f64>,
}

impl Roulette {
    fn new(fitness: &[f64]) -> Self {
        let worst = fitness.iter().copied().fold(f64::INFINITY, f64::min);
        let mut total = 0.0;
        let mut cumulative: Vec<f64> = fitness
            .iter()
            .map(|&f| {
                total += f - worst;
                total
            })
            .collect();
        if total <= 0.0 {
            cumulative = (1..=fitness.len()).map(|i| i as f64).collect();
        }
        Self { cumulative }
    }

    fn pick(&self, rng: &mut Rng) -> usize {
        let total = *self.cumulative.last().expect("non-empty population");
        let x = rng.random::<f64>() * total;
        self.cumulative
            .partition_point(|&c| c <= x)
            .min(self.cumulative.len() - 1)
    }
}

fn blend(a: f64, b: f64, rng: &mut Rng) -> f64 {
    let u = rng.random_range(-BLEND_ALPHA..=1.0 + BLEND_ALPHA);
    a + u * (b - a)
}

/// A standard normal deviate: rand_distr's ziggurat, which needs no
/// logarithm or cosine for almost every draw (Box–Muller's were about 3 %
/// of a 1-thread run, all of it serial work between batches).
pub(crate) fn gaussian(rng: &mut Rng) -> f64 {
    rng.sample(rand_distr::StandardNormal)
}
