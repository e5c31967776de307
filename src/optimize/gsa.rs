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
//! coordinates) and `rand_i` one scalar per agent. Here `rand_j` is a hash of
//! the pair and a per-generation stream rather than a draw from the
//! generator, and the force sums run in single precision, so that the
//! O(N·K) loop vectorises (a generation's update went from 17 to 5 µs);
//! positions and velocities stay in double precision.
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

use super::{Backbone, BackboneParams, Generation, Rng, best_indices, worst_indices};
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

/// The `gsa` backbone: the gravitational search algorithm.
pub struct GravitationalSearch {
    size: usize,
    positions: Vec<Point>,
    velocities: Vec<Vec2>,
    /// Fresh fitness of each agent's last position, from the last `tell`.
    fitness: Vec<f64>,
}

impl GravitationalSearch {
    /// A population of `params.population` agents.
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

/// The force's random weights `rand_j` of one attracting agent `j`, one per
/// attracted agent `i`: a hash of the generation's stream, `j` and `i`
/// (Wellons' `lowbias32` mixer) instead of a draw from the generator, so
/// that the force loop over `i` vectorises. 24 bits of `U(0,1)` each.
struct PairWeights {
    key: u32,
}

impl PairWeights {
    #[inline(always)]
    fn new(stream: u32, j: usize) -> Self {
        Self {
            key: lowbias32(stream ^ (j as u32).wrapping_mul(0x85eb_ca6b)),
        }
    }

    #[inline(always)]
    fn get(&self, i: usize) -> f32 {
        let bits = lowbias32(self.key ^ (i as u32).wrapping_mul(0x9e37_79b9)) >> 8;
        bits as i32 as f32 * (1.0 / (1 << 24) as f32)
    }
}

/// The accelerations `a_i` of agents at `positions`, attracted by the
/// agents `kbest` of masses `gm` (`G(t) · M_j`), in single precision. Agent
/// `i` is the inner loop so that it vectorises; each `a_i` still adds its
/// terms in Kbest order, so every instruction set gives the same sums.
fn accelerations(
    positions: &[Point],
    kbest: &[usize],
    gm: &[f32],
    stream: u32,
) -> (Vec<f32>, Vec<f32>) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { accelerations_avx2(positions, kbest, gm, stream) };
    }
    accelerations_portable(positions, kbest, gm, stream)
}

/// [`accelerations`] compiled for AVX2: twice the vector width.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn accelerations_avx2(
    positions: &[Point],
    kbest: &[usize],
    gm: &[f32],
    stream: u32,
) -> (Vec<f32>, Vec<f32>) {
    accelerations_portable(positions, kbest, gm, stream)
}

#[inline(always)]
fn accelerations_portable(
    positions: &[Point],
    kbest: &[usize],
    gm: &[f32],
    stream: u32,
) -> (Vec<f32>, Vec<f32>) {
    let n = positions.len();
    let xs: Vec<f32> = positions.iter().map(|p| p.x as f32).collect();
    let ys: Vec<f32> = positions.iter().map(|p| p.y as f32).collect();
    let (mut ax, mut ay) = (vec![0.0f32; n], vec![0.0f32; n]);
    for &j in kbest {
        let (xj, yj, gmj) = (xs[j], ys[j], gm[j]);
        let weights = PairWeights::new(stream, j);
        // The term with j = i is 0 (x_j − x_i = 0), so it is not skipped.
        for i in 0..n {
            let (dx, dy) = (xj - xs[i], yj - ys[i]);
            let w = weights.get(i) * gmj / ((dx * dx + dy * dy).sqrt() + EPSILON as f32);
            ax[i] += dx * w;
            ay[i] += dy * w;
        }
    }
    (ax, ay)
}

/// Chris Wellons' `lowbias32` integer hash (hash-prospector): a bijection
/// on `u32` with near-ideal avalanche.
#[inline(always)]
fn lowbias32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^ (x >> 16)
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
        // Kbest: the k heaviest agents, heaviest first, ties to the lower
        // index.
        let kbest = best_indices(&mass, k);

        let stream: u32 = rng.random();
        let gm: Vec<f32> = mass.iter().map(|&m| (g * m) as f32).collect();
        let (ax, ay) = accelerations(&self.positions, &kbest, &gm, stream);
        let mut next = Vec::with_capacity(n);
        for i in 0..n {
            let v =
                self.velocities[i] * rng.random::<f64>() + Vec2::new(ax[i].into(), ay[i].into());
            self.velocities[i] = v;
            next.push(space.clamp(self.positions[i] + v));
        }
        self.positions = next;
        self.fitness = fitness.to_vec();
    }

    /// The lightest agents (worst last score) restart at the immigrants, at rest.
    fn immigrate(&mut self, points: &[Point]) -> Vec<usize> {
        let slots = worst_indices(&self.fitness, points.len());
        for (&i, &p) in slots.iter().zip(points) {
            self.positions[i] = p;
            self.velocities[i] = Vec2::ZERO;
        }
        slots
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masses_are_normalised() {
        assert_eq!(masses(&[-3.0, -1.0, -2.0]), vec![0.0, 2.0 / 3.0, 1.0 / 3.0]);
        assert_eq!(masses(&[2.0, 2.0]), vec![0.5, 0.5]);
    }

    #[test]
    fn accelerations_are_the_same_with_and_without_avx2() {
        use rand::SeedableRng;
        let mut rng = Rng::seed_from_u64(5);
        // 37 agents: the vector loops end with a remainder.
        let positions: Vec<Point> = (0..37)
            .map(|_| Point::new(rng.random_range(0.0..256.0), rng.random_range(0.0..256.0)))
            .collect();
        let gm: Vec<f32> = (0..37).map(|_| rng.random_range(0.0..3.0)).collect();
        let kbest = [4, 0, 36, 17, 9];
        let portable = accelerations_portable(&positions, &kbest, &gm, 77);
        // Pulled towards the attractors, with random weights.
        assert!(portable.0.iter().chain(&portable.1).all(|a| a.is_finite()));
        assert!(portable.0.iter().any(|&a| a != 0.0));
        assert_eq!(accelerations(&positions, &kbest, &gm, 77), portable);
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: checked just above.
            let avx2 = unsafe { accelerations_avx2(&positions, &kbest, &gm, 77) };
            assert_eq!(avx2, portable);
        }
    }
}
