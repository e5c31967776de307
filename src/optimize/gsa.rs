//! The gravitational search algorithm (Rashedi, Nezamabadi-pour & Saryazdi
//! 2009, "GSA: A Gravitational Search Algorithm", Information Sciences 179).
//!
//! Agents are masses that attract one another. With fitness maximised, every
//! generation:
//!
//! ```text
//! m_i  = (fit_i − worst) / (best − worst)        (all m_i = 1 when best = worst)
//! M_i  = m_i / Σ_j m_j
//! G(t) = G0 · exp(−α · t / T)
//! F_i  = Σ_{j ∈ Kbest, j ≠ i} rand_j · G(t) · M_i · M_j · (x_j − x_i) / (R_ij + ε)
//! a_i  = F_i / M_i
//!      = Σ_{j ∈ Kbest, j ≠ i} rand_j · G(t) · M_j · (x_j − x_i) / (R_ij + ε)
//! v_i  ← rand_i · v_i + a_i
//! x_i  ← x_i + v_i
//! ```
//!
//! where `R_ij = ‖x_i − x_j‖₂` (the paper uses the distance, not its square),
//! `rand_j, rand_i ~ U(0,1)` are drawn afresh for every term, active and
//! passive gravitational mass equal the inertial mass so `M_i` cancels, and
//! `Kbest` is the set of the `K(t)` heaviest agents, `K` shrinking linearly
//! from `N` at the start to 1 at the end: `K(t) = round(N − (N − 1) · t / T)`.
//! As the paper writes them, `rand_j` is one scalar per pair (for both
//! coordinates) and `rand_i` one scalar per agent.
//!
//! `α = 20` as in the paper. The paper's `G0 = 100` is tuned for its benchmark
//! domains of side 200 (`[−100, 100]ⁿ`), and `G(t)` has the units of a step
//! (the force term is a unit vector scaled by `G`), so here `G0` is scaled to
//! the search space: `G0 = 100 · extent / 200`, which is exactly 100 on the
//! paper's domain and in image units on the canvas. Agents leaving the search
//! space are clamped back to its boundary (the reference code re-seeds them
//! at random instead).
//!
//! Every agent is re-scored every generation (the update uses only the
//! current generation's fitness), so the batch is the `N` agents.

use super::{Backbone, BackboneParams, Generation, Rng, worst_indices};
use kurbo::{Point, Vec2};
use rand::RngExt;

/// The paper's initial gravitational constant, for a domain of side
/// [`G0_DOMAIN`].
pub const G0: f64 = 100.0;
/// The side of the domain [`G0`] belongs to (`[−100, 100]`).
pub const G0_DOMAIN: f64 = 200.0;
/// Decay rate of the gravitational constant.
pub const ALPHA: f64 = 20.0;
/// Softening of the distance in the force, avoiding division by zero.
pub const EPSILON: f64 = f64::EPSILON;

pub struct GravitationalSearch {
    size: usize,
    positions: Vec<Point>,
    velocities: Vec<Vec2>,
    /// Fresh fitness of each agent's last position, from the last `tell`.
    fitness: Vec<f64>,
}

impl GravitationalSearch {
    pub fn new(params: &BackboneParams) -> Self {
        Self {
            size: params.population,
            positions: Vec::new(),
            velocities: Vec::new(),
            fitness: Vec::new(),
        }
    }
}

/// The normalised masses `M_i` of the agents with `fitness`:
/// `m_i = (fit_i − worst) / (best − worst)`, `M_i = m_i / Σ m_j`, and equal
/// masses when all agents score alike (the paper's `best = worst` case).
fn masses(fitness: &[f64]) -> Vec<f64> {
    let best = fitness.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let worst = fitness.iter().copied().fold(f64::INFINITY, f64::min);
    let m: Vec<f64> = if best > worst {
        fitness
            .iter()
            .map(|&f| (f - worst) / (best - worst))
            .collect()
    } else {
        vec![1.0; fitness.len()]
    };
    let total: f64 = m.iter().sum();
    m.iter().map(|&m| m / total).collect()
}

impl Backbone for GravitationalSearch {
    fn ask(&mut self, generation: &Generation, rng: &mut Rng) -> Vec<Point> {
        if self.positions.is_empty() {
            self.positions = (0..self.size)
                .map(|_| generation.space.sample(rng))
                .collect();
            self.velocities = vec![Vec2::ZERO; self.size];
        }
        self.positions.clone()
    }

    fn tell(&mut self, fitness: &[f64], generation: &Generation, rng: &mut Rng) {
        let n = self.positions.len();
        if n == 0 {
            return;
        }
        debug_assert_eq!(fitness.len(), n);
        let space = generation.space;
        let t = generation.progress();
        let g = G0 * space.extent() / G0_DOMAIN * (-ALPHA * t).exp();
        let mass = masses(fitness);
        let k = ((n as f64 - (n as f64 - 1.0) * t).round() as usize).clamp(1, n);
        // Kbest: the k heaviest agents, ties to the lower index.
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| mass[b].total_cmp(&mass[a]).then(a.cmp(&b)));
        let kbest = &order[..k];

        let mut next = Vec::with_capacity(n);
        for i in 0..n {
            let xi = self.positions[i];
            let mut a = Vec2::ZERO;
            for &j in kbest {
                if j == i {
                    continue;
                }
                let d = self.positions[j] - xi;
                let r = d.hypot();
                a += d * (rng.random::<f64>() * g * mass[j] / (r + EPSILON));
            }
            let v = self.velocities[i] * rng.random::<f64>() + a;
            self.velocities[i] = v;
            next.push(space.clamp(xi + v));
        }
        self.positions = next;
        self.fitness = fitness.to_vec();
    }

    /// The lightest agents (worst last score) restart at the immigrants, at rest.
    fn immigrate(&mut self, points: &[Point]) {
        for (&i, &p) in worst_indices(&self.fitness, points.len())
            .iter()
            .zip(points)
        {
            self.positions[i] = p;
            self.velocities[i] = Vec2::ZERO;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_functions::{minimise, rastrigin, sphere};
    use super::*;
    use crate::optimize::random::RandomSearch;

    #[test]
    fn masses_are_normalised() {
        assert_eq!(masses(&[-3.0, -1.0, -2.0]), vec![0.0, 2.0 / 3.0, 1.0 / 3.0]);
        assert_eq!(masses(&[2.0, 2.0]), vec![0.5, 0.5]);
    }

    #[test]
    fn gsa_finds_the_sphere_minimum_and_beats_random() {
        let params = BackboneParams::default();
        // 200 generations: G(t) decays by e^-20 over the run, and in 100
        // generations 7 of seeds 0..20 stall between 1e-3 and 3.5e-2. In 200
        // all 20 reach at most 1.1e-22.
        let gsa = minimise(&mut GravitationalSearch::new(&params), sphere, 200, 7);
        let random = minimise(&mut RandomSearch::new(&params), sphere, 200, 7);
        assert!(gsa < 1e-15, "GSA reached {gsa}");
        assert!(gsa < random, "GSA {gsa} vs random {random}");
    }

    #[test]
    fn gsa_escapes_rastrigin_local_minima() {
        let params = BackboneParams::default();
        let gsa = minimise(&mut GravitationalSearch::new(&params), rastrigin, 200, 11);
        let random = minimise(&mut RandomSearch::new(&params), rastrigin, 200, 11);
        // Measured: exactly 0 (the global minimum) for this seed and 18 of
        // seeds 0..20; the other two stall in local minima at 0.089 and 0.55.
        assert!(gsa < 1e-6, "GSA reached {gsa}");
        assert!(gsa < random, "GSA {gsa} vs random {random}");
    }

    #[test]
    fn gsa_is_deterministic() {
        let params = BackboneParams::default();
        let a = minimise(&mut GravitationalSearch::new(&params), rastrigin, 50, 3);
        let b = minimise(&mut GravitationalSearch::new(&params), rastrigin, 50, 3);
        assert_eq!(a.to_bits(), b.to_bits());
    }
}
