//! Particle swarm optimisation (Kennedy & Eberhart 1995, "Particle Swarm
//! Optimization", Proc. ICNN) with the linearly decreasing inertia weight of
//! Shi & Eberhart (1998, "A Modified Particle Swarm Optimizer", Proc. IEEE
//! ICEC).
//!
//! Every particle `i` has a position `x_i`, a velocity `v_i` and a personal
//! best `p_i`; `g` is the best personal best of the swarm (the global-best
//! topology). Per coordinate, with fresh `r1, r2 ~ U(0,1)`:
//!
//! ```text
//! v_i ← w(t)·v_i + c1·r1·(p_i − x_i) + c2·r2·(g − x_i)
//! v_i ← clamp(v_i, −v_max, v_max),   v_max = 0.2 · extent
//! x_i ← x_i + v_i
//! w(t) = w_max − (w_max − w_min) · t / T,   w_max = 0.9, w_min = 0.4
//! ```
//!
//! with the acceleration coefficients `c1 = c2 = 2.0` of both papers (the
//! inertia-weight form, *not* Clerc's constriction with `c = 1.49445`).
//! Positions are clamped into the search space after the move (the velocity
//! is kept).
//!
//! Personal bests are remembered positions whose scores go stale as the
//! landscape changes, so each generation asks for the `N` positions *and* the
//! personal bests (positions first; only the `N` positions in the first
//! generation, before any personal best exists). A personal best that is
//! the particle's position (an immigrant, at rest where it started) is not
//! asked twice: its fresh score is the position's. `p_i` becomes `x_i` when
//! `f(x_i) > f(p_i)` in the same batch, and `g` is the personal best with
//! the highest fresh score.

use super::{Backbone, BackboneParams, Generation, Rng, best_index, worst_indices};
use kurbo::{Point, Vec2};
use rand::RngExt;

/// Inertia weight at the start of the run.
pub const W_MAX: f64 = 0.9;
/// Inertia weight at the end of the run.
pub const W_MIN: f64 = 0.4;
/// Cognitive acceleration coefficient `c1`.
pub const C1: f64 = 2.0;
/// Social acceleration coefficient `c2`.
pub const C2: f64 = 2.0;
/// Velocity clamp as a fraction of the search space's long side.
pub const V_MAX: f64 = 0.2;

/// The `pso` backbone: a global-best particle swarm with linearly
/// decreasing inertia.
pub struct ParticleSwarm {
    size: usize,
    positions: Vec<Point>,
    velocities: Vec<Vec2>,
    /// Personal bests `p_i`; empty until the first generation is told.
    personal: Vec<Point>,
    /// Fresh fitness of each personal best, from the last `tell`.
    personal_fitness: Vec<f64>,
    /// The particles whose personal bests the last `ask` asked for, in
    /// order after the positions (the others sit on their personal bests).
    asked_personal: Vec<usize>,
}

impl ParticleSwarm {
    /// A swarm of `params.population` particles.
    pub fn new(params: &BackboneParams) -> Self {
        Self {
            size: params.population,
            positions: Vec::new(),
            velocities: Vec::new(),
            personal: Vec::new(),
            personal_fitness: Vec::new(),
            asked_personal: Vec::new(),
        }
    }
}

impl Backbone for ParticleSwarm {
    fn ask(&mut self, generation: &Generation, rng: &mut Rng) -> Vec<Point> {
        if self.positions.is_empty() {
            let v_max = V_MAX * generation.space.extent();
            self.positions = (0..self.size)
                .map(|_| generation.space.sample(rng))
                .collect();
            self.velocities = (0..self.size)
                .map(|_| {
                    Vec2::new(
                        rng.random_range(-v_max..=v_max),
                        rng.random_range(-v_max..=v_max),
                    )
                })
                .collect();
        }
        self.asked_personal.clear();
        self.asked_personal
            .extend((0..self.personal.len()).filter(|&i| self.personal[i] != self.positions[i]));
        let mut asked = self.positions.clone();
        asked.extend(self.asked_personal.iter().map(|&i| self.personal[i]));
        asked
    }

    fn tell(&mut self, fitness: &[f64], generation: &Generation, rng: &mut Rng) {
        let n = self.positions.len();
        if n == 0 {
            return;
        }
        let (current, asked_personal) = fitness.split_at(n);
        // Fresh scores of the personal bests after the update.
        let mut personal_fitness = current.to_vec();
        if self.personal.is_empty() {
            self.personal = self.positions.clone();
        } else {
            debug_assert_eq!(asked_personal.len(), self.asked_personal.len());
            // A personal best not asked for is the position: same score.
            let mut remembered = current.to_vec();
            for (&i, &f) in self.asked_personal.iter().zip(asked_personal) {
                remembered[i] = f;
            }
            for i in 0..n {
                if current[i] > remembered[i] {
                    self.personal[i] = self.positions[i];
                } else {
                    personal_fitness[i] = remembered[i];
                }
            }
        }
        let global = self.personal[best_index(&personal_fitness).expect("non-empty swarm")];
        self.personal_fitness = personal_fitness;

        let space = generation.space;
        let v_max = V_MAX * space.extent();
        let w = W_MAX - (W_MAX - W_MIN) * generation.progress();
        for i in 0..n {
            let x = self.positions[i];
            let p = self.personal[i];
            let v = self.velocities[i];
            let mut axis = |v: f64, x: f64, p: f64, g: f64| {
                let (r1, r2) = (rng.random::<f64>(), rng.random::<f64>());
                (w * v + C1 * r1 * (p - x) + C2 * r2 * (g - x)).clamp(-v_max, v_max)
            };
            let v = Vec2::new(axis(v.x, x.x, p.x, global.x), axis(v.y, x.y, p.y, global.y));
            self.velocities[i] = v;
            self.positions[i] = space.clamp(x + v);
        }
    }

    /// The particles with the worst personal bests restart at the
    /// immigrants, at rest, with the immigrant as their personal best
    /// (asked once, with the positions).
    fn immigrate(&mut self, points: &[Point]) -> Vec<usize> {
        let slots = worst_indices(&self.personal_fitness, points.len());
        for (&i, &p) in slots.iter().zip(points) {
            self.positions[i] = p;
            self.velocities[i] = Vec2::ZERO;
            self.personal[i] = p;
        }
        slots
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An immigrant sits on its personal best: asked once, and its
    /// personal best gets its position's score; the other personal bests
    /// keep their own scores.
    #[test]
    fn a_personal_best_on_its_position_is_asked_once() {
        use crate::optimize::SearchSpace;
        use kurbo::Rect;
        use rand::SeedableRng;
        let params = BackboneParams {
            population: 4,
            ..BackboneParams::default()
        };
        let mut pso = ParticleSwarm::new(&params);
        let space = SearchSpace::uniform(Rect::new(0.0, 0.0, 10.0, 10.0));
        let generation = Generation {
            index: 0,
            total: 10,
            space: &space,
            immigrants: 2,
        };
        let mut rng = Rng::seed_from_u64(1);
        assert_eq!(pso.ask(&generation, &mut rng).len(), 4);
        pso.tell(&[1.0, 2.0, 3.0, 4.0], &generation, &mut rng);
        // The two worst (particles 0 and 1) restart at the immigrants.
        let immigrants = [Point::new(1.0, 1.0), Point::new(2.0, 2.0)];
        assert_eq!(pso.immigrate(&immigrants), [0, 1]);
        let asked = pso.ask(&generation, &mut rng);
        assert_eq!(&asked[..2], &immigrants);
        assert_eq!(asked[4..], [pso.personal[2], pso.personal[3]]);
        pso.tell(&[0.5, 0.25, 0.0, 0.0, 10.0, 20.0], &generation, &mut rng);
        assert_eq!(pso.personal_fitness, [0.5, 0.25, 10.0, 20.0]);
        assert_eq!(&pso.personal[..2], &immigrants);
    }
}
